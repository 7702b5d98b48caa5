//! `tmpnav solve`: plan for a PDDL domain and problem with the task planner alone.
//!
//! The plan goes to stdout in the IPC temporal format, a summary to stderr (or everything
//! as JSON on stdout with `--json`). [`run_with_attachment`] is the entry point for callers
//! that bring a semantic attachment (the plugin host).

use crate::exit::Outcome;
use crate::output::{Verbosity, eprint_line};
use crate::values::{Heuristic, TaskSearch};
use indicatif::ProgressBar;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tmpnav_task::attachment::Attachment;
use tmpnav_task::plan_output::{format_number, format_plan};
use tmpnav_task::search::{self, Limits, Options, PlanHook, SearchResult};

/// Arguments of `tmpnav solve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The PDDL domain file.
    #[arg(long)]
    pub domain: PathBuf,
    /// The PDDL problem file.
    #[arg(long)]
    pub problem: PathBuf,
    /// Task search.
    #[arg(long, value_enum, default_value = "astar")]
    pub search: TaskSearch,
    /// Heuristic: admissible (lmcut, hmax, blind) or not (ff, ff-plus-one, with helpful
    /// actions; lama, for gbfs and lazy-gbfs only). Default: lmcut for astar and wastar,
    /// lama for gbfs and lazy-gbfs.
    #[arg(long, value_enum)]
    pub heuristic: Option<Heuristic>,
    /// Weight of weighted A* (`--search wastar`).
    #[arg(long, default_value_t = 2.0, value_parser = crate::values::weight)]
    pub weight: f64,
    /// Stop after expanding this many nodes.
    #[arg(long)]
    pub max_nodes: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long, value_name = "SECS", value_parser = crate::values::positive_seconds)]
    pub time_limit: Option<Duration>,
    /// Stop when the search space exceeds this many MiB (estimated).
    #[arg(long)]
    pub max_memory: Option<u64>,
    /// Keep searching after the first plan for cheaper ones, until the best is proven
    /// optimal (status `optimal`) or a limit or Ctrl-C stops the search with the best so
    /// far; each improvement is reported on stderr.
    #[arg(long)]
    pub anytime: bool,
    /// Call the plugin for every successor when it is generated, instead of when the
    /// search pops it (calls are deferred by default: a successor waits on the plugin's
    /// lower bound). For comparisons; the plan's cost is the same under A*.
    #[arg(long)]
    pub eager_calls: bool,
    /// With `--search gbfs` or `lazy-gbfs`: do not pop from the type-based exploration
    /// queue (by default every third pop draws a random node of a random (h, g) type,
    /// seeded, so the search stays deterministic). For comparisons.
    #[arg(long)]
    pub no_exploration: bool,
    /// Print the result as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Motion-cost plugin (name or path) to use as the semantic attachment.
    #[arg(long, value_name = "NAME|PATH")]
    pub plugin: Option<String>,
    /// A plugin parameter (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE", value_parser = tmpnav_host::parse_param)]
    pub params: Vec<(String, String)>,
    /// Scenario file whose text is handed to the plugin.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Longest one plugin call may take, in seconds; a slower call is reported as an
    /// error naming the plugin and the call (exit 1).
    #[arg(long, value_name = "SECS", value_parser = crate::values::positive_seconds)]
    pub plugin_timeout: Option<Duration>,
}

/// Parse and check a domain and a problem, printing diagnostics on failure.
pub fn load(
    domain: &Path,
    problem: &Path,
) -> Result<(tmpnav_pddl::Domain, tmpnav_pddl::Problem), String> {
    let read = |p: &Path| {
        std::fs::read_to_string(p).map_err(|e| format!("error: cannot read {}: {e}", p.display()))
    };
    let dfile = tmpnav_pddl::SourceFile::new(domain.display().to_string(), read(domain)?);
    let pfile = tmpnav_pddl::SourceFile::new(problem.display().to_string(), read(problem)?);
    let d = tmpnav_pddl::parse_domain_file(&dfile).map_err(|d| d.render())?;
    let diags = tmpnav_pddl::check_domain(&d);
    if diags.has_errors() {
        return Err(diags.render());
    }
    let p = tmpnav_pddl::parse_problem_file(&pfile).map_err(|d| d.render())?;
    let diags = tmpnav_pddl::check_problem(&d, &p);
    if diags.has_errors() {
        return Err(diags.render());
    }
    Ok((d, p))
}

/// Reports each new best plan of the task search on stderr, as it is found (above the
/// progress spinner `bar`, when one is drawn): with a limit or Ctrl-C after it, that plan
/// is what is printed.
pub fn plan_progress(bar: Option<ProgressBar>) -> PlanHook {
    PlanHook(Arc::new(move |plan, stats| {
        let cost = format_number(plan.metric);
        eprint_line(
            bar.as_ref(),
            &format!(
                "plan found: cost {cost}, {} actions ({} nodes expanded)",
                plan.steps.len(),
                stats.expanded
            ),
        );
        if let Some(bar) = &bar {
            bar.set_message(format!("task search: best plan so far costs {cost}"));
        }
    }))
}

