//! Willow Garage with config1 and one to four objects, beside the paper's figures.

use std::fmt::Write as _;

use anyhow::Result;
use serde_json::json;

use crate::measure::plan_once;
use crate::plots::write_scatter;
use crate::{Bench, root};

/// Runs the Willow rows and writes their section.
pub(crate) fn run(bench: &mut Bench) -> Result<()> {
    let Bench {
        settings,
        out_dir,
        willow,
        report,
        json_rows,
        bar,
        ..
    } = bench;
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
        let (m, _) = plan_once("config1", willow, &problem, &[], settings.limit)?;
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
    Ok(())
}
