//! Numeric conditions in h_FF's relaxation: each linear comparison of an operator's
//! conditions or of the goal becomes a relaxed fact (an *atom*), true in a state whose
//! values satisfy it and added by every operator that can raise its left side, as in the
//! subgoaling relaxation of Scala, Haslum, Thiébaux and Ramírez (JAIR 2020). An atom that
//! no operator can raise and the state does not satisfy makes the state a dead end.
//!
//! The relaxed plan counts an atom's supporter as often as it must run to close the gap
//! from the state's value with its increment there (at least once), so that a rover needing
//! three recharges is told so. Only h_FF uses the atoms: the repetition count is not
//! admissible, and h_max and LM-cut keep ignoring numeric conditions.
//!
//! **Why a dead end reported here is real.** A condition `E ≥ 0` (or `> 0`) that fails in
//! a state can only hold later if some operator of the plan raises `E`: one whose constant
//! effects on `E`'s fluents sum to a positive change, or whose change is not constant (it
//! reads fluents or `?duration`), or which assigns or scales one of them, or updates one
//! that is undefined at the start (the update then starts from 0). Every such
//! operator is an achiever of the atom here, whatever its change in the state at hand, and
//! the relaxation never deletes an atom once reached. So if the goal is unreachable in the
//! relaxation, it is in the task. Comparisons of indirect fluents (written by an attachment,
//! never by an operator) are left out, as are `=` comparisons.

use super::relaxation::{conjuncts, dedup};
use crate::task::{
    Cmp, Condition, Expr, FactId, FluentId, LinearVar, NumericOp, Operator, State, Task,
};

/// One linear condition `constant + Σ coefficient · fluent ≥ 0` (`> 0` when `strict`).
#[derive(Debug, Clone, PartialEq)]
struct Atom {
    constant: f64,
    terms: Vec<(FluentId, f64)>,
    strict: bool,
}

impl Atom {
    /// The atom of comparison `cmp(a, b)`, when both sides are linear in fluents only
    /// (`=` is left out: neither side's rise alone achieves it).
    fn of(cmp: Cmp, a: &Expr, b: &Expr) -> Option<Atom> {
        let (ca, ta) = a.linear()?;
        let (cb, tb) = b.linear()?;
        // a − b, or b − a for `<`, `≤`.
        let sign = match cmp {
            Cmp::Ge | Cmp::Gt => 1.0,
            Cmp::Le | Cmp::Lt => -1.0,
            Cmp::Eq => return None,
        };
        let mut terms: Vec<(FluentId, f64)> = Vec::new();
        for (var, coef, side) in ta
            .into_iter()
            .map(|(v, c)| (v, c, 1.0))
            .chain(tb.into_iter().map(|(v, c)| (v, c, -1.0)))
        {
            let LinearVar::Fluent(f) = var else {
                return None;
            };
            match terms.iter_mut().find(|(g, _)| *g == f) {
                Some((_, c)) => *c += sign * side * coef,
                None => terms.push((f, sign * side * coef)),
            }
        }
        terms.retain(|&(_, c)| c != 0.0);
        terms.sort_by_key(|&(f, _)| f);
        if terms.is_empty() {
            return None;
        }
        Some(Atom {
            constant: sign * (ca - cb),
            terms,
            strict: matches!(cmp, Cmp::Gt | Cmp::Lt),
        })
    }

    /// The left side's value in `state`; `None` when a fluent it reads is undefined.
    fn value(&self, state: &State) -> Option<f64> {
        let mut v = self.constant;
        for &(f, c) in &self.terms {
            let x = state.fluents[f];
            if x.is_nan() {
                return None;
            }
            v += c * x;
        }
        Some(v)
    }

    fn holds(&self, state: &State) -> bool {
        self.value(state)
            .is_some_and(|v| if self.strict { v > 0.0 } else { v >= 0.0 })
    }
}

/// How an operator changes an atom's left side.
#[derive(Debug, Clone)]
enum Change {
    /// By this constant, always positive.
    Constant(f64),
    /// By `Σ coefficient · increment` evaluated in the state (with the operator's
    /// duration there), or unknowably (an `assign`, a scale, a conditional effect): `None`.
    Varying(Option<Vec<(f64, Expr)>>),
}

/// An operator that can raise an atom's left side.
#[derive(Debug, Clone)]
struct Achiever {
    /// Index of the relaxed operator.
    relaxed_op: usize,
    change: Change,
    /// The operator's duration, for `?duration` in a varying change (`None`: unknown).
    duration: Option<Expr>,
}

/// The atoms of one relaxed task, their relaxed fact ids (`first_fact + i`) and achievers.
#[derive(Debug, Clone, Default)]
pub(super) struct NumericAtoms {
    atoms: Vec<Atom>,
    first_fact: usize,
    achievers: Vec<Vec<Achiever>>,
}

impl NumericAtoms {
    /// No atoms (h_max, LM-cut, blind).
    pub(super) fn none() -> NumericAtoms {
        NumericAtoms::default()
    }

    /// Number of atoms.
    pub(super) fn len(&self) -> usize {
        self.atoms.len()
    }

    /// Start numbering atoms at relaxed fact `first` (after every other relaxed fact).
    pub(super) fn number_from(&mut self, first: usize) {
        self.first_fact = first;
    }

