//! Simplification: folding unreached facts away and renumbering the rest, constant
//! folding of expressions, negation pushed to the literals, flattening of conditions and
//! the merge of unconditional effects.

use super::*;

impl Grounder<'_> {
    /// Fold the facts never reached away (false in every state) and renumber the rest:
    /// the map from old to new fact ids, the new fact names, the operators whose
    /// conditions can still hold, and the goal.
    pub(super) fn fold_unreached(
        &self,
        reached: &HashSet<FactId>,
        operators: Vec<Operator>,
        goal: Condition,
    ) -> (Vec<Option<FactId>>, Vec<String>, Vec<Operator>, Condition) {
        // Fold unreached facts away and renumber.
        let mut map = vec![None; self.facts.len()];
        let mut names = Vec::new();
        let mut order: Vec<FactId> = reached.iter().copied().collect();
        order.sort_unstable();
        for f in order {
            map[f] = Some(names.len());
            let (p, args) = &self.facts[f];
            let mut s = format!("({p}");
            for a in args {
                s.push(' ');
                s.push_str(a);
            }
            s.push(')');
            names.push(s);
        }
        let mut kept = Vec::new();
        for mut op in operators {
            op.pre_start = simplify(remap(&op.pre_start, &map));
            op.over_all = simplify(remap(&op.over_all, &map));
            op.pre_end = simplify(remap(&op.pre_end, &map));
            if op.pre_start.is_false() || op.over_all.is_false() || op.pre_end.is_false() {
                continue;
            }
            for e in op.eff_start.iter_mut().chain(op.eff_end.iter_mut()) {
                e.condition = simplify(remap(&e.condition, &map));
                e.adds = e.adds.iter().filter_map(|&a| map[a]).collect();
                e.dels = e.dels.iter().filter_map(|&d| map[d]).collect();
            }
            op.eff_start.retain(|e| !e.condition.is_false());
            op.eff_end.retain(|e| !e.condition.is_false());
            kept.push(op);
        }
        let goal = simplify(remap(&goal, &map));
        (map, names, kept, goal)
    }
}

pub(super) fn merge_effects(effects: Vec<Effect>) -> Vec<Effect> {
    let mut unconditional = Effect {
        condition: Condition::True,
        adds: Vec::new(),
        dels: Vec::new(),
        numeric: Vec::new(),
        cost: Vec::new(),
        dropped: Vec::new(),
    };
    let mut rest = Vec::new();
    for e in effects {
        if e.condition == Condition::True {
            unconditional.adds.extend(e.adds);
            unconditional.dels.extend(e.dels);
            unconditional.numeric.extend(e.numeric);
            unconditional.cost.extend(e.cost);
            unconditional.dropped.extend(e.dropped);
        } else {
            rest.push(e);
        }
    }
    unconditional.adds.sort_unstable();
    unconditional.adds.dedup();
    unconditional.dels.sort_unstable();
    unconditional.dels.dedup();
    let mut out = Vec::new();
    if !(unconditional.adds.is_empty()
        && unconditional.dels.is_empty()
        && unconditional.numeric.is_empty()
        && unconditional.cost.is_empty()
        && unconditional.dropped.is_empty())
    {
        out.push(unconditional);
    }
    out.extend(rest);
    out
}

pub(super) fn fold(e: Expr) -> Expr {
    match e.as_const() {
        Some(c) => Expr::Const(c),
        None => {
            // A constant NaN (undefined static fluent) anywhere makes the whole undefined.
            let mut consts_nan = false;
            fn has_nan(e: &Expr, flag: &mut bool) {
                match e {
                    Expr::Const(c) if c.is_nan() => *flag = true,
                    Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                        has_nan(a, flag);
                        has_nan(b, flag);
                    }
                    Expr::Neg(a) => has_nan(a, flag),
                    _ => {}
                }
            }
            has_nan(&e, &mut consts_nan);
            if consts_nan { Expr::Const(f64::NAN) } else { e }
        }
    }
}

/// `not c`, pushed to the literals.
pub fn negate(c: Condition) -> Condition {
    match c {
        Condition::True => Condition::False,
        Condition::False => Condition::True,
        Condition::Fact(f) => Condition::NotFact(f),
        Condition::NotFact(f) => Condition::Fact(f),
        Condition::And(parts) => Condition::Or(parts.into_iter().map(negate).collect()),
        Condition::Or(parts) => Condition::And(parts.into_iter().map(negate).collect()),
        // PDDL 2.1: a comparison over an undefined fluent is false, and so is its negation
        // (VAL); keeping "not" exact needs the comparison to be defined: both sides read.
        Condition::Compare(cmp, a, b) => {
            let flipped = match cmp {
                Cmp::Lt => Some(Cmp::Ge),
                Cmp::Le => Some(Cmp::Gt),
                Cmp::Ge => Some(Cmp::Lt),
                Cmp::Gt => Some(Cmp::Le),
                Cmp::Eq => None,
            };
            match flipped {
                Some(f) => Condition::Compare(f, a, b),
                None => Condition::Or(vec![
                    Condition::Compare(Cmp::Lt, a.clone(), b.clone()),
                    Condition::Compare(Cmp::Gt, a, b),
                ]),
            }
        }
    }
}

/// Flatten, drop `True` parts, collapse on `False`.
pub fn simplify(c: Condition) -> Condition {
    match c {
        Condition::And(parts) => {
            let mut out = Vec::new();
            for p in parts {
                match simplify(p) {
                    Condition::True => {}
                    Condition::False => return Condition::False,
                    Condition::And(inner) => out.extend(inner),
                    other => out.push(other),
                }
            }
            match out.len() {
                0 => Condition::True,
                1 => out.pop().unwrap_or(Condition::True),
                _ => Condition::And(out),
            }
        }
        Condition::Or(parts) => {
            let mut out = Vec::new();
            for p in parts {
                match simplify(p) {
                    Condition::False => {}
                    Condition::True => return Condition::True,
                    Condition::Or(inner) => out.extend(inner),
                    other => out.push(other),
                }
            }
            match out.len() {
                0 => Condition::False,
                1 => out.pop().unwrap_or(Condition::False),
                _ => Condition::Or(out),
            }
        }
        Condition::Compare(cmp, a, b) => match (a.as_const(), b.as_const()) {
            (Some(x), Some(y)) => {
                if cmp.holds(x, y) {
                    Condition::True
                } else {
                    Condition::False
                }
            }
            _ => Condition::Compare(cmp, a, b),
        },
        other => other,
    }
}

pub(super) fn remap(c: &Condition, map: &[Option<FactId>]) -> Condition {
    match c {
        Condition::Fact(f) => match map.get(*f).copied().flatten() {
            Some(n) => Condition::Fact(n),
            None => Condition::False,
        },
        Condition::NotFact(f) => match map.get(*f).copied().flatten() {
            Some(n) => Condition::NotFact(n),
            None => Condition::True,
        },
        Condition::And(parts) => Condition::And(parts.iter().map(|p| remap(p, map)).collect()),
        Condition::Or(parts) => Condition::Or(parts.iter().map(|p| remap(p, map)).collect()),
        other => other.clone(),
    }
}