/// Run `tmpnav solve`.
pub fn run(args: Args, verbosity: Verbosity) -> Outcome {
    let options = tmpnav_host::PluginOptions {
        call_timeout: args.plugin_timeout,
        ..Default::default()
    };
    match super::plugins::attachment_from_args(
        args.plugin.as_deref(),
        &args.params,
        args.scenario.as_deref(),
        &options,
    ) {
        Ok(attachment) => {
            run_with_attachment(&args, attachment.as_ref().map(|a| a as _), verbosity)
        }
        Err(outcome) => outcome,
    }
}

/// Run `tmpnav solve` with an optional semantic attachment.
pub fn run_with_attachment(
    args: &Args,
    attachment: Option<&dyn Attachment>,
    verbosity: Verbosity,
) -> Outcome {
    let (domain, problem) = match load(&args.domain, &args.problem) {
        Ok(x) => x,
        Err(message) => {
            eprint!("{message}");
            if !message.ends_with('\n') {
                eprintln!();
            }
            return Outcome::InvalidInput;
        }
    };
    let stop = super::ctrl_c_stop_flag();
    let bar = verbosity.spinner("task search");
    let options = Options {
        search: args.search.into(),
        heuristic: args
            .heuristic
            .unwrap_or(match args.search {
                TaskSearch::Astar | TaskSearch::Wastar => Heuristic::Lmcut,
                TaskSearch::Gbfs | TaskSearch::LazyGbfs => Heuristic::Lama,
            })
            .into(),
        weight: args.weight,
        limits: Limits {
            max_nodes: args.max_nodes,
            time_limit: args.time_limit,
            max_memory: args.max_memory.map(|m| m.saturating_mul(1 << 20)),
            stop: Some(stop),
            ..Limits::default()
        },
        anytime: args.anytime,
        lazy_calls: !args.eager_calls,
        exploration: (!args.no_exploration).then_some(0),
        on_plan: verbosity.informs().then(|| plan_progress(bar.clone())),
        ..Options::default()
    };
    let solved = tmpnav_task::solve(&domain, &problem, attachment, &options);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let (task, result) = match solved {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    report(&task, &result, args.json)
}

/// What a proven optimum of a task with durative actions ranges over.
const SEQUENTIAL_SCHEDULES: &str = "sequential schedules";

/// The plans an optimum proven on `task` is optimal among: every plan for a task without
/// durative actions, the sequential schedules otherwise (the search never overlaps them).
fn optimality_scope(task: &tmpnav_task::task::Task) -> &'static str {
    if task.operators.iter().any(|op| op.duration.is_some()) {
        SEQUENTIAL_SCHEDULES
    } else {
        "all plans"
    }
}

