//! `tmpnav plan`: task-motion planning with a motion-cost plugin.
//!
//! stdout: the plan in IPC format (with `--json`, the plan.json document instead).
//! stderr: the total cost; per navigation action its motion cost, goal-covariance trace
//! and chosen instantiation; plugin calls and cache hits; and where the time went (plugin
//! create = roadmap build, task search, motion search). `--out` writes plan.json
//! (docs/plan-json.md), `--nav2`/`--csv` the robot-facing files (docs/nav2-export.md),
//! `--svg` the picture of the routes, `--timings-json` the wall-clock timings (kept out of
//! plan.json so that plan.json repeats byte for byte).

use crate::exit::Outcome;
use crate::output::{Verbosity, eprint_line};
use crate::values::{Heuristic, MotionSearch, TaskSearch};
use std::path::PathBuf;
use std::time::Duration;
use tmpnav_plan::{PlanError, Session, Status, draw_plan, load_problem, plan_json};
use tmpnav_task::plan_output::format_number;
use tmpnav_task::search::Options;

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
    #[arg(long, value_name = "NAME|PATH")]
    pub plugin: String,
    /// A plugin parameter `key=value` (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE", value_parser = tmpnav_host::parse_param)]
    pub params: Vec<(String, String)>,
    /// Roadmap density, samples per m² of free space (the plugin's `density`).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::positive)]
    pub density: Option<f64>,
    /// Bound η on the goal-covariance trace (the plugin's `eta`).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::positive)]
    pub eta: Option<f64>,
    /// Motion search of the belief plugins (their `search` parameter; default bfs).
    #[arg(long, value_enum)]
    pub motion_search: Option<MotionSearch>,
    /// Roadmap and observation seed (the plugin's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Task search (as in `tmpnav solve`).
    #[arg(long, value_enum, default_value = "astar")]
    pub search: TaskSearch,
    /// Task heuristic: admissible (lmcut, hmax, blind) or not (ff, ff-plus-one; lama with
    /// gbfs or lazy-gbfs).
    #[arg(long, value_enum, default_value = "lmcut")]
    pub heuristic: Heuristic,
    /// Weight of weighted A* (`--search wastar`).
    #[arg(long, default_value_t = 2.0, value_parser = crate::values::weight)]
    pub weight: f64,
    /// Keep the task search going after the first plan for cheaper ones (with
    /// `--search wastar` or `gbfs`), until the best is proven optimal or the time
    /// limit or Ctrl-C stops it; each improvement is reported on stderr.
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
    /// Ask a stepwise walk's steps once per target (ABI 1.2 `evaluate_steps` per member
    /// of the walk's family) instead of in one ABI 1.4 `evaluate_step_family` call per
    /// expansion. For comparisons: the same nodes, plan and plan.json but for the call
    /// counters.
    #[arg(long)]
    pub no_family_steps: bool,
    /// Stop the task search after this many seconds.
    #[arg(long, value_name = "SECS", value_parser = crate::values::positive_seconds)]
    pub time_limit: Option<Duration>,
    /// Longest one plugin call may take, in seconds; a slower call is reported as an
    /// error naming the plugin and the call (exit 1).
    #[arg(long, value_name = "SECS", value_parser = crate::values::positive_seconds)]
    pub plugin_timeout: Option<Duration>,
    /// Threads for the plugin calls of one task-search expansion (thread-safe plugins
    /// only; default: one per core). The plan and plan.json do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
    /// Print plan.json on stdout instead of the IPC plan.
    #[arg(long)]
    pub json: bool,
    /// Write plan.json here (deterministic: the same inputs and seed give the same bytes).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the navigation actions as Nav2 NavigateThroughPoses goals (YAML) here.
    #[arg(long, value_name = "FILE")]
    pub nav2: Option<PathBuf>,
    /// Write every waypoint (action, x, y, θ, covariance) as CSV here.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the wall-clock timings of the run (the `time:` line on stderr) as JSON here.
    #[arg(long, value_name = "FILE")]
    pub timings_json: Option<PathBuf>,
    /// Write an SVG of the routes with 2σ ellipses here.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

/// `--param` pairs, then the dedicated flags as the plugin parameters they stand for.
fn plugin_params(args: &Args) -> Result<Vec<(String, String)>, String> {
    tmpnav_host::reserved::check_user_params(&args.params)?;
    let mut params = args.params.clone();
    let mut flag = |key: &str, flag: &str, value: Option<String>| -> Result<(), String> {
        if let Some(v) = value {
            if params.iter().any(|(k, _)| k == key) {
                return Err(format!("`{key}` given both as --{flag} and as --param"));
            }
            params.push((key.to_owned(), v));
        }
        Ok(())
    };
    flag("density", "density", args.density.map(|d| d.to_string()))?;
    flag("eta", "eta", args.eta.map(|e| e.to_string()))?;
    flag(
        "search",
        "motion-search",
        args.motion_search.map(|s| s.as_param().to_owned()),
    )?;
    flag("seed", "seed", args.seed.map(|s| s.to_string()))?;
    Ok(params)
}

