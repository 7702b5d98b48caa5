//! Anytime search: after its first plan a weighted-A* or greedy search keeps going with the
//! incumbent as a bound and must end at the brute-force optimum, proven; every plan it
//! reports on the way is valid and cheaper than the one before; a limit returns the
//! incumbent.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{Office, domain_path};
use std::sync::{Arc, Mutex};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::search::{Limits, Options, Outcome, PlanHook, SearchKind, search};
use tmpnav_task::task::Task;

fn office_task(office: &Office) -> Task {
    let (domain, problem) = office_model(office);
    tmpnav_task::ground::ground(&domain, &problem, None).unwrap()
}

fn office_model(office: &Office) -> (tmpnav_pddl::Domain, tmpnav_pddl::Problem) {
    let domain_text = std::fs::read_to_string(domain_path("office_static.pddl")).unwrap();
    common::parse_checked(&domain_text, &office.problem(true))
}

/// The metric the validator gives the plan's text (the oracle for each reported plan).
fn validated_metric(
    task: &Task,
    model: &(tmpnav_pddl::Domain, tmpnav_pddl::Problem),
    plan: &tmpnav_task::search::Plan,
) -> f64 {
    let text = tmpnav_task::plan_output::format_plan(task, plan);
    common::validate_lifted(&model.0, &model.1, &text)
        .unwrap_or_else(|e| panic!("reported plan rejected: {e}\n{text}"))
        .metric
}

/// Run `options` with a hook that records the metric of every reported plan (validated).
fn run_recording(
    task: &Task,
    office: &Office,
    options: Options,
) -> (tmpnav_task::search::SearchResult, Vec<f64>) {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let task_copy = Arc::new(task.clone());
    let model = Arc::new(office_model(office));
    let hook_seen = Arc::clone(&seen);
    let options = Options {
        on_plan: Some(PlanHook(Arc::new(move |plan, _stats| {
            let metric = validated_metric(&task_copy, &model, plan);
            assert!((metric - plan.metric).abs() < 1e-6);
            hook_seen.lock().unwrap().push(plan.metric);
        }))),
        ..options
    };
    let result = search(task, None, &options).unwrap();
    let seen = seen.lock().unwrap().clone();
    (result, seen)
}

#[test]
fn anytime_searches_end_at_the_brute_force_optimum() {
    let mut improved_somewhere = false;
    for seed in 300..312u64 {
        let office = Office::random(seed, 3 + (seed as usize % 4));
        let optimum = office.brute_force(&|d, _| d);
        let task = office_task(&office);
        for (search_kind, heuristic) in [
            (SearchKind::Greedy, HeuristicKind::Ff),
            (SearchKind::Greedy, HeuristicKind::LmCut),
            (SearchKind::WeightedAStar, HeuristicKind::Ff),
            (SearchKind::AStar, HeuristicKind::Ff),
        ] {
            let (result, seen) = run_recording(
                &task,
                &office,
                Options {
                    search: search_kind,
                    heuristic,
                    anytime: true,
                    ..Options::default()
                },
            );
            let Outcome::Solved { plan, optimal } = result.outcome else {
                panic!("seed {seed}: {:?}", result.outcome);
            };
            let what = format!("seed {seed} {search_kind:?} {heuristic:?}");
            assert!(optimal, "{what}: an exhausted anytime search is optimal");
            assert!(
                (plan.metric - optimum).abs() < 1e-6,
                "{what}: {} vs brute force {optimum}",
                plan.metric
            );
            assert!(!seen.is_empty(), "{what}: the plan was reported");
            assert!(
                seen.windows(2).all(|w| w[1] < w[0]),
                "{what}: each report improves: {seen:?}"
            );
            assert!((seen.last().unwrap() - plan.metric).abs() < 1e-9, "{what}");
            improved_somewhere |= seen.len() > 1;
        }
    }
    // The control: some first plan was not optimal, so the anytime phase did real work.
    assert!(improved_somewhere);
}

#[test]
fn without_anytime_greedy_stops_at_its_first_plan() {
    // The same hook in a plain greedy search: the result is the last plan reported, and
    // on some seed it is worse than the optimum (what anytime is for).
    let mut worse_somewhere = false;
    for seed in 300..312u64 {
        let office = Office::random(seed, 3 + (seed as usize % 4));
        let optimum = office.brute_force(&|d, _| d);
        let task = office_task(&office);
        let (result, seen) = run_recording(
            &task,
            &office,
            Options {
                search: SearchKind::Greedy,
                heuristic: HeuristicKind::Ff,
                ..Options::default()
            },
        );
        let Outcome::Solved { plan, optimal } = result.outcome else {
            panic!("seed {seed}: {:?}", result.outcome);
        };
        assert!(!optimal);
        assert!((seen.last().unwrap() - plan.metric).abs() < 1e-9);
        worse_somewhere |= plan.metric > optimum + 1e-6;
    }
    assert!(worse_somewhere);
}

#[test]
fn a_limit_in_the_anytime_phase_returns_the_incumbent() {
    // Stop after each of a range of node counts: whenever a plan had been reported, the
    // limit returns exactly the last one; the reported costs only go down with more nodes.
    let office = Office::random(305, 6);
    let optimum = office.brute_force(&|d, _| d);
    let task = office_task(&office);
    let mut last_best = f64::INFINITY;
    for max_nodes in [5, 20, 50, 100, 200, 400, 800] {
        let (result, seen) = run_recording(
            &task,
            &office,
            Options {
                search: SearchKind::Greedy,
                heuristic: HeuristicKind::Ff,
                anytime: true,
                limits: Limits {
                    max_nodes: Some(max_nodes),
                    ..Limits::default()
                },
                ..Options::default()
            },
        );
        let best = match result.outcome {
            Outcome::LimitReached { best, .. } => best.map(|p| p.metric),
            Outcome::Solved { plan, optimal } => {
                assert!(optimal);
                Some(plan.metric)
            }
            Outcome::Unsolvable => panic!("solvable"),
        };
        assert_eq!(best, seen.last().copied(), "{max_nodes} nodes");
        if let Some(b) = best {
            assert!(
                b >= optimum - 1e-6 && b <= last_best + 1e-9,
                "{max_nodes}: {b}"
            );
            last_best = b;
        }
    }
    assert!(last_best.is_finite());
}

#[test]
fn anytime_does_not_change_optimal_astar() {
    let office = Office::random(307, 5);
    let task = office_task(&office);
    let plain = search(&task, None, &Options::default()).unwrap();
    let anytime = search(
        &task,
        None,
        &Options {
            anytime: true,
            ..Options::default()
        },
    )
    .unwrap();
    let (Outcome::Solved { plan: a, .. }, Outcome::Solved { plan: b, .. }) =
        (plain.outcome, anytime.outcome)
    else {
        panic!("not solved");
    };
    assert_eq!(a.metric, b.metric);
    assert_eq!(plain.stats.expanded, anytime.stats.expanded);
}
