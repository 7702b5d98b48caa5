//! Separate versus combined planning (the paper's §5): config2's task plan costed
//! afterwards by config3's motion planner, against config3 planning task and motion
//! together, at the scenario's odometry noise and scaled up.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::{Value, json};
use tmpnav_plan::PlanRun;
use tmpnav_task::attachment::{Attachment, Call};

use crate::measure::{fmt_total, plan_once};
use crate::{Bench, root};

/// Runs the comparison and writes its section.
pub(crate) fn run(bench: &mut Bench) -> Result<()> {
    let Bench {
        settings,
        out_dir,
        office,
        report,
        json_rows,
        bar,
        ..
    } = bench;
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
            std::fs::write(&path, scaled_odometry(office, noise)?)?;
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
/// is the plan's metric under config3, from the grounded task's own action costs: the plan
/// replayed in the task model with config3's answers as the indirect values (the step
/// costs the search adds up, so it compares with the combined plan's metric as is).
fn cost_afterwards(run: &PlanRun, motion: &dyn Attachment) -> Result<f64, String> {
    let task = &run.task;
    let mut belief = motion.initial_state().map_err(|e| e.to_string())?;
    let mut world = task.init.clone();
    let mut total = task
        .metric_cost(&world, 0.0, 0)
        .ok_or("the metric is undefined in the initial state")?;
    for (length, step) in run.plan.steps.iter().enumerate() {
        let op = &task.operators[step.op];
        let mut values = None;
        if op.attachment_trigger.is_some() && op.calls_attachment {
            let (args, trigger_args) = task.call_arguments(op);
            let answer = motion
                .evaluate(&Call {
                    action: &op.name,
                    args: &args,
                    trigger_args: &trigger_args,
                    state: &belief,
                    is_heuristic: false,
                })
                .map_err(|e| e.to_string())?;
            if !answer.feasible {
                return Err(format!("{} infeasible under config3", op.display_name()));
            }
            values = Some(answer.values);
            belief = answer.state;
        }
        let transition = task
            .apply(op, &world, values.as_deref())
            .map_err(|why| format!("{} not applicable in replay: {why:?}", op.display_name()))?;
        total += task
            .step_cost(&world, step.start, length, &transition)
            .ok_or_else(|| format!("{}: the metric is undefined after it", op.display_name()))?;
        world = transition.state;
    }
    Ok(total)
}
