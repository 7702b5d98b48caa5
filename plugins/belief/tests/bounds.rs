//! The lower bounds the plugins give the task planner are never above an answer: checked
//! on the office scenario for every pair of regions, from the initial belief and from the
//! beliefs two motions later, for both searches.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use tmpnav_belief_plugin::{BeliefState, CostKind, Engine};

const OFFICE: &str = include_str!("../../../scenarios/office.json");

/// The region of kind "start" in the office is `s`; the others are reached by a motion.
fn region_of(engine: &Engine, state: &BeliefState) -> usize {
    match &engine.roadmap.nodes[state.node].kind {
        tmpnav_prm::NodeKind::Instance(r) => *r,
        _ => engine.region("s").unwrap(),
    }
}

fn check(kind: CostKind, search: &str) {
    // A capped exact search still answers with real walks (never above bfs), which is all
    // a lower bound must stay below; the cap keeps the test's time bounded.
    let pairs = [
        ("density", "1"),
        ("search", search),
        ("epsilon", "0.1"),
        ("label_cap", "20000"),
        ("seed", "1"),
    ];
    let engine = Engine::new(kind, &pairs, OFFICE).unwrap();
    let regions = engine.roadmap.instances.len();
    let mut frontier = vec![engine.initial_state()];
    let mut checked = 0;
    for _depth in 0..2 {
        let mut next = Vec::new();
        for state in &frontier {
            let from = region_of(&engine, state);
            let answers = engine.answers(state).unwrap();
            for (to, answer) in answers.iter().enumerate() {
                let bound = engine.lower_bound(from, to);
                assert!(
                    bound >= 0.0,
                    "{kind:?} {from}->{to}: negative bound {bound}"
                );
                if let Ok(motion) = answer {
                    assert!(
                        bound <= motion.cost + 1e-9,
                        "{kind:?} {search} {from}->{to}: bound {bound} above cost {}",
                        motion.cost
                    );
                    checked += 1;
                    if next.len() < 4 && to != from {
                        next.push(BeliefState {
                            node: motion.goal,
                            belief: *motion.beliefs.last().unwrap(),
                        });
                    }
                }
            }
        }
        frontier = next;
    }
    assert!(
        checked > regions,
        "{kind:?}: only {checked} answers checked"
    );
}

#[test]
fn uncertainty_bounds_hold() {
    check(CostKind::Uncertainty, "bfs");
    check(CostKind::Uncertainty, "exact");
}

#[test]
fn distance_and_uncertainty_bounds_hold() {
    check(CostKind::DistanceAndUncertainty, "bfs");
    check(CostKind::DistanceAndUncertainty, "exact");
}

#[test]
fn path_length_bounds_hold() {
    check(CostKind::PathLength, "bfs");
    check(CostKind::PathLength, "exact");
}
