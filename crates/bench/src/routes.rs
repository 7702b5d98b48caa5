//! config1 against config4 on one cubicle: the routes each chooses (goal covariance, path
//! length, share driven near a landmark), drawn, and each plan executed in simulation.

use std::fmt::Write as _;
use std::time::Duration;

use anyhow::Result;
use serde_json::json;
use tmpnav_plan::{PlanRun, Session, draw_routes};
use tmpnav_task::search::Options;

use crate::measure::plan_once;
use crate::{Bench, EXACT_EPSILON, root};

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
    let d = if settings.quick { 1.0 } else { 1.5 };
    bar.set_message("config1 vs config4, one cubicle");
    let single = out_dir.join("office-single-c5.pddl");
    std::fs::write(&single, single_cubicle_problem("c5"))?;
    let mut routes = Vec::new();
    let _ = writeln!(
        report,
        "## config1 vs config4: office, collect c5 then L, d = {d}, search exact (config4: ε = {EXACT_EPSILON}), one walk per action (`alternatives=cheapest`)\n"
    );
    let _ = writeln!(
        report,
        "| config | trace at c5 | path length s→c5 (m) | share near a landmark | total cost |\n|---|---|---|---|---|"
    );
    // The paper's BFS builds one path tree whatever the cost, so under `bfs` both
    // configurations choose among the same routes; `exact` lets each find its own.
    for plugin in ["config1", "config4"] {
        // The routes each cost chooses, not the task-level optimum: one walk per action
        // (A* over Pareto fronts does not finish on the office; Table 1's exact A* cells).
        let params = vec![
            ("density", d.to_string()),
            ("search", "exact".to_owned()),
            ("alternatives", "cheapest".to_owned()),
        ];
        let limit = settings.limit.max(Duration::from_secs(60));
        let (m, run) = plan_once(plugin, office, &single, &params, limit)?;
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

    Ok(())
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
