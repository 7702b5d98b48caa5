//! `tmpnav validate`: check a plan against a domain and problem (on the lifted model, with
//! `tmpnav-validate`) and print its metric.
//!
//! The metric of a domain whose actions read fluents only a plugin writes (`external`,
//! `bound`) depends on the plugin's answers. With `--plugin` (and `--param`, `--scenario`,
//! as for `tmpnav solve`) every navigation action is re-evaluated along the plan, from the
//! plugin's initial state, and the metric is the plan's real cost. Without it the metric
//! is reported as not checked, naming those fluents.
//!
//! With a plugin, the planner's grounding is used only to build the plugin's calls (which
//! actions call it, and the trigger's arguments, exactly as the planner asked them) and to
//! step the plugin's state along the plan; the plugin's answers go to the lifted validator
//! as the indirect fluents' values of each step, and the validation itself stays lifted.

use crate::commands::solve::load;
use crate::exit::Outcome;
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Duration;
use tmpnav_task::attachment::{Alternative, Attachment, AttachmentState, Call};
use tmpnav_task::plan_output::format_number;
use tmpnav_task::task::{OpId, Task};
use tmpnav_validate::indirect::StepEnd;
use tmpnav_validate::{PlanError, Validation};

/// Arguments of `tmpnav validate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The PDDL domain file.
    #[arg(long)]
    pub domain: PathBuf,
    /// The PDDL problem file.
    #[arg(long)]
    pub problem: PathBuf,
    /// The plan file (IPC temporal or sequential format).
    #[arg(long)]
    pub plan: PathBuf,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Motion-cost plugin (name or path) that re-evaluates the navigation actions, so
    /// that the metric is checked.
    #[arg(long, value_name = "NAME|PATH")]
    pub plugin: Option<String>,
    /// A plugin parameter (repeatable), as the plan was made with.
    #[arg(long = "param", value_name = "KEY=VALUE", value_parser = tmpnav_host::parse_param)]
    pub params: Vec<(String, String)>,
    /// Scenario file whose text is handed to the plugin.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Longest one plugin call may take, in seconds.
    #[arg(long, value_name = "SECS", value_parser = crate::values::positive_seconds)]
    pub plugin_timeout: Option<Duration>,
}

/// What is known of the metric.
enum Metric {
    /// Computed with every value the actions read.
    Checked(f64),
    /// The actions read these fluents, which only a plugin writes and none was given;
    /// the value is what their `:init` values give.
    Unchecked { fluents: Vec<String>, assumed: f64 },
}

/// Run `tmpnav validate`: exit 0 for a valid plan, 1 for an invalid plan or input.
pub fn run(args: Args) -> Outcome {
    let (domain, problem) = match load(&args.domain, &args.problem) {
        Ok(x) => x,
        Err(message) => {
            eprint!("{message}");
            return Outcome::InvalidInput;
        }
    };
    let options = tmpnav_host::PluginOptions {
        call_timeout: args.plugin_timeout,
        ..Default::default()
    };
    let attachment = match super::plugins::attachment_from_args(
        args.plugin.as_deref(),
        &args.params,
        args.scenario.as_deref(),
        &options,
    ) {
        Ok(a) => a,
        Err(outcome) => return outcome,
    };
    let attachment: Option<&dyn Attachment> = attachment.as_ref().map(|a| a as _);
    // The planner's grounding, only to build the plugin's calls (see the module docs).
    let task = match attachment {
        Some(a) => match tmpnav_task::ground::ground(&domain, &problem, Some(a)) {
            Ok(t) => Some(t),
            Err(e) => {
                eprintln!("error: {e}");
                return Outcome::InvalidInput;
            }
        },
        None => None,
    };
    let file = args.plan.display().to_string();
    let text = match std::fs::read_to_string(&args.plan) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {file}: {e}");
            return Outcome::InvalidInput;
        }
    };
    // The plan is read by the PDDL crate's reader (diagnostics with line and column).
    let source = tmpnav_pddl::SourceFile::new(file.clone(), text);
    let plan = match tmpnav_pddl::parse_plan_file(&source) {
        Ok(p) => p,
        Err(diags) => {
            eprint!("{}", diags.render());
            return Outcome::InvalidInput;
        }
    };
    // The lifted model: only the plan's actions are instantiated, by a validator that
    // shares no code with the planner's grounding.
    let result = match (attachment, &task) {
        (Some(a), Some(task)) => re_evaluated(&domain, &problem, &plan, &file, &source, task, a),
        _ => tmpnav_validate::validate_with_source(&domain, &problem, &plan, &file, Some(&source)),
    };
    match result {
        Ok(v) => {
            let metric = match attachment {
                Some(_) => Metric::Checked(v.metric),
                None => {
                    let fluents = tmpnav_task::binding::indirect_candidates(&domain);
                    if fluents.is_empty() {
                        Metric::Checked(v.metric)
                    } else {
                        Metric::Unchecked {
                            fluents,
                            assumed: v.metric,
                        }
                    }
                }
            };
            print_valid(&v, &metric, args.json);
            Outcome::Success
        }
        Err(e) => {
            if args.json {
                println!(
                    "{:#}",
                    serde_json::json!({"valid": false, "error": e.to_string()})
                );
            } else {
                eprintln!("plan invalid: {e}");
            }
            Outcome::InvalidInput
        }
    }
}

