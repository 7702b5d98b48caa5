//! ABI 1.4's step family of the belief plugins answers, for every target at once, what
//! `evaluate_steps` answers target by target: checked on the strip scenario from the
//! start belief and from the walks in progress three edges deep, for both stepwise costs,
//! with and without motion plans and with each target weighed apart.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use tmpnav_abi::Step;
use tmpnav_belief_plugin::{CostKind, Engine};

const STRIP: &str = include_str!("../../../crates/plan/tests/data/strip.json");

fn check(kind: CostKind) {
    let pairs = [("search", "exact"), ("epsilon", "0"), ("seed", "1")];
    let engine = Engine::new(kind, &pairs, STRIP).unwrap();
    let regions = engine.roadmap.instances.len();
    // Each target its own weights: the remaining bound weighs `external` by the first
    // (a negative weight claims nothing).
    let weights: Vec<Vec<f64>> = (0..regions)
        .map(|t| vec![[1.0, 2.5, -1.0][t % 3], 0.0])
        .collect();
    let targets: Vec<(usize, &[f64])> = weights
        .iter()
        .enumerate()
        .map(|(t, w)| (t, w.as_slice()))
        .collect();
    let mut frontier = vec![engine.initial_state().encode()];
    let (mut walks_checked, mut finished_checked) = (0, 0);
    for _depth in 0..4 {
        let mut next = Vec::new();
        for state in &frontier {
            for plans in [false, true] {
                let family = engine
                    .step_family(state, &targets, plans)
                    .unwrap()
                    .expect("stepwise");
                assert_eq!(family.finished_counts.len(), regions);
                assert_eq!(family.bounds.len(), regions * family.walks.len());
                let mut offset = 0;
                for (c, &(target, w)) in targets.iter().enumerate() {
                    let steps = engine.steps(state, target, w, plans).unwrap().unwrap();
                    let (walks, finished): (Vec<Step>, Vec<Step>) =
                        steps.into_iter().partition(|s| !s.finished);
                    let count = family.finished_counts[c];
                    assert_eq!(
                        family.finished[offset..offset + count],
                        finished[..],
                        "{kind:?} target {target}"
                    );
                    offset += count;
                    finished_checked += count;
                    assert_eq!(walks.len(), family.walks.len(), "{kind:?} target {target}");
                    for (w, (mine, shared)) in walks.iter().zip(&family.walks).enumerate() {
                        assert_eq!(
                            (&mine.values, &mine.state, &mine.motion_plan, mine.feasible),
                            (
                                &shared.values,
                                &shared.state,
                                &shared.motion_plan,
                                shared.feasible
                            ),
                            "{kind:?} target {target} walk {w}"
                        );
                        let bound = family.bounds[c * family.walks.len() + w];
                        assert_eq!(
                            mine.remaining_bound.to_bits(),
                            bound.to_bits(),
                            "{kind:?} target {target} walk {w}"
                        );
                        walks_checked += 1;
                    }
                }
                assert_eq!(offset, family.finished.len());
                if !plans {
                    next.extend(family.walks.iter().take(3).map(|w| w.state.clone()));
                }
            }
        }
        frontier = next;
    }
    assert!(
        walks_checked > 100 && finished_checked > 0,
        "{kind:?}: {walks_checked} walks and {finished_checked} finished steps checked"
    );
}

#[test]
fn the_family_of_config4_is_its_steps_per_target() {
    check(CostKind::Uncertainty);
}

#[test]
fn the_family_of_config3_is_its_steps_per_target() {
    check(CostKind::DistanceAndUncertainty);
}
