//! `bench-configs`: the experiments of the paper's §5 on our scenarios, in one process
//! (the four plugins are loaded one after another through `tmpnav-host`: the runtime swap).
//! Run by `cargo xtask bench-configs [--quick]`; writes `target/bench/configs.json`,
//! `target/bench/*.svg` and a markdown report on stdout.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};
use tmpnav_plan::{PlanError, PlanRun, Session, draw_routes, load_problem};
use tmpnav_task::attachment::{Attachment, Call};
use tmpnav_task::search::{Options, SearchKind};

/// (config, d, c, Some((time s, cost)) or None = infeasible).
type PaperRow = (&'static str, f64, usize, Option<(f64, f64)>);

/// The paper's Table 1.
const PAPER_TABLE1: &[PaperRow] = &[
    ("config1", 1.0, 2, Some((0.47, 47.80))),
    ("config1", 1.0, 4, Some((0.77, 84.88))),
    ("config1", 1.0, 6, Some((1.77, 161.47))),
    ("config1", 1.5, 2, Some((3.17, 55.77))),
    ("config1", 1.5, 4, Some((4.91, 95.74))),
    ("config1", 1.5, 6, Some((7.10, 174.90))),
    ("config1", 2.0, 2, Some((6.08, 56.19))),
    ("config1", 2.0, 4, Some((9.86, 95.77))),
    ("config1", 2.0, 6, Some((15.14, 181.06))),
    ("config4", 1.0, 2, Some((1.34, 13.84))),
    ("config4", 1.0, 4, Some((2.24, 90.27))),
    ("config4", 1.0, 6, None),
    ("config4", 1.5, 2, Some((3.41, 20.18))),
    ("config4", 1.5, 4, Some((7.16, 57.01))),
    ("config4", 1.5, 6, Some((14.04, 79.86))),
    ("config4", 2.0, 2, Some((9.11, 16.32))),
    ("config4", 2.0, 4, Some((28.48, 54.96))),
    ("config4", 2.0, 6, Some((46.15, 82.02))),
];

/// Relative pruning slack ε of the exact search in this benchmark (its cost is within
/// `(1 + ε)^(h+1)` of the optimum over walks of h edges ending within `η / (1 + ε)^h`).
const EXACT_EPSILON: f64 = 0.1;
/// The weight of the satisficing task search.
const WASTAR_WEIGHT: f64 = 2.0;
/// Time limit of the exact-search A* runs of config4 in the full grid: A* expands
/// 10^3–10^4 beliefs there and each needs its own exact search, so those runs mostly
/// show how far that combination is from practical.
const EXACT_ASTAR_LIMIT: Duration = Duration::from_secs(20);
/// The same limit in `--quick`, which must finish in under two minutes.
const QUICK_EXACT_ASTAR_LIMIT: Duration = Duration::from_secs(4);
/// Label cap of the exact search in this benchmark.
const EXACT_LABEL_CAP: usize = 50_000;

struct Settings {
    quick: bool,
    seeds: Vec<u64>,
    densities: Vec<f64>,
    cubicles: Vec<usize>,
    limit: Duration,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One planning run's measurements.
#[derive(Clone)]
struct Measure {
    ok: bool,
    note: String,
    time: f64,
    cost: f64,
    length: f64,
    trace: f64,
}

/// The task search of a run: A* (optimal over the plugin's answers) or weighted A*
/// (satisficing, as the paper's POPF-TIF is), both with LM-cut.
#[derive(Clone, Copy, PartialEq, Eq)]
enum TaskSearch {
    AStar,
    WeightedAStar,
}

impl TaskSearch {
    fn name(self) -> &'static str {
        match self {
            TaskSearch::AStar => "A*",
            TaskSearch::WeightedAStar => "wA*",
        }
    }

    fn options(self, limit: Duration) -> Options {
        let mut options = Options::default();
        options.limits.time_limit = Some(limit);
        if self == TaskSearch::WeightedAStar {
            options.search = SearchKind::WeightedAStar;
            options.weight = WASTAR_WEIGHT;
        }
        options
    }
}

/// Runs of each plan in the execution row (issue 14).
const EXECUTION_RUNS: usize = 1000;
/// Time limit of each planning run of the execution row.
const EXECUTION_LIMIT: Duration = Duration::from_secs(600);

/// Office c4 (c3 c4 c6 c9 then L), d = 1.5, config1 and config4 with the exact motion
/// search and weighted A*, each plan executed [`EXECUTION_RUNS`] times with sensing at
/// every step: success, collision, predicted success, mean NEES.
fn execution_row(
    settings: &Settings,
    office: &Path,
    c4: &Path,
    report: &mut String,
    json_rows: &mut Vec<Value>,
    bar: &ProgressBar,
) -> Result<()> {
    let d = if settings.quick { 1.0 } else { 1.5 };
    let runs = if settings.quick { 200 } else { EXECUTION_RUNS };
    let _ = writeln!(
        report,
        "\n## Execution: office c3 c4 c6 c9 then L, d = {d}, exact motion search (ε = {EXACT_EPSILON}), wA* (w = {WASTAR_WEIGHT}), {runs} runs each (seed 1, sensing at every step)\n"
    );
    let _ = writeln!(
        report,
        "| config | collision budget | success | collision | predicted success | mean NEES (95% interval per node) | plan time s |\n|---|---|---|---|---|---|---|"
    );
    for plugin in ["config1", "config4"] {
        bar.set_message(format!("execution row, {plugin}"));
        let params = vec![
            ("density", d.to_string()),
            ("search", "exact".to_owned()),
            ("epsilon", EXACT_EPSILON.to_string()),
            ("label_cap", EXACT_LABEL_CAP.to_string()),
        ];
        let (m, run) = plan_with(
            plugin,
            office,
            c4,
            &params,
            TaskSearch::WeightedAStar,
            EXECUTION_LIMIT,
        )?;
        let Some((session, run)) = run else {
            let _ = writeln!(
                report,
                "| {plugin} | | no plan: {} | | | | {:.1} |",
                m.note, m.time
            );
            continue;
        };
        let budget = match plugin {
            "config1" => "off".to_owned(),
            _ => tmpnav_world::defaults::COLLISION_PROBABILITY.to_string(),
        };
        let value = tmpnav_plan::plan_json(
            &session,
            &run,
            &root().join("domains/office.pddl"),
            c4,
            &Options::default(),
        );
        let predicted = value["predicted"]["success"].as_f64().unwrap_or(f64::NAN);
        let plan = tmpnav_sim::PlanFile::from_value(&value, &format!("{plugin} plan"))?;
        let mut options = plan.sim_options(&session.scenario);
        options.update_at = tmpnav_ekf::UpdateAt::Steps;
        let simulator =
            tmpnav_sim::Simulator::new(&session.scenario, plan.mission.clone(), options)?;
        let summary = tmpnav_sim::MonteCarlo {
            runs,
            seed: 1,
            threads: None,
        }
        .execute(&simulator)?
        .summary;
        let _ = writeln!(
            report,
            "| {plugin} | {budget} | {:.3} | {:.3} | {predicted:.3} | {:.3} [{:.3}, {:.3}] | {:.1} |",
            summary.success_rate,
            summary.collision_rate,
            summary.nees_mean,
            summary.nees_interval_95[0],
            summary.nees_interval_95[1],
            m.time
        );
        json_rows.push(
            json!({"experiment": "execution_c4", "config": plugin, "density": d,
            "collision_budget": budget, "runs": runs, "success_rate": summary.success_rate,
            "collision_rate": summary.collision_rate, "predicted_success": predicted,
            "nees_mean": summary.nees_mean, "nees_interval_95": summary.nees_interval_95,
            "plan_time_s": m.time}),
        );
        bar.inc(1);
    }
    Ok(())
}

fn plan_once(
    plugin: &str,
    scenario: &Path,
    problem: &Path,
    params: &[(&str, String)],
    limit: Duration,
) -> Result<(Measure, Option<(Session, PlanRun)>)> {
    plan_with(plugin, scenario, problem, params, TaskSearch::AStar, limit)
}

fn plan_with(
    plugin: &str,
    scenario: &Path,
    problem: &Path,
    params: &[(&str, String)],
    task_search: TaskSearch,
    limit: Duration,
) -> Result<(Measure, Option<(Session, PlanRun)>)> {
    let (domain, problem) = load_problem(&root().join("domains/office.pddl"), problem)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let params: Vec<(String, String)> = params
        .iter()
        .map(|(k, v)| ((*k).to_owned(), v.clone()))
        .collect();
    let clock = Instant::now();
    let failed = |note: String, clock: Instant| Measure {
        ok: false,
        note,
        time: clock.elapsed().as_secs_f64(),
        cost: f64::NAN,
        length: f64::NAN,
        trace: f64::NAN,
    };
    let session = match Session::start(plugin, scenario, &params, false) {
        Ok(s) => s,
        Err(PlanError::Unsolvable(m)) => return Ok((failed(short(&m), clock), None)),
        Err(e) => bail!("{plugin}: {e}"),
    };
    let options = task_search.options(limit);
    match session.plan(&domain, &problem, &options) {
        Ok(run) if run.status.stopped_early() => {
            Ok((failed(format!("limit {} s", limit.as_secs()), clock), None))
        }
        Ok(run) => {
            let m = Measure {
                ok: true,
                note: run.status.as_str().to_owned(),
                time: (run.timings.create + run.timings.total).as_secs_f64(),
                cost: run.plan.metric,
                length: run.path_length(),
                trace: run.final_trace().unwrap_or(f64::NAN),
            };
            Ok((m, Some((session, run))))
        }
        Err(PlanError::Limit(_)) => {
            Ok((failed(format!("limit {} s", limit.as_secs()), clock), None))
        }
        Err(PlanError::Unsolvable(m)) => Ok((failed(short(&m), clock), None)),
        Err(e) => bail!("{plugin}: {e}"),
    }
}

fn short(message: &str) -> String {
    if message.contains("cannot be met") {
        "infeasible (η)".to_owned()
    } else if message.contains("reach") {
        "unreachable".to_owned()
    } else {
        "no plan".to_owned()
    }
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    if values.is_empty() {
        return f64::NAN;
    }
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Median and (min, max) of the successful runs; the note of the first failure otherwise.
fn summary(runs: &[Measure], field: fn(&Measure) -> f64) -> (f64, f64, f64) {
    let mut v: Vec<f64> = runs.iter().filter(|m| m.ok).map(field).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (median(&mut v), lo, hi)
}

fn fmt_cell(runs: &[Measure], field: fn(&Measure) -> f64, digits: usize) -> String {
    let ok = runs.iter().filter(|m| m.ok).count();
    if ok == 0 {
        return runs.first().map_or("-".to_owned(), |m| m.note.clone());
    }
    let (med, lo, hi) = summary(runs, field);
    let mut s = format!("{med:.digits$} [{lo:.digits$}–{hi:.digits$}]");
    if ok < runs.len() {
        let _ = write!(s, " ({}/{} ok)", ok, runs.len());
    }
    s
}

fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    if let Some(bad) = args.iter().find(|a| *a != "--quick") {
        bail!("unknown argument `{bad}` (usage: bench-configs [--quick])");
    }
    let settings = if quick {
        Settings {
            quick,
            seeds: vec![1],
            densities: vec![1.0, 1.5],
            cubicles: vec![2],
            limit: Duration::from_secs(15),
        }
    } else {
        Settings {
            quick,
            seeds: vec![1, 2, 3],
            densities: vec![1.0, 1.5, 2.0],
            cubicles: vec![2, 4, 6],
            limit: Duration::from_secs(120),
        }
    };
    let out_dir = root().join("target/bench");
    std::fs::create_dir_all(&out_dir).context("creating target/bench")?;
    let office = root().join("scenarios/office.json");
    let willow = root().join("scenarios/willow.json");

    let cells = settings.densities.len() * settings.cubicles.len();
    // Per cell: four searches for config1, three with every seed and one with the first
    // for config4.
    let table_cells = cells * (4 * settings.seeds.len() + 3 * settings.seeds.len() + 1);
    let bar = ProgressBar::new((table_cells + 3 + 2 + 2 + 4) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut report = String::new();
    let mut json_rows = Vec::new();
    let mut peak_cell = (0.0f64, String::new());

    // --- Table 1 ---
    let _ = writeln!(
        report,
        "## Table 1: office, planning time (s, plugin create included) and cost; median [min–max] over seeds {:?} (config4 exact A*: the first seed only); LM-cut; A* is optimal over the plugin's answers only with `dominance=off` (the default next-action dominance is a heuristic), wA* (w = {WASTAR_WEIGHT}) is satisficing like the paper's POPF-TIF; time limit {} s per run ({} s for config4 exact A*); exact search with relative pruning slack ε = {EXACT_EPSILON} and label cap {EXACT_LABEL_CAP} for config4\n",
        settings.seeds,
        settings.limit.as_secs(),
        if settings.quick {
            QUICK_EXACT_ASTAR_LIMIT
        } else {
            EXACT_ASTAR_LIMIT
        }
        .as_secs(),
    );
    let _ = writeln!(
        report,
        "| config | d | c | paper t | paper cost | bfs A* t | bfs A* cost | bfs wA* t | bfs wA* cost | exact wA* t | exact wA* cost | exact A* t | exact A* cost | paper / bfs A* | paper / bfs wA* | paper / exact wA* | bfs / exact, wA* | bfs / exact, A* |"
    );
    let _ = writeln!(report, "|{}", "---|".repeat(18));
    let variants = [
        ("bfs", TaskSearch::AStar),
        ("bfs", TaskSearch::WeightedAStar),
        ("exact", TaskSearch::WeightedAStar),
        ("exact", TaskSearch::AStar),
    ];
    let mut exact_above_bfs = Vec::new();
    let mut time_points: Vec<(String, f64, usize, f64)> = Vec::new();
    for plugin in ["config1", "config4"] {
        for &d in &settings.densities {
            for &c in &settings.cubicles {
                let problem = root().join(format!("domains/office/c{c}.pddl"));
                let mut per_variant: Vec<Vec<Measure>> = Vec::new();
                for (search, task_search) in variants {
                    let mut runs = Vec::new();
                    // A* over exact searches of config4 runs into its limit on every cell
                    // (one exact search per expanded belief): one seed shows that.
                    let seeds = if search == "exact"
                        && task_search == TaskSearch::AStar
                        && plugin != "config1"
                    {
                        &settings.seeds[..1]
                    } else {
                        &settings.seeds[..]
                    };
                    for &seed in seeds {
                        let label = format!(
                            "{plugin} d={d} c={c} {search} {} seed {seed}",
                            task_search.name()
                        );
                        bar.set_message(label.clone());
                        let mut params = vec![
                            ("density", d.to_string()),
                            ("seed", seed.to_string()),
                            ("search", search.to_owned()),
                        ];
                        let mut limit = settings.limit;
                        if search == "exact" && plugin != "config1" {
                            // The default ε (1e-9) takes minutes per office search; the
                            // slack and the cap are stated in the report.
                            params.push(("epsilon", EXACT_EPSILON.to_string()));
                            params.push(("label_cap", EXACT_LABEL_CAP.to_string()));
                            if task_search == TaskSearch::AStar {
                                limit = limit.min(if settings.quick {
                                    QUICK_EXACT_ASTAR_LIMIT
                                } else {
                                    EXACT_ASTAR_LIMIT
                                });
                            }
                        }
                        let (m, _) =
                            plan_with(plugin, &office, &problem, &params, task_search, limit)?;
                        eprintln!("{label}: {} {:.3} s cost {:.3}", m.note, m.time, m.cost);
                        if let Some(rss) = peak_rss_mib().filter(|r| *r > peak_cell.0) {
                            peak_cell = (rss, label);
                        }
                        runs.push(m);
                        bar.inc(1);
                    }
                    per_variant.push(runs);
                }
                // Same task search, same roadmap (seed): exact against bfs.
                for (b, e, task_search) in [
                    (&per_variant[0], &per_variant[3], TaskSearch::AStar),
                    (&per_variant[1], &per_variant[2], TaskSearch::WeightedAStar),
                ] {
                    for (seed, (b, e)) in settings.seeds.iter().zip(b.iter().zip(e)) {
                        if b.ok && e.ok && e.cost > b.cost + 1e-9 {
                            exact_above_bfs.push(format!(
                                "{plugin} d={d} c={c} {} seed {seed}: exact {:.4} > bfs {:.4}",
                                task_search.name(),
                                e.cost,
                                b.cost
                            ));
                        }
                    }
                }
                let paper = PAPER_TABLE1
                    .iter()
                    .find(|(p, pd, pc, _)| *p == plugin && (*pd - d).abs() < 1e-9 && *pc == c)
                    .and_then(|row| row.3);
                let medians: Vec<f64> = per_variant
                    .iter()
                    .map(|runs| summary(runs, |m| m.time).0)
                    .collect();
                time_points.push((format!("{plugin} d={d}"), d, c, medians[0]));
                let ratio = |t: f64| {
                    paper
                        .filter(|_| t.is_finite())
                        .map_or("–".to_owned(), |p| format!("{:.0}×", p.0 / t))
                };
                let mut row = format!(
                    "| {plugin} | {d} | {c} | {} | {} |",
                    paper.map_or("infeasible".to_owned(), |p| format!("{:.2}", p.0)),
                    paper.map_or("–".to_owned(), |p| format!("{:.2}", p.1)),
                );
                for runs in &per_variant {
                    let _ = write!(
                        row,
                        " {} | {} |",
                        fmt_cell(runs, |m| m.time, 3),
                        fmt_cell(runs, |m| m.cost, 2)
                    );
                }
                let _ = writeln!(
                    report,
                    "{row} {} | {} | {} | {} | {} |",
                    ratio(medians[0]),
                    ratio(medians[1]),
                    ratio(medians[2]),
                    baseline_over_ours(medians[1], medians[2]),
                    baseline_over_ours(medians[0], medians[3]),
                );
                json_rows.push(json!({
                    "experiment": "table1", "config": plugin, "density": d, "cubicles": c,
                    "paper": paper.map(|p| json!({"time_s": p.0, "cost": p.1})),
                    "bfs_astar": runs_json(&per_variant[0]), "bfs_wastar": runs_json(&per_variant[1]),
                    "exact_wastar": runs_json(&per_variant[2]), "exact_astar": runs_json(&per_variant[3]),
                }));
            }
        }
    }
    let _ = writeln!(
        report,
        "\nexact cost above bfs cost in the same (seed, cell, task search): {}\n",
        if exact_above_bfs.is_empty() {
            "never".to_owned()
        } else {
            exact_above_bfs.join("; ")
        }
    );
    write_time_plot(&out_dir.join("table1-time.svg"), &time_points)?;

    // --- Separate versus combined ---
    let c4 = root().join("domains/office/c4.pddl");
    let d = if settings.quick { 1.0 } else { 1.5 };
    let params = [("density", d.to_string())];
    let _ = writeln!(
        report,
        "## Separate vs combined: office c3 c4 c6 c9 then L, d = {d}, bfs motion search, A*\n\nThe ratio depends on how large the uncertainty terms are against the distances, so it is measured at the scenario's odometry noise and with α1–α4 scaled up (scenario copies under target/bench/).\n"
    );
    let _ = writeln!(
        report,
        "| odometry noise | planner | order | total | time s | paper total | paper time s |\n|---|---|---|---|---|---|---|"
    );
    let mut ratios = Vec::new();
    for &noise in &[1.0, 2.0, 4.0] {
        bar.set_message(format!("separate vs combined, noise ×{noise}"));
        let scenario = if noise == 1.0 {
            office.clone()
        } else {
            let path = out_dir.join(format!("office-odometry-x{noise}.json"));
            std::fs::write(&path, scaled_odometry(&office, noise)?)?;
            path
        };
        let (m2, run2) = plan_once("config2", &scenario, &c4, &params, settings.limit)?;
        let (m3, run3) = plan_once("config3", &scenario, &c4, &params, settings.limit)?;
        bar.inc(1);
        match (run2, &run3) {
            (Some((_, run2)), Some((session3, run3))) => {
                let separate = cost_afterwards(&run2, &session3.attachment);
                let (order2, order3) = (order(&run2), order(run3));
                let _ = writeln!(
                    report,
                    "| ×{noise} | separate (config2 plan, costed by config3) | {order2} | {} | {:.3} | 298.84 | 0.94 |",
                    fmt_total(&separate),
                    m2.time
                );
                let _ = writeln!(
                    report,
                    "| ×{noise} | combined (config3) | {order3} | {:.2} | {:.3} | 90.89 | 1.28 |",
                    m3.cost, m3.time
                );
                if let Ok(sep) = &separate {
                    ratios.push(format!("×{noise}: {:.2}", sep / m3.cost));
                }
                json_rows.push(json!({"experiment": "separate_vs_combined", "density": d, "odometry_noise_scale": noise,
                    "separate_total": separate.as_ref().ok(), "separate_order": order2, "separate_time_s": m2.time,
                    "combined_total": m3.cost, "combined_order": order3, "combined_time_s": m3.time}));
            }
            _ => {
                let _ = writeln!(
                    report,
                    "| ×{noise} | no plan: config2 {}, config3 {} | | | | | |",
                    m2.note, m3.note
                );
            }
        }
    }
    let _ = writeln!(
        report,
        "\nratio separate / combined: {} (paper 3.3)\n",
        ratios.join(", ")
    );

    // --- config1 against config4 on one cubicle ---
    bar.set_message("config1 vs config4, one cubicle");
    let single = out_dir.join("office-single-c5.pddl");
    std::fs::write(&single, single_cubicle_problem("c5"))?;
    let mut routes = Vec::new();
    let _ = writeln!(
        report,
        "## config1 vs config4: office, collect c5 then L, d = {d}, search exact (config4: ε = {EXACT_EPSILON})\n"
    );
    let _ = writeln!(
        report,
        "| config | trace at c5 | path length s→c5 (m) | share near a landmark | total cost |\n|---|---|---|---|---|"
    );
    // The paper's BFS builds one path tree whatever the cost, so under `bfs` both
    // configurations choose among the same routes; `exact` lets each find its own.
    for plugin in ["config1", "config4"] {
        let mut params = vec![("density", d.to_string()), ("search", "exact".to_owned())];
        if plugin == "config4" {
            params.push(("epsilon", EXACT_EPSILON.to_string()));
            params.push(("label_cap", EXACT_LABEL_CAP.to_string()));
        }
        let limit = settings.limit.max(Duration::from_secs(60));
        let (m, run) = plan_once(plugin, &office, &single, &params, limit)?;
        bar.inc(1);
        if let Some((session, run)) = run {
            let first = run.navigation().next().map(|(_, n)| n.clone());
            let (trace, length, share) = match &first {
                Some(n) => (
                    n.goal_trace().unwrap_or(f64::NAN),
                    n.path_length,
                    near_landmark_share(&session, n),
                ),
                None => (f64::NAN, f64::NAN, f64::NAN),
            };
            let _ = writeln!(
                report,
                "| {plugin} | {trace:.4} | {length:.2} | {:.0}% | {:.3} |",
                share * 100.0,
                m.cost
            );
            json_rows.push(
                json!({"experiment": "single_cubicle", "config": plugin, "goal_trace": trace,
                "path_length": length, "share_near_landmark": share, "cost": m.cost}),
            );
            routes.push((plugin, session, run));
        } else {
            let _ = writeln!(report, "| {plugin} | {} | | | |", m.note);
        }
    }
    if routes.len() == 2 {
        let refs: Vec<(&str, &PlanRun)> = routes.iter().map(|(p, _, r)| (*p, r)).collect();
        let picture = draw_routes(
            &routes[0].1.scenario,
            &refs,
            "office: collect c5, config1 vs config4",
        );
        std::fs::write(out_dir.join("config1-vs-config4.svg"), picture.to_svg())?;
        // Execution (issue 7): each plan driven 200 times by the simulated robot and EKF.
        bar.set_message("config1 vs config4, executed 200 times each");
        let monte_carlo = tmpnav_sim::MonteCarlo {
            runs: 200,
            seed: 1,
            threads: None,
        };
        let mut executed = Vec::new();
        for (plugin, session, run) in &routes {
            let value = tmpnav_plan::plan_json(
                session,
                run,
                &root().join("domains/office.pddl"),
                &single,
                &Options::default(),
            );
            let plan = tmpnav_sim::PlanFile::from_value(&value, &format!("{plugin} plan"))?;
            let summary = plan.execute(&session.scenario, &monte_carlo)?.summary;
            json_rows.push(
                json!({"experiment": "single_cubicle_execution", "config": plugin,
                "runs": summary.runs, "seed": summary.seed, "success_rate": summary.success_rate,
                "collision_rate": summary.collision_rate, "nees_mean": summary.nees_mean}),
            );
            executed.push(tmpnav_sim::ComparisonRow {
                config: (*plugin).to_owned(),
                summary,
            });
        }
        let _ = writeln!(
            report,
            "\nExecuted (tmpnav-sim, a collision ends a run): {}",
            tmpnav_sim::comparison_line(&executed)
        );
    }

    // --- Execution of the office c4 plan (issue 14) ---
    execution_row(&settings, &office, &c4, &mut report, &mut json_rows, &bar)?;

    // --- Willow ---
    let _ = writeln!(
        report,
        "\n## Willow Garage, config1, d = scenario default\n"
    );
    let _ = writeln!(
        report,
        "| objects | time s | plan length (m) | cost | paper |\n|---|---|---|---|---|"
    );
    let mut willow_points = Vec::new();
    for n in 1..=4 {
        bar.set_message(format!("willow {n} objects"));
        let problem = root().join(format!("domains/willow/objects{n}.pddl"));
        let (m, _) = plan_once("config1", &willow, &problem, &[], settings.limit)?;
        bar.inc(1);
        let paper = match n {
            2 => "53.94 m in 3.69 s",
            4 => "about 25 s",
            _ => "–",
        };
        let _ = writeln!(
            report,
            "| {n} | {:.3} | {:.2} | {:.2} | {paper} |",
            m.time, m.length, m.cost
        );
        willow_points.push((format!("{n}"), m.time, m.length));
        json_rows.push(json!({"experiment": "willow", "objects": n, "time_s": m.time, "plan_length": m.length, "cost": m.cost, "ok": m.ok}));
    }
    write_scatter(&out_dir.join("willow-length-vs-time.svg"), &willow_points)?;
    bar.finish_and_clear();

    let rss = peak_rss_mib().unwrap_or(f64::NAN);
    let _ = writeln!(
        report,
        "\npeak resident memory of the process: {rss:.0} MiB (first reached during {}: {:.0} MiB)",
        peak_cell.1, peak_cell.0
    );
    print!("{report}");
    let json = json!({"quick": settings.quick, "seeds": settings.seeds, "time_limit_s": settings.limit.as_secs(),
        "peak_rss_mib": rss, "rows": json_rows});
    let path = out_dir.join(if settings.quick {
        "configs-quick.json"
    } else {
        "configs.json"
    });
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)?;
    eprintln!("wrote {} and SVGs in {}", path.display(), out_dir.display());
    Ok(())
}

/// The scenario at `path` with the odometry noise α1–α4 multiplied by `scale`.
fn scaled_odometry(path: &Path, scale: f64) -> Result<String> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut value: Value = serde_json::from_str(&text)?;
    let robot = value
        .get_mut("robot")
        .and_then(Value::as_object_mut)
        .context("scenario has no `robot` object")?;
    for key in ["alpha1", "alpha2", "alpha3", "alpha4"] {
        let alpha = robot
            .get(key)
            .and_then(Value::as_f64)
            .with_context(|| format!("scenario has no robot.{key}"))?;
        robot.insert(key.to_owned(), json!(alpha * scale));
    }
    Ok(serde_json::to_string_pretty(&value)?)
}

