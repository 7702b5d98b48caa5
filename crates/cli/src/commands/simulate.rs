//! `tmpnav simulate`: execute a plan.json many times with a simulated robot and an EKF.
//!
//! stdout: success and collision rates, final error (mean, 95th percentile), mean NEES and
//! per goal region how often it was reached (and entered through its door). `--json`
//! prints the summary and every run's record as JSON on stdout instead, `--json-out FILE`
//! writes that JSON to a file, `--svg` the true traces over the map with the planned path
//! and its 2σ ellipses.

use crate::exit::Outcome;
use crate::output::Verbosity;
use anyhow::{Context, Result, bail};
use nalgebra::Point2;
use serde::Serialize;
use std::path::PathBuf;
use tmpnav_sim::{MonteCarlo, PlanFile, Report, Simulator, read_plan_file};
use tmpnav_viz::{Picture, xy_block};
use tmpnav_world::Scenario;

/// Arguments of `tmpnav simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The plan.json written by `tmpnav plan --out`.
    #[arg(long)]
    pub plan: PathBuf,
    /// Number of simulated runs.
    #[arg(long, default_value_t = 25, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    pub runs: u64,
    /// Master seed; run i uses stream i of it, so results do not depend on --threads.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Write an SVG of the traces over the map, with the planned path and its ellipses.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Print the summary and the per-run records as JSON on stdout (instead of the text
    /// summary).
    #[arg(long)]
    pub json: bool,
    /// Write the summary and the per-run records as JSON to this file.
    #[arg(long, value_name = "FILE")]
    pub json_out: Option<PathBuf>,
    /// Do not end a run at its first collision: drive on (through the wall) to see where
    /// the traces would have gone. Collisions still count as failures.
    #[arg(long)]
    pub keep_going: bool,
    /// After a node's update, drive back to the node when the estimate is more than this
    /// far from it (m) before going on; `inf` never does (the robot then drives the next
    /// edge from wherever the update put it).
    #[arg(long, default_value_t = tmpnav_sim::DEFAULT_ARRIVAL_TOLERANCE, value_parser = parse_tolerance)]
    pub arrival_tolerance: f64,
    /// When the simulated robot reads its sensor: `steps` after every control step (a
    /// robot's sensor does not wait for roadmap nodes), or `plan` as the plan's
    /// `update_at` says (`nodes` in the paper's model).
    #[arg(long, value_enum, default_value_t = Sensing::Steps)]
    pub sensing: Sensing,
    /// Trajectories drawn for the predicted success printed beside the measured one
    /// (the linear-Gaussian model of `tmpnav_sim::predict`, seeded by --seed).
    #[arg(long, default_value_t = 4000, value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub predict_samples: u64,
}

/// When the simulated robot reads its sensor (`--sensing`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Sensing {
    /// After every control step.
    Steps,
    /// As the plan's `update_at` says.
    Plan,
}

fn parse_tolerance(text: &str) -> std::result::Result<f64, String> {
    let value: f64 = text
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))?;
    if value.is_nan() || value < 0.0 {
        return Err(format!("must be >= 0 (or inf), got {text}"));
    }
    Ok(value)
}

/// Invalid input (exit 1) as opposed to a failure to write the outputs.
struct Loaded {
    plan: PlanFile,
    scenario: Scenario,
}

fn load(args: &Args) -> Result<Loaded> {
    let plan = read_plan_file(&args.plan)?;
    let scenario = Scenario::load(&plan.scenario).with_context(|| {
        format!(
            "{}: the plan's scenario `{}` (a relative path is looked for from the current \
             directory, then from the plan's directory)",
            args.plan.display(),
            plan.scenario.display()
        )
    })?;
    Ok(Loaded { plan, scenario })
}

/// The error and its causes on one line, leaving out a cause whose text the line already
/// holds (library errors often print their source themselves).
fn message(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}

/// Run `tmpnav simulate`.
pub fn run(args: Args, verbosity: Verbosity) -> Outcome {
    let result = load(&args).and_then(|loaded| simulate(&args, &loaded, verbosity));
    match result {
        Ok(outcome) => outcome,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            Outcome::InvalidInput
        }
    }
}

