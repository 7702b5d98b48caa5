//! The mission search's refusals of bad queries, and its answers' consistency on the office
//! (its optimality is checked against an independent brute force in
//! `crates/plan/tests/oracle.rs`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use tmpnav_ekf::TransferEstimator;
use tmpnav_prm::{
    MissionOptions, MissionQuery, Prepared, PrmError, Roadmap, Uncertainty, mission, scenario,
    search::evaluate_walk,
};
use tmpnav_world::Scenario;

fn office() -> (Scenario, Roadmap, Prepared<TransferEstimator>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/office.json");
    let mut sc = Scenario::load(&path).unwrap();
    sc.planner.set_density(0.3).unwrap();
    let roadmap = scenario::roadmap(&sc).unwrap();
    let prepared = Prepared::new(
        TransferEstimator::new(scenario::models(&sc)).unwrap(),
        &roadmap,
    )
    .unwrap();
    (sc, roadmap, prepared)
}

fn query(sc: &Scenario, roadmap: &Roadmap, targets: &[&str], last: &str) -> MissionQuery {
    let region = |n: &str| roadmap.region_index(n).unwrap();
    MissionQuery {
        start: roadmap.start,
        belief: scenario::start_belief(sc),
        eta: sc.planner.eta,
        targets: targets.iter().map(|t| region(t)).collect(),
        last: region(last),
        collision_budget: f64::INFINITY,
    }
}

#[test]
fn bad_queries_are_refused_naming_what_is_wrong() {
    let (sc, roadmap, prepared) = office();
    let good = query(&sc, &roadmap, &["c3"], "l");
    let refuse = |q: &MissionQuery, o: &MissionOptions, needle: &str| {
        let e = mission(&roadmap, &prepared, &Uncertainty, q, o).unwrap_err();
        assert!(e.to_string().contains(needle), "{e} (wanted `{needle}`)");
    };
    let o = MissionOptions::default();
    refuse(
        &MissionQuery {
            start: usize::MAX,
            ..good.clone()
        },
        &o,
        "start node",
    );
    refuse(
        &MissionQuery {
            eta: f64::NAN,
            ..good.clone()
        },
        &o,
        "NaN",
    );
    refuse(
        &MissionQuery {
            targets: vec![good.last],
            ..good.clone()
        },
        &o,
        "twice",
    );
    refuse(
        &MissionQuery {
            last: usize::MAX,
            ..good.clone()
        },
        &o,
        "not on the roadmap",
    );
    refuse(
        &MissionQuery {
            targets: vec![0; 17],
            ..good.clone()
        },
        &o,
        "at most 16",
    );
    let mut nan = good.clone();
    nan.belief.cov[(0, 0)] = f64::NAN;
    refuse(&nan, &o, "start belief");
    let mut indefinite = good.clone();
    indefinite.belief.cov[(1, 1)] = -1.0;
    refuse(&indefinite, &o, "start belief");
    refuse(&good, &MissionOptions { epsilon: -1.0, ..o }, "epsilon");
    refuse(
        &good,
        &MissionOptions {
            epsilon: f64::NAN,
            ..o
        },
        "epsilon",
    );
    let cap = mission(
        &roadmap,
        &prepared,
        &Uncertainty,
        &good,
        &MissionOptions { label_cap: 0, ..o },
    );
    assert!(matches!(
        cap,
        Err(PrmError::InvalidParameter {
            name: "label_cap",
            ..
        })
    ));
}

/// The legs chain into the mission: each starts where the last ended, ends in its region
/// with trace(Σ) ≤ η, and re-priced from the belief the last left costs what it says; a
/// tiny label cap is reported, never a wrong answer; the same query gives the same answer.
#[test]
fn missions_are_walks_that_cost_what_they_say() {
    let (sc, roadmap, prepared) = office();
    let q = query(&sc, &roadmap, &["c3", "c6"], "l");
    let o = MissionOptions {
        epsilon: 0.5,
        ..MissionOptions::default()
    };
    let found = mission(&roadmap, &prepared, &Uncertainty, &q, &o).unwrap();
    let cost = found.cost.expect("the office mission is feasible");
    assert_eq!(found.legs.len(), 3);
    let mut regions: Vec<usize> = found.legs[..2].iter().map(|l| l.region).collect();
    regions.sort_unstable();
    let mut wanted = q.targets.clone();
    wanted.sort_unstable();
    assert_eq!(regions, wanted);
    assert_eq!(found.legs[2].region, q.last);
    let (mut at, mut belief, mut total) = (q.start, q.belief, 0.0);
    for leg in &found.legs {
        assert_eq!(leg.path[0], at);
        assert!(leg.path.len() >= 2, "every leg drives an edge");
        assert!(roadmap.instances[leg.region].contains(&leg.goal));
        assert!(leg.goal_trace <= q.eta);
        let (c, beliefs) =
            evaluate_walk(&roadmap, &prepared, &Uncertainty, &belief, &leg.path).unwrap();
        assert!(
            (c - leg.cost).abs() <= 1e-12 * c.max(1.0),
            "{c} vs {}",
            leg.cost
        );
        total += c;
        at = leg.goal;
        belief = *beliefs.last().unwrap();
    }
    assert!((total - cost).abs() <= 1e-12 * total.max(1.0));
    let again = mission(&roadmap, &prepared, &Uncertainty, &q, &o).unwrap();
    assert_eq!(again.cost, found.cost);
    let capped = mission(
        &roadmap,
        &prepared,
        &Uncertainty,
        &q,
        &MissionOptions { label_cap: 10, ..o },
    )
    .unwrap();
    assert!(capped.stats.cap_reached);
    assert_eq!(capped.cost, None);
}
