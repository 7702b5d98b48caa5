//! The exact search's per-node sets of kept labels and the dominance test between two
//! labels at one node (what dominance means and why pruning by it is sound: `exact.rs`).
//!
//! **Speed without a changed answer.** A new label is checked against every kept label
//! cheaper than it (could one dominate it?) and every dearer one (does it dominate one?),
//! so these scans are most of the search's time. What keeps them fast:
//! - the labels that pruned a candidate at the node most recently are tried first, then
//!   those that arrived over the candidate's edge (three quarters of the pruners a scan
//!   finds, office, d = 0.5, config4), whose comparison needs no turn noise, then the
//!   others;
//! - a set keeps its costs, its arrival edges and what the test reads of each label's
//!   covariance and risk ([`Entry`], one 64-byte cache line) in arrays of their own, so
//!   finding the candidate's place (a binary search) and the scans read dense memory;
//! - the cost comparison, which the candidate's place already decides when costs are
//!   non-negative (`g_k ≤ g_b ≤ scale·g_b` before it, `g_k > g_b` after it), is not
//!   repeated per label then;
//! - of the turns onto every outgoing edge, which must all pass, the one that refuted a
//!   pair at the node most recently is tried first, and the turn noises are fetched
//!   only for a pair whose covariances compare.
//!
//! The test makes the same floating-point operations in the same order as before these
//! were introduced, and a scan's verdict (some kept label with `g ≤ g_b` prunes the
//! candidate `b`; which kept labels with `g > g_b` it dominates) does not depend on the
//! order it visits the labels in (nor which outgoing edge's turn it tries first), so the
//! searches return the same labels, costs and counters bit for bit.

use std::cell::Cell;

use tmpnav_ekf::{Belief, Estimator};

use super::CostFloors;
use super::loewner::Sym3;
use crate::{NodeId, prepared::Prepared, roadmap::Roadmap};

/// What the dominance test reads of a label, kept in the node's set so that a scan reads
/// the set rather than the label arena.
#[derive(Debug, Clone, Copy)]
pub(super) struct Mark {
    /// The cost so far.
    pub(super) g: f64,
    /// The summed collision risk so far.
    pub(super) risk: f64,
    /// The covariance.
    pub(super) cov: Sym3,
    /// The largest entry of `cov` in magnitude (the scale of the rounding allowance).
    pub(super) cov_amax: f64,
    /// The edge the label arrived over (the start label: the number of edges).
    pub(super) arrival: usize,
    /// The label's index in the arena.
    pub(super) id: usize,
}

/// The turn noise onto each outgoing edge, per arrival edge (the start label's from its
/// own heading).
pub(super) struct Turns<'f> {
    pub(super) floors: &'f CostFloors,
    pub(super) start: Option<Vec<Sym3>>,
    pub(super) start_key: usize,
}

impl<'f> Turns<'f> {
    /// The turns of a search from `belief` at node `start`: its start label's onto that
    /// node's edges from its own heading (keyed by the number of edges), every other
    /// label's from `floors`.
    pub(super) fn at_start<E: Estimator>(
        floors: &'f CostFloors,
        roadmap: &Roadmap,
        prepared: &Prepared<E>,
        start: NodeId,
        belief: &Belief,
    ) -> Self {
        Turns {
            floors,
            start: floors.turns.as_ref().and_then(|_| {
                roadmap.outgoing[start]
                    .iter()
                    .map(|&o| {
                        prepared
                            .estimator
                            .turn_noise(belief.mean.z, &roadmap.edges[o].drive)
                            .map(|t| Sym3::upper(&t))
                    })
                    .collect()
            }),
            start_key: roadmap.edges.len(),
        }
    }

    /// The turn noises after arriving over `arrival`, one per outgoing edge of its head.
    pub(super) fn of(&self, arrival: usize) -> Option<&[Sym3]> {
        if arrival == self.start_key {
            self.start.as_deref()
        } else {
            self.floors
                .turns
                .as_ref()
                .and_then(|t| t.get(arrival))
                .map(Vec::as_slice)
        }
    }
}

/// What the test reads of a kept label besides its cost and arrival: its risk, the
/// largest entry of its covariance in magnitude and the covariance, in one cache line.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Entry {
    risk: f64,
    amax: f64,
    cov: Sym3,
}

