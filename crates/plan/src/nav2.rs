//! Robot-facing output of a plan: the navigation actions of a plan.json as a YAML file a
//! ROS 2 node turns into Nav2 `NavigateThroughPoses` goals, and as a CSV of waypoints
//! (format: docs/nav2-export.md).
//!
//! plan.json is read through [`PlanFile`], which names only the fields used here and
//! ignores every other (others add fields to plan.json; an exporter must not break on
//! them). `tmpnav plan --nav2` converts the plan.json value it has just built, and `tmpnav
//! export` the file, through the same functions, so both write the same bytes.

use serde::{Deserialize, Serialize};

/// The `format` field of every Nav2 YAML this version writes.
pub const NAV2_FORMAT: &str = "tmpnav-nav2/1";

/// The frame every pose is in: scenario coordinates are the map frame (the occupancy
/// map's origin is the map_server origin; scenarios without a map use their own metres).
pub const MAP_FRAME: &str = "map";

/// Why a plan.json cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Not a plan.json (or a field of the wrong shape): the field path and the reason.
    #[error("{source_name}: field `{field}`: {message}")]
    Plan {
        /// The file (or a stand-in name for an in-memory plan).
        source_name: String,
        /// Field path, e.g. `actions[2].navigation.waypoints[0].pose`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The output could not be formatted.
    #[error("{0}")]
    Format(String),
}

/// The part of plan.json (docs/plan-json.md) the export reads.
#[derive(Debug, Clone, Deserialize)]
pub struct PlanFile {
    /// `tmpnav-plan/1`.
    pub format: String,
    /// The scenario file, as given to `tmpnav plan`.
    #[serde(default)]
    pub scenario: Option<String>,
    /// The problem file.
    #[serde(default)]
    pub problem: Option<String>,
    /// The plugin that costed the motions.
    #[serde(default)]
    pub plugin: Option<PluginJson>,
    /// The plan, in order.
    pub actions: Vec<ActionJson>,
}

/// `plugin` of plan.json.
#[derive(Debug, Clone, Deserialize)]
pub struct PluginJson {
    /// The plugin's name.
    #[serde(default)]
    pub name: Option<String>,
}

/// `actions[i]` of plan.json.
#[derive(Debug, Clone, Deserialize)]
pub struct ActionJson {
    /// Start time (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
    /// `(name arg …)`.
    pub text: String,
    /// The motion behind the action, for navigation actions.
    #[serde(default)]
    pub navigation: Option<NavigationJson>,
}

/// `actions[i].navigation` of plan.json.
#[derive(Debug, Clone, Deserialize)]
pub struct NavigationJson {
    /// Region the motion starts in.
    pub from: String,
    /// Goal region.
    pub to: String,
    /// The chosen instantiation of `to`.
    #[serde(default)]
    pub instantiation: Option<String>,
    /// Every node of the motion plan, start and goal included.
    pub waypoints: Vec<WaypointJson>,
}

/// `actions[i].navigation.waypoints[j]` of plan.json.
#[derive(Debug, Clone, Deserialize)]
pub struct WaypointJson {
    /// Roadmap node, if any.
    #[serde(default)]
    pub node: Option<u64>,
    /// `[x, y, θ]`.
    pub pose: [f64; 3],
    /// 3×3 over `(x, y, θ)`, row by row.
    pub covariance: [[f64; 3]; 3],
}

