//! Grounding: from a checked PDDL domain and problem to a [`Task`].
//!
//! - Objects are the domain's constants and the problem's objects; a parameter of type `t`
//!   ranges over the objects whose declared type is `t` or below it (`either` included).
//! - Actions are instantiated by a **relaxed reachability fixpoint over snap actions**:
//!   starting from the initial facts, an action is instantiated only for bindings whose
//!   `at start` precondition atoms are all reached; its start half then adds its start
//!   effects, and its end half, once its `over all` and `at end` atoms are reached too,
//!   adds its end effects (conditional ones included), until nothing new is reached. The
//!   halves are separate so that an action whose end needs what another action's start
//!   gives (they overlap in every plan) is not pruned unseen: such a task is refused as
//!   required concurrency below, never reported unsolvable. Facts never reached are false
//!   in every state of every plan, concurrent or not, and are folded away.
//! - **Static** predicates (no action adds or deletes them) are evaluated against the
//!   initial state and disappear; **static** functions (no action updates them) are folded
//!   into constants (a comparison reading an undefined one fails, negated or not, as in
//!   VAL).
//! - `forall`/`exists` are expanded over the objects; `imply` becomes `or`; negation is
//!   pushed to the literals; disjunctions stay in the task (the search evaluates them
//!   exactly; the heuristics drop them, which is a relaxation); object equality is decided
//!   while grounding.
//! - Functions that appear in the metric, are only increased or decreased, and are read
//!   nowhere else (`act-cost`, `total-cost`) become action costs and leave the state.
//!   Functions that are updated but read nowhere (the office domain's `goal-trace`) leave
//!   the state as well. With an attachment, its trigger function (`triggered`) is the
//!   channel that names the motion asked for: an operator's `increase` of it says which
//!   `from`/`to` the attachment is called with, and it leaves the state too.
//!
//! **Required concurrency.** Actions are scheduled one after the other, so a domain whose
//! plans need two actions to overlap is refused with "not supported: required
//! concurrency". Detected (on the reachable ground operators):
//! 1. an `over all` or `at end` condition on a fact that the action's own start effects
//!    delete (and do not add again) while some other action adds that fact: it could only
//!    be restored by an action running inside the interval;
//! 2. the negative form: `over all`/`at end` `(not p)` where the action's own start
//!    effects add `p` while another action deletes it;
//! 3. an envelope: a fact that every action adding it adds at start and deletes at end,
//!    that is false initially, and that another action needs: it only holds inside the
//!    interval of its achiever (the classic `light-match`/`mend-fuse` pattern);
//! 4. a numeric envelope: a fluent that an action changes at start and changes back at
//!    end (the same `increase` and `decrease`, or an `assign` at each end), that another
//!    action's condition reads: the reader sees the changed value only inside the interval;
//! 5. a goal that the snap-action relaxation reaches but the relaxation of sequential
//!    schedules (each action's `over all` and `at end` atoms must hold after its own start
//!    effects, with nothing in between) does not: no sequential schedule can reach it.
//!
//! These are the patterns found; they do not prove that every other task has a sequential
//! plan whenever it has a concurrent one. So when the search runs out of sequential
//! schedules on a task with durative actions, [`Task::has_durative_actions`] tells the
//! caller not to report "proven unsolvable" (the CLI says "not supported: required
//! concurrency" instead), unless the snap relaxation already rules out the goal (the
//! goal folds to false).
//!
//! Timed initial literals and `at end` duration constraints are refused as not supported.

use crate::attachment::Attachment;
use crate::task::{
    Cmp, Condition, DroppedUpdate, Effect, Expr, FactId, Fluent, FluentId, LinearVar, Metric,
    NumericEffect, NumericOp, Operator, Sense, State, Task,
};
use std::collections::{HashMap, HashSet};
use tmpnav_pddl as pddl;

/// A grounding failure: something the planner does not support, or an input it cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{location}: {message}")]
pub struct GroundError {
    /// `file:line:column` of the construct, or the file name alone.
    pub location: String,
    /// What is wrong.
    pub message: String,
}

fn err_at(source: &pddl::SourceFile, span: pddl::Span, message: impl Into<String>) -> GroundError {
    let lc = source.line_column(span.start);
    GroundError {
        location: format!("{}:{}:{}", source.name(), lc.line, lc.column),
        message: message.into(),
    }
}

type Binding = HashMap<String, String>;

/// The durations an action may be given (one operator each) and the constraints they obey.
type DurationChoice = (Vec<Expr>, Vec<(Cmp, Expr)>);

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Time {
    Start,
    OverAll,
    End,
}

/// What the grounder knows about each function.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum FunctionRole {
    /// Never updated: folded into constants.
    Static,
    /// Updated and read: kept in the state.
    State,
    /// Only in the metric, only increased/decreased: action cost.
    Cost,
    /// Updated, never read: dropped.
    Unused,
    /// The attachment's trigger function.
    Trigger,
    /// Written by the attachment.
    Indirect,
}

struct Grounder<'a> {
    domain: &'a pddl::Domain,
    problem: &'a pddl::Problem,
    objects: Vec<(String, pddl::TypeRef)>,
    type_cache: HashMap<String, Vec<String>>,
    static_preds: HashSet<String>,
    init_facts: HashSet<(String, Vec<String>)>,
    init_values: HashMap<(String, Vec<String>), f64>,
    roles: HashMap<String, FunctionRole>,
    metric_weights: HashMap<FluentId, f64>,
    facts: Vec<(String, Vec<String>)>,
    fact_ids: HashMap<(String, Vec<String>), FactId>,
    fluents: Vec<Fluent>,
    fluent_ids: HashMap<(String, Vec<String>), FluentId>,
    sign: f64,
    attachment: Option<(&'a [String], &'a str)>,
    // Per operator being grounded: the trigger fluent it raised.
    current_trigger: Option<FluentId>,
    /// Ground fluents the state does not keep, numbered for [`DroppedUpdate::target`].
    dropped_ids: HashMap<(String, Vec<String>), usize>,
}

