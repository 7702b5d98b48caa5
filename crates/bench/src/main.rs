//! `bench-configs`: the experiments of the paper's §5 on our scenarios, in one process
//! (the four plugins are loaded one after another through `tmpnav-host`: the runtime swap).
//! Run by `cargo xtask bench-configs [--quick]`; writes `target/bench/configs.json`,
//! `target/bench/*.svg` and a markdown report on stdout.
//!
//! One module per experiment: [`table1`] (the paper's Table 1 grid), [`separate`]
//! (separate versus combined planning), [`routes`] (config1 against config4 on one
//! cubicle, executed), [`execution`] (the office c4 plans executed, with predicted
//! success), [`willow`]; [`measure`] runs one plan and summarises runs, [`plots`] draws.

mod execution;
mod measure;
mod plots;
mod routes;
mod separate;
mod table1;
mod willow;

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::{Value, json};

use std::fmt::Write as _;

use crate::measure::peak_rss_mib;

/// Relative pruning slack ε of config4's exact search in this benchmark: the plugins'
/// default, so the benchmark measures what `--motion-search exact` ships (a cost within
/// `(1 + ε)^H` of the optimum on the roadmap, plugins/belief's "Steps").
pub(crate) const EXACT_EPSILON: f64 = tmpnav_plan::belief_defaults::EPSILON;
/// Time limit of the exact-search A* runs of config4 in the full grid: A* expands
/// 10^3–10^4 beliefs there and each needs its own exact search, so those runs mostly
/// show how far that combination is from practical.
pub(crate) const EXACT_ASTAR_LIMIT: Duration = Duration::from_secs(20);
/// The same limit in `--quick` (one seed, c = 2, d = 1 and 1.5).
pub(crate) const QUICK_EXACT_ASTAR_LIMIT: Duration = Duration::from_secs(4);

/// What `--quick` or the full run measures.
pub(crate) struct Settings {
    /// Whether this is the `--quick` run (one seed, fewer cells, shorter limits).
    pub(crate) quick: bool,
    /// Roadmap seeds of each Table 1 cell.
    pub(crate) seeds: Vec<u64>,
    /// Roadmap densities (samples per m² of free space).
    pub(crate) densities: Vec<f64>,
    /// Numbers of cubicles (the office problems `c{n}.pddl`).
    pub(crate) cubicles: Vec<usize>,
    /// Time limit of one planning run.
    pub(crate) limit: Duration,
}

/// The run's shared state: what it measures, where it writes, the report so far.
pub(crate) struct Bench {
    pub(crate) settings: Settings,
    pub(crate) out_dir: PathBuf,
    pub(crate) office: PathBuf,
    pub(crate) willow: PathBuf,
    /// The markdown report, printed at the end.
    pub(crate) report: String,
    /// The rows of `configs.json`.
    pub(crate) json_rows: Vec<Value>,
    /// Progress; per-run lines are printed with it suspended, so they do not draw over it.
    pub(crate) bar: ProgressBar,
}

/// The workspace root.
pub(crate) fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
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
    // Per cell: four searches with every seed, for config1 and for config4.
    let table_cells = cells * 2 * 4 * settings.seeds.len();
    let bar = ProgressBar::new((table_cells + 3 + 2 + 2 + 4) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} ({elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut bench = Bench {
        settings,
        out_dir: out_dir.clone(),
        office,
        willow,
        report: String::new(),
        json_rows: Vec::new(),
        bar,
    };
    let peak_cell = table1::run(&mut bench)?;
    separate::run(&mut bench)?;
    routes::run(&mut bench)?;
    let c4 = root().join("domains/office/c4.pddl");
    execution::execution_row(
        &bench.settings,
        &bench.office,
        &c4,
        &mut bench.report,
        &mut bench.json_rows,
        &bench.bar,
    )?;
    willow::run(&mut bench)?;
    let Bench {
        settings,
        mut report,
        json_rows,
        bar,
        ..
    } = bench;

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