    /// The atom id (not yet numbered as a fact) of comparison `c`, interned; `None` when
    /// `c` is no linear comparison.
    fn intern(&mut self, c: &Condition, indirect: &[FluentId]) -> Option<usize> {
        let Condition::Compare(cmp, a, b) = c else {
            return None;
        };
        let atom = Atom::of(*cmp, a, b)?;
        // An attachment writes indirect fluents, no operator does: such an atom would
        // have no achiever, so it is left out (ignored, as before).
        if atom.terms.iter().any(|(f, _)| indirect.contains(f)) {
            return None;
        }
        Some(match self.atoms.iter().position(|x| *x == atom) {
            Some(i) => i,
            None => {
                self.atoms.push(atom);
                self.achievers.push(Vec::new());
                self.atoms.len() - 1
            }
        })
    }

    /// The atoms the conjuncts of `c` need, skipping those `skip` says are handled
    /// otherwise; as atom ids, to be turned into fact ids by [`NumericAtoms::fact`] once
    /// numbered.
    pub(super) fn needs(
        &mut self,
        task: &Task,
        c: &Condition,
        skip: impl Fn(&Condition) -> bool,
        out: &mut Vec<usize>,
    ) {
        for part in conjuncts(c) {
            if !skip(part)
                && let Some(i) = self.intern(part, &task.indirect)
            {
                out.push(i);
            }
        }
    }

    /// The relaxed fact of atom `i`.
    pub(super) fn fact(&self, i: usize) -> FactId {
        self.first_fact + i
    }

    /// Record, for every atom, the operators that can raise it (`ops[k]` is relaxed
    /// operator `k`'s ground operator), and return each relaxed operator's added atoms.
    pub(super) fn find_achievers(&mut self, task: &Task, ops: &[usize]) -> Vec<Vec<FactId>> {
        let mut adds = vec![Vec::new(); ops.len()];
        for (k, &o) in ops.iter().enumerate() {
            let op = &task.operators[o];
            for (i, atom) in self.atoms.iter().enumerate() {
                if let Some(change) = change_of(op, atom, &task.init.fluents) {
                    let duration = match (&op.duration, op.duration_constraints.is_empty()) {
                        (Some(d), true) => Some(d.clone()),
                        (None, true) => Some(Expr::Const(0.0)),
                        (_, false) => None,
                    };
                    self.achievers[i].push(Achiever {
                        relaxed_op: k,
                        change,
                        duration,
                    });
                    adds[k].push(self.first_fact + i);
                }
            }
        }
        adds.into_iter().map(dedup).collect()
    }

    /// The atoms' facts that hold in `state`.
    pub(super) fn holding(&self, state: &State, out: &mut Vec<FactId>) {
        for (i, atom) in self.atoms.iter().enumerate() {
            if atom.holds(state) {
                out.push(self.first_fact + i);
            }
        }
    }

    /// How often relaxed operator `relaxed_op` must run from `state` to make atom `i`
    /// hold (at least 1): the gap over its change there, rounded up; 1 when the change is
    /// not known to be positive there.
    pub(super) fn repetitions(&self, i: usize, relaxed_op: usize, state: &State) -> f64 {
        let atom = &self.atoms[i];
        let Some(gap) = atom.value(state).map(|v| -v) else {
            return 1.0;
        };
        let Some(achiever) = self.achievers[i]
            .iter()
            .find(|a| a.relaxed_op == relaxed_op)
        else {
            return 1.0;
        };
        let step = match &achiever.change {
            Change::Constant(d) => *d,
            Change::Varying(None) => return 1.0,
            Change::Varying(Some(parts)) => {
                let Some(duration) = achiever
                    .duration
                    .as_ref()
                    .and_then(|d| d.eval(&state.fluents, 0.0, 0.0))
                else {
                    return 1.0;
                };
                let mut d = 0.0;
                for (c, e) in parts {
                    match e.eval(&state.fluents, duration, 0.0) {
                        Some(x) => d += c * x,
                        None => return 1.0,
                    }
                }
                d
            }
        };
        if step <= 0.0 || gap < 0.0 {
            return 1.0;
        }
        let k = if atom.strict {
            (gap / step).floor() + 1.0
        } else {
            (gap / step).ceil()
        };
        k.clamp(1.0, 1e6)
    }
}

/// How `op` changes `atom`'s left side, if it can raise it (see the module docs).
fn change_of(op: &Operator, atom: &Atom, initial: &[f64]) -> Option<Change> {
    let mut constant = 0.0;
    let mut varying: Vec<(f64, Expr)> = Vec::new();
    let mut unknowable = false;
    let mut touches = false;
    for e in op.eff_start.iter().chain(&op.eff_end) {
        for n in &e.numeric {
            let Some(&(_, coef)) = atom.terms.iter().find(|(f, _)| *f == n.fluent) else {
                continue;
            };
            touches = true;
            if initial.get(n.fluent).is_none_or(|v| v.is_nan()) {
                // An update of an undefined fluent starts from 0, which may raise the side
                // whatever the update's sign.
                unknowable = true;
                continue;
            }
            let sign = match n.op {
                NumericOp::Increase => coef,
                NumericOp::Decrease => -coef,
                NumericOp::Assign | NumericOp::ScaleUp | NumericOp::ScaleDown => {
                    unknowable = true;
                    continue;
                }
            };
            if !matches!(e.condition, Condition::True) {
                // A conditional change may or may not happen: it can raise the side if it
                // can be positive at all.
                unknowable = true;
                continue;
            }
            match n.expr.as_const() {
                Some(x) => constant += sign * x,
                None => varying.push((sign, n.expr.clone())),
            }
        }
    }
    if !touches {
        return None;
    }
    if unknowable {
        return Some(Change::Varying(None));
    }
    if !varying.is_empty() {
        if constant != 0.0 {
            varying.push((1.0, Expr::Const(constant)));
        }
        return Some(Change::Varying(Some(varying)));
    }
    (constant > 0.0).then_some(Change::Constant(constant))
}