/// Ground `problem` over `domain`. With an attachment, its indirect fluents and trigger
/// function get their roles (see the module documentation).
pub fn ground(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    attachment: Option<&dyn Attachment>,
) -> Result<Task, GroundError> {
    if let Some(a) = attachment {
        crate::binding::check_attachment_fluents(
            domain,
            a.name(),
            a.indirect_fluents(),
            a.trigger_fluent(),
        )?;
    }
    let mut g = Grounder::new(
        domain,
        problem,
        attachment.map(|a| (a.indirect_fluents(), a.trigger_fluent())),
    )?;
    g.run()
}

/// Ground with the names of an attachment's indirect fluents and trigger function, without
/// the attachment itself (e.g. to validate a plan produced with one).
pub fn ground_with_roles(
    domain: &pddl::Domain,
    problem: &pddl::Problem,
    roles: Option<(&[String], &str)>,
) -> Result<Task, GroundError> {
    if let Some((indirect, trigger)) = roles {
        crate::binding::check_attachment_fluents(domain, "attachment", indirect, trigger)?;
    }
    let mut g = Grounder::new(domain, problem, roles)?;
    g.run()
}

fn collect_updates(effect: &pddl::Effect, out: &mut Vec<(pddl::AssignOp, String)>) {
    match &effect.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| collect_updates(p, out)),
        pddl::EffectKind::Forall(_, e)
        | pddl::EffectKind::When(_, e)
        | pddl::EffectKind::Timed(_, e) => collect_updates(e, out),
        pddl::EffectKind::Update(op, f, _) => out.push((*op, f.function.text.clone())),
        _ => {}
    }
}

fn collect_changed_preds(effect: &pddl::Effect, out: &mut HashSet<String>) {
    match &effect.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| collect_changed_preds(p, out)),
        pddl::EffectKind::Forall(_, e)
        | pddl::EffectKind::When(_, e)
        | pddl::EffectKind::Timed(_, e) => collect_changed_preds(e, out),
        pddl::EffectKind::Add(a) | pddl::EffectKind::Delete(a) => {
            out.insert(a.predicate.text.clone());
        }
        pddl::EffectKind::Update(..) => {}
    }
}

fn num_reads(e: &pddl::NumExpr, out: &mut HashSet<String>) {
    match &e.kind {
        pddl::NumExprKind::Fluent(f) => {
            out.insert(f.function.text.clone());
        }
        pddl::NumExprKind::Binary(_, a, b) => {
            num_reads(a, out);
            num_reads(b, out);
        }
        pddl::NumExprKind::Neg(a) => num_reads(a, out),
        _ => {}
    }
}

fn condition_reads(c: &pddl::Condition, out: &mut HashSet<String>) {
    use pddl::ConditionKind as K;
    match &c.kind {
        K::And(parts) | K::Or(parts) => parts.iter().for_each(|p| condition_reads(p, out)),
        K::Not(a) | K::Exists(_, a) | K::Forall(_, a) | K::Timed(_, a) => condition_reads(a, out),
        K::Imply(a, b) => {
            condition_reads(a, out);
            condition_reads(b, out);
        }
        K::Compare(_, a, b) => {
            num_reads(a, out);
            num_reads(b, out);
        }
        K::Atom(_) | K::Equal(..) => {}
    }
}

/// Reads in effects: conditions of `when`, and right-hand sides, per target function.
fn effect_reads(
    e: &pddl::Effect,
    cond_out: &mut HashSet<String>,
    rhs: &mut Vec<(String, HashSet<String>)>,
) {
    match &e.kind {
        pddl::EffectKind::And(parts) => parts.iter().for_each(|p| effect_reads(p, cond_out, rhs)),
        pddl::EffectKind::Forall(_, x) | pddl::EffectKind::Timed(_, x) => {
            effect_reads(x, cond_out, rhs)
        }
        pddl::EffectKind::When(c, x) => {
            condition_reads(c, cond_out);
            effect_reads(x, cond_out, rhs);
        }
        pddl::EffectKind::Update(_, f, value) => {
            let mut r = HashSet::new();
            num_reads(value, &mut r);
            rhs.push((f.function.text.clone(), r));
        }
        _ => {}
    }
}