impl Entry {
    fn of(m: &Mark) -> Self {
        Self {
            risk: m.risk,
            amax: m.cov_amax,
            cov: m.cov,
        }
    }
}

/// The checks of [`label_dominates`] after the costs' and the risks' and before the
/// covariance difference is formed, as it makes them: `None` when they refute `a`
/// dominating `b`, else the rounding allowance.
#[inline(always)]
fn screen(a: &Entry, b: &Entry, scale: f64) -> Option<f64> {
    // Rounding noise of covariances reached by different walks (see `loewner_le`).
    let allowance = 1e-12 * a.amax.max(b.amax);
    // A necessary condition, before the difference is formed: most pairs fail on a
    // diagonal entry of it.
    let ([xa, _, _, ya, _, ta], [xb, _, _, yb, _, tb]) = (a.cov.0, b.cov.0);
    if scale * xb - xa < -allowance || scale * yb - ya < -allowance || scale * tb - ta < -allowance
    {
        return None;
    }
    Some(allowance)
}

/// `a > b` (so that its negation reads as the test's, NaN included).
fn greater(a: f64, b: f64) -> bool {
    a > b
}

/// A candidate's summed collision risk, known to lie between two bounds until a
/// comparison needs more (most candidates are pruned, and a bound mostly settles their
/// comparisons): the search computes the risk of an edge only for them.
pub(super) struct CandidateRisk<'f> {
    /// At most the risk (the label's before the edge).
    pub(super) lower: f64,
    /// At least the risk.
    pub(super) upper: f64,
    value: Cell<Option<f64>>,
    exact: &'f dyn Fn() -> f64,
}

impl<'f> CandidateRisk<'f> {
    /// A risk between `lower` and `upper` (each the same sum, `parent + x`, as the risk
    /// with a smaller and a larger `x`, so rounding keeps the order), computed by `exact`.
    pub(super) fn between(lower: f64, upper: f64, exact: &'f dyn Fn() -> f64) -> Self {
        Self {
            lower,
            upper,
            value: Cell::new(None),
            exact,
        }
    }

    /// The risk itself.
    pub(super) fn get(&self) -> f64 {
        if self.lower == self.upper {
            return self.lower;
        }
        if let Some(v) = self.value.get() {
            return v;
        }
        let v = (self.exact)();
        self.value.set(Some(v));
        v
    }

    /// `kept > risk + allowance`, the test's refutation of a kept label pruning the
    /// candidate: decided by the bounds when they can (`x ↦ x + allowance` is monotone
    /// in floating point too), `None` otherwise.
    fn below(&self, kept: f64, allowance: f64) -> Option<bool> {
        if kept <= self.lower + allowance {
            Some(false)
        } else if kept > self.upper + allowance {
            Some(true)
        } else {
            None
        }
    }

    /// `risk > kept + 0`, the test's refutation of the candidate dominating a kept label,
    /// likewise.
    fn above(&self, kept: f64) -> Option<bool> {
        let kept = kept + 0.0;
        if self.lower > kept {
            Some(true)
        } else if self.upper <= kept {
            Some(false)
        } else {
            None
        }
    }
}

/// The rest of [`label_dominates`], for a pair [`screen`] did not refute: `turns` gives
/// the two labels' turn noises (asked only when their arrivals differ); `first` is the
/// outgoing edge to try first (set to the one that refutes, if one does).
fn confirm<'t>(
    (a, b): (&Sym3, &Sym3),
    same_arrival: bool,
    turns: impl FnOnce() -> (Option<&'t [Sym3]>, Option<&'t [Sym3]>),
    (scale, allowance): (f64, f64),
    first: &Cell<usize>,
) -> bool {
    // loewner_le's test, with the difference formed once for the node and then shifted
    // by each edge's turn difference: s(Σb + Tb) − (Σa + Ta) = (sΣb − Σa) + (sTb − Ta).
    let d = b.scaled_minus(scale, a);
    if !d.psd_within(allowance) {
        return false;
    }
    if same_arrival {
        return true;
    }
    match turns() {
        (Some(ta), Some(tb)) if ta.len() == tb.len() => {
            let holds = |j: usize| {
                d.plus_scaled_minus(scale, &tb[j], &ta[j])
                    .psd_within(allowance)
            };
            // Every edge must pass, so the order is free: the one that refuted last first.
            let hint = first.get();
            if hint < ta.len() && !holds(hint) {
                return false;
            }
            match (0..ta.len()).find(|&j| j != hint && !holds(j)) {
                Some(j) => {
                    first.set(j);
                    false
                }
                None => true,
            }
        }
        _ => false,
    }
}

