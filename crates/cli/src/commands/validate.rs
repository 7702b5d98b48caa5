//! `tmpnav validate`: check a plan against a domain and problem and print its metric.
//!
//! The metric of a domain whose actions read fluents only a plugin writes (`external`,
//! `bound`) depends on the plugin's answers. With `--plugin` (and `--param`, `--scenario`,
//! as for `tmpnav solve`) every navigation action is re-evaluated along the plan, from the
//! plugin's initial state, and the metric is the plan's real cost. Without it the metric
//! is reported as not checked, naming those fluents.

use crate::commands::solve::load;
use crate::exit::Outcome;
use std::path::PathBuf;
use std::time::Duration;
use tmpnav_task::attachment::{Attachment, Call};
use tmpnav_task::plan_output::format_number;
use tmpnav_task::task::Task;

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
    let task = match tmpnav_task::ground::ground(&domain, &problem, attachment) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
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
    let lines: Vec<tmpnav_task::validate::PlanLine> = plan
        .steps
        .iter()
        .map(|s| tmpnav_task::validate::PlanLine {
            line: source.line_column(s.span.start).line,
            time: s.time,
            action: s.action.text.clone(),
            args: s.args.iter().map(|a| a.text.clone()).collect(),
            duration: s.duration,
        })
        .collect();
    let result = match attachment {
        Some(a) => re_evaluated(&task, a, &lines, &file),
        None => tmpnav_task::validate::validate(&task, &lines, &file),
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

fn print_valid(v: &tmpnav_task::validate::Validation, metric: &Metric, json: bool) {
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

/// Validates with the plugin's answers: from its initial state, each action that calls
/// the attachment is evaluated in the state the previous answers led to, and its values
/// feed the action's end effects.
fn re_evaluated(
    task: &Task,
    attachment: &dyn Attachment,
    lines: &[tmpnav_task::validate::PlanLine],
    file: &str,
) -> Result<tmpnav_task::validate::Validation, tmpnav_task::validate::PlanError> {
    let mut state = attachment
        .initial_state()
        .map_err(|e| tmpnav_task::validate::PlanError {
            location: file.to_owned(),
            message: e.to_string(),
        })?;
    tmpnav_task::validate::validate_with(task, lines, file, &mut |op, _| {
        let (Some(trigger), true) = (op.attachment_trigger, op.calls_attachment) else {
            return Ok(None);
        };
        let (args, trigger_args) = tmpnav_plan::call_arguments(task, op, trigger);
        let call = Call {
            action: &op.name,
            args: &args,
            trigger_args: &trigger_args,
            state: &state,
            is_heuristic: false,
        };
        let answer = attachment.evaluate(&call).map_err(|e| e.to_string())?;
        if !answer.feasible {
            return Err(format!(
                "the plugin `{}` answers this motion infeasible from the belief the plan \
                 reaches here",
                attachment.name()
            ));
        }
        state = answer.state;
        Ok(Some(answer.values))
    })
}