impl<'a> Grounder<'a> {
    fn new(
        domain: &'a pddl::Domain,
        problem: &'a pddl::Problem,
        attachment: Option<(&'a [String], &'a str)>,
    ) -> Result<Self, GroundError> {
        let src = &problem.source;
        let mut objects: Vec<(String, pddl::TypeRef)> = Vec::new();
        for o in domain.constants.iter().chain(&problem.objects) {
            if !objects.iter().any(|(n, _)| *n == o.name.text) {
                objects.push((o.name.text.clone(), o.ty.clone()));
            }
        }
        let mut init_facts = HashSet::new();
        let mut init_values = HashMap::new();
        for e in &problem.init {
            match &e.kind {
                pddl::InitKind::Fact(a) => {
                    init_facts.insert((a.predicate.text.clone(), term_names(&a.args)));
                }
                pddl::InitKind::Value(f, v) => {
                    init_values.insert((f.function.text.clone(), term_names(&f.args)), *v);
                }
                pddl::InitKind::Timed { .. } => {
                    return Err(err_at(src, e.span, "not supported: timed initial literals"));
                }
            }
        }
        // Roles of predicates and functions, from the lifted actions.
        let mut changed = HashSet::new();
        let mut updates = Vec::new();
        let mut cond_reads = HashSet::new();
        let mut rhs_reads: Vec<(String, HashSet<String>)> = Vec::new();
        for a in &domain.actions {
            if let Some(e) = a.effect() {
                collect_changed_preds(e, &mut changed);
                collect_updates(e, &mut updates);
                effect_reads(e, &mut cond_reads, &mut rhs_reads);
            }
            if let Some(c) = a.condition() {
                condition_reads(c, &mut cond_reads);
            }
            if let pddl::ActionBody::Durative { duration, .. } = &a.body {
                for d in duration {
                    num_reads(&d.value, &mut cond_reads);
                }
            }
        }
        condition_reads(&problem.goal, &mut cond_reads);
        let mut metric_reads = HashSet::new();
        if let Some(m) = &problem.metric {
            num_reads(&m.expr, &mut metric_reads);
        }
        let static_preds: HashSet<String> = domain
            .predicates
            .iter()
            .map(|p| p.name.text.clone())
            .filter(|p| !changed.contains(p))
            .collect();
        let mut roles = HashMap::new();
        for f in &domain.functions {
            let name = f.name.text.clone();
            let updated: Vec<pddl::AssignOp> = updates
                .iter()
                .filter(|(_, n)| *n == name)
                .map(|(op, _)| *op)
                .collect();
            // Read by a condition, a duration, the goal, or the right-hand side of an update
            // of some *other* function that is itself kept (reads feeding a cost are fine).
            let read_by_condition = cond_reads.contains(&name);
            let read_by_rhs_of = |target: &str| {
                rhs_reads
                    .iter()
                    .any(|(t, r)| t == target && r.contains(&name))
            };
            let read_in_rhs = rhs_reads.iter().any(|(_, r)| r.contains(&name));
            let role = if let Some((indirect, trigger)) = attachment {
                if indirect.contains(&name) {
                    Some(FunctionRole::Indirect)
                } else if name == trigger {
                    Some(FunctionRole::Trigger)
                } else {
                    None
                }
            } else {
                None
            };
            let role = role.unwrap_or(if updated.is_empty() {
                FunctionRole::Static
            } else if read_by_condition || read_by_rhs_of(&name) {
                FunctionRole::State
            } else if metric_reads.contains(&name)
                && !read_in_rhs
                && updated
                    .iter()
                    .all(|op| matches!(op, pddl::AssignOp::Increase | pddl::AssignOp::Decrease))
            {
                FunctionRole::Cost
            } else if metric_reads.contains(&name) || read_in_rhs {
                FunctionRole::State
            } else {
                FunctionRole::Unused
            });
            roles.insert(name, role);
        }
        // A function read in the right-hand side of a kept update must itself be kept.
        loop {
            let mut changed_any = false;
            for (target, reads) in &rhs_reads {
                if roles.get(target) == Some(&FunctionRole::State) {
                    for r in reads {
                        if roles.get(r) == Some(&FunctionRole::Unused)
                            || roles.get(r) == Some(&FunctionRole::Cost)
                        {
                            roles.insert(r.clone(), FunctionRole::State);
                            changed_any = true;
                        }
                    }
                }
            }
            if !changed_any {
                break;
            }
        }
        let sign = match &problem.metric {
            Some(m) if m.optimization == pddl::Optimization::Maximize => -1.0,
            _ => 1.0,
        };
        Ok(Grounder {
            domain,
            problem,
            objects,
            type_cache: HashMap::new(),
            static_preds,
            init_facts,
            init_values,
            roles,
            metric_weights: HashMap::new(),
            facts: Vec::new(),
            fact_ids: HashMap::new(),
            fluents: Vec::new(),
            fluent_ids: HashMap::new(),
            sign,
            attachment,
            current_trigger: None,
            dropped_ids: HashMap::new(),
        })
    }

    fn objects_of(&mut self, ty: &pddl::TypeRef) -> Vec<String> {
        let key = ty.to_string();
        if let Some(v) = self.type_cache.get(&key) {
            return v.clone();
        }
        let v: Vec<String> = self
            .objects
            .iter()
            .filter(|(_, oty)| self.domain.type_matches(oty, ty))
            .map(|(n, _)| n.clone())
            .collect();
        self.type_cache.insert(key, v.clone());
        v
    }

    fn fact_id(&mut self, pred: &str, args: Vec<String>) -> FactId {
        let key = (pred.to_owned(), args);
        if let Some(&id) = self.fact_ids.get(&key) {
            return id;
        }
        let id = self.facts.len();
        self.facts.push(key.clone());
        self.fact_ids.insert(key, id);
        id
    }

    fn fluent_id(&mut self, function: &str, args: Vec<String>) -> FluentId {
        let key = (function.to_owned(), args);
        if let Some(&id) = self.fluent_ids.get(&key) {
            return id;
        }
        let id = self.fluents.len();
        let indirect = self.roles.get(function) == Some(&FunctionRole::Indirect);
        self.fluents.push(Fluent {
            function: key.0.clone(),
            args: key.1.clone(),
            indirect,
        });
        self.fluent_ids.insert(key, id);
        id
    }

    fn role(&self, function: &str) -> FunctionRole {
        self.roles
            .get(function)
            .copied()
            .unwrap_or(FunctionRole::Static)
    }

