//! Instantiation: the relaxed reachability fixpoint over snap actions, and the join of
//! an action's `at start` atoms with the facts reached, which proposes its bindings.

use super::*;

impl Grounder<'_> {
    /// The facts reached and the operators instantiated by the relaxed reachability
    /// fixpoint (see the module docs of [`super`]).
    pub(super) fn instantiate(&mut self) -> Result<(HashSet<FactId>, Vec<Operator>), GroundError> {
        // Relaxed reachability fixpoint.
        let mut reached: HashSet<FactId> = HashSet::new();
        let mut init_list: Vec<(String, Vec<String>)> = self
            .init_facts
            .iter()
            .filter(|(p, _)| !self.static_preds.contains(p))
            .cloned()
            .collect();
        // Numbered in a fixed order, not the hash set's: fact numbers decide ties in the
        // heuristics and the search, so that a run is reproducible.
        init_list.sort_unstable();
        for (p, args) in init_list {
            let id = self.fact_id(&p, args);
            reached.insert(id);
        }
        let mut operators: Vec<Operator> = Vec::new();
        let mut done: HashSet<(usize, Vec<String>)> = HashSet::new();
        let domain = self.domain;
        loop {
            let mut progress = false;
            for (ai, action) in domain.actions.iter().enumerate() {
                let bindings = self.candidate_bindings(action, &reached);
                for args in bindings {
                    if done.contains(&(ai, args.clone())) {
                        continue;
                    }
                    let binding: Binding = action
                        .parameters
                        .iter()
                        .map(|p| p.name.text.clone())
                        .zip(args.iter().cloned())
                        .collect();
                    let ops = self.ground_action(action, &binding, args.clone())?;
                    if ops.is_empty() {
                        done.insert((ai, args));
                        continue;
                    }
                    // The start half, then (when its later atoms are reached) the end half.
                    let mut start_pre = Vec::new();
                    ops[0].pre_start.relaxed_facts(&mut start_pre);
                    if !start_pre.iter().all(|f| reached.contains(f)) {
                        continue;
                    }
                    for op in &ops {
                        for e in &op.eff_start {
                            for &a in &e.adds {
                                progress |= reached.insert(a);
                            }
                        }
                    }
                    let mut later = Vec::new();
                    ops[0].over_all.relaxed_facts(&mut later);
                    ops[0].pre_end.relaxed_facts(&mut later);
                    if !later.iter().all(|f| reached.contains(f)) {
                        continue;
                    }
                    done.insert((ai, args));
                    for op in ops {
                        for e in &op.eff_end {
                            for &a in &e.adds {
                                progress |= reached.insert(a);
                            }
                        }
                        operators.push(op);
                    }
                }
            }
            if !progress {
                break;
            }
        }
        Ok((reached, operators))
    }

    /// Bindings of the action's parameters for which every `at start` (or plain)
    /// precondition atom over a dynamic predicate is reached and every static one holds.
    fn candidate_bindings(
        &mut self,
        action: &pddl::Action,
        reached: &HashSet<FactId>,
    ) -> Vec<Vec<String>> {
        let mut atoms = Vec::new();
        if let Some(c) = action.condition() {
            start_atoms(c, action.is_durative(), false, &mut atoms);
        }
        let params: Vec<String> = action
            .parameters
            .iter()
            .map(|p| p.name.text.clone())
            .collect();
        let domains: Vec<Vec<String>> = action
            .parameters
            .iter()
            .map(|p| self.objects_of(&p.ty))
            .collect();
        // Candidate tuples per atom.
        let mut by_pred: HashMap<&str, Vec<&Vec<String>>> = HashMap::new();
        let reached_facts: Vec<&(String, Vec<String>)> =
            reached.iter().map(|&f| &self.facts[f]).collect();
        for (p, args) in &reached_facts {
            by_pred.entry(p.as_str()).or_default().push(args);
        }
        let mut static_by_pred: HashMap<&str, Vec<&Vec<String>>> = HashMap::new();
        for (p, args) in &self.init_facts {
            if self.static_preds.contains(p) {
                static_by_pred.entry(p.as_str()).or_default().push(args);
            }
        }
        let empty = Vec::new();
        let mut results = Vec::new();
        let mut current: Vec<Option<String>> = vec![None; params.len()];
        #[allow(clippy::too_many_arguments)]
        fn rec(
            i: usize,
            atoms: &[&pddl::Atom],
            params: &[String],
            domains: &[Vec<String>],
            lookup: &dyn Fn(&str) -> (bool, usize),
            tuples: &dyn Fn(&str, bool) -> Vec<Vec<String>>,
            current: &mut Vec<Option<String>>,
            results: &mut Vec<Vec<String>>,
        ) {
            if i == atoms.len() {
                // Enumerate the rest over their types.
                let free: Vec<usize> = (0..params.len())
                    .filter(|&k| current[k].is_none())
                    .collect();
                fn fill(
                    j: usize,
                    free: &[usize],
                    domains: &[Vec<String>],
                    current: &mut Vec<Option<String>>,
                    results: &mut Vec<Vec<String>>,
                ) {
                    if j == free.len() {
                        results.push(
                            current
                                .iter()
                                .map(|c| c.clone().unwrap_or_default())
                                .collect(),
                        );
                        return;
                    }
                    let k = free[j];
                    for o in &domains[k] {
                        current[k] = Some(o.clone());
                        fill(j + 1, free, domains, current, results);
                    }
                    current[k] = None;
                }
                fill(0, &free, domains, current, results);
                return;
            }
            let atom = atoms[i];
            let (is_static, _) = lookup(&atom.predicate.text);
            for tuple in tuples(&atom.predicate.text, is_static) {
                if tuple.len() != atom.args.len() {
                    continue;
                }
                let saved = current.clone();
                let mut ok = true;
                for (term, value) in atom.args.iter().zip(&tuple) {
                    match term {
                        pddl::Term::Name(n) => {
                            if n.text != *value {
                                ok = false;
                                break;
                            }
                        }
                        pddl::Term::Variable(v) => {
                            // A variable of an enclosing quantifier is not joined here.
                            let Some(k) = params.iter().position(|p| *p == v.text) else {
                                continue;
                            };
                            match &current[k] {
                                Some(bound) if bound != value => {
                                    ok = false;
                                    break;
                                }
                                Some(_) => {}
                                None => {
                                    if !domains[k].contains(value) {
                                        ok = false;
                                        break;
                                    }
                                    current[k] = Some(value.clone());
                                }
                            }
                        }
                    }
                }
                if ok {
                    rec(
                        i + 1,
                        atoms,
                        params,
                        domains,
                        lookup,
                        tuples,
                        current,
                        results,
                    );
                }
                *current = saved;
            }
        }
        let static_preds = &self.static_preds;
        let lookup = |p: &str| (static_preds.contains(p), 0);
        let tuples = |p: &str, is_static: bool| -> Vec<Vec<String>> {
            let source = if is_static { &static_by_pred } else { &by_pred };
            source
                .get(p)
                .unwrap_or(&empty)
                .iter()
                .map(|t| (*t).clone())
                .collect()
        };
        // Only atoms whose variables are all action parameters can be joined.
        let atoms: Vec<&pddl::Atom> = atoms
            .into_iter()
            .filter(|a| {
                a.args.iter().all(|t| match t {
                    pddl::Term::Variable(v) => params.contains(&v.text),
                    pddl::Term::Name(_) => true,
                })
            })
            .collect();
        rec(
            0,
            &atoms,
            &params,
            &domains,
            &lookup,
            &tuples,
            &mut current,
            &mut results,
        );
        results.sort();
        results.dedup();
        results
    }
}

/// Positive atoms of the precondition that must hold at start (for the binding join).
fn start_atoms<'c>(
    c: &'c pddl::Condition,
    durative: bool,
    in_start: bool,
    out: &mut Vec<&'c pddl::Atom>,
) {
    use pddl::ConditionKind as K;
    match &c.kind {
        K::And(parts) => parts
            .iter()
            .for_each(|p| start_atoms(p, durative, in_start, out)),
        K::Timed(pddl::TimeSpec::AtStart, inner) => start_atoms(inner, durative, true, out),
        K::Atom(a) if !durative || in_start => out.push(a),
        _ => {}
    }
}
