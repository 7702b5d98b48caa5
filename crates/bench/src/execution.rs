//! The execution row: the office c4 plans of config1 and config4 driven many times by
//! the simulated robot, beside the planner's predicted success.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

use anyhow::Result;
use indicatif::ProgressBar;
use serde_json::{Value, json};
use tmpnav_task::search::Options;

use crate::measure::{TaskSearch, plan_with};
use crate::{EXACT_EPSILON, Settings, root};

/// Runs of each plan in the execution row (issue 14).
const EXECUTION_RUNS: usize = 1000;
/// Time limit of each planning run of the execution row.
const EXECUTION_LIMIT: Duration = Duration::from_secs(600);

/// Office c4 (c3 c4 c6 c9 then L), d = 1.5, config1 and config4 with the exact motion
/// search and A* at the plugins' defaults (config4 stepwise at the default ε, no collision
/// budget: what issue 14's target names; config1 one shortest walk per action, which is
/// its optimum, its cost not depending on the belief), each plan executed [`EXECUTION_RUNS`] times with sensing at
/// every step: success, collision, predicted success, mean NEES.
pub(crate) fn execution_row(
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
        "\n## Execution: office c3 c4 c6 c9 then L, d = {d}, exact motion search at the plugins' defaults (config4 stepwise, ε = {EXACT_EPSILON}, no collision budget; config1 one shortest walk per action), A*, {runs} runs each (seed 1, sensing at every step)\n"
    );
    let _ = writeln!(
        report,
        "| config | collision budget | success | collision | predicted success | mean NEES (95% interval per node) | plan time s |\n|---|---|---|---|---|---|---|"
    );
    for plugin in ["config1", "config4"] {
        bar.set_message(format!("execution row, {plugin}"));
        let mut params = vec![("density", d.to_string()), ("search", "exact".to_owned())];
        if plugin == "config1" {
            params.push(("alternatives", "cheapest".to_owned()));
        }
        let (m, run) = plan_with(
            plugin,
            office,
            c4,
            &params,
            TaskSearch::AStar,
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
        let budget = "off".to_owned();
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