    fn run(&mut self) -> Result<Task, GroundError> {
        let src = self.problem.source.clone();
        // Indirect fluents first, in the attachment's order.
        let mut indirect = Vec::new();
        if let Some((names, _)) = self.attachment {
            for n in names {
                indirect.push(self.fluent_id(n, Vec::new()));
            }
        }
        // The metric, so that cost weights are known before effects are grounded.
        let metric = match &self.problem.metric.clone() {
            None => Metric::PlanLength,
            Some(m) => {
                let expr = self.ground_expr(&m.expr, &Binding::new(), &src)?;
                let sense = if m.optimization == pddl::Optimization::Minimize {
                    Sense::Minimize
                } else {
                    Sense::Maximize
                };
                match expr.linear() {
                    Some((_, terms)) => {
                        for (var, w) in terms {
                            if let LinearVar::Fluent(f) = var {
                                self.metric_weights.insert(f, w);
                            }
                        }
                    }
                    None => {
                        // A non-linear metric over cost functions cannot be split into
                        // per-action costs: keep those functions in the state instead.
                        let roles: Vec<String> = self
                            .roles
                            .iter()
                            .filter(|(_, r)| **r == FunctionRole::Cost)
                            .map(|(n, _)| n.clone())
                            .collect();
                        for n in roles {
                            self.roles.insert(n, FunctionRole::State);
                        }
                    }
                }
                Metric::Expression { sense, expr }
            }
        };
        let problem = self.problem;
        let goal = {
            let c = self.ground_condition(&problem.goal, &Binding::new(), &src)?;
            simplify(c)
        };

        // Relaxed reachability fixpoint.
        let mut reached: HashSet<FactId> = HashSet::new();
        let init_list: Vec<(String, Vec<String>)> = self
            .init_facts
            .iter()
            .filter(|(p, _)| !self.static_preds.contains(p))
            .cloned()
            .collect();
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

        let values: Vec<f64> = self
            .fluents
            .iter()
            .map(|f| {
                self.init_values
                    .get(&(f.function.clone(), f.args.clone()))
                    .copied()
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let mut init = State::new(names.len(), values);
        for (p, args) in &self.init_facts {
            if let Some(Some(n)) = self
                .fact_ids
                .get(&(p.clone(), args.clone()))
                .and_then(|&id| map.get(id))
            {
                init.set(*n, true);
            }
        }
        let steps_are_time_units = kept.iter().all(|op| op.duration.is_none());
        let task = Task {
            steps_are_time_units,
            facts: names,
            fluents: self.fluents.clone(),
            operators: kept,
            init,
            goal,
            metric,
            indirect,
        };
        check_sequential_reachability(&task).map_err(|m| GroundError {
            location: self.domain.source.name().to_owned(),
            message: m,
        })?;
        check_required_concurrency(&task).map_err(|m| GroundError {
            location: self.domain.source.name().to_owned(),
            message: m,
        })?;
        Ok(task)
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

    fn ground_action(
        &mut self,
        action: &pddl::Action,
        binding: &Binding,
        args: Vec<String>,
    ) -> Result<Vec<Operator>, GroundError> {
        let src = self.domain.source.clone();
        let mut conds: [Vec<Condition>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        if let Some(c) = action.condition() {
            let t = if action.is_durative() {
                None
            } else {
                Some(Time::Start)
            };
            self.ground_timed_condition(c, binding, t, &mut conds, &src)?;
        }
        let [start, over_all, end] = conds;
        let pre_start = simplify(Condition::And(start));
        let over_all = simplify(Condition::And(over_all));
        let pre_end = simplify(Condition::And(end));
        if pre_start.is_false() || over_all.is_false() || pre_end.is_false() {
            return Ok(Vec::new());
        }
        let mut effs: [Vec<Effect>; 2] = [Vec::new(), Vec::new()];
        self.current_trigger = None;
        if let Some(e) = action.effect() {
            let t = if action.is_durative() {
                None
            } else {
                Some(Time::Start)
            };
            self.ground_effect(e, binding, t, Condition::True, &mut effs, &src)?;
        }
        let [eff_start, eff_end] = effs;
        let eff_start = merge_effects(eff_start);
        let eff_end = merge_effects(eff_end);
        let (durations, duration_constraints) = match &action.body {
            pddl::ActionBody::Instant { .. } => (vec![None], Vec::new()),
            pddl::ActionBody::Durative { duration, .. } => {
                let (variants, constraints) =
                    self.ground_duration(duration, binding, action, &src)?;
                (variants.into_iter().map(Some).collect(), constraints)
            }
        };
        // Which operators need the attachment.
        let mut read = Vec::new();
        for e in &eff_end {
            e.condition.fluents_read(&mut read);
            for n in &e.numeric {
                n.expr.fluents_read(&mut read);
            }
            for (_, x) in &e.cost {
                x.fluents_read(&mut read);
            }
        }
        over_all.fluents_read(&mut read);
        pre_end.fluents_read(&mut read);
        let calls_attachment = read.iter().any(|&f| self.fluents[f].indirect);
        let mut start_read = Vec::new();
        pre_start.fluents_read(&mut start_read);
        for e in &eff_start {
            e.condition.fluents_read(&mut start_read);
            for n in &e.numeric {
                n.expr.fluents_read(&mut start_read);
            }
            for (_, x) in &e.cost {
                x.fluents_read(&mut start_read);
            }
        }
        if start_read.iter().any(|&f| self.fluents[f].indirect) {
            return Err(err_at(
                &src,
                action.name.span,
                format!(
                    "not supported: `{}` reads an indirect fluent at start; the attachment answers only once the action has started (read it at end)",
                    action.name
                ),
            ));
        }
        let mut ops = Vec::new();
        for duration in durations {
            if let Some(Expr::Const(d)) = &duration
                && (d.is_nan() || *d < 0.0)
            {
                continue;
            }
            ops.push(Operator {
                name: action.name.text.clone(),
                args: args.clone(),
                duration,
                duration_constraints: duration_constraints.clone(),
                pre_start: pre_start.clone(),
                over_all: over_all.clone(),
                pre_end: pre_end.clone(),
                eff_start: eff_start.clone(),
                eff_end: eff_end.clone(),
                attachment_trigger: if calls_attachment {
                    self.current_trigger
                } else {
                    None
                },
                calls_attachment,
            });
        }
        Ok(ops)
    }

    fn ground_duration(
        &mut self,
        constraints: &[pddl::DurationConstraint],
        binding: &Binding,
        action: &pddl::Action,
        src: &pddl::SourceFile,
    ) -> Result<DurationChoice, GroundError> {
        let mut exact = None;
        let mut lower = None;
        let mut upper = None;
        let mut bounds = Vec::new();
        for c in constraints {
            if c.time == Some(pddl::TimeSpec::AtEnd) {
                return Err(err_at(
                    src,
                    c.span,
                    "not supported: duration constraints `at end`",
                ));
            }
            let v = self.ground_expr(&c.value, binding, src)?;
            match c.op {
                pddl::CompareOp::Eq => exact = exact.or(Some(v.clone())),
                pddl::CompareOp::Ge => lower = Some(v.clone()),
                pddl::CompareOp::Le => upper = Some(v.clone()),
                pddl::CompareOp::Lt | pddl::CompareOp::Gt => {
                    return Err(err_at(
                        src,
                        c.span,
                        "not supported: strict duration inequalities",
                    ));
                }
            }
            let cmp = match c.op {
                pddl::CompareOp::Ge => Cmp::Ge,
                pddl::CompareOp::Le => Cmp::Le,
                _ => Cmp::Eq,
            };
            bounds.push((cmp, v));
        }
        // The search picks a duration: the exact one, or else the shortest and the longest
        // allowed (two operators), since an action whose effects read ?duration (a charge)
        // may be worth running long while a longer one otherwise only delays.
        if let Some(e) = exact {
            return Ok((vec![e], bounds));
        }
        match (lower, upper) {
            (Some(l), Some(u)) => Ok((vec![l, u], bounds)),
            (Some(e), None) | (None, Some(e)) => Ok((vec![e], bounds)),
            (None, None) => Err(err_at(
                src,
                action.name.span,
                format!("durative action `{}` has no duration", action.name),
            )),
        }
    }

    fn ground_timed_condition(
        &mut self,
        c: &pddl::Condition,
        binding: &Binding,
        time: Option<Time>,
        out: &mut [Vec<Condition>; 3],
        src: &pddl::SourceFile,
    ) -> Result<(), GroundError> {
        use pddl::ConditionKind as K;
        match (&c.kind, time) {
            (K::And(parts), _) => {
                for p in parts {
                    self.ground_timed_condition(p, binding, time, out, src)?;
                }
                Ok(())
            }
            (K::Timed(spec, inner), _) => {
                let t = match spec {
                    pddl::TimeSpec::AtStart => Time::Start,
                    pddl::TimeSpec::OverAll => Time::OverAll,
                    pddl::TimeSpec::AtEnd => Time::End,
                };
                self.ground_timed_condition(inner, binding, Some(t), out, src)
            }
            (K::Forall(vars, inner), None) => {
                for b in self.extend_bindings(binding, vars) {
                    self.ground_timed_condition(inner, &b, None, out, src)?;
                }
                Ok(())
            }
            (_, t) => {
                let g = self.ground_condition(c, binding, src)?;
                let slot = match t.unwrap_or(Time::Start) {
                    Time::Start => 0,
                    Time::OverAll => 1,
                    Time::End => 2,
                };
                out[slot].push(g);
                Ok(())
            }
        }
    }

    fn extend_bindings(&mut self, binding: &Binding, vars: &[pddl::TypedName]) -> Vec<Binding> {
        let mut result = vec![binding.clone()];
        for v in vars {
            let objs = self.objects_of(&v.ty);
            let mut next = Vec::new();
            for b in &result {
                for o in &objs {
                    let mut nb = b.clone();
                    nb.insert(v.name.text.clone(), o.clone());
                    next.push(nb);
                }
            }
            result = next;
        }
        result
    }

    fn term(
        &self,
        t: &pddl::Term,
        binding: &Binding,
        src: &pddl::SourceFile,
    ) -> Result<String, GroundError> {
        match t {
            pddl::Term::Name(n) => Ok(n.text.clone()),
            pddl::Term::Variable(v) => binding
                .get(&v.text)
                .cloned()
                .ok_or_else(|| err_at(src, v.span, format!("variable `{}` is not bound", v))),
        }
    }

    fn ground_condition(
        &mut self,
        c: &pddl::Condition,
        binding: &Binding,
        src: &pddl::SourceFile,
    ) -> Result<Condition, GroundError> {
        use pddl::ConditionKind as K;
        Ok(match &c.kind {
            K::And(parts) => Condition::And(
                parts
                    .iter()
                    .map(|p| self.ground_condition(p, binding, src))
                    .collect::<Result<_, _>>()?,
            ),
            K::Or(parts) => Condition::Or(
                parts
                    .iter()
                    .map(|p| self.ground_condition(p, binding, src))
                    .collect::<Result<_, _>>()?,
            ),
            K::Not(inner) => negate(self.ground_condition(inner, binding, src)?),
            K::Imply(a, b) => Condition::Or(vec![
                negate(self.ground_condition(a, binding, src)?),
                self.ground_condition(b, binding, src)?,
            ]),
            K::Exists(vars, inner) => {
                let mut parts = Vec::new();
                for b in self.extend_bindings(binding, vars) {
                    parts.push(self.ground_condition(inner, &b, src)?);
                }
                Condition::Or(parts)
            }
            K::Forall(vars, inner) => {
                let mut parts = Vec::new();
                for b in self.extend_bindings(binding, vars) {
                    parts.push(self.ground_condition(inner, &b, src)?);
                }
                Condition::And(parts)
            }
            K::Atom(a) => {
                let args = a
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                if self.static_preds.contains(&a.predicate.text) {
                    if self.init_facts.contains(&(a.predicate.text.clone(), args)) {
                        Condition::True
                    } else {
                        Condition::False
                    }
                } else {
                    Condition::Fact(self.fact_id(&a.predicate.text, args))
                }
            }
            K::Equal(a, b) => {
                if self.term(a, binding, src)? == self.term(b, binding, src)? {
                    Condition::True
                } else {
                    Condition::False
                }
            }
            K::Compare(op, a, b) => {
                let a = self.ground_expr(a, binding, src)?;
                let b = self.ground_expr(b, binding, src)?;
                let cmp = match op {
                    pddl::CompareOp::Lt => Cmp::Lt,
                    pddl::CompareOp::Le => Cmp::Le,
                    pddl::CompareOp::Eq => Cmp::Eq,
                    pddl::CompareOp::Ge => Cmp::Ge,
                    pddl::CompareOp::Gt => Cmp::Gt,
                };
                match (a.as_const(), b.as_const()) {
                    // An undefined static fluent: kept as a comparison that fails under
                    // negation too (VAL rejects reading it, `not` or no `not`).
                    (Some(x), Some(y)) if x.is_nan() || y.is_nan() => {
                        Condition::Compare(cmp, Expr::Const(f64::NAN), Expr::Const(f64::NAN))
                    }
                    (Some(x), Some(y)) => {
                        if cmp.holds(x, y) {
                            Condition::True
                        } else {
                            Condition::False
                        }
                    }
                    _ => Condition::Compare(cmp, a, b),
                }
            }
            K::Timed(_, inner) => self.ground_condition(inner, binding, src)?,
        })
    }

    fn ground_expr(
        &mut self,
        e: &pddl::NumExpr,
        binding: &Binding,
        src: &pddl::SourceFile,
    ) -> Result<Expr, GroundError> {
        Ok(match &e.kind {
            pddl::NumExprKind::Number(v) => Expr::Const(*v),
            pddl::NumExprKind::Duration => Expr::Duration,
            pddl::NumExprKind::TotalTime => Expr::TotalTime,
            pddl::NumExprKind::Fluent(f) => {
                let args = f
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                match self.role(&f.function.text) {
                    FunctionRole::Static => Expr::Const(
                        self.init_values
                            .get(&(f.function.text.clone(), args))
                            .copied()
                            .unwrap_or(f64::NAN),
                    ),
                    _ => Expr::Fluent(self.fluent_id(&f.function.text, args)),
                }
            }
            pddl::NumExprKind::Binary(op, a, b) => {
                let a = Box::new(self.ground_expr(a, binding, src)?);
                let b = Box::new(self.ground_expr(b, binding, src)?);
                let e = match op {
                    pddl::BinaryOp::Add => Expr::Add(a, b),
                    pddl::BinaryOp::Sub => Expr::Sub(a, b),
                    pddl::BinaryOp::Mul => Expr::Mul(a, b),
                    pddl::BinaryOp::Div => Expr::Div(a, b),
                };
                fold(e)
            }
            pddl::NumExprKind::Neg(a) => {
                fold(Expr::Neg(Box::new(self.ground_expr(a, binding, src)?)))
            }
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn ground_effect(
        &mut self,
        e: &pddl::Effect,
        binding: &Binding,
        time: Option<Time>,
        when: Condition,
        out: &mut [Vec<Effect>; 2],
        src: &pddl::SourceFile,
    ) -> Result<(), GroundError> {
        use pddl::EffectKind as K;
        let slot = match time {
            Some(Time::End) => 1,
            _ => 0,
        };
        let empty = |condition: Condition| Effect {
            condition,
            adds: Vec::new(),
            dels: Vec::new(),
            numeric: Vec::new(),
            cost: Vec::new(),
            dropped: Vec::new(),
        };
        match &e.kind {
            K::And(parts) => {
                for p in parts {
                    self.ground_effect(p, binding, time, when.clone(), out, src)?;
                }
            }
            K::Timed(spec, inner) => {
                let t = match spec {
                    pddl::TimeSpec::AtEnd => Time::End,
                    _ => Time::Start,
                };
                self.ground_effect(inner, binding, Some(t), when, out, src)?;
            }
            K::Forall(vars, inner) => {
                for b in self.extend_bindings(binding, vars) {
                    self.ground_effect(inner, &b, time, when.clone(), out, src)?;
                }
            }
            K::When(c, inner) => {
                let effect_at = effect_time(inner).or(time);
                if let (Some(t), Some(ct)) = (effect_at, condition_time(c))
                    && t != ct
                {
                    return Err(err_at(
                        src,
                        c.span,
                        "not supported: a conditional effect whose condition is at a different time than its effect",
                    ));
                }
                let gc = simplify(self.ground_condition(c, binding, src)?);
                if gc.is_false() {
                    return Ok(());
                }
                let joined = simplify(Condition::And(vec![when, gc]));
                let t = time.or(condition_time(c));
                self.ground_effect(inner, binding, t, joined, out, src)?;
            }
            K::Add(a) | K::Delete(a) => {
                let args = a
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                let id = self.fact_id(&a.predicate.text, args);
                let mut eff = empty(when);
                if matches!(e.kind, K::Add(_)) {
                    eff.adds.push(id);
                } else {
                    eff.dels.push(id);
                }
                out[slot].push(eff);
            }
            K::Update(op, f, value) => {
                let args = f
                    .args
                    .iter()
                    .map(|t| self.term(t, binding, src))
                    .collect::<Result<Vec<_>, _>>()?;
                let role = self.role(&f.function.text);
                let expr = self.ground_expr(value, binding, src)?;
                let numeric_op = match op {
                    pddl::AssignOp::Assign => NumericOp::Assign,
                    pddl::AssignOp::Increase => NumericOp::Increase,
                    pddl::AssignOp::Decrease => NumericOp::Decrease,
                    pddl::AssignOp::ScaleUp => NumericOp::ScaleUp,
                    pddl::AssignOp::ScaleDown => NumericOp::ScaleDown,
                };
                // A fluent that leaves the state still has its update evaluated and
                // counted (VAL rejects an undefined value or a second, clashing update).
                let mut dropped = |this: &mut Self, when: Condition, cost: Option<(f64, Expr)>| {
                    let key = (f.function.text.clone(), args.clone());
                    let next = this.dropped_ids.len();
                    let target = *this.dropped_ids.entry(key).or_insert(next);
                    let mut eff = empty(when);
                    eff.dropped.push(DroppedUpdate {
                        target,
                        op: numeric_op,
                        expr: expr.clone(),
                    });
                    eff.cost.extend(cost);
                    out[slot].push(eff);
                };
                match role {
                    FunctionRole::Unused => dropped(self, when, None),
                    FunctionRole::Trigger => {
                        if *op == pddl::AssignOp::Increase && time != Some(Time::End) {
                            self.current_trigger = Some(self.fluent_id(&f.function.text, args));
                        }
                    }
                    FunctionRole::Indirect | FunctionRole::Static => {
                        return Err(err_at(
                            src,
                            f.span,
                            format!(
                                "not supported: an action updates `{}`, which the attachment writes",
                                f.function
                            ),
                        ));
                    }
                    FunctionRole::Cost => {
                        let fid = self.fluent_id(&f.function.text, args.clone());
                        let w = self.metric_weights.get(&fid).copied().unwrap_or(0.0) * self.sign;
                        let coef = if *op == pddl::AssignOp::Increase {
                            w
                        } else {
                            -w
                        };
                        let cost = (w != 0.0).then(|| (coef, expr.clone()));
                        dropped(self, when, cost);
                    }
                    FunctionRole::State => {
                        let fid = self.fluent_id(&f.function.text, args);
                        let mut eff = empty(when);
                        eff.numeric.push(NumericEffect {
                            fluent: fid,
                            op: numeric_op,
                            expr,
                        });
                        out[slot].push(eff);
                    }
                }
            }
        }
        Ok(())
    }
}

fn effect_time(e: &pddl::Effect) -> Option<Time> {
    match &e.kind {
        pddl::EffectKind::Timed(spec, _) => Some(match spec {
            pddl::TimeSpec::AtEnd => Time::End,
            _ => Time::Start,
        }),
        pddl::EffectKind::And(parts) => parts.iter().find_map(effect_time),
        _ => None,
    }
}

fn condition_time(c: &pddl::Condition) -> Option<Time> {
    match &c.kind {
        pddl::ConditionKind::Timed(spec, _) => Some(match spec {
            pddl::TimeSpec::AtStart => Time::Start,
            pddl::TimeSpec::OverAll => Time::OverAll,
            pddl::TimeSpec::AtEnd => Time::End,
        }),
        pddl::ConditionKind::And(parts) => parts.iter().find_map(condition_time),
        _ => None,
    }
}

fn term_names(terms: &[pddl::Term]) -> Vec<String> {
    terms.iter().map(|t| t.name().text.clone()).collect()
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

fn relaxed_pre(op: &Operator) -> Vec<FactId> {
    let mut pre = Vec::new();
    op.pre_start.relaxed_facts(&mut pre);
    let mut start_adds = Vec::new();
    for e in &op.eff_start {
        start_adds.extend_from_slice(&e.adds);
    }
    let mut later = Vec::new();
    op.over_all.relaxed_facts(&mut later);
    op.pre_end.relaxed_facts(&mut later);
    pre.extend(later.into_iter().filter(|f| !start_adds.contains(f)));
    pre
}

fn merge_effects(effects: Vec<Effect>) -> Vec<Effect> {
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

fn fold(e: Expr) -> Expr {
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

fn remap(c: &Condition, map: &[Option<FactId>]) -> Condition {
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

/// Pattern 5 of the module docs: the goal (already reached by the snap relaxation, or it
/// would have folded to false) must be reached by the relaxation of sequential schedules.
fn check_sequential_reachability(task: &Task) -> Result<(), String> {
    let mut goal = Vec::new();
    task.goal.relaxed_facts(&mut goal);
    let mut reached = vec![false; task.facts.len()];
    for f in task.init.facts() {
        reached[f] = true;
    }
    let mut applied = vec![false; task.operators.len()];
    loop {
        let mut progress = false;
        for (i, op) in task.operators.iter().enumerate() {
            if applied[i] || !relaxed_pre(op).iter().all(|&f| reached[f]) {
                continue;
            }
            applied[i] = true;
            for e in op.eff_start.iter().chain(&op.eff_end) {
                for &a in &e.adds {
                    progress |= !std::mem::replace(&mut reached[a], true);
                }
            }
        }
        if !progress {
            break;
        }
    }
    if goal.iter().all(|&f| reached[f]) {
        return Ok(());
    }
    // Name an action whose later conditions only an overlapping action can give.
    let culprit = task
        .operators
        .iter()
        .enumerate()
        .find(|(i, op)| {
            let mut start = Vec::new();
            op.pre_start.relaxed_facts(&mut start);
            !applied[*i] && start.iter().all(|&f| reached[f])
        })
        .map(|(_, op)| {
            let missing: Vec<&str> = relaxed_pre(op)
                .into_iter()
                .filter(|&f| !reached[f])
                .map(|f| task.facts[f].as_str())
                .collect();
            format!(
                ": `{}` needs {} during or at the end of its interval, which only an action running at the same time can give",
                op.display_name(),
                missing.join(", ")
            )
        })
        .unwrap_or_default();
    Err(format!(
        "not supported: required concurrency: the goal is reachable only by overlapping durative actions{culprit}"
    ))
}

/// Pattern 4 of the module docs: fluents changed at start and changed back at end.
fn numeric_envelope(task: &Task) -> Option<String> {
    let mut readers: Vec<Vec<usize>> = vec![Vec::new(); task.fluents.len()];
    for (i, op) in task.operators.iter().enumerate() {
        let mut read = Vec::new();
        op.pre_start.fluents_read(&mut read);
        op.over_all.fluents_read(&mut read);
        op.pre_end.fluents_read(&mut read);
        for f in read {
            readers[f].push(i);
        }
    }
    for (i, op) in task.operators.iter().enumerate() {
        if op.duration.is_none() {
            continue;
        }
        let at = |effects: &[Effect]| -> Vec<(FluentId, NumericOp, Expr)> {
            effects
                .iter()
                .flat_map(|e| e.numeric.iter())
                .map(|n| (n.fluent, n.op, n.expr.clone()))
                .collect()
        };
        let (start, end) = (at(&op.eff_start), at(&op.eff_end));
        for (f, op_s, e_s) in &start {
            let undone = end.iter().any(|(g, op_e, e_e)| {
                g == f
                    && match (op_s, op_e) {
                        (NumericOp::Increase, NumericOp::Decrease)
                        | (NumericOp::Decrease, NumericOp::Increase) => e_s == e_e,
                        (NumericOp::Assign, NumericOp::Assign) => true,
                        _ => false,
                    }
            });
            if undone && readers[*f].iter().any(|&r| r != i) {
                return Some(format!(
                    "not supported: required concurrency: `{}` changes {} at start and changes it back at end, and `{}` reads it, so it sees the change only while `{}` runs",
                    op.display_name(),
                    task.fluents[*f],
                    task.operators[readers[*f].iter().copied().find(|&r| r != i)?].display_name(),
                    op.display_name()
                ));
            }
        }
    }
    None
}

fn check_required_concurrency(task: &Task) -> Result<(), String> {
    if let Some(why) = numeric_envelope(task) {
        return Err(why);
    }
    let mut adders: Vec<Vec<usize>> = vec![Vec::new(); task.facts.len()];
    let mut deleters: Vec<Vec<usize>> = vec![Vec::new(); task.facts.len()];
    for (i, op) in task.operators.iter().enumerate() {
        for e in op.eff_start.iter().chain(&op.eff_end) {
            for &a in &e.adds {
                adders[a].push(i);
            }
            for &d in &e.dels {
                deleters[d].push(i);
            }
        }
    }
    let start_adds = |op: &Operator| -> Vec<FactId> {
        op.eff_start.iter().flat_map(|e| e.adds.clone()).collect()
    };
    let start_dels = |op: &Operator| -> Vec<FactId> {
        op.eff_start.iter().flat_map(|e| e.dels.clone()).collect()
    };
    for (i, op) in task.operators.iter().enumerate() {
        if op.duration.is_none() {
            continue;
        }
        let (sa, sd) = (start_adds(op), start_dels(op));
        let mut later = Vec::new();
        op.over_all.relaxed_facts(&mut later);
        op.pre_end.relaxed_facts(&mut later);
        for f in later {
            if sd.contains(&f) && !sa.contains(&f) && adders[f].iter().any(|&o| o != i) {
                return Err(format!(
                    "not supported: required concurrency: `{}` deletes {} at start but needs it later, so another action would have to restore it during its interval",
                    op.display_name(),
                    task.facts[f]
                ));
            }
        }
        let mut neg = Vec::new();
        negative_facts(&op.over_all, &mut neg);
        negative_facts(&op.pre_end, &mut neg);
        for f in neg {
            if sa.contains(&f) && deleters[f].iter().any(|&o| o != i) {
                return Err(format!(
                    "not supported: required concurrency: `{}` adds {} at start but needs it false later, so another action would have to delete it during its interval",
                    op.display_name(),
                    task.facts[f]
                ));
            }
        }
    }
    // Envelopes: facts that only ever hold inside their achiever's interval.
    for (f, achievers) in adders.iter().enumerate() {
        if task.init.has(f) || achievers.is_empty() {
            continue;
        }
        let envelope = achievers.iter().all(|&o| {
            let op = &task.operators[o];
            op.duration.is_some()
                && op.eff_start.iter().any(|e| e.adds.contains(&f))
                && op
                    .eff_end
                    .iter()
                    .any(|e| e.condition == Condition::True && e.dels.contains(&f))
                && !op.eff_end.iter().any(|e| e.adds.contains(&f))
        });
        if !envelope {
            continue;
        }
        for (i, op) in task.operators.iter().enumerate() {
            if achievers.contains(&i) {
                continue;
            }
            let mut needs = Vec::new();
            op.pre_start.relaxed_facts(&mut needs);
            op.over_all.relaxed_facts(&mut needs);
            op.pre_end.relaxed_facts(&mut needs);
            if needs.contains(&f) {
                return Err(format!(
                    "not supported: required concurrency: {} holds only while `{}` runs, and `{}` needs it",
                    task.facts[f],
                    task.operators[achievers[0]].display_name(),
                    op.display_name()
                ));
            }
        }
    }
    Ok(())
}

fn negative_facts(c: &Condition, out: &mut Vec<FactId>) {
    match c {
        Condition::NotFact(f) => out.push(*f),
        Condition::And(parts) => parts.iter().for_each(|p| negative_facts(p, out)),
        _ => {}
    }
}