impl PlanFile {
    /// Reads plan.json text; `name` names the file in errors.
    pub fn from_json(text: &str, name: &str) -> Result<PlanFile, ExportError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let plan: PlanFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            ExportError::Plan {
                source_name: name.to_owned(),
                field,
                message: format!("{inner} (line {}, column {})", inner.line(), inner.column()),
            }
        })?;
        plan.check(name)?;
        Ok(plan)
    }

    /// A plan.json value built in memory (`tmpnav plan --nav2`).
    pub fn from_value(value: &serde_json::Value, name: &str) -> Result<PlanFile, ExportError> {
        PlanFile::from_json(&value.to_string(), name)
    }

    fn check(&self, name: &str) -> Result<(), ExportError> {
        let bad = |field: String, message: &str| ExportError::Plan {
            source_name: name.to_owned(),
            field,
            message: message.to_owned(),
        };
        if self.format != crate::PLAN_FORMAT {
            return Err(bad(
                "format".to_owned(),
                &format!(
                    "`{}` is not a plan this tmpnav reads (expected `{}`)",
                    self.format,
                    crate::PLAN_FORMAT
                ),
            ));
        }
        for (i, action) in self.actions.iter().enumerate() {
            let Some(nav) = &action.navigation else {
                continue;
            };
            if nav.waypoints.is_empty() {
                return Err(bad(
                    format!("actions[{i}].navigation.waypoints"),
                    "a motion plan needs at least one waypoint",
                ));
            }
            for (j, w) in nav.waypoints.iter().enumerate() {
                if w.pose
                    .iter()
                    .chain(w.covariance.iter().flatten())
                    .any(|v| !v.is_finite())
                {
                    return Err(bad(
                        format!("actions[{i}].navigation.waypoints[{j}]"),
                        "poses and covariances must be finite",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The Nav2 YAML document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nav2Plan {
    /// [`NAV2_FORMAT`].
    pub format: String,
    /// [`MAP_FRAME`]: the `header.frame_id` of every pose.
    pub frame_id: String,
    /// The scenario the plan was made in (as plan.json gives it).
    pub scenario: Option<String>,
    /// The problem file.
    pub problem: Option<String>,
    /// The plugin that costed the motions.
    pub plugin: Option<String>,
    /// One entry per navigation action, in plan order.
    pub actions: Vec<Nav2Action>,
}

/// One navigation action: one `NavigateThroughPoses` goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Nav2Action {
    /// Index of the action in plan.json's `actions`.
    pub index: usize,
    /// `(name arg …)`, as in the IPC plan.
    pub action: String,
    /// Planned start time (s).
    pub start: f64,
    /// Planned duration (s).
    pub duration: f64,
    /// Region the motion starts in.
    pub from: String,
    /// Goal region.
    pub to: String,
    /// The chosen instantiation of `to`.
    pub instantiation: Option<String>,
    /// Where the plan expects the robot to be, with the belief it starts from.
    pub start_pose: PoseWithCovariance,
    /// The goal's poses: every waypoint after the start, the last one the goal (for a
    /// motion of one waypoint, that waypoint: the robot is already there).
    pub poses: Vec<PoseWithCovariance>,
}

/// `geometry_msgs/PoseWithCovariance`, plus the roadmap node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// `geometry_msgs/Pose`.
    pub pose: Pose,
    /// Row-major 6×6 over `(x, y, z, roll, pitch, yaw)`: the plan's 3×3 over `(x, y, θ)`
    /// in rows/columns 0, 1, 5; zero elsewhere (a planar robot).
    pub covariance: Vec<f64>,
    /// The roadmap node of the waypoint, if any.
    pub node: Option<u64>,
}

/// `geometry_msgs/Pose`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// `geometry_msgs/Point` (z = 0).
    pub position: Point,
    /// `geometry_msgs/Quaternion` of a rotation by θ about z.
    pub orientation: Quaternion,
}

/// `geometry_msgs/Point`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
    /// m (always 0).
    pub z: f64,
}

/// `geometry_msgs/Quaternion`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// 0 for a rotation about z.
    pub x: f64,
    /// 0 for a rotation about z.
    pub y: f64,
    /// sin(θ/2).
    pub z: f64,
    /// cos(θ/2).
    pub w: f64,
}

/// Where the plan's (x, y, θ) go in ROS's (x, y, z, roll, pitch, yaw).
const ROS_INDEX: [usize; 3] = [0, 1, 5];

fn pose_with_covariance(w: &WaypointJson) -> PoseWithCovariance {
    let [x, y, theta] = w.pose;
    let mut covariance = vec![0.0; 36];
    for (i, row) in w.covariance.iter().enumerate() {
        for (j, value) in row.iter().enumerate() {
            covariance[ROS_INDEX[i] * 6 + ROS_INDEX[j]] = *value;
        }
    }
    PoseWithCovariance {
        pose: Pose {
            position: Point { x, y, z: 0.0 },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: (theta / 2.0).sin(),
                w: (theta / 2.0).cos(),
            },
        },
        covariance,
        node: w.node,
    }
}

