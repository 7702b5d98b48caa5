//! `plan.json`: everything needed to reproduce and to check a run (docs/plan-json.md).

use std::path::Path;

use serde_json::{Value, json};
use tmpnav_task::search::Options;
use tmpnav_world::{Connection, Observations, UpdateAt};

use crate::run::{PlanRun, Session};

/// The `format` field of every plan.json this version writes.
pub const PLAN_FORMAT: &str = "tmpnav-plan/1";

/// Trajectories behind the predicted success written to plan.json (`tmpnav_sim::predict`,
/// seed [`PREDICTION_SEED`]): a standard error of at most 0.011 on each rate.
pub const PREDICTION_SAMPLES: usize = 2000;
/// The seed of those trajectories, fixed so that the same run writes the same bytes.
pub const PREDICTION_SEED: u64 = 1;

/// Adds the predicted success (`predicted` at the top level, `predicted_success` per
/// navigation action) to a plan's JSON, for a robot that reads its sensor at every step
/// (what `tmpnav simulate` does by default). Both are `null` when the plan cannot be
/// executed (no navigation action) or the prediction fails.
fn add_prediction(value: &mut Value, session: &Session) {
    let prediction = tmpnav_sim::PlanFile::from_value(value, "plan.json")
        .ok()
        .and_then(|file| {
            tmpnav_sim::predict(
                &session.scenario,
                &file.mission,
                &tmpnav_sim::scenario_models(&session.scenario),
                file.step_length,
                tmpnav_ekf::UpdateAt::Steps,
                PREDICTION_SAMPLES,
                PREDICTION_SEED,
            )
            .ok()
        });
    let Some(map) = value.as_object_mut() else {
        return;
    };
    map.insert(
        "predicted".to_owned(),
        prediction.as_ref().map_or(Value::Null, |p| {
            json!({
                "success": p.success,
                "collision": p.collision,
                "samples": p.samples,
                "seed": PREDICTION_SEED,
                "sensing": "steps",
                "model": "lqg-mp",
            })
        }),
    );
    let mut leg = 0;
    if let Some(actions) = map.get_mut("actions").and_then(Value::as_array_mut) {
        for action in actions {
            let Some(nav) = action.get_mut("navigation").and_then(Value::as_object_mut) else {
                continue;
            };
            let p = prediction
                .as_ref()
                .and_then(|p| p.actions.get(leg).copied());
            nav.insert("predicted_success".to_owned(), json!(p));
            leg += 1;
        }
    }
}

fn matrix(c: &[f64; 9]) -> Value {
    json!([[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]])
}

/// The effective planner parameters: the scenario's, overridden by the plugin
/// parameters that name them.
fn parameters(session: &Session) -> Value {
    let p = &session.scenario.planner;
    let (k, radius) = match p.connection {
        Connection::Nearest(k) => (Some(k), None),
        Connection::Radius(r) => (None, Some(r)),
    };
    let mut value = json!({
        "density": p.density,
        "instantiations": p.instantiations,
        "k": k,
        "radius": radius,
        "step_length": p.step_length,
        "eta": p.eta,
        "search": "bfs",
        "update_at": match p.update_at { UpdateAt::Nodes => "nodes", UpdateAt::Steps => "steps" },
        "observations": match p.observations { Observations::Ml => "ml", Observations::Sampled => "sampled" },
        "seed": p.seed,
    });
    if let Some(map) = value.as_object_mut() {
        for (key, v) in &session.params {
            if key == "scenario_dir"
                || key == "log"
                || key.starts_with(tmpnav_host::reserved::RESERVED_PREFIX)
            {
                continue;
            }
            let parsed = v
                .parse::<u64>()
                .map(Value::from)
                .or_else(|_| v.parse::<f64>().map(Value::from))
                .unwrap_or_else(|_| Value::from(v.as_str()));
            if key == "k" {
                map.insert("radius".to_owned(), Value::Null);
            }
            if key == "radius" {
                map.insert("k".to_owned(), Value::Null);
            }
            map.insert(key.clone(), parsed);
        }
    }
    value
}