fn print_valid(v: &Validation, metric: &Metric, json: bool) {
    match metric {
        Metric::Checked(value) if json => println!(
            "{:#}",
            serde_json::json!({"valid": true, "metric": value, "metric_checked": true, "makespan": v.makespan, "actions": v.actions})
        ),
        Metric::Checked(value) => println!(
            "plan valid: metric {} makespan {:.3} actions {}",
            format_number(*value),
            v.makespan,
            v.actions
        ),
        Metric::Unchecked { fluents, assumed } if json => println!(
            "{:#}",
            serde_json::json!({"valid": true, "metric": null, "metric_checked": false, "unchecked_fluents": fluents, "metric_with_init_values": assumed, "makespan": v.makespan, "actions": v.actions})
        ),
        Metric::Unchecked { fluents, assumed } => {
            let names: Vec<String> = fluents.iter().map(|f| format!("`{f}`")).collect();
            println!(
                "plan valid: metric not checked makespan {:.3} actions {}",
                v.makespan, v.actions
            );
            eprintln!(
                "note: the actions read {}, which no action writes: a plugin does. Without \
                 --plugin their :init values give a metric of {}, which is not the plan's \
                 cost; give --plugin (and --scenario, --param as planned) to re-evaluate them",
                names.join(", "),
                format_number(*assumed)
            );
        }
    }
}