/// Whether label `a` dominates label `b` at the same node for every continuation, within
/// the factor `scale = 1 + ε` (1 for exact dominance): `g_a ≤ scale·g_b`, its risk at most
/// `risk_allowance` above b's, and `Σ_a + T_a ⪯ scale·(Σ_b + T_b)` after the turn onto
/// each outgoing edge (the turn is the only part of the future that depends on the
/// arrival heading) and before any (for a plan that ends here). Labels over the same
/// edge compare covariances directly (`exact.rs` says why that suffices).
pub(super) fn label_dominates(
    a: &Mark,
    b: &Mark,
    turns_a: Option<&[Sym3]>,
    turns_b: Option<&[Sym3]>,
    (scale, risk_allowance): (f64, f64),
) -> bool {
    if a.g > scale * b.g || a.risk > b.risk + risk_allowance {
        return false;
    }
    screen(&Entry::of(a), &Entry::of(b), scale).is_some_and(|allowance| {
        confirm(
            (&a.cov, &b.cov),
            a.arrival == b.arrival,
            || (turns_a, turns_b),
            (scale, allowance),
            &Cell::new(0),
        )
    })
}

/// How a [`KeptSet`] compares a candidate with its labels.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rule {
    /// `1 + ε`: the factor a kept label may exceed the candidate by and still prune it.
    pub(super) scale: f64,
    /// How much riskier a kept label may be and still prune the candidate.
    pub(super) risk_allowance: f64,
    /// A kept label whose covariance diagonal sums to more than this does not prune
    /// the candidate (`exact.rs`: the ε-bound's η caveat); ∞ for none.
    pub(super) guard_trace: f64,
}

/// Where a label of cost `g` goes among the ascending `costs`: after every cost at most
/// `g`. A candidate is mostly the dearest label at its node (labels are expanded in order
/// of cost plus cost to go), so the last cost is looked at before a binary search.
fn place_of(costs: &[f64], g: f64) -> usize {
    match costs.last() {
        Some(&last) if last <= g => costs.len(),
        _ => costs.partition_point(|&k| k <= g),
    }
}

/// How many recent pruners a [`KeptSet`] tries before its scans.
const RECENT: usize = 4;

/// The labels kept at one node, in order of cost (ties: in the order kept).
#[derive(Debug, Clone, Default)]
pub(super) struct KeptSet {
    g: Vec<f64>,
    arrivals: Vec<usize>,
    entries: Vec<Entry>,
    marks: Vec<Mark>,
    /// The kept labels that pruned a candidate most recently, latest first (at most
    /// [`RECENT`]): most candidates are pruned, and mostly by one of these.
    recent: Vec<Mark>,
    /// The outgoing edge whose turn refuted a dominance most recently.
    turn_hint: Cell<usize>,
}

impl KeptSet {
    /// The kept labels, cheapest first.
    pub(super) fn marks(&self) -> &[Mark] {
        &self.marks
    }

