//! The four configuration plugins, loaded through `tmpnav-host` as the planner loads them,
//! against hand-checkable oracles on a small scenario. The plugins are cdylibs: build them
//! first (`cargo build -p tmpnav-plugin-config1 …`; `cargo xtask test` does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BinaryHeap;
use std::path::{Path, PathBuf};

use tmpnav_host::Plugin;
use tmpnav_plan::{PlanError, Session, load_problem};
use tmpnav_prm::{Roadmap, scenario as prm_scenario};
use tmpnav_task::attachment::{Attachment, Call};
use tmpnav_task::search::Options;
use tmpnav_world::Scenario;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn domain() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../domains/office.pddl")
}

fn load(name: &str) -> Plugin {
    Plugin::load(name).unwrap_or_else(|e| {
        panic!("{e}\n(build the plugins first: cargo build -p tmpnav-plugin-{name})")
    })
}

fn scenario() -> (Scenario, String) {
    let path = data("strip.json");
    (
        Scenario::load(&path).unwrap(),
        std::fs::read_to_string(&path).unwrap(),
    )
}

/// The roadmap the plugins build from the same scenario and seed (construction is
/// deterministic).
fn roadmap(scenario: &Scenario) -> Roadmap {
    Roadmap::build(
        scenario,
        &prm_scenario::roadmap_config(scenario),
        prm_scenario::start_position(scenario),
    )
    .unwrap()
}

/// Plain Dijkstra on edge lengths, written here independently of the plugin's searches.
fn shortest(roadmap: &Roadmap, from: usize) -> Vec<f64> {
    let mut dist = vec![f64::INFINITY; roadmap.nodes.len()];
    let mut done = vec![false; roadmap.nodes.len()];
    dist[from] = 0.0;
    let mut heap = BinaryHeap::new();
    heap.push((std::cmp::Reverse(0u64), from));
    while let Some((_, u)) = heap.pop() {
        if done[u] {
            continue;
        }
        done[u] = true;
        for &e in &roadmap.outgoing[u] {
            let edge = &roadmap.edges[e];
            let d = dist[u] + edge.length();
            if d < dist[edge.to] {
                dist[edge.to] = d;
                // Order by the bits of a non-negative float: monotone for d >= 0.
                heap.push((std::cmp::Reverse(d.to_bits()), edge.to));
            }
        }
    }
    dist
}

fn call<'a>(trigger: &'a [&'a str], state: &'a [u8]) -> Call<'a> {
    Call {
        action: "goto_region",
        args: &[],
        trigger_args: trigger,
        state,
        is_heuristic: false,
    }
}

#[test]
fn config1_costs_the_shortest_roadmap_path() {
    let (scenario, text) = scenario();
    let map = roadmap(&scenario);
    let dist = shortest(&map, map.start);
    for search in ["exact", "bfs"] {
        let plugin = load("config1")
            .create(&[("search".into(), search.into())], &text)
            .unwrap();
        assert_eq!(plugin.indirect_fluents(), ["external", "bound"]);
        let init = plugin.initial_state().unwrap();
        for (r, region) in ["a", "l"].iter().enumerate() {
            let region_index = map.region_index(region).unwrap();
            let best = map.instances[region_index]
                .iter()
                .map(|&g| dist[g])
                .fold(f64::INFINITY, f64::min);
            let answer = plugin.evaluate(&call(&["s", region], &init)).unwrap();
            assert!(answer.feasible);
            if search == "exact" {
                assert!(
                    (answer.values[0] - best).abs() < 1e-9,
                    "{region}: {} vs {best}",
                    answer.values[0]
                );
            } else {
                assert!(
                    answer.values[0] >= best - 1e-9,
                    "bfs below the shortest path"
                );
            }
            // The motion plan drives roadmap edges whose lengths add up to the cost, and
            // ends where `bound` says: its goal trace.
            let plan = plugin
                .motion_plan(&call(&["s", region], &init))
                .unwrap()
                .unwrap();
            assert!(
                plan.instantiation.starts_with(&format!("{region}#")),
                "{}",
                plan.instantiation
            );
            let mut length = 0.0;
            for pair in plan.waypoints.windows(2) {
                let (a, b) = (
                    pair[0].node.unwrap() as usize,
                    pair[1].node.unwrap() as usize,
                );
                let e = map
                    .edge_between(a, b)
                    .expect("consecutive waypoints are roadmap neighbours");
                length += map.edges[e].length();
            }
            assert!((length - answer.values[0]).abs() < 1e-9);
            let last = plan.waypoints.last().unwrap();
            let trace = last.covariance[0] + last.covariance[4] + last.covariance[8];
            assert!((trace - answer.values[1]).abs() < 1e-12);
            // The lower bound the heuristic uses never exceeds the answer.
            let lb = plugin
                .lower_bound("goto_region", &[], &["s", region])
                .unwrap()
                .unwrap();
            assert!(
                lb[0] <= answer.values[0] + 1e-9 && lb[1] == 0.0,
                "bound {lb:?} (r = {r})"
            );
        }
    }
}

#[test]
fn config2_costs_the_euclidean_distance_to_the_nearest_instantiation() {
    let (scenario, text) = scenario();
    let map = roadmap(&scenario);
    let plugin = load("config2").create(&[], &text).unwrap();
    let init = plugin.initial_state().unwrap();
    let start = map.nodes[map.start].position;
    let a = map.region_index("a").unwrap();
    let nearest = map.instances[a]
        .iter()
        .map(|&g| (map.nodes[g].position - start).norm())
        .fold(f64::INFINITY, f64::min);
    let answer = plugin.evaluate(&call(&["s", "a"], &init)).unwrap();
    assert!(answer.feasible);
    assert!((answer.values[0] - nearest).abs() < 1e-12);
    // The successor starts where the straight line ended: from there, a is 0 away.
    let again = plugin.evaluate(&call(&["a", "a"], &answer.state)).unwrap();
    assert_eq!(again.values[0], 0.0);
    // bound grows along an open straight line without landmarks early on: it is the EKF's
    // trace at the end, above the start trace of 0.0225 for a 9 m drive.
    assert!(answer.values[1] > 0.0225);
}