/// Validates on the lifted model with the plugin's answers as the indirect fluents' values:
/// from the plugin's initial state, each step whose ground operator calls the attachment
/// is evaluated (at its end happening, in time order) in the state the previous answers
/// led to, and its values feed that step's end.
///
/// A plugin may answer a call with several feasible alternatives (ABI 1.1), and a plan
/// file does not say which one the plan took. The validator then takes, over the plan's
/// sequence of calls, the chain of alternatives of least total weighted cost (each call's
/// weights those of its action's cost; a shortest path over the attachment states the
/// alternatives reach, states with equal `state_key` merged): for the plan's own actions
/// that is the chain the planner costed, since a cheaper one would have been a cheaper
/// plan. When the action's cost is not linear in the indirect fluents, or more than
/// [`MAX_CHAIN_STATES`] states are reached at one call, that is refused as not supported.
fn re_evaluated(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    plan: &tmpnav_pddl::Plan,
    file: &str,
    source: &tmpnav_pddl::SourceFile,
    task: &Task,
    attachment: &dyn Attachment,
) -> Result<Validation, PlanError> {
    let whole = |message: String| PlanError {
        location: file.to_owned(),
        message,
    };
    let initial: AttachmentState = attachment
        .initial_state()
        .map_err(|e| whole(e.to_string()))?;
    // Duration variants of one binding share name and arguments, hence the same call.
    let mut operators: HashMap<(&str, &[String]), OpId> = HashMap::new();
    for (id, op) in task.operators.iter().enumerate() {
        operators
            .entry((op.name.as_str(), op.args.as_slice()))
            .or_insert(id);
    }
    // First pass: the first feasible alternative of every call, recording the calls.
    let mut calls: Vec<OpId> = Vec::new();
    let mut several = false;
    let mut state = initial.clone();
    let (first, missing) = pass(
        domain,
        problem,
        plan,
        file,
        source,
        task,
        &operators,
        attachment.indirect_fluents(),
        &mut |op| {
            let feasible = match feasible_alternatives(task, attachment, op, &state) {
                Ok(f) => f,
                // Once alternatives were seen, an infeasible call from the first ones' state
                // need not be infeasible from another: record it and let the cheapest
                // chain decide (the values of this pass are not used then).
                Err(_) if several => {
                    calls.push(op);
                    return Ok(vec![0.0; attachment.indirect_fluents().len()]);
                }
                Err(e) => return Err(e),
            };
            several |= feasible
                .iter()
                .any(|a| a.values != feasible[0].values || a.state != feasible[0].state);
            calls.push(op);
            let (values, next) = feasible
                .into_iter()
                .next()
                .map(|a| (a.values, a.state))
                .ok_or_else(|| infeasible(attachment))?;
            state = next;
            Ok(values)
        },
    );
    let result = if several {
        match first {
            Ok(_) => {
                // The cheapest chain, then the validation again with its values.
                let chain = cheapest_chain(task, attachment, &calls, initial).map_err(whole)?;
                let mut next = chain.into_iter();
                pass(
                    domain,
                    problem,
                    plan,
                    file,
                    source,
                    task,
                    &operators,
                    attachment.indirect_fluents(),
                    &mut |_| {
                        next.next()
                            .ok_or_else(|| "the plan's calls changed".to_owned())
                    },
                )
                .0
            }
            Err(e) => Err(PlanError {
                message: format!(
                    "{} (with the first feasible alternative at every step: the plugin `{}` \
                     answers some steps with several, and the plan does not say which it took)",
                    e.message,
                    attachment.name()
                ),
                ..e
            }),
        }
    } else {
        first
    };
    let result = result?;
    if let Some(&k) = missing.first() {
        let step = &plan.steps[k];
        let lc = source.line_column(step.span.start);
        return Err(PlanError {
            location: format!("{file}:{}:{}", lc.line, lc.column),
            message: format!(
                "not supported: the lifted validator accepts this step, but the planner's \
                 grounding has no operator `({})` to build the plugin's call from, so its \
                 indirect fluents were not re-evaluated",
                std::iter::once(step.action.text.as_str())
                    .chain(step.args.iter().map(|a| a.text.as_str()))
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
        });
    }
    Ok(result)
}

/// Most attachment states the validator follows at one call when choosing among
/// alternatives (see [`re_evaluated`]).
pub const MAX_CHAIN_STATES: usize = 4096;

/// The message for a call with no feasible alternative.
fn infeasible(attachment: &dyn Attachment) -> String {
    format!(
        "the plugin `{}` answers this motion infeasible from the belief the plan reaches here",
        attachment.name()
    )
}

/// The feasible alternatives of `op` from `state`, each checked to have one value per
/// indirect fluent; an error when there is none.
fn feasible_alternatives(
    task: &Task,
    attachment: &dyn Attachment,
    op: OpId,
    state: &AttachmentState,
) -> Result<Vec<Alternative>, String> {
    let op = &task.operators[op];
    let (args, trigger_args) = task.call_arguments(op);
    let call = Call {
        action: &op.name,
        args: &args,
        trigger_args: &trigger_args,
        state,
        is_heuristic: false,
    };
    let weights = tmpnav_task::costs::indirect_weights(task, op);
    let all = tmpnav_task::outcomes::gather(attachment, &call, &weights, false)
        .map_err(|e| e.to_string())?;
    let names = attachment.indirect_fluents();
    let feasible: Vec<Alternative> = all.into_iter().filter(|a| a.feasible).collect();
    if let Some(bad) = feasible.iter().find(|a| a.values.len() != names.len()) {
        return Err(format!(
            "the plugin `{}` answers {} values for its {} indirect fluents",
            attachment.name(),
            bad.values.len(),
            names.len()
        ));
    }
    if feasible.is_empty() {
        return Err(infeasible(attachment));
    }
    Ok(feasible)
}

/// One validation pass, `values_of(op)` answering each call in time order; returns the
/// result and the steps the grounding has no operator for.
#[allow(clippy::too_many_arguments)]
fn pass(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    plan: &tmpnav_pddl::Plan,
    file: &str,
    source: &tmpnav_pddl::SourceFile,
    task: &Task,
    operators: &HashMap<(&str, &[String]), OpId>,
    names: &[String],
    values_of: &mut dyn FnMut(OpId) -> Result<Vec<f64>, String>,
) -> (Result<Validation, PlanError>, Vec<usize>) {
    // Steps the grounding has no operator for: the plan must then be invalid (the
    // validator says why), or the grounding pruned a reachable operator.
    let mut missing: Vec<usize> = Vec::new();
    let result = tmpnav_validate::validate_with_indirect(
        domain,
        problem,
        plan,
        file,
        Some(source),
        &mut |step: &StepEnd<'_>| {
            let Some(&id) = operators.get(&(step.action, step.args)) else {
                missing.push(step.step);
                return Ok(Vec::new());
            };
            if !task.operators[id].calls_attachment {
                return Ok(Vec::new());
            }
            let values = values_of(id)?;
            Ok(names.iter().cloned().zip(values).collect())
        },
    );
    (result, missing)
}

