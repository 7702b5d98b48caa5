//! Optimality on generated office problems: A* with an admissible heuristic must return
//! the brute-force optimum over visiting orders.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Office, domain_path, dump};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::{Options, Outcome, SearchKind, search};

fn solve_static(office: &Office, heuristic: HeuristicKind, kind: SearchKind) -> f64 {
    solve_static_named(office, heuristic, kind, None)
}

fn solve_static_named(
    office: &Office,
    heuristic: HeuristicKind,
    kind: SearchKind,
    name: Option<&str>,
) -> f64 {
    let domain_text = std::fs::read_to_string(domain_path("office_static.pddl")).unwrap();
    let problem_text = office.problem(true);
    let (domain, problem) = common::parse_checked(&domain_text, &problem_text);
    let task = tmpnav_task::ground::ground(&domain, &problem, None).unwrap();
    let options = Options {
        search: kind,
        heuristic,
        ..Options::default()
    };
    let result = search(&task, None, &options).unwrap();
    match result.outcome {
        Outcome::Solved { plan, .. } => {
            let text = tmpnav_task::plan_output::format_plan(&task, &plan);
            let v = common::validate_lifted(&domain, &problem, &text).unwrap();
            assert!((v.metric - plan.metric).abs() < 1e-9);
            if let Some(name) = name {
                dump(name, &domain_text, &problem_text, &text);
            }
            plan.metric
        }
        other => panic!("not solved: {other:?}"),
    }
}

#[test]
fn astar_lmcut_matches_brute_force_on_fifty_seeds() {
    for seed in 0..50u64 {
        let k = 2 + (seed as usize % 7);
        let office = Office::random(seed, k);
        let expected = office.brute_force(&|d, _| d);
        let name = format!("office-seed{seed}-k{k}");
        let got = solve_static_named(
            &office,
            HeuristicKind::LmCut,
            SearchKind::AStar,
            Some(&name),
        );
        assert!(
            (got - expected).abs() < 1e-6,
            "seed {seed}, k {k}: A* cost {got}, brute force {expected}"
        );
    }
}

#[test]
fn every_admissible_heuristic_is_optimal() {
    for seed in 100..106u64 {
        let office = Office::random(seed, 4);
        let expected = office.brute_force(&|d, _| d);
        for h in [
            HeuristicKind::Blind,
            HeuristicKind::HMax,
            HeuristicKind::LmCut,
        ] {
            let got = solve_static(&office, h, SearchKind::AStar);
            assert!(
                (got - expected).abs() < 1e-6,
                "seed {seed} {h:?}: {got} vs {expected}"
            );
        }
    }
}

#[test]
fn satisficing_searches_find_valid_plans_no_cheaper_than_optimal() {
    for seed in 200..205u64 {
        let office = Office::random(seed, 5);
        let expected = office.brute_force(&|d, _| d);
        for kind in [SearchKind::Greedy, SearchKind::WeightedAStar] {
            let got = solve_static(&office, HeuristicKind::Ff, kind);
            assert!(
                got >= expected - 1e-6,
                "seed {seed} {kind:?}: {got} below optimum {expected}"
            );
        }
    }
}
