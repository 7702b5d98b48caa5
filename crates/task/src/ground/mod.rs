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

//!
//! The grounder is split as Fast Downward's translator is: the roles of predicates and
//! functions from the lifted model ([`roles`], normalize), the relaxed reachability
//! fixpoint that instantiates actions ([`instantiate`]), the lowering of conditions,
//! expressions and effects to the task's form ([`lower`], build_model), folding and
//! simplification ([`simplify`]), and the required-concurrency checks ([`concurrency`]).

mod concurrency;
mod instantiate;
mod lower;
mod roles;
mod simplify;

pub use simplify::{negate, simplify};

use crate::attachment::Attachment;
use crate::task::{
    Cmp, Condition, DroppedUpdate, Effect, Expr, FactId, Fluent, FluentId, LinearVar, Metric,
    NumericEffect, NumericOp, Operator, Sense, State, Task, TriggerId,
};
use concurrency::{check_required_concurrency, check_sequential_reachability};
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
    // Per operator being grounded: the trigger it raised.
    current_trigger: Option<TriggerId>,
    /// The ground trigger fluents ([`Task::triggers`]): they name attachment calls and
    /// never enter the state.
    triggers: Vec<Fluent>,
    trigger_ids: HashMap<(String, Vec<String>), TriggerId>,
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

impl<'a> Grounder<'a> {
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

    /// The id of the ground trigger fluent `function(args)` in [`Task::triggers`].
    fn trigger_id(&mut self, function: &str, args: Vec<String>) -> TriggerId {
        let key = (function.to_owned(), args);
        if let Some(&id) = self.trigger_ids.get(&key) {
            return id;
        }
        let id = self.triggers.len();
        self.triggers.push(Fluent {
            function: key.0.clone(),
            args: key.1.clone(),
            indirect: false,
        });
        self.trigger_ids.insert(key, id);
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

        let (reached, operators) = self.instantiate()?;
        let (map, names, kept, goal) = self.fold_unreached(&reached, operators, goal);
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
            triggers: self.triggers.clone(),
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
}
