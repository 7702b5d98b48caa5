//! The paper's Table 1 grid: config1 and config4 on the office for every density and
//! number of cubicles, bfs and exact motion searches under A* and weighted A*, beside the
//! paper's times and costs.

use std::fmt::Write as _;

use anyhow::Result;
use serde_json::json;

use crate::measure::{
    Measure, TaskSearch, WASTAR_WEIGHT, all_limited, baseline_over_ours, fmt_cell, peak_rss_mib,
    plan_with, runs_json, summary,
};
use crate::plots::write_time_plot;
use crate::{Bench, EXACT_ASTAR_LIMIT, EXACT_EPSILON, QUICK_EXACT_ASTAR_LIMIT, root};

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

/// Runs the grid and writes its section; returns the peak resident memory (MiB) and the
/// run during which it was first reached.
pub(crate) fn run(bench: &mut Bench) -> Result<(f64, String)> {
    let Bench {
        settings,
        out_dir,
        office,
        report,
        json_rows,
        bar,
        ..
    } = bench;
    let mut peak_cell = (0.0f64, String::new());
    // --- Table 1 ---
    let _ = writeln!(
        report,
        "## Table 1: office, planning time (s, plugin create included) and cost; median [min–max] over seeds {:?}; LM-cut; config4's A* proves what plan.json's `optimality_not_proven` says (with bfs one walk per action and a dominance proven for the next action only; with exact every walk on the roadmap, planned edge by edge, within (1 + ε)^H), wA* (w = {WASTAR_WEIGHT}) is satisficing like the paper's POPF-TIF; time limit {} s per run ({} s for config4 exact A*); config4's exact search at the plugins' defaults (stepwise, ε = {EXACT_EPSILON}, no collision budget)\n",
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
                    // Every variant with every seed: ratios are paired by seed.
                    for &seed in &settings.seeds {
                        let label = format!(
                            "{plugin} d={d} c={c} {search} {} seed {seed}",
                            task_search.name()
                        );
                        bar.set_message(label.clone());
                        let params = vec![
                            ("density", d.to_string()),
                            // The paper's Table 1 grid: uniform samples at density d only,
                            // whatever the scenario's passage_width.
                            ("passage_width", "0".to_owned()),
                            ("seed", seed.to_string()),
                            ("search", search.to_owned()),
                        ];
                        let mut limit = settings.limit;
                        if search == "exact" && plugin != "config1" {
                            // The plugins' defaults (what `--motion-search exact`
                            // ships), with a shorter limit for A*.
                            if task_search == TaskSearch::AStar {
                                limit = limit.min(if settings.quick {
                                    QUICK_EXACT_ASTAR_LIMIT
                                } else {
                                    EXACT_ASTAR_LIMIT
                                });
                            }
                        }
                        let (m, _) =
                            plan_with(plugin, office, &problem, &params, task_search, limit)?;
                        // Printed with the bar suspended, so it does not draw over the bar;
                        // unlike `bar.println`, the line is kept when stderr is no terminal.
                        bar.suspend(|| {
                            eprintln!("{label}: {} {:.3} s cost {:.3}", m.note, m.time, m.cost);
                        });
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
                let limits: Vec<Option<f64>> = per_variant.iter().map(|r| all_limited(r)).collect();
                // A variant whose every run hit its limit is at most paper / limit faster.
                let ratio = |i: usize| match (paper, medians[i].is_finite(), limits[i]) {
                    (Some(p), true, _) => format!("{:.0}×", p.0 / medians[i]),
                    (Some(p), false, Some(limit)) => format!("< {:.1}×", p.0 / limit),
                    _ => "–".to_owned(),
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
                    ratio(0),
                    ratio(1),
                    ratio(2),
                    baseline_over_ours(medians[1], medians[2], limits[2]),
                    baseline_over_ours(medians[0], medians[3], limits[3]),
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

    Ok(peak_cell)
}