/// The values, call by call, of the chain of alternatives of least total weighted cost
/// along `calls` from `initial` (see [`re_evaluated`]).
fn cheapest_chain(
    task: &Task,
    attachment: &dyn Attachment,
    calls: &[OpId],
    initial: AttachmentState,
) -> Result<Vec<Vec<f64>>, String> {
    struct Reached {
        state: AttachmentState,
        cost: f64,
        parent: usize,
        values: Vec<f64>,
    }
    let mut layers: Vec<Vec<Reached>> = vec![vec![Reached {
        state: initial,
        cost: 0.0,
        parent: 0,
        values: Vec::new(),
    }]];
    for (i, &op) in calls.iter().enumerate() {
        let weights = tmpnav_task::costs::indirect_weights(task, &task.operators[op]);
        let mut next: Vec<Reached> = Vec::new();
        let mut by_key: HashMap<Vec<u8>, usize> = HashMap::new();
        for (j, from) in layers[i].iter().enumerate() {
            let feasible = match feasible_alternatives(task, attachment, op, &from.state) {
                Ok(f) => f,
                // Infeasible from this state: this chain ends here.
                Err(_) => continue,
            };
            if weights.is_empty() && feasible.len() > 1 {
                return Err(format!(
                    "not supported: the plugin `{}` answers {} with several alternatives and \
                     its cost is not a non-negative linear combination of the indirect \
                     fluents, so the validator cannot tell which the plan took",
                    attachment.name(),
                    task.operators[op].display_name()
                ));
            }
            for alternative in feasible {
                let cost = from.cost
                    + weights
                        .iter()
                        .zip(&alternative.values)
                        .map(|(w, v)| w * v)
                        .sum::<f64>();
                let key = attachment
                    .state_key(&alternative.state)
                    .map_err(|e| e.to_string())?;
                let reached = Reached {
                    state: alternative.state,
                    cost,
                    parent: j,
                    values: alternative.values,
                };
                match by_key.get(&key) {
                    Some(&k) if next[k].cost <= cost => {}
                    Some(&k) => next[k] = reached,
                    None => {
                        by_key.insert(key, next.len());
                        next.push(reached);
                    }
                }
            }
        }
        if next.is_empty() {
            return Err(format!(
                "{} (call {} of the plan, {}, from every state its alternatives reach)",
                infeasible(attachment),
                i + 1,
                task.operators[op].display_name()
            ));
        }
        if next.len() > MAX_CHAIN_STATES {
            return Err(format!(
                "not supported: the plugin's alternatives reach more than {MAX_CHAIN_STATES} \
                 states at call {} of the plan",
                i + 1
            ));
        }
        layers.push(next);
    }
    let last = layers.last().map_or(&[][..], Vec::as_slice);
    let Some(mut at) = (0..last.len()).min_by(|&a, &b| last[a].cost.total_cmp(&last[b].cost))
    else {
        return Ok(Vec::new());
    };
    let mut chain = Vec::with_capacity(calls.len());
    for layer in layers[1..].iter().rev() {
        chain.push(layer[at].values.clone());
        at = layer[at].parent;
    }
    chain.reverse();
    Ok(chain)
}
