//! Dominance bounds (ABI 1.3, `dominance_bounds`): per state a few numbers `lo` and `hi`
//! such that `dominates(a, b)` can say yes only if `lo_a[i] <= hi_b[i]` for every `i`,
//! and says no whenever that fails, so that the host rules out most pairs of stored
//! states without asking.
//!
//! **Why they hold.** `dominates(a, b)` says yes only through the Loewner test
//! `loewner_le(Σ_a, s·Σ_b, 0)` (`s` = 1 for finished states, the plugin's `walk_scale()`
//! for walks in progress; `CostFloors::arrivals_dominate` starts with it
//! whatever the arrival edges), and that test accepts only when `D = s·Σ_b − Σ_a` is
//! positive semidefinite up to its allowance `A = 1e-12·max(amax Σ_a, amax s·Σ_b)` (at
//! least the least positive double). Then for each unit vector `e_i`,
//! `e_iᵀ (D + A·I) e_i = s·Σ_b[i][i] − Σ_a[i][i] + A ≥ 0`, i.e.
//! `Σ_a[i][i] ≤ s·Σ_b[i][i] + A` (the test computes `D[i][i]` with one rounding of
//! relative size 2⁻⁵², far below the 1e-12 of `A`). With the margins below,
//! `lo_a[i] = Σ_a[i][i] − 2e-12·amax Σ_a` and
//! `hi_b[i] = s·Σ_b[i][i] + 2e-12·s·amax Σ_b + f64::MIN_POSITIVE`, so
//! `hi_b[i] − lo_a[i] ≥ s·Σ_b[i][i] − Σ_a[i][i] + A ≥ 0` up to roundings that the doubled
//! margin covers: yes ⇒ `lo_a[i] ≤ hi_b[i]`, and contrapositively a failed bound means no.
//! The same argument for the six directions `v = e_i ± e_j` (`|v|² = 2`) gives
//! `vᵀΣ_a v ≤ s·vᵀΣ_b v + 2A`, bounded the same way with the margins doubled; these see
//! the correlations a diagonal misses (a pair whose diagonals compare but whose Loewner
//! test fails on an off-diagonal entry).
//! For a walk in progress the plugin's quick test also says no whenever
//! `trace(a) > s·trace(b)` or `risk(a) > risk(b) + δ` (`δ` the walk risk slack, 0 for
//! exact comparisons), computed from the bytes exactly as `lo = [trace, …, risk]`,
//! `hi = [s·trace, …, risk + δ]` are here, so those two bounds hold with no margin at
//! all.

use nalgebra::Matrix3;
use tmpnav_abi::DominanceBounds;

use crate::state::layout;

/// The relative margin of the quadratic-form bounds (per `|v|²`): twice the Loewner
/// test's allowance.
pub(crate) const MARGIN: f64 = 2e-12;

/// The pairs `(i, j)` of the directions `e_i + e_j` and `e_i − e_j` the bounds read.
const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// The quadratic-form bounds of a covariance compared within the factor `scale`: for the
/// unit vectors `e_i` and the six `e_i ± e_j`, lower numbers `vᵀΣv − MARGIN·|v|²·amax Σ`
/// and upper numbers `scale·vᵀΣv + MARGIN·|v|²·scale·amax Σ + f64::MIN_POSITIVE`.
fn quadratic_forms(cov: &Matrix3<f64>, scale: f64, lo: &mut Vec<f64>, hi: &mut Vec<f64>) {
    let amax = cov.amax();
    let mut push = |q: f64, norm2: f64| {
        lo.push(q - MARGIN * norm2 * amax);
        hi.push(scale * q + MARGIN * norm2 * scale * amax + f64::MIN_POSITIVE);
    };
    for i in 0..3 {
        push(cov[(i, i)], 1.0);
    }
    for (i, j) in PAIRS {
        let (d, c) = (cov[(i, i)] + cov[(j, j)], cov[(i, j)] + cov[(j, i)]);
        push(d + c, 2.0);
        push(d - c, 2.0);
    }
}

