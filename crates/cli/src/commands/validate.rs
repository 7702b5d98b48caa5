//! `tmpnav validate`: check a plan against a domain and problem (on the lifted model, with
//! `tmpnav-validate`) and print its metric.

use crate::commands::solve::load;
use crate::exit::Outcome;
use std::path::PathBuf;
use tmpnav_task::plan_output::format_number;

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
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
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
    let result =
        tmpnav_validate::validate_with_source(&domain, &problem, &plan, &file, Some(&source));
    match result {
        Ok(v) => {
            if args.json {
                println!(
                    "{:#}",
                    serde_json::json!({"valid": true, "metric": v.metric, "makespan": v.makespan, "actions": v.actions})
                );
            } else {
                println!(
                    "plan valid: metric {} makespan {:.3} actions {}",
                    format_number(v.metric),
                    v.makespan,
                    v.actions
                );
            }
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