    /// Offers `mark` (the candidate, arriving over `mark.arrival`, with the summed risk
    /// `risk`; `mark.risk` is not read): `false` when a kept label prunes it under
    /// `rule`; else every kept label it dominates exactly is removed (its id passed to
    /// `superseded`) and it is kept, with `risk.get()` as its risk.
    pub(super) fn offer(
        &mut self,
        mut mark: Mark,
        risk: &CandidateRisk<'_>,
        rule: Rule,
        turns: &Turns<'_>,
        mut superseded: impl FnMut(usize),
    ) -> bool {
        let gv = mark.g;
        // Only the kept labels before the candidate's place can dominate it, only those
        // after can be superseded.
        let place = place_of(&self.g, gv);
        // Before its place every g_k ≤ g_v; then g_k ≤ scale·g_v too when g_v ≥ 0 and
        // scale ≥ 1 (a rounded product is no less than the exact one's lower neighbour,
        // and g_v is representable), so the test's cost comparison is decided.
        let cost_decided = gv >= 0.0 && rule.scale >= 1.0;
        let candidate = Entry::of(&mark);
        let own = mark.arrival;
        let mine = || turns.of(own);
        let hint = &self.turn_hint;
        let guarded = rule.guard_trace.is_finite();
        let prunes = |g: f64, arrival: usize, k: &Entry| {
            if !cost_decided && g > rule.scale * gv {
                return false;
            }
            if guarded {
                let [xx, _, _, yy, _, tt] = k.cov.0;
                if [xx, yy, tt].iter().sum::<f64>() > rule.guard_trace {
                    return false;
                }
            }
            let Some(allowance) = screen(k, &candidate, rule.scale) else {
                return false;
            };
            let refuted = risk.below(k.risk, rule.risk_allowance);
            refuted != Some(true)
                && confirm(
                    (&k.cov, &candidate.cov),
                    arrival == own,
                    || (turns.of(arrival), mine()),
                    (rule.scale, allowance),
                    hint,
                )
                && !refuted.unwrap_or_else(|| greater(k.risk, risk.get() + rule.risk_allowance))
        };
        // Some kept label of cost at most g_v prunes the candidate: the recent pruners
        // first, then (nearest in cost first: kept labels much cheaper than the
        // candidate tend to carry larger covariances, the set being a front) those over
        // the same edge, then the others.
        if let Some(at) = self
            .recent
            .iter()
            .position(|k| k.g <= gv && prunes(k.g, k.arrival, &Entry::of(k)))
        {
            let k = self.recent.remove(at);
            self.recent.insert(0, k);
            return false;
        }
        let (g, arrivals, entries) = (&self.g, &self.arrivals, &self.entries);
        let pruner = (0..place)
            .rev()
            .filter(|&i| arrivals[i] == own)
            .chain((0..place).rev().filter(|&i| arrivals[i] != own))
            .find(|&i| prunes(g[i], arrivals[i], &entries[i]));
        if let Some(i) = pruner {
            self.recent.insert(0, self.marks[i]);
            self.recent.truncate(RECENT);
            return false;
        }
        let mut kept_to = place;
        for read in place..self.marks.len() {
            let k = &self.entries[read];
            let arrival = self.arrivals[read];
            let costlier = !cost_decided && gv > self.g[read];
            let beaten = !costlier
                && screen(&candidate, k, 1.0).is_some_and(|allowance| {
                    let refuted = risk.above(k.risk);
                    refuted != Some(true)
                        && confirm(
                            (&candidate.cov, &k.cov),
                            arrival == own,
                            || (mine(), turns.of(arrival)),
                            (1.0, allowance),
                            hint,
                        )
                        && !refuted.unwrap_or_else(|| greater(risk.get(), k.risk + 0.0))
                });
            if beaten {
                let id = self.marks[read].id;
                self.recent.retain(|r| r.id != id);
                superseded(id);
            } else {
                self.g[kept_to] = self.g[read];
                self.arrivals[kept_to] = self.arrivals[read];
                self.entries[kept_to] = self.entries[read];
                self.marks[kept_to] = self.marks[read];
                kept_to += 1;
            }
        }
        self.g.truncate(kept_to);
        self.arrivals.truncate(kept_to);
        self.entries.truncate(kept_to);
        self.marks.truncate(kept_to);
        mark.risk = risk.get();
        self.insert_at(place, mark);
        true
    }

    /// Removes the kept label with arena index `id`, if kept (the mission search, whose
    /// merges lower a kept label's apex, offers it again after).
    pub(super) fn remove(&mut self, id: usize) {
        if let Some(i) = self.marks.iter().position(|m| m.id == id) {
            self.g.remove(i);
            self.arrivals.remove(i);
            self.entries.remove(i);
            self.marks.remove(i);
        }
        self.recent.retain(|r| r.id != id);
    }

    /// Keeps `mark` without comparing (the start label, into an empty set).
    pub(super) fn push(&mut self, mark: Mark) {
        let place = place_of(&self.g, mark.g);
        self.insert_at(place, mark);
    }

    fn insert_at(&mut self, place: usize, mark: Mark) {
        self.g.insert(place, mark.g);
        self.arrivals.insert(place, mark.arrival);
        self.entries.insert(place, Entry::of(&mark));
        self.marks.insert(place, mark);
    }
}
