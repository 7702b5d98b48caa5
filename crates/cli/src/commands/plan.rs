//! `tmpnav plan`: task-motion planning with a motion-cost plugin.
//!
//! stdout: the plan in IPC format. stderr: the total cost; per navigation action its motion
//! cost, goal-covariance trace and chosen instantiation; plugin calls and cache hits; and
//! where the time went (plugin create = roadmap build, task search, motion search).
//! `--out` writes plan.json (docs/plan-json.md), `--svg` the picture of the routes,
//! `--timings-json` the wall-clock timings (kept out of plan.json so that plan.json repeats
//! byte for byte).

use crate::exit::Outcome;
use std::path::PathBuf;
use tmpnav_plan::{PlanError, Session, Status, draw_plan, load_problem, plan_json};
use tmpnav_task::heuristic::HeuristicKind;
use tmpnav_task::plan_output::format_number;
use tmpnav_task::search::{Options, SearchKind};

/// Arguments of `tmpnav plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The PDDL domain file.
    #[arg(long)]
    pub domain: PathBuf,
    /// The PDDL problem file.
    #[arg(long)]
    pub problem: PathBuf,
    /// The scenario JSON.
    #[arg(long)]
    pub scenario: PathBuf,
    /// The motion-cost plugin: a name (`config4`, looked up as `libconfig4.so`) or a path.
    #[arg(long)]
    pub plugin: String,
    /// A plugin parameter `key=value` (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Roadmap density, samples per m² of free space (the plugin's `density`).
    #[arg(long)]
    pub density: Option<f64>,
    /// Bound η on the goal-covariance trace (the plugin's `eta`).
    #[arg(long)]
    pub eta: Option<f64>,
    /// Motion search: `bfs` (the paper's) or `exact` (the plugin's `search`).
    #[arg(long, value_parser = ["bfs", "exact"])]
    pub search: Option<String>,
    /// Roadmap and observation seed (the plugin's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Task search: astar (optimal), wastar, gbfs.
    #[arg(long, default_value = "astar")]
    pub task_search: SearchKind,
    /// Task heuristic: lmcut, hmax, blind (admissible) or ff.
    #[arg(long, default_value = "lmcut")]
    pub heuristic: HeuristicKind,
    /// Keep the task search going after the first plan for cheaper ones (with
    /// `--task-search wastar` or `gbfs`), until the best is proven optimal or the time
    /// limit or Ctrl-C stops it; each improvement is reported on stderr.
    #[arg(long)]
    pub anytime: bool,
    /// Stop the task search after this many seconds.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Longest one plugin call may take, in seconds; a slower call is reported as an
    /// error naming the plugin and the call (exit 1).
    #[arg(long, value_name = "SECS")]
    pub plugin_timeout: Option<f64>,
    /// Threads for the plugin calls of one task-search expansion (thread-safe plugins
    /// only; default: one per core). The plan and plan.json do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Write plan.json here (deterministic: the same inputs and seed give the same bytes).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the wall-clock timings of the run (the `time:` line on stderr) as JSON here.
    #[arg(long, value_name = "FILE")]
    pub timings_json: Option<PathBuf>,
    /// Write an SVG of the routes with 2σ ellipses here.
    #[arg(long)]
    pub svg: Option<PathBuf>,
}

fn plugin_params(args: &Args) -> Result<Vec<(String, String)>, String> {
    let mut params = Vec::new();
    for p in &args.params {
        let Some((k, v)) = p.split_once('=') else {
            return Err(format!("--param `{p}`: expected KEY=VALUE"));
        };
        params.push((k.trim().to_owned(), v.trim().to_owned()));
    }
    let mut flag = |key: &str, value: Option<String>| -> Result<(), String> {
        if let Some(v) = value {
            if params.iter().any(|(k, _)| k == key) {
                return Err(format!("`{key}` given both as --{key} and as --param"));
            }
            params.push((key.to_owned(), v));
        }
        Ok(())
    };
    flag("density", args.density.map(|d| d.to_string()))?;
    flag("eta", args.eta.map(|e| e.to_string()))?;
    flag("search", args.search.clone())?;
    flag("seed", args.seed.map(|s| s.to_string()))?;
    Ok(params)
}

/// Run `tmpnav plan`.
pub fn run(args: Args) -> Outcome {
    let params = match plugin_params(&args) {
        Ok(p) => p,
        Err(message) => {
            eprintln!("error: {message}");
            return Outcome::Usage;
        }
    };
    let time_limit = match args.time_limit {
        Some(t) if !(t.is_finite() && t > 0.0) => {
            eprintln!("error: --time-limit must be a positive number of seconds (got {t})");
            return Outcome::Usage;
        }
        t => t.map(std::time::Duration::from_secs_f64),
    };
    let Some(plugin_options) = super::solve::plugin_options(args.plugin_timeout) else {
        return Outcome::Usage;
    };
    match plan(&args, &params, time_limit, &plugin_options) {
        Ok(Status::LimitReached) => Outcome::LimitReached,
        Ok(Status::Interrupted) => Outcome::Interrupted,
        Ok(Status::Optimal | Status::Solved) => Outcome::Success,
        Err(e) => {
            eprintln!("error: {e}");
            match e.exit_code() {
                3 => Outcome::Unsolvable,
                4 => Outcome::LimitReached,
                130 => Outcome::Interrupted,
                _ => Outcome::InvalidInput,
            }
        }
    }
}