/// The baseline's (bfs) median time over ours (exact) under the same task search, from the
/// same run; "–" when either has no successful run.
fn baseline_over_ours(bfs: f64, exact: f64) -> String {
    if bfs.is_finite() && exact.is_finite() && exact > 0.0 {
        format!("{:.3}", bfs / exact)
    } else {
        "–".to_owned()
    }
}

fn runs_json(runs: &[Measure]) -> Value {
    Value::Array(
        runs.iter()
            .map(|m| json!({"ok": m.ok, "note": m.note, "time_s": m.time, "cost": m.cost, "path_length": m.length, "final_trace": m.trace}))
            .collect(),
    )
}

fn fmt_total(total: &Result<f64, String>) -> String {
    match total {
        Ok(t) => format!("{t:.2}"),
        Err(e) => e.clone(),
    }
}

fn order(run: &PlanRun) -> String {
    let mut s = String::from("s");
    for (_, n) in run.navigation() {
        if n.to != n.from {
            let _ = write!(s, "→{}", n.to);
        }
    }
    s
}

/// The paper's separate planning: the task plan of config2, each navigation action then
/// given to config3's motion planner in order, from config3's own initial belief. The total
/// is the plan's act-cost under config3: its motion costs plus 4 per collect action.
fn cost_afterwards(run: &PlanRun, motion: &dyn Attachment) -> Result<f64, String> {
    let mut state = motion.initial_state().map_err(|e| e.to_string())?;
    let mut total = 0.0;
    for step in &run.plan.steps {
        let op = &run.task.operators[step.op];
        if op.name == "collect_document" {
            total += 4.0;
        }
        let Some(trigger) = op.attachment_trigger.filter(|_| op.calls_attachment) else {
            continue;
        };
        let (args, trigger_args) = tmpnav_plan::call_arguments(&run.task, op, trigger);
        let answer = motion
            .evaluate(&Call {
                action: &op.name,
                args: &args,
                trigger_args: &trigger_args,
                state: &state,
                is_heuristic: false,
            })
            .map_err(|e| e.to_string())?;
        if !answer.feasible {
            return Err(format!("{} infeasible under config3", op.display_name()));
        }
        total += answer.values[0];
        state = answer.state;
    }
    Ok(total)
}