/// The run as plan.json.
///
/// A function of the inputs and the seed only: nothing measured on the clock (timings go
/// to stderr, or to `tmpnav plan --timings-json`) and nothing that depends on the thread
/// count, so the same run writes the same bytes (tests/tests/determinism.rs).
pub fn plan_json(
    session: &Session,
    run: &PlanRun,
    domain: &Path,
    problem: &Path,
    options: &Options,
) -> Value {
    let actions: Vec<Value> = run
        .plan
        .steps
        .iter()
        .zip(&run.nav)
        .map(|(step, nav)| {
            let op = &run.task.operators[step.op];
            let navigation = nav.as_ref().map(|n| {
                json!({
                    "from": n.from,
                    "to": n.to,
                    "instantiation": n.instantiation,
                    "alternative": n.alternative,
                    "external": n.external,
                    "bound": n.bound,
                    "values": n.values.iter().map(|(k, v)| (k.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
                    "goal_trace": n.goal_trace(),
                    "path_length": n.path_length,
                    "waypoints": n.waypoints.iter().map(|w| json!({
                        "node": w.node,
                        "pose": w.pose,
                        "covariance": matrix(&w.covariance),
                    })).collect::<Vec<_>>(),
                    "controls": n.segments.iter().map(|s| json!({
                        "turn": s.turn,
                        "heading": s.heading,
                        "length": s.length,
                        "steps": s.steps,
                        "step": s.step,
                    })).collect::<Vec<_>>(),
                })
            });
            json!({
                "start": step.start,
                "duration": step.duration,
                "action": op.name,
                "args": op.args,
                "text": op.display_name(),
                "navigation": navigation,
            })
        })
        .collect();
    let s = &run.result.stats;
    let mut value = json!({
        "format": PLAN_FORMAT,
        "tmpnav_version": env!("CARGO_PKG_VERSION"),
        "domain": domain.display().to_string(),
        "problem": problem.display().to_string(),
        "scenario": session.scenario_path.display().to_string(),
        "scenario_name": session.scenario.name,
        "plugin": {
            "name": session.info.name,
            "version": session.info.version,
            "path": session.info.path.display().to_string(),
            // What the plugin was given, but for the thread count: plan.json does not
            // depend on `--threads`.
            "params": session
                .params
                .iter()
                .filter(|(k, _)| k != tmpnav_host::reserved::THREADS)
                .map(|(k, v)| json!([k, v]))
                .collect::<Vec<_>>(),
        },
        "parameters": parameters(session),
        "seed": parameters(session).get("seed").cloned(),
        "task_search": {
            "search": format!("{:?}", options.search),
            "heuristic": run.result.heuristic,
            "weight": options.weight,
            "anytime": options.anytime,
        },
        "status": run.status.as_str(),
        "optimal_among": run.optimal_among,
        "optimality_not_proven": run.not_proven,
        "metric": run.plan.metric,
        "makespan": run.plan.makespan,
        "path_length": run.path_length(),
        "final_goal_trace": run.final_trace(),
        "start": {
            "mean": [session.scenario.start.mean.x, session.scenario.start.mean.y, session.scenario.start.mean.z],
            "covariance": matrix(&std::array::from_fn(|i| session.scenario.start.covariance[(i / 3, i % 3)])),
        },
        "stats": {
            "expanded": s.expanded,
            "generated": s.generated,
            "plugin_calls": run.calls,
            "cache_hits": s.cache_hits,
            "alternatives": s.alternatives,
            "max_alternatives": s.max_alternatives,
            "median_alternatives": s.median_alternatives(),
            "pruned_infeasible": s.pruned_infeasible,
            "pruned_dominated": s.pruned_dominated,
            "dominates_calls": s.dominates_calls,
            "ruled_out_by_bounds": s.ruled_out_by_bounds,
            "step_calls": s.step_calls,
            "median_steps_per_answer": s.median_steps(),
            "max_steps_per_answer": s.max_steps(),
            "family_calls": s.family_calls,
            "family_answers": s.family_answers,
            "stale_steps": s.stale_steps,
        },
        "actions": actions,
    });
    add_prediction(&mut value, session);
    value
}