/// Run `tmpnav plan`.
pub fn run(args: Args, verbosity: Verbosity) -> Outcome {
    let params = match plugin_params(&args) {
        Ok(p) => p,
        Err(message) => {
            eprintln!("error: {message}");
            return Outcome::Usage;
        }
    };
    let plugin_options = tmpnav_host::PluginOptions {
        call_timeout: args.plugin_timeout,
        threads: args.threads.map(usize::from),
    };
    match plan(&args, &params, &plugin_options, verbosity) {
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
    plugin_options: &tmpnav_host::PluginOptions,
    verbosity: Verbosity,
) -> Result<Status, PlanError> {
    let (domain, problem) = load_problem(&args.domain, &args.problem)?;
    let bar = verbosity.spinner(format!(
        "starting {} (our plugins build the roadmap)",
        args.plugin
    ));
    let session = Session::start_with(
        &args.plugin,
        &args.scenario,
        params,
        verbosity.plugin_log(),
        plugin_options,
    );
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let session = session?;
    let bar = verbosity.spinner("task search");
    let mut options = Options {
        search: args.search.into(),
        heuristic: args.heuristic.into(),
        weight: args.weight,
        anytime: args.anytime,
        lazy_calls: !args.eager_calls,
        exploration: (!args.no_exploration).then_some(0),
        family_steps: !args.no_family_steps,
        on_plan: verbosity
            .informs()
            .then(|| super::solve::plan_progress(bar.clone())),
        ..Options::default()
    };
    if let Some(threads) = args.threads {
        options.threads = usize::from(threads);
    }
    options.limits.time_limit = args.time_limit;
    options.limits.stop = Some(super::ctrl_c_stop_flag());
    let run = session.plan(&domain, &problem, &options);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let run = run?;
    let value = plan_json(&session, &run, &args.domain, &args.problem, &options);
    if args.json {
        println!("{value:#}");
    } else {
        print!("{}", run.ipc());
    }
    if verbosity.informs() {
        report(&session, &run);
    }
    write_outputs(args, &session, &run, &value, verbosity)?;
    if run.status.stopped_early() {
        eprint_line(
            None,
            &format!(
                "the search stopped early ({}): the plan above is the best found so far",
                run.status.as_str()
            ),
        );
    }
    Ok(run.status)
}

/// The report on stderr: cost, every navigation action, counters, times.
fn report(session: &Session, run: &tmpnav_plan::PlanRun) {
    eprintln!(
        "{}: total cost {} ({}), {} actions, makespan {:.3}",
        session.info.name,
        format_number(run.plan.metric),
        run.status.as_str(),
        run.plan.steps.len(),
        run.plan.makespan
    );
    if let Some(among) = &run.optimal_among {
        eprintln!("optimal among {among}");
    }
    if let Some(why) = &run.not_proven {
        eprintln!("A* finished, but optimality is not proven: {why}");
    }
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
    eprintln!(
        "plugin calls {} (cache hits {}, feasible alternatives {}, median {} and at most {} per call), expanded {} generated {}, pruned infeasible {} dominated {}",
        run.calls,
        s.cache_hits,
        s.alternatives,
        s.median_alternatives().unwrap_or(0),
        s.max_alternatives,
        s.expanded,
        s.generated,
        s.pruned_infeasible,
        s.pruned_dominated
    );
    eprintln!(
        "dominance: {} dominates calls, {} candidates ruled out by dominance bounds",
        s.dominates_calls, s.ruled_out_by_bounds
    );
    if s.step_calls > 0 {
        eprintln!(
            "steps: {} evaluate_steps answers (feasible next steps per answer: median {}, at most {}), {} of them in {} evaluate_step_family calls",
            s.step_calls,
            s.median_steps().unwrap_or(0),
            s.max_steps(),
            s.family_answers,
            s.family_calls
        );
    }
    eprintln!(
        "time: plugin create{} {:.3} s, task search {:.3} s, motion search {:.3} s, total {:.3} s",
        tmpnav_prm_summary(session),
        run.timings.create.as_secs_f64(),
        run.timings.task_search.as_secs_f64(),
        run.timings.motion_search.as_secs_f64(),
        (run.timings.create + run.timings.total).as_secs_f64()
    );
}

/// The files asked for: plan.json, the robot-facing exports, timings, the picture.
fn write_outputs(
    args: &Args,
    session: &Session,
    run: &tmpnav_plan::PlanRun,
    value: &serde_json::Value,
    verbosity: Verbosity,
) -> Result<(), PlanError> {
    let wrote = |path: &std::path::Path| {
        if verbosity.informs() {
            eprintln!("wrote {}", path.display());
        }
    };
    if let Some(out) = &args.out {
        let text = serde_json::to_string_pretty(value)
            .map_err(|e| PlanError::Input(format!("plan.json: {e}")))?;
        write(out, text.as_bytes())?;
        wrote(out);
    }
    if args.nav2.is_some() || args.csv.is_some() {
        let plan = tmpnav_plan::nav2::PlanFile::from_value(value, "plan.json")
            .map_err(|e| PlanError::Input(e.to_string()))?;
        super::export::write_exports(
            &plan,
            args.nav2.as_deref(),
            args.csv.as_deref(),
            verbosity.informs(),
        )
        .map_err(PlanError::Input)?;
    }
    if let Some(path) = &args.timings_json {
        write(path, timings_json(&run.timings).as_bytes())?;
        wrote(path);
    }
    if let Some(svg) = &args.svg {
        let title = format!(
            "{} — {} with {}",
            session.scenario.name,
            args.problem.display(),
            session.info.name
        );
        let picture = draw_plan(&session.scenario, run, &title);
        write(svg, picture.to_svg().as_bytes())?;
        wrote(svg);
    }
    Ok(())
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