/// Share of the driven length (sampled every 0.1 m) within sensor range of a landmark
/// that is also in line of sight when the scenario asks for it.
fn near_landmark_share(session: &Session, nav: &tmpnav_plan::NavStep) -> f64 {
    let scenario = &session.scenario;
    let (mut near, mut all) = (0usize, 0usize);
    for pair in nav.waypoints.windows(2) {
        let (a, b) = (pair[0].pose, pair[1].pose);
        let length = (b[0] - a[0]).hypot(b[1] - a[1]);
        let n = ((length / 0.1).ceil() as usize).max(1);
        for i in 0..n {
            let t = (i as f64 + 0.5) / n as f64;
            let p = nalgebra::Point2::new(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
            all += 1;
            if !scenario.visible_landmarks(&p).is_empty() {
                near += 1;
            }
        }
    }
    if all == 0 {
        0.0
    } else {
        near as f64 / all as f64
    }
}

fn single_cubicle_problem(cubicle: &str) -> String {
    let regions = [
        "s", "c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8", "c9", "l",
    ];
    let mut text = format!(
        ";; Written by bench-configs: collect the document of {cubicle}, then go to the lift.\n(define (problem office-single-{cubicle})\n (:domain office)\n (:objects r - robot {} - region)\n (:init (robot_in r s)\n",
        regions.join(" ")
    );
    for r in regions {
        let _ = writeln!(text, "        (= (get {r}) {})", u8::from(r == cubicle));
    }
    text.push_str("        (= (act-cost) 0) (= (goal-trace) 0) (= (external) 0) (= (bound) 0) (= (prepared) 0)\n");
    for a in regions {
        for b in regions {
            let _ = write!(text, " (= (triggered {a} {b}) 0)");
        }
        text.push('\n');
    }
    text.push_str(" )\n (:goal (reached l))\n (:metric minimize (act-cost)))\n");
    text
}

/// A line plot of planning time against c, one line per (config, d).
fn write_time_plot(path: &Path, points: &[(String, f64, usize, f64)]) -> Result<()> {
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (label, _, c, t) in points {
        if !t.is_finite() {
            continue;
        }
        match series.iter_mut().find(|(l, _)| l == label) {
            Some((_, v)) => v.push((*c as f64, *t)),
            None => series.push((label.clone(), vec![(*c as f64, *t)])),
        }
    }
    std::fs::write(
        path,
        line_plot(
            "planning time (bfs, median) against c",
            "cubicles c",
            "time (s)",
            &series,
        ),
    )?;
    Ok(())
}

fn write_scatter(path: &Path, points: &[(String, f64, f64)]) -> Result<()> {
    let series = vec![(
        "willow config1".to_owned(),
        points
            .iter()
            .filter(|p| p.1.is_finite() && p.2.is_finite())
            .map(|p| (p.1, p.2))
            .collect(),
    )];
    std::fs::write(
        path,
        line_plot(
            "Willow: plan length against planning time",
            "time (s)",
            "plan length (m)",
            &series,
        ),
    )?;
    Ok(())
}

fn line_plot(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> String {
    const COLOURS: [&str; 6] = [
        "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b",
    ];
    let (w, h, m) = (640.0, 400.0, 60.0);
    let all: Vec<(f64, f64)> = series.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    let xmax = all.iter().map(|p| p.0).fold(0.0f64, f64::max).max(1e-9) * 1.05;
    let ymax = all.iter().map(|p| p.1).fold(0.0f64, f64::max).max(1e-9) * 1.1;
    let px = |x: f64| m + x / xmax * (w - 2.0 * m);
    let py = |y: f64| h - m - y / ymax * (h - 2.0 * m);
    let mut s = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/><text x="{}" y="20" text-anchor="middle" font-size="14">{title}</text>"#,
        w / 2.0
    );
    let _ = write!(
        s,
        r#"<line x1="{m}" y1="{}" x2="{}" y2="{}" stroke="black"/><line x1="{m}" y1="{m}" x2="{m}" y2="{}" stroke="black"/>"#,
        h - m,
        w - m,
        h - m,
        h - m
    );
    for i in 0..=4 {
        let (xv, yv) = (xmax * i as f64 / 4.0, ymax * i as f64 / 4.0);
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{}" text-anchor="middle">{xv:.2}</text><text x="{}" y="{:.1}" text-anchor="end">{yv:.2}</text>"#,
            px(xv),
            h - m + 16.0,
            m - 6.0,
            py(yv) + 4.0
        );
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">{xlabel}</text><text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">{ylabel}</text>"#,
        w / 2.0,
        h - 16.0,
        h / 2.0,
        h / 2.0
    );
    for (i, (label, points)) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let d: Vec<String> = points
            .iter()
            .map(|(x, y)| format!("{:.1},{:.1}", px(*x), py(*y)))
            .collect();
        let _ = write!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"/>"#,
            d.join(" ")
        );
        for (x, y) in points {
            let _ = write!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{colour}"/>"#,
                px(*x),
                py(*y)
            );
        }
        let _ = write!(
            s,
            r#"<text x="{}" y="{}" fill="{colour}">{label}</text>"#,
            w - m - 120.0,
            m + 16.0 * i as f64
        );
    }
    s.push_str("</svg>\n");
    s
}
