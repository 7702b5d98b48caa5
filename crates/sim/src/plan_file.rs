//! Reading the [`Mission`] out of a `plan.json` written by `tmpnav plan`
//! (format `tmpnav-plan/1`, docs/plan-json.md).
//!
//! Only what execution needs is read, and anything else in the file is ignored: `scenario`
//! (the scenario file), `parameters.step_length` and `parameters.update_at` (the values the
//! plan was made with, which may override the scenario's), `start` (the start belief),
//! `plugin.name` (the configuration, for reports) and, per action with a `navigation`
//! object, its goal region `to` and its `waypoints` (`pose`, `covariance` at every node,
//! start node included). Errors name the file, the field path and the line:column.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Point2, Vector3};
use serde::Deserialize;
use tmpnav_ekf::{Belief, UpdateAt};

use crate::mission::{Leg, Mission, PlannedNode};

/// The plan format this reader understands.
pub const PLAN_FORMAT: &str = "tmpnav-plan/1";

/// Why a plan file cannot be executed.
#[derive(Debug, thiserror::Error)]
pub enum PlanFileError {
    /// The file cannot be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The plan file.
        path: PathBuf,
        /// The underlying error (in the message, so not also a `source`).
        cause: std::io::Error,
    },
    /// The JSON is malformed or a field has the wrong shape.
    #[error("{path}:{line}:{column}: field `{field}`: {message}")]
    Syntax {
        /// The plan file.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Field path, e.g. `actions[2].navigation.waypoints[0].pose`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The fields parse but their values cannot be executed.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The plan file.
        path: PathBuf,
        /// Field path.
        field: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Debug, Deserialize)]
struct PlanJson {
    #[serde(default)]
    format: Option<String>,
    scenario: String,
    #[serde(default)]
    plugin: Option<PluginJson>,
    parameters: ParametersJson,
    start: StartJson,
    actions: Vec<ActionJson>,
}

#[derive(Debug, Deserialize)]
struct PluginJson {
    #[serde(default)]
    name: Option<String>,
}

#[derive(Debug, Deserialize)]
struct ParametersJson {
    step_length: f64,
    #[serde(default = "default_update_at")]
    update_at: String,
}

fn default_update_at() -> String {
    "nodes".to_owned()
}

#[derive(Debug, Deserialize)]
struct StartJson {
    mean: [f64; 3],
    covariance: [[f64; 3]; 3],
}

#[derive(Debug, Deserialize)]
struct ActionJson {
    #[serde(default)]
    text: Option<String>,
    action: String,
    #[serde(default)]
    args: Vec<String>,
    #[serde(default)]
    navigation: Option<NavigationJson>,
}

#[derive(Debug, Deserialize)]
struct NavigationJson {
    to: String,
    waypoints: Vec<WaypointJson>,
}

#[derive(Debug, Deserialize)]
struct WaypointJson {
    pose: [f64; 3],
    covariance: [[f64; 3]; 3],
}

/// A plan file, read: the mission and how it was planned.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFile {
    /// The scenario file, resolved (see [`read_plan_file`]).
    pub scenario: PathBuf,
    /// The configuration (plugin name), when the file names it.
    pub config: Option<String>,
    /// Step length the plan was made with (m).
    pub step_length: f64,
    /// Update policy the plan was made with.
    pub update_at: UpdateAt,
    /// The start belief and the navigation legs.
    pub mission: Mission,
}

impl PlanFile {
    /// A plan given as a JSON value (e.g. `tmpnav_plan::plan_json` in process); `name`
    /// stands for the file in error messages, and a relative scenario path is taken
    /// relative to the current directory.
    pub fn from_value(value: &serde_json::Value, name: &str) -> Result<PlanFile, PlanFileError> {
        parse_plan_json(&value.to_string(), Path::new(name), Path::new("."))
    }

    /// Executes the plan in `scenario` (the one [`PlanFile::scenario`] names, loaded by the
    /// caller) with the plan's step length and update policy.
    pub fn execute(
        &self,
        scenario: &tmpnav_world::Scenario,
        monte_carlo: &crate::MonteCarlo,
    ) -> Result<crate::Report, crate::SimError> {
        let simulator =
            crate::Simulator::new(scenario, self.mission.clone(), self.sim_options(scenario))?;
        monte_carlo.execute(&simulator)
    }