/// The Nav2 document of a plan.
pub fn nav2_plan(plan: &PlanFile) -> Nav2Plan {
    let actions = plan
        .actions
        .iter()
        .enumerate()
        .filter_map(|(index, action)| {
            let nav = action.navigation.as_ref()?;
            let start = nav.waypoints.first()?;
            let goals = if nav.waypoints.len() > 1 {
                &nav.waypoints[1..]
            } else {
                &nav.waypoints[..]
            };
            Some(Nav2Action {
                index,
                action: action.text.clone(),
                start: action.start,
                duration: action.duration,
                from: nav.from.clone(),
                to: nav.to.clone(),
                instantiation: nav.instantiation.clone(),
                start_pose: pose_with_covariance(start),
                poses: goals.iter().map(pose_with_covariance).collect(),
            })
        })
        .collect();
    Nav2Plan {
        format: NAV2_FORMAT.to_owned(),
        frame_id: MAP_FRAME.to_owned(),
        scenario: plan.scenario.clone(),
        problem: plan.problem.clone(),
        plugin: plan.plugin.as_ref().and_then(|p| p.name.clone()),
        actions,
    }
}

/// The Nav2 document as YAML text.
pub fn nav2_yaml(plan: &PlanFile) -> Result<String, ExportError> {
    let body = serde_yaml_ng::to_string(&nav2_plan(plan))
        .map_err(|e| ExportError::Format(format!("Nav2 YAML: {e}")))?;
    Ok(format!(
        "# tmpnav plan for Nav2 (format {NAV2_FORMAT}, docs/nav2-export.md): one \
         NavigateThroughPoses goal per action, poses in frame `{MAP_FRAME}`\n{body}"
    ))
}

/// One row of the waypoint CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaypointRow {
    /// Index of the action in plan.json's `actions`.
    pub action_index: usize,
    /// `(name arg …)`.
    pub action: String,
    /// Index of the waypoint in the motion plan (0 = its start).
    pub waypoint: usize,
    /// Roadmap node, if any.
    pub node: Option<u64>,
    /// m.
    pub x: f64,
    /// m.
    pub y: f64,
    /// rad.
    pub theta: f64,
    /// Covariance, row by row over (x, y, θ).
    pub cov_xx: f64,
    /// Covariance (x, y).
    pub cov_xy: f64,
    /// Covariance (x, θ).
    pub cov_xtheta: f64,
    /// Covariance (y, x).
    pub cov_yx: f64,
    /// Covariance (y, y).
    pub cov_yy: f64,
    /// Covariance (y, θ).
    pub cov_ytheta: f64,
    /// Covariance (θ, x).
    pub cov_thetax: f64,
    /// Covariance (θ, y).
    pub cov_thetay: f64,
    /// Covariance (θ, θ).
    pub cov_thetatheta: f64,
}

/// Every waypoint of every navigation action, start waypoints included.
pub fn waypoint_rows(plan: &PlanFile) -> Vec<WaypointRow> {
    let mut rows = Vec::new();
    for (action_index, action) in plan.actions.iter().enumerate() {
        let Some(nav) = &action.navigation else {
            continue;
        };
        for (waypoint, w) in nav.waypoints.iter().enumerate() {
            let c = &w.covariance;
            rows.push(WaypointRow {
                action_index,
                action: action.text.clone(),
                waypoint,
                node: w.node,
                x: w.pose[0],
                y: w.pose[1],
                theta: w.pose[2],
                cov_xx: c[0][0],
                cov_xy: c[0][1],
                cov_xtheta: c[0][2],
                cov_yx: c[1][0],
                cov_yy: c[1][1],
                cov_ytheta: c[1][2],
                cov_thetax: c[2][0],
                cov_thetay: c[2][1],
                cov_thetatheta: c[2][2],
            });
        }
    }
    rows
}

/// The waypoint CSV (a header row, then [`waypoint_rows`]).
pub fn waypoints_csv(plan: &PlanFile) -> Result<String, ExportError> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in waypoint_rows(plan) {
        writer
            .serialize(row)
            .map_err(|e| ExportError::Format(format!("waypoint CSV: {e}")))?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|e| ExportError::Format(format!("waypoint CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| ExportError::Format(format!("waypoint CSV: {e}")))
}