fn report(task: &tmpnav_task::task::Task, result: &SearchResult, json: bool) -> Outcome {
    // The search tries sequential schedules only: running out of them proves nothing
    // about plans whose durative actions overlap, unless the snap relaxation (which every
    // plan, concurrent or not, obeys) already ruled out the goal.
    if matches!(result.outcome, search::Outcome::Unsolvable)
        && task.has_durative_actions()
        && !task.goal.is_false()
    {
        eprintln!(
            "error: not supported: required concurrency: no sequential schedule reaches the goal, and tmpnav does not search schedules whose durative actions overlap, so one of those may (expanded {} nodes)",
            result.stats.expanded
        );
        return Outcome::InvalidInput;
    }
    let (status, plan, outcome) = match &result.outcome {
        search::Outcome::Solved { plan, optimal } => (
            if *optimal { "optimal" } else { "solved" },
            Some(plan),
            Outcome::Success,
        ),
        search::Outcome::Unsolvable => ("unsolvable", None, Outcome::Unsolvable),
        search::Outcome::LimitReached {
            best,
            limit: search::Limit::Interrupted,
        } => ("interrupted", best.as_ref(), Outcome::Interrupted),
        search::Outcome::LimitReached { best, .. } => {
            ("limit-reached", best.as_ref(), Outcome::LimitReached)
        }
    };
    let limit = match &result.outcome {
        search::Outcome::LimitReached { limit, .. } => Some(limit.to_string()),
        _ => None,
    };
    // The sequential plan lifted to a partial order and scheduled at earliest start
    // times (tasks without durative actions keep their plan): what is printed and written.
    let scheduled = match plan
        .map(|p| tmpnav_task::schedule::schedule(task, p))
        .transpose()
    {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: internal: the plan found does not replay: {e}");
            return Outcome::InvalidInput;
        }
    };
    let sequential = plan;
    let plan = scheduled.as_ref().map(|s| &s.plan);
    // The search runs durative actions one after another, so an optimum it proves is one
    // among sequential schedules: a concurrent plan may be cheaper (shorter, with a
    // `total-time` metric) and is never considered. Say so wherever that is what holds.
    let proven_optimal = matches!(
        result.outcome,
        search::Outcome::Solved { optimal: true, .. }
    );
    let optimal_among = proven_optimal.then(|| optimality_scope(task));
    let status_text = match optimal_among {
        Some(scope @ SEQUENTIAL_SCHEDULES) => format!("{status} among {scope}"),
        _ => status.to_owned(),
    };
    let s = &result.stats;
    if json {
        let steps: Vec<serde_json::Value> = plan
            .map(|p| {
                p.steps
                    .iter()
                    .map(|st| {
                        let op = &task.operators[st.op];
                        serde_json::json!({
                            "start": st.start,
                            "action": op.name,
                            "args": op.args,
                            "duration": op.duration.as_ref().map(|_| st.duration),
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        let value = serde_json::json!({
            "status": status,
            "optimal_among": optimal_among,
            "limit": limit,
            "metric": plan.map(|p| p.metric),
            "makespan": plan.map(|p| p.makespan),
            "sequential_metric": sequential.map(|p| p.metric),
            "sequential_makespan": sequential.map(|p| p.makespan),
            "bound": result.bound,
            "heuristic": result.heuristic,
            "initial_h": result.initial_h,
            "expanded": s.expanded,
            "generated": s.generated,
            "evaluated": s.evaluated,
            "eliminated_actions": s.eliminated_actions,
            "attachment_calls": s.attachment_calls,
            "attachment_deferred_calls": s.deferred_calls,
            "attachment_cache_hits": s.cache_hits,
            "attachment_alternatives": s.alternatives,
            "attachment_max_alternatives": s.max_alternatives,
            "attachment_median_alternatives": s.median_alternatives(),
            "pruned_infeasible": s.pruned_infeasible,
            "pruned_dominated": s.pruned_dominated,
            "dominates_calls": s.dominates_calls,
            "ruled_out_by_bounds": s.ruled_out_by_bounds,
            "memory_bytes": s.memory_bytes,
            "time_s": s.time.as_secs_f64(),
            "first_plan_time_s": s.first_plan_time.map(|t| t.as_secs_f64()),
            "kept_plan_time_s": s.kept_plan_time.map(|t| t.as_secs_f64()),
            "plan": steps,
        });
        println!("{value:#}");
    } else {
        if let Some(p) = plan {
            print!("{}", format_plan(task, p));
        }
        let mut line = format!("{status_text}:");
        match &limit {
            Some(_) if outcome == Outcome::Interrupted => line.push_str(" stopped by Ctrl-C;"),
            Some(l) => line.push_str(&format!(" {l} reached;")),
            None => {}
        }
        match plan {
            Some(p) => {
                line.push_str(&format!(
                    " cost {} makespan {:.3} actions {};",
                    format_number(p.metric),
                    p.makespan,
                    p.steps.len()
                ));
                if let Some(seq) = sequential.filter(|_| task.has_durative_actions()) {
                    line.push_str(&format!(
                        " sequential cost {} makespan {:.3};",
                        format_number(seq.metric),
                        seq.makespan
                    ));
                }
            }
            None if matches!(outcome, Outcome::LimitReached | Outcome::Interrupted) => {
                line.push_str(" no plan yet;")
            }
            None => line.push_str(" no plan exists;"),
        }
        if let Some(b) = result.bound {
            // A concurrent schedule of a `total-time` metric may beat a bound proven over
            // sequential schedules.
            let scope = if task.has_durative_actions() && task.metric_uses_time() {
                " among sequential schedules"
            } else {
                ""
            };
            line.push_str(&format!(" proven bound {}{scope};", format_number(b)));
        }
        line.push_str(&format!(
            " expanded {} generated {} heuristic {} time {:.3}s",
            s.expanded,
            s.generated,
            result.heuristic,
            s.time.as_secs_f64()
        ));
        if let (Some(first), Some(kept)) = (s.first_plan_time, s.kept_plan_time) {
            // The search went on after its first plan for a shorter schedule.
            line.push_str(&format!(
                " (first plan after {:.3}s, the plan kept after {:.3}s)",
                first.as_secs_f64(),
                kept.as_secs_f64()
            ));
        }
        if s.eliminated_actions > 0 {
            line.push_str(&format!(
                "; {} redundant actions eliminated",
                s.eliminated_actions
            ));
        }
        if s.attachment_calls + s.cache_hits > 0 {
            line.push_str(&format!(
                "; attachment calls {} (cache hits {}, feasible alternatives {}, median {} and at \
                 most {} per call, infeasible {}, dominated {}; dominates calls {}, ruled out by \
                 bounds {})",
                s.attachment_calls,
                s.cache_hits,
                s.alternatives,
                s.median_alternatives().unwrap_or(0),
                s.max_alternatives,
                s.pruned_infeasible,
                s.pruned_dominated,
                s.dominates_calls,
                s.ruled_out_by_bounds
            ));
        }
        eprintln!("{line}");
    }
    outcome
}