    /// Execution options for this plan in `scenario`: the scenario's, with the step
    /// length and update policy the plan was made with.
    pub fn sim_options(&self, scenario: &tmpnav_world::Scenario) -> crate::SimOptions {
        let mut options = crate::SimOptions::from_scenario(scenario);
        options.step_length = self.step_length;
        options.update_at = self.update_at;
        options
    }
}

fn matrix(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| rows[i][j])
}

/// Reads `path`. A relative `scenario` is taken relative to the current directory when
/// that file exists (plan.json records the path as `tmpnav plan` was given it), otherwise
/// relative to the plan file's directory.
pub fn read_plan_file(path: &Path) -> Result<PlanFile, PlanFileError> {
    let text = std::fs::read_to_string(path).map_err(|cause| PlanFileError::Io {
        path: path.to_owned(),
        cause,
    })?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    parse_plan_json(&text, path, base)
}

/// Parses plan JSON `text`; `path` names the file in errors and `base_dir` resolves a
/// relative scenario path that does not exist relative to the current directory.
pub fn parse_plan_json(
    text: &str,
    path: &Path,
    base_dir: &Path,
) -> Result<PlanFile, PlanFileError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let plan: PlanJson = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        syntax(path, field, &inner)
    })?;
    de.end().map_err(|e| syntax(path, ".".to_owned(), &e))?;
    let invalid = |field: &str, message: String| PlanFileError::Invalid {
        path: path.to_owned(),
        field: field.to_owned(),
        message,
    };
    if let Some(format) = &plan.format
        && format != PLAN_FORMAT
    {
        return Err(invalid(
            "format",
            format!("`{format}` is not supported (this version reads `{PLAN_FORMAT}`)"),
        ));
    }
    let step_length = plan.parameters.step_length;
    if !step_length.is_finite() || step_length <= 0.0 {
        return Err(invalid(
            "parameters.step_length",
            format!("must be finite and > 0, got {step_length}"),
        ));
    }
    let update_at = match plan.parameters.update_at.as_str() {
        "nodes" => UpdateAt::Nodes,
        "steps" => UpdateAt::Steps,
        other => {
            return Err(invalid(
                "parameters.update_at",
                format!("`{other}` is neither `nodes` nor `steps`"),
            ));
        }
    };
    let mean = Vector3::from(plan.start.mean);
    let cov = matrix(&plan.start.covariance);
    if !mean.iter().chain(cov.iter()).all(|v| v.is_finite()) {
        return Err(invalid(
            "start",
            "mean and covariance must be finite".to_owned(),
        ));
    }
    let mut legs = Vec::new();
    for (i, action) in plan.actions.iter().enumerate() {
        let Some(nav) = &action.navigation else {
            continue;
        };
        if nav.waypoints.is_empty() {
            return Err(invalid(
                &format!("actions[{i}].navigation.waypoints"),
                "a navigation action needs at least its start waypoint".to_owned(),
            ));
        }
        let mut nodes = Vec::with_capacity(nav.waypoints.len());
        for (j, w) in nav.waypoints.iter().enumerate() {
            let covariance = matrix(&w.covariance);
            if !w
                .pose
                .iter()
                .chain(covariance.iter())
                .all(|v| v.is_finite())
            {
                return Err(invalid(
                    &format!("actions[{i}].navigation.waypoints[{j}]"),
                    "pose and covariance must be finite".to_owned(),
                ));
            }
            nodes.push(PlannedNode {
                position: Point2::new(w.pose[0], w.pose[1]),
                covariance: Some(covariance),
            });
        }
        let text = action
            .text
            .clone()
            .unwrap_or_else(|| format!("({} {})", action.action, action.args.join(" ")));
        legs.push(Leg {
            action: text,
            goal_region: nav.to.clone(),
            nodes,
        });
    }
    if legs.is_empty() {
        return Err(invalid(
            "actions",
            "no action has a navigation (motion plan) to execute".to_owned(),
        ));
    }
    let scenario = PathBuf::from(&plan.scenario);
    let scenario = if scenario.is_absolute() || scenario.exists() {
        scenario
    } else {
        base_dir.join(scenario)
    };
    Ok(PlanFile {
        scenario,
        config: plan.plugin.and_then(|p| p.name),
        step_length,
        update_at,
        mission: Mission {
            start: Belief::new(mean, cov),
            legs,
        },
    })
}

