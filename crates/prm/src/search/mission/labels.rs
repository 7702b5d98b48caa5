//! The mission search's labels and their apexes: the merge of two labels into one
//! (its apex a lower bound of both, [`meet`]), and the per-turn bounds of the merge across
//! arrival edges. What is proven of them is in the parent module's docs.

use std::rc::Rc;

use nalgebra::Matrix3;
use tmpnav_ekf::Belief;

use super::super::dominance::{Mark, Turns};
use super::super::loewner::{Sym3, loewner_le};
use crate::NodeId;

/// A label of the mission search: a real walk so far (the representative) and the apex
/// of the walks merged into it (module docs, "The apexes").
#[derive(Debug, Clone)]
pub(super) struct Label {
    pub(super) node: NodeId,
    /// The edge it arrived over (the start label: the number of edges).
    pub(super) arrival: usize,
    pub(super) visited: u32,
    /// Where its current leg started.
    pub(super) leg_start: NodeId,
    /// The representative: cost, belief, risk (factor 1) and parent.
    pub(super) g: f64,
    pub(super) belief: Belief,
    pub(super) risk: f64,
    pub(super) parent: usize,
    /// The apex: lower bounds of cost, covariance and risk at factor `1 + ε`.
    pub(super) apex_g: f64,
    pub(super) apex_cov: Matrix3<f64>,
    pub(super) apex_risk: f64,
    /// A *turned* apex (merged across arrival edges): its covariance bound after the turn
    /// onto each outgoing edge of its node, in `outgoing` order (`apex_cov` is the bound
    /// before any turn). `None`: the bounds are `apex_cov` plus the turn noises of
    /// `arrival`.
    pub(super) turned: Option<Rc<[Matrix3<f64>]>>,
    /// Whether the apex's cost and covariance are the representative's own (no merge on
    /// the way), so that one propagation serves both.
    pub(super) own_apex: bool,
    /// A final-region end: popping it ends the search.
    pub(super) done: bool,
    /// Superseded by a dominating label: skipped when popped.
    pub(super) alive: bool,
    /// Popped and expanded: never merged into any more.
    pub(super) expanded: bool,
    /// Its current key in the open list (entries with another key are stale).
    pub(super) key: f64,
}

impl Label {
    pub(super) fn mark(&self, id: usize) -> Mark {
        let cov = Sym3::upper(&self.apex_cov);
        Mark {
            g: self.apex_g,
            risk: self.apex_risk,
            cov,
            cov_amax: cov.amax(),
            arrival: self.arrival,
            id,
        }
    }
}

/// A lower bound of the covariances `a` and `b` in the Loewner order, `None` when `a` is
/// not positive definite: with `a = S²` (S its symmetric root) and `S⁻¹ b S⁻¹ = U D Uᵀ`,
/// `S U min(I, D) Uᵀ S` is below `a` (as `min(I, D) ⪯ I`) and below `b` (as
/// `min(I, D) ⪯ D`); the eigenvalues are clipped at `(1 − 1e-9)·min(1, d)` so that
/// rounding in the two eigen-decompositions does not lift it above either.
fn meet(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let sym = |m: Matrix3<f64>| (m + m.transpose()) * 0.5;
    let eig = sym(*a).symmetric_eigen();
    if eig.eigenvalues.iter().any(|l| l.is_nan() || *l <= 0.0) {
        return None;
    }
    let (v, l) = (eig.eigenvectors, eig.eigenvalues);
    let root = v * Matrix3::from_diagonal(&l.map(f64::sqrt)) * v.transpose();
    let inv_root = v * Matrix3::from_diagonal(&l.map(|x| 1.0 / x.sqrt())) * v.transpose();
    let w = sym(inv_root * b * inv_root).symmetric_eigen();
    if w.eigenvalues.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let clipped = w.eigenvectors
        * Matrix3::from_diagonal(&w.eigenvalues.map(|d| (1.0 - 1e-9) * d.clamp(0.0, 1.0)))
        * w.eigenvectors.transpose();
    Some(sym(root * clipped * root))
}

/// The merged label of kept `a` and new `b` (same node, visited set, leg start and
/// arrival edge), if one of their representatives keeps (R) against the lowered apex.
pub(super) fn merged(a: &Label, b: &Label, scale: f64) -> Option<Label> {
    let apex_g = a.apex_g.min(b.apex_g);
    let apex_risk = a.apex_risk.min(b.apex_risk);
    // Necessary conditions first (M ⪯ L_a, L_b, so Σ_r ⪯ s·M needs the diagonal of
    // Σ_r below s times both apexes' diagonals): most pairs fail them, and the meets
    // cost two eigen-decompositions.
    let fits = |rep: &Label| {
        rep.g <= scale * apex_g
            && rep.risk <= apex_risk
            && (0..3).all(|i| {
                let d = rep.belief.cov[(i, i)];
                let slack = 1e-12 * d.abs();
                d <= scale * a.apex_cov[(i, i)] + slack && d <= scale * b.apex_cov[(i, i)] + slack
            })
    };
    let (fit_a, fit_b) = (fits(a), fits(b));
    if !fit_a && !fit_b {
        return None;
    }
    let lows = [
        meet(&a.apex_cov, &b.apex_cov),
        meet(&b.apex_cov, &a.apex_cov),
    ];
    for (rep, fit) in [(a, fit_a), (b, fit_b)] {
        if !fit {
            continue;
        }
        for low in lows.iter().flatten() {
            if loewner_le(&rep.belief.cov, &(low * scale), 0.0) {
                return Some(Label {
                    apex_g,
                    apex_cov: *low,
                    apex_risk,
                    own_apex: false,
                    ..rep.clone()
                });
            }
        }
    }
    None
}