fn plan(
    args: &Args,
    params: &[(String, String)],
    time_limit: Option<std::time::Duration>,
    plugin_options: &tmpnav_host::PluginOptions,
) -> Result<Status, PlanError> {
    let (domain, problem) = load_problem(&args.domain, &args.problem)?;
    let session = Session::start_with(&args.plugin, &args.scenario, params, true, plugin_options)?;
    let mut options = Options {
        search: args.task_search,
        heuristic: args.heuristic,
        anytime: args.anytime,
        on_plan: Some(super::solve::plan_progress()),
        ..Options::default()
    };
    if let Some(threads) = args.threads {
        options.threads = usize::from(threads);
    }
    options.limits.time_limit = time_limit;
    options.limits.stop = Some(super::ctrl_c_stop_flag());
    let run = session.plan(&domain, &problem, &options)?;
    print!("{}", run.ipc());

    eprintln!(
        "{}: total cost {} ({}), {} actions, makespan {:.3}",
        session.info.name,
        format_number(run.plan.metric),
        run.status.as_str(),
        run.plan.steps.len(),
        run.plan.makespan
    );
    for (text, nav) in run.navigation() {
        eprintln!(
            "  {text}: motion cost {} goal trace {} instantiation {} ({} nodes, {:.2} m)",
            nav.external.map_or("-".to_owned(), format_number),
            nav.goal_trace()
                .or(nav.bound)
                .map_or("-".to_owned(), |t| format!("{t:.4}")),
            nav.instantiation.as_deref().unwrap_or("-"),
            nav.waypoints.len(),
            nav.path_length
        );
    }
    let s = &run.result.stats;
    let roadmap = tmpnav_prm_summary(&session);
    eprintln!(
        "plugin calls {} (cache hits {}), expanded {} generated {}, pruned infeasible {} dominated {}",
        run.calls, s.cache_hits, s.expanded, s.generated, s.pruned_infeasible, s.pruned_dominated
    );
    eprintln!(
        "time: plugin create{roadmap} {:.3} s, task search {:.3} s, motion search {:.3} s, total {:.3} s",
        run.timings.create.as_secs_f64(),
        run.timings.task_search.as_secs_f64(),
        run.timings.motion_search.as_secs_f64(),
        (run.timings.create + run.timings.total).as_secs_f64()
    );

    if let Some(out) = &args.out {
        let value = plan_json(&session, &run, &args.domain, &args.problem, &options);
        let text = serde_json::to_string_pretty(&value)
            .map_err(|e| PlanError::Input(format!("plan.json: {e}")))?;
        write(out, text.as_bytes())?;
        eprintln!("wrote {}", out.display());
    }
    if let Some(path) = &args.timings_json {
        write(path, timings_json(&run.timings).as_bytes())?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(svg) = &args.svg {
        let title = format!(
            "{} — {} with {}",
            session.scenario.name,
            args.problem.display(),
            session.info.name
        );
        let picture = draw_plan(&session.scenario, &run, &title);
        write(svg, picture.to_svg().as_bytes())?;
        eprintln!("wrote {}", svg.display());
    }
    if run.status.stopped_early() {
        eprintln!(
            "the search stopped early ({}): the plan above is the best found so far",
            run.status.as_str()
        );
    }
    Ok(run.status)
}

/// The `time:` line of stderr as JSON: seconds, `total` including `plugin_create`.
fn timings_json(t: &tmpnav_plan::Timings) -> String {
    let value = serde_json::json!({
        "plugin_create": t.create.as_secs_f64(),
        "task_search": t.task_search.as_secs_f64(),
        "motion_search": t.motion_search.as_secs_f64(),
        "total": (t.create + t.total).as_secs_f64(),
    });
    format!("{value:#}\n")
}

/// " (roadmap build)" for the roadmap plugins, whose `create` builds the roadmap.
fn tmpnav_prm_summary(session: &Session) -> &'static str {
    if ["config1", "config3", "config4"].contains(&session.info.name.as_str()) {
        " (roadmap build)"
    } else {
        ""
    }
}

fn write(path: &std::path::Path, bytes: &[u8]) -> Result<(), PlanError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| PlanError::Input(format!("cannot create {}: {e}", dir.display())))?;
    }
    std::fs::write(path, bytes)
        .map_err(|e| PlanError::Input(format!("cannot write {}: {e}", path.display())))
}