fn syntax(path: &Path, field: String, e: &serde_json::Error) -> PlanFileError {
    let message = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    PlanFileError::Syntax {
        path: path.to_owned(),
        line: e.line(),
        column: e.column(),
        field,
        message: message.strip_suffix(&suffix).unwrap_or(&message).to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLAN: &str = r#"{
      "format": "tmpnav-plan/1",
      "scenario": "no/such/office.json",
      "plugin": {"name": "config4", "version": "1.0"},
      "parameters": {"step_length": 0.25, "update_at": "steps", "density": 1.5},
      "start": {"mean": [1, 2, 0.5], "covariance": [[0.01,0,0],[0,0.01,0],[0,0,0.0025]]},
      "actions": [
        {"action": "goto_region", "args": ["s", "c4"], "text": "(goto_region s c4)",
         "navigation": {"from": "s", "to": "c4", "waypoints": [
            {"node": 0, "pose": [1, 2, 0.5], "covariance": [[0.01,0,0],[0,0.01,0],[0,0,0.0025]]},
            {"node": 7, "pose": [4, 6, 0.9], "covariance": [[0.02,0,0],[0,0.03,0],[0,0,0.004]]}
         ]}},
        {"action": "inspect", "args": ["c4"], "navigation": null}
      ]
    }"#;

    #[test]
    fn reads_what_execution_needs() {
        let plan = parse_plan_json(PLAN, Path::new("p.json"), Path::new("/plans")).unwrap();
        assert_eq!(plan.scenario, PathBuf::from("/plans/no/such/office.json"));
        assert_eq!(plan.config.as_deref(), Some("config4"));
        assert_eq!(plan.step_length, 0.25);
        assert_eq!(plan.update_at, UpdateAt::Steps);
        assert_eq!(plan.mission.legs.len(), 1);
        let leg = &plan.mission.legs[0];
        assert_eq!(leg.goal_region, "c4");
        assert_eq!(leg.action, "(goto_region s c4)");
        assert_eq!(leg.nodes[1].position, Point2::new(4.0, 6.0));
        assert_eq!(leg.nodes[1].covariance.unwrap()[(1, 1)], 0.03);
        assert_eq!(plan.mission.start.mean, Vector3::new(1.0, 2.0, 0.5));
    }

    #[test]
    fn a_json_value_reads_like_the_file() {
        let value: serde_json::Value = serde_json::from_str(PLAN).unwrap();
        let from_value = PlanFile::from_value(&value, "config4 plan").unwrap();
        let from_text = parse_plan_json(PLAN, Path::new("p.json"), Path::new(".")).unwrap();
        assert_eq!(from_value, from_text);
    }

    #[test]
    fn errors_name_the_field_and_position() {
        let bad = PLAN.replace(r#""pose": [4, 6, 0.9]"#, r#""pose": [4, "six", 0.9]"#);
        let err = parse_plan_json(&bad, Path::new("p.json"), Path::new(".")).unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("p.json:"), "{text}");
        assert!(
            text.contains("actions[0].navigation.waypoints[1].pose"),
            "{text}"
        );
        let bad = PLAN.replace(r#""update_at": "steps""#, r#""update_at": "often""#);
        let text = parse_plan_json(&bad, Path::new("p.json"), Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(text.contains("parameters.update_at"), "{text}");
        let bad = PLAN.replace("tmpnav-plan/1", "tmpnav-plan/9");
        assert!(parse_plan_json(&bad, Path::new("p.json"), Path::new(".")).is_err());
        let truncated = &PLAN[..PLAN.len() / 2];
        let text = parse_plan_json(truncated, Path::new("p.json"), Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(text.contains("p.json:"), "{text}");
    }
}
