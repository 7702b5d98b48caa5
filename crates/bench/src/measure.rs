//! One planning run of the benchmark and how its measurements are summarised: the run
//! itself (a [`Session`] and the task search), medians over seeds, table cells.

use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use serde_json::{Value, json};
use tmpnav_plan::{PlanError, PlanRun, Session, load_problem};
use tmpnav_task::search::{Options, SearchKind};

use crate::root;

/// The weight of the satisficing task search.
pub(crate) const WASTAR_WEIGHT: f64 = 2.0;

/// One planning run's measurements.
#[derive(Clone)]
pub(crate) struct Measure {
    pub(crate) ok: bool,
    pub(crate) note: String,
    pub(crate) time: f64,
    pub(crate) cost: f64,
    pub(crate) length: f64,
    pub(crate) trace: f64,
    /// The time limit (s) when the run stopped at it.
    pub(crate) limit_hit: Option<f64>,
}

/// The task search of a run: A* (optimal over the plugin's answers) or weighted A*
/// (satisficing, as the paper's POPF-TIF is), both with LM-cut.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum TaskSearch {
    AStar,
    WeightedAStar,
}

impl TaskSearch {
    pub(crate) fn name(self) -> &'static str {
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

pub(crate) fn plan_once(
    plugin: &str,
    scenario: &Path,
    problem: &Path,
    params: &[(&str, String)],
    limit: Duration,
) -> Result<(Measure, Option<(Session, PlanRun)>)> {
    plan_with(plugin, scenario, problem, params, TaskSearch::AStar, limit)
}

pub(crate) fn plan_with(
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
        limit_hit: None,
    };
    let limited = |clock: Instant| Measure {
        note: format!("> {} s", limit.as_secs()),
        limit_hit: Some(limit.as_secs_f64()),
        ..failed(String::new(), clock)
    };
    let session = match Session::start(plugin, scenario, &params, false) {
        Ok(s) => s,
        Err(PlanError::Unsolvable(m)) => return Ok((failed(short(&m), clock), None)),
        Err(e) => bail!("{plugin}: {e}"),
    };
    let options = task_search.options(limit);
    match session.plan(&domain, &problem, &options) {
        Ok(run) if run.status.stopped_early() => Ok((limited(clock), None)),
        Ok(run) => {
            let m = Measure {
                ok: true,
                note: run.status.as_str().to_owned(),
                time: (run.timings.create + run.timings.total).as_secs_f64(),
                cost: run.plan.metric,
                length: run.path_length(),
                trace: run.final_trace().unwrap_or(f64::NAN),
                limit_hit: None,
            };
            Ok((m, Some((session, run))))
        }
        Err(PlanError::Limit(_)) => Ok((limited(clock), None)),
        Err(PlanError::Unsolvable(m)) => Ok((failed(short(&m), clock), None)),
        Err(e) => bail!("{plugin}: {e}"),
    }
}

pub(crate) fn short(message: &str) -> String {
    if message.contains("cannot be met") {
        "infeasible (η)".to_owned()
    } else if message.contains("reach") {
        "unreachable".to_owned()
    } else {
        "no plan".to_owned()
    }
}

pub(crate) fn median(values: &mut [f64]) -> f64 {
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
pub(crate) fn summary(runs: &[Measure], field: fn(&Measure) -> f64) -> (f64, f64, f64) {
    let mut v: Vec<f64> = runs.iter().filter(|m| m.ok).map(field).collect();
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (median(&mut v), lo, hi)
}

pub(crate) fn fmt_cell(runs: &[Measure], field: fn(&Measure) -> f64, digits: usize) -> String {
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

pub(crate) fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// The baseline's (bfs) median time over ours (exact) under the same task search, from the
/// same run; "–" when either has no successful run.
pub(crate) fn baseline_over_ours(bfs: f64, exact: f64, exact_limit: Option<f64>) -> String {
    if bfs.is_finite() && exact.is_finite() && exact > 0.0 {
        format!("{:.3}", bfs / exact)
    } else if let (true, Some(limit)) = (bfs.is_finite(), exact_limit) {
        // Every exact run hit its limit: its time is above it, the ratio below this.
        format!("< {:.3}", bfs / limit)
    } else {
        "–".to_owned()
    }
}

/// The time limit every run of `runs` stopped at, when all did (their time is then only
/// known to be above it).
pub(crate) fn all_limited(runs: &[Measure]) -> Option<f64> {
    let first = runs.first()?.limit_hit?;
    runs.iter().all(|m| m.limit_hit.is_some()).then_some(first)
}

pub(crate) fn runs_json(runs: &[Measure]) -> Value {
    Value::Array(
        runs.iter()
            .map(|m| json!({"ok": m.ok, "note": m.note, "time_s": m.time, "cost": m.cost, "path_length": m.length, "final_trace": m.trace}))
            .collect(),
    )
}

pub(crate) fn fmt_total(total: &Result<f64, String>) -> String {
    match total {
        Ok(t) => format!("{t:.2}"),
        Err(e) => e.clone(),
    }
}