/// The symmetric matrix of an upper triangle.
fn full(s: &Sym3) -> Matrix3<f64> {
    let [xx, xy, xt, yy, yt, tt] = s.0;
    Matrix3::new(xx, xy, xt, xy, yy, yt, xt, yt, tt)
}

/// Label `l`'s apex bound after the turn onto its node's `k`-th outgoing edge, or before
/// any turn for `k` = the node's out-degree (`None` when the turn noises are unknown).
fn apex_after(l: &Label, k: usize, turns: &Turns<'_>) -> Option<Matrix3<f64>> {
    match &l.turned {
        Some(bounds) => bounds.get(k).copied().or(Some(l.apex_cov)),
        None => match turns.of(l.arrival)?.get(k) {
            Some(t) => Some(l.apex_cov + full(t)),
            None => Some(l.apex_cov),
        },
    }
}

/// Label `l`'s representative covariance after the same turn as [`apex_after`]'s.
fn rep_after(l: &Label, k: usize, turns: &Turns<'_>) -> Option<Matrix3<f64>> {
    match turns.of(l.arrival)?.get(k) {
        Some(t) => Some(l.belief.cov + full(t)),
        None => Some(l.belief.cov),
    }
}

/// Whether `a`'s apex is below `c`'s (same node, visited set and leg start; `degree` the
/// node's out-degree): cost, risk, and the covariance bound before any turn and after
/// each, in the Loewner order — so `a` covers every state `c` covers.
pub(super) fn apex_below(a: &Label, c: &Label, turns: &Turns<'_>, degree: usize) -> bool {
    if a.apex_g > c.apex_g || a.apex_risk > c.apex_risk {
        return false;
    }
    let pair = |k: usize| Some((apex_after(a, k, turns)?, apex_after(c, k, turns)?));
    // The diagonals first (most pairs fail on one), then the full tests.
    let all = (0..=degree).map(pair).collect::<Option<Vec<_>>>();
    all.is_some_and(|pairs| {
        pairs
            .iter()
            .all(|(x, y)| (0..3).all(|i| x[(i, i)] <= y[(i, i)] + 1e-12 * x.amax().max(y.amax())))
            && pairs.iter().all(|(x, y)| loewner_le(x, y, 0.0))
    })
}

/// The merged label of kept `a` and new `b` at one node (same visited set and leg start,
/// any arrival edges; `degree` the node's out-degree), with a turned apex: for each turn
/// (and before any) a Loewner lower bound ([`meet`]) of the two apexes' bounds, if one of
/// the representatives keeps (R) against every one of them (its own covariance after the
/// same turn below `s` times the bound).
pub(super) fn merged_across(
    a: &Label,
    b: &Label,
    scale: f64,
    turns: &Turns<'_>,
    degree: usize,
) -> Option<Label> {
    let apex_g = a.apex_g.min(b.apex_g);
    let apex_risk = a.apex_risk.min(b.apex_risk);
    let bounds = (0..=degree)
        .map(|k| Some((apex_after(a, k, turns)?, apex_after(b, k, turns)?)))
        .collect::<Option<Vec<_>>>()?;
    // The representative's covariances after each turn, when they pass the necessary
    // diagonal condition against both apexes' bounds (the meets cost two
    // eigen-decompositions each).
    let fits = |rep: &Label| -> Option<Vec<Matrix3<f64>>> {
        if rep.g > scale * apex_g || rep.risk > apex_risk {
            return None;
        }
        let covs = (0..=degree)
            .map(|k| rep_after(rep, k, turns))
            .collect::<Option<Vec<_>>>()?;
        let screened = covs.iter().zip(&bounds).all(|(c, (x, y))| {
            (0..3).all(|i| {
                let d = c[(i, i)];
                let slack = 1e-12 * d.abs();
                d <= scale * x[(i, i)] + slack && d <= scale * y[(i, i)] + slack
            })
        });
        screened.then_some(covs)
    };
    for rep in [a, b] {
        let Some(covs) = fits(rep) else {
            continue;
        };
        let mut lows = Vec::with_capacity(degree + 1);
        for (c, (x, y)) in covs.iter().zip(&bounds) {
            let low = [(x, y), (y, x)]
                .into_iter()
                .filter_map(|(p, q)| meet(p, q))
                .find(|m| loewner_le(c, &(m * scale), 0.0));
            match low {
                Some(m) => lows.push(m),
                None => break,
            }
        }
        if lows.len() == degree + 1 {
            let before = lows.pop()?;
            return Some(Label {
                apex_g,
                apex_cov: before,
                apex_risk,
                turned: Some(lows.into()),
                own_apex: false,
                ..rep.clone()
            });
        }
    }
    None
}