fn simulate(args: &Args, loaded: &Loaded, verbosity: Verbosity) -> Result<Outcome> {
    let Loaded { plan, scenario } = loaded;
    let mut options = plan.sim_options(scenario);
    options.stop_on_collision = !args.keep_going;
    options.controller.arrival_tolerance = args.arrival_tolerance;
    if args.sensing == Sensing::Steps {
        options.update_at = tmpnav_ekf::UpdateAt::Steps;
    }
    let simulator = Simulator::new(scenario, plan.mission.clone(), options)
        .with_context(|| format!("{}", args.plan.display()))?;
    let Ok(runs) = usize::try_from(args.runs) else {
        bail!("--runs {} is too large for this machine", args.runs);
    };
    let bar = verbosity.spinner(format!("simulating {runs} runs"));
    let report = MonteCarlo {
        runs,
        seed: args.seed,
        threads: args.threads.and_then(|t| usize::try_from(t).ok()),
    }
    .execute(&simulator);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let report = report?;
    let prediction = tmpnav_sim::predict(
        scenario,
        &plan.mission,
        &tmpnav_sim::scenario_models(scenario),
        options.step_length,
        options.update_at,
        usize::try_from(args.predict_samples).unwrap_or(usize::MAX),
        args.seed,
    )
    .with_context(|| format!("{}: predicting success", args.plan.display()))?;
    if args.json {
        print!(
            "{}",
            report_json(&report, &prediction).context("serialising the report")?
        );
    } else {
        print_summary(plan, scenario, &report, &prediction);
    }
    if let Some(path) = &args.json_out {
        let text = report_json(&report, &prediction).context("serialising the report")?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        if verbosity.informs() {
            eprintln!("wrote {}", path.display());
        }
    }
    if let Some(path) = &args.svg {
        let picture = picture(plan, scenario, &report);
        picture
            .write(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        if verbosity.informs() {
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(Outcome::Success)
}

/// The report as JSON: the summary's fields, then `records` with one run per line (a
/// run holds its whole trace; pretty-printing those would put every coordinate on a line of
/// its own and make the file several times larger). Each record is serialised compactly
/// into a raw JSON value, which the pretty printer then copies as it is.
fn report_json(report: &Report, prediction: &tmpnav_sim::Prediction) -> Result<String> {
    #[derive(Serialize)]
    struct ReportJson<'a> {
        #[serde(flatten)]
        summary: &'a tmpnav_sim::Summary,
        prediction: &'a tmpnav_sim::Prediction,
        records: Vec<Box<serde_json::value::RawValue>>,
    }
    let records = report
        .records
        .iter()
        .map(serde_json::value::to_raw_value)
        .collect::<serde_json::Result<Vec<_>>>()?;
    let mut text = serde_json::to_string_pretty(&ReportJson {
        summary: &report.summary,
        prediction,
        records,
    })?;
    text.push('\n');
    Ok(text)
}

fn rate(value: f64, runs: usize) -> String {
    format!(
        "{value:.3} ({}/{runs})",
        (value * runs as f64).round() as u64
    )
}

fn print_summary(
    plan: &PlanFile,
    scenario: &Scenario,
    report: &Report,
    prediction: &tmpnav_sim::Prediction,
) {
    let s = &report.summary;
    println!(
        "plan: {} legs, {}, scenario {}; {} runs, seed {}",
        plan.mission.legs.len(),
        plan.config.as_deref().unwrap_or("unknown configuration"),
        scenario.name,
        s.runs,
        s.seed
    );
    println!(
        "success rate     {}   predicted {:.3}",
        rate(s.success_rate, s.runs),
        prediction.success
    );
    println!(
        "collision rate   {}   predicted {:.3}",
        rate(s.collision_rate, s.runs),
        prediction.collision
    );
    if let Some(door) = s.door_rate {
        println!("door entries     {door:.3} of cubicle entries through the door");
    }
    println!(
        "final error      mean {:.3} m, p95 {:.3} m (true position to the plan's last node)",
        s.final_error_mean, s.final_error_p95
    );
    println!(
        "estimation error mean {:.3} m at the end (true position to the estimate)",
        s.final_estimation_error_mean
    );
    if s.nees_mean.is_finite() {
        println!(
            "NEES             mean {:.3} (3 if consistent; 95% interval per node over {} runs [{:.3}, {:.3}])",
            s.nees_mean, s.runs, s.nees_interval_95[0], s.nees_interval_95[1]
        );
    } else {
        println!("NEES             n/a (no run reached a node of the plan)");
    }
    let mut predicted = 1.0;
    for r in &s.regions {
        let door = r
            .door_rate
            .map(|d| format!(", through the door {d:.3}"))
            .unwrap_or_default();
        predicted *= prediction.actions.get(r.leg).copied().unwrap_or(f64::NAN);
        let predicted_collision = prediction
            .collisions
            .get(r.leg)
            .copied()
            .unwrap_or(f64::NAN);
        println!(
            "  leg {:>2} → {:<8} on plan {:.3} (predicted {predicted:.3}), collided {:.3} (predicted {predicted_collision:.3}), reached {:.3}{door}",
            r.leg, r.region, r.on_plan_rate, r.collision_rate, r.reached_rate
        );
    }
    println!(
        "predicted: the linear-Gaussian closed loop (LQG-MP), {} trajectories",
        prediction.samples
    );
}

fn picture(plan: &PlanFile, scenario: &Scenario, report: &Report) -> Picture {
    let mut picture = Picture::of_scenario(scenario);
    picture.set_title(format!(
        "{}: {} simulated runs of the {} plan (seed {})",
        scenario.name,
        report.summary.runs,
        plan.config.as_deref().unwrap_or("given"),
        report.summary.seed
    ));
    let nodes: Vec<_> = plan
        .mission
        .legs
        .iter()
        .flat_map(|leg| &leg.nodes)
        .collect();
    let positions: Vec<Point2<f64>> = nodes.iter().map(|n| n.position).collect();
    let covariances: Vec<_> = nodes
        .iter()
        .map(|n| {
            n.covariance
                .map(|c| xy_block(&c))
                .unwrap_or_else(nalgebra::Matrix2::zeros)
        })
        .collect();
    let trace = |r: &tmpnav_sim::RunRecord| -> Vec<Point2<f64>> {
        r.trace.iter().map(|p| Point2::new(p[0], p[1])).collect()
    };
    let (ok, failed): (Vec<_>, Vec<_>) = report.records.iter().partition(|r| r.success);
    picture.add_plan("planned path", &positions, &covariances);
    picture.add_traces(
        "true path, success",
        &ok.iter().map(|r| trace(r)).collect::<Vec<_>>(),
    );
    if !failed.is_empty() {
        picture.add_traces(
            "true path, failed",
            &failed.iter().map(|r| trace(r)).collect::<Vec<_>>(),
        );
    }
    picture
}