/// The bounds of a finished state whose `dominates` is the Loewner test at scale 1 at the
/// same place (configurations 3 and 4 with dominance on): its quadratic forms.
pub(crate) fn place_bounds(cov: &Matrix3<f64>) -> DominanceBounds {
    let (mut lo, mut hi) = (Vec::with_capacity(9), Vec::with_capacity(9));
    quadratic_forms(cov, 1.0, &mut lo, &mut hi);
    DominanceBounds { lo, hi }
}

/// The bounds of a walk in progress (`bytes` its encoded state, `cov` its decoded
/// covariance), compared within the factor `scale` and the risk slack `risk_slack`: the
/// trace (as the quick test reads it off the bytes), the risk so far, and the quadratic
/// forms.
pub(crate) fn walk_bounds(
    bytes: &[u8],
    cov: &Matrix3<f64>,
    scale: f64,
    risk_slack: f64,
) -> DominanceBounds {
    let (mut lo, mut hi) = (Vec::with_capacity(11), Vec::with_capacity(11));
    let trace = layout::trace(bytes);
    lo.push(trace);
    hi.push(scale * trace);
    let risk = layout::number(bytes, layout::RISK);
    lo.push(risk);
    hi.push(risk + risk_slack);
    quadratic_forms(cov, scale, &mut lo, &mut hi);
    DominanceBounds { lo, hi }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use crate::{BeliefPlugin, Configuration, CostKind};
    use std::collections::BTreeMap;
    use tmpnav_abi::{DominanceBounds, MotionCostPlugin};

    struct Config4;
    impl Configuration for Config4 {
        const NAME: &'static std::ffi::CStr = c"config4";
        const VERSION: &'static std::ffi::CStr = c"0";
        const DESCRIPTION: &'static std::ffi::CStr = c"test";
        const KIND: CostKind = CostKind::Uncertainty;
    }

    const STRIP: &str = include_str!("../../../crates/plan/tests/data/strip.json");

    fn holds(a: &DominanceBounds, b: &DominanceBounds) -> bool {
        a.lo.len() == b.hi.len() && a.lo.iter().zip(&b.hi).all(|(l, h)| l <= h)
    }

    /// Every in-progress state of the walks from the start of the strip scenario, up to
    /// `depth` edges, by dominance key.
    fn walks(
        plugin: &BeliefPlugin<Config4>,
        depth: usize,
        cap: usize,
    ) -> BTreeMap<Vec<u8>, Vec<Vec<u8>>> {
        let engine = &plugin.engine;
        let target = engine.region("a").unwrap();
        let mut frontier = vec![plugin.initial_state().unwrap()];
        let mut classes: BTreeMap<Vec<u8>, Vec<Vec<u8>>> = BTreeMap::new();
        let mut total = 0;
        for _ in 0..depth {
            let mut next = Vec::new();
            for state in &frontier {
                let steps = engine.steps(state, target, &[1.0, 0.0], false).unwrap();
                for step in steps.into_iter().flatten() {
                    if step.finished || !step.feasible || total >= cap {
                        continue;
                    }
                    let key = plugin.dominance_key(&step.state).unwrap();
                    classes.entry(key).or_default().push(step.state.clone());
                    next.push(step.state);
                    total += 1;
                }
            }
            frontier = next;
        }
        classes
    }

    /// On every pair of in-progress states of one class drawn from real walks (and every
    /// pair of finished states at one place, built from them): `dominates == Some(true)`
    /// only where the bounds hold, and `Some(false)` wherever they fail; with a walk scale
    /// above 1 (the host's slack) so that the scaled bounds are exercised.
    #[test]
    fn a_dominating_pair_always_satisfies_the_bounds() {
        // The host's slack of 0.5 makes the scale 1.5 with and without a collision budget;
        // under the budget the risk bound also carries the risk slack.
        for budget in ["0.01", "1"] {
            let params = [
                ("search", "exact"),
                ("epsilon", "0.5"),
                ("tmpnav.step_slack", "0.5"),
                ("collision_probability", budget),
                ("density", "1"),
            ];
            let plugin = BeliefPlugin::<Config4>::new(&params, STRIP).unwrap();
            let scale = plugin.walk_scale();
            let classes = walks(&plugin, 6, 4000);
            let (mut pairs, mut yes, mut ruled_out, mut tight_fails) = (0, 0, 0, 0);
            for states in classes.values() {
                let bounds: Vec<DominanceBounds> = states
                    .iter()
                    .map(|s| plugin.dominance_bounds(s).unwrap().unwrap())
                    .collect();
                for (i, a) in states.iter().enumerate() {
                    for (j, b) in states.iter().enumerate() {
                        if i == j {
                            continue;
                        }
                        pairs += 1;
                        let verdict = plugin.dominates(a, b).unwrap();
                        if holds(&bounds[i], &bounds[j]) {
                            if verdict == Some(true) {
                                yes += 1;
                                // A bound made too tight (the diagonal's upper numbers
                                // without the walk scale) fails on some dominating pair.
                                let unscaled = bounds[j].hi[2..5]
                                    .iter()
                                    .zip(&bounds[i].lo[2..5])
                                    .any(|(h, l)| *l > h / scale);
                                tight_fails += usize::from(unscaled);
                            }
                        } else {
                            ruled_out += 1;
                            assert_eq!(
                                verdict,
                                Some(false),
                                "bounds rule the pair out but dominates says {verdict:?}:\n\
                                 a {:?}\n b {:?}",
                                bounds[i],
                                bounds[j]
                            );
                        }
                    }
                }
            }
            eprintln!(
                "scale {scale}: {pairs} pairs, {yes} dominating, {ruled_out} ruled out, \
                 {tight_fails} need the scale"
            );
            assert!(
                pairs > 10_000 && yes > 100 && ruled_out > pairs / 3,
                "scale {scale}: {pairs} pairs, {yes} dominating, {ruled_out} ruled out"
            );
            if scale > 1.0 {
                assert!(tight_fails > 0, "no dominating pair needs the scale");
            }
        }
    }

    /// Finished states at one place (configurations 3 and 4 with dominance on): the
    /// quadratic-form bounds hold for every dominating pair and fail only on pairs that do not
    /// dominate; built from the walks' beliefs, moved to one place.
    #[test]
    fn finished_states_at_one_place_satisfy_the_quadratic_form_bounds() {
        let params = [("search", "exact"), ("density", "1"), ("dominance", "1")];
        let plugin = BeliefPlugin::<Config4>::new(&params, STRIP).unwrap();
        let n = plugin.engine.roadmap.nodes.len();
        let place = crate::BeliefState::decode(&plugin.initial_state().unwrap(), n).unwrap();
        let classes = walks(&plugin, 5, 600);
        let states: Vec<Vec<u8>> = classes
            .values()
            .flatten()
            .map(|bytes| {
                let walk =
                    crate::state::InProgress::decode(bytes, n, plugin.engine.roadmap.edges.len())
                        .unwrap();
                let mut at = place;
                at.belief.cov = walk.at.belief.cov;
                at.encode()
            })
            .collect();
        let bounds: Vec<DominanceBounds> = states
            .iter()
            .map(|s| plugin.dominance_bounds(s).unwrap().unwrap())
            .collect();
        let (mut yes, mut ruled_out) = (0, 0);
        for (i, a) in states.iter().enumerate() {
            for (j, b) in states.iter().enumerate() {
                let verdict = plugin.dominates(a, b).unwrap();
                if holds(&bounds[i], &bounds[j]) {
                    yes += usize::from(verdict == Some(true));
                } else {
                    ruled_out += 1;
                    assert_eq!(verdict, Some(false));
                }
            }
        }
        assert!(
            yes > states.len() && ruled_out > 1000,
            "{} states: {yes} dominating, {ruled_out} ruled out",
            states.len()
        );
    }
}