#[test]
fn config3_adds_the_euclidean_distance_to_the_uncertainty_of_config4() {
    let (scenario, text) = scenario();
    let map = roadmap(&scenario);
    let three = load("config3").create(&[], &text).unwrap();
    let four = load("config4").create(&[], &text).unwrap();
    let init = three.initial_state().unwrap();
    let answer3 = three.evaluate(&call(&["s", "l"], &init)).unwrap();
    let plan3 = three
        .motion_plan(&call(&["s", "l"], &init))
        .unwrap()
        .unwrap();
    let answer4 = four.evaluate(&call(&["s", "l"], &init)).unwrap();
    // Recompute config3's cost from its own plan: distance + Σ traces after the start + goal trace.
    let trace =
        |w: &tmpnav_task::attachment::Waypoint| w.covariance[0] + w.covariance[4] + w.covariance[8];
    let first = &plan3.waypoints[0];
    let last = plan3.waypoints.last().unwrap();
    let distance = (last.pose[0] - first.pose[0]).hypot(last.pose[1] - first.pose[1]);
    let c_sigma: f64 = plan3.waypoints[1..].iter().map(trace).sum();
    assert!((answer3.values[0] - (distance + c_sigma + trace(last))).abs() < 1e-9);
    assert!((answer3.values[1] - trace(last)).abs() < 1e-12);
    // Both plugins run the default bfs search, whose tree does not depend on the cost, so
    // they choose among the same walks, one per instantiation i of l: config4 answers
    // min_i U_i (U = c_Σ + c_Σg) and config3 min_i (d_i + U_i) ≥ min_i d_i + min_i U_i,
    // with d_i the straight-line distance to instantiation i: config3 ≥ config4 + least.
    let l = map.region_index("l").unwrap();
    let start = map.nodes[map.start].position;
    let least = map.instances[l]
        .iter()
        .map(|&g| (map.nodes[g].position - start).norm())
        .fold(f64::INFINITY, f64::min);
    assert!(answer4.feasible);
    assert!(
        answer3.values[0] >= answer4.values[0] + least - 1e-9,
        "config3 {} < config4 {} + distance {least}",
        answer3.values[0],
        answer4.values[0]
    );
}

#[test]
fn an_unmeetable_eta_is_infeasible_and_the_planner_says_why() {
    let (_, text) = scenario();
    let plugin = load("config4")
        .create(&[("eta".into(), "0.0001".into())], &text)
        .unwrap();
    let init = plugin.initial_state().unwrap();
    let answer = plugin.evaluate(&call(&["s", "a"], &init)).unwrap();
    assert!(!answer.feasible);
    assert!(
        answer.values[1] > 0.0001,
        "bound holds the least reachable trace"
    );

    let (d, p) = load_problem(&domain(), &data("strip.pddl")).unwrap();
    let session = Session::start(
        "config4",
        &data("strip.json"),
        &[("eta".into(), "0.0001".into())],
        false,
    )
    .unwrap();
    let err = session
        .plan(&d, &p, &Options::default())
        .err()
        .expect("no plan");
    assert!(matches!(err, PlanError::Unsolvable(_)), "{err}");
    assert_eq!(err.exit_code(), 3);
    let message = err.to_string();
    assert!(
        // The action named depends on the search's order: every navigation from s fails.
        (message.contains("(goto_region r s a)") || message.contains("(goto_region r s l)"))
            && message.contains("η = 0.0001"),
        "{message}"
    );
}

#[test]
fn unknown_parameters_are_refused_by_name() {
    let (_, text) = scenario();
    let err = load("config1")
        .create(&[("densty".into(), "2".into())], &text)
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("unknown parameter `densty`"),
        "{err}"
    );
}

#[test]
fn exact_is_never_above_bfs_on_the_office_roadmap() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/office.json"),
    )
    .unwrap();
    // A sparse roadmap keeps the exact search small enough for a test.
    let params = |search: &str| {
        vec![
            ("density".to_owned(), "0.4".to_owned()),
            ("search".to_owned(), search.to_owned()),
            ("epsilon".to_owned(), "0.1".to_owned()),
            ("label_cap".to_owned(), "50000".to_owned()),
            // Without a collision budget (the default since 2026-12-18, given here so a
            // scenario's own budget cannot enter): under one, bfs's single tree reaches
            // too few targets within it to compare.
            ("collision_probability".to_owned(), "1".to_owned()),
        ]
    };
    let (Ok(bfs), Ok(exact)) = (
        load("config4").create(&params("bfs"), &text),
        load("config4").create(&params("exact"), &text),
    ) else {
        panic!("office roadmap at d = 0.4 could not be built");
    };
    let init = bfs.initial_state().unwrap();
    let mut compared = 0;
    for target in ["c1", "c3", "c4", "l"] {
        let b = bfs.evaluate(&call(&["s", target], &init)).unwrap();
        let e = exact.evaluate(&call(&["s", target], &init)).unwrap();
        if b.feasible {
            assert!(e.feasible, "{target}: bfs feasible, exact not");
            assert!(
                e.values[0] <= b.values[0] + 1e-9,
                "{target}: exact {} > bfs {}",
                e.values[0],
                b.values[0]
            );
            compared += 1;
        }
    }
    assert!(compared >= 2, "too few feasible targets to compare");
}
