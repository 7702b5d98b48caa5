//! One simulated execution of a mission: the true robot, its sensor, the EKF and the
//! controller, step by step.

use nalgebra::{Point2, Vector2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tmpnav_ekf::{
    Belief, Control, EdgeDrive, Models, MotionNoise, SensorNoise, UpdateAt, VisibleWithinRange,
    models::{motion, observe},
    predict, update_stacked,
};
use tmpnav_world::{RegionKind, Scenario};

use crate::{
    SimError,
    controller::WaypointController,
    mission::Mission,
    stats::{nees, sample_pose, standard_normal},
};

/// Which sources of randomness the simulated world has. The filter always assumes the
/// scenario's models; switching a source off makes the truth noise-free (e.g. to check
/// that a noise-free run reproduces the plan).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrueNoise {
    /// The true start pose is drawn from the start belief (else it is the mean).
    pub start: bool,
    /// Every control is corrupted by odometry noise with covariance M(u) (α1…α4).
    pub motion: bool,
    /// Every reading is corrupted by sensor noise with covariance Q.
    pub sensor: bool,
}

impl TrueNoise {
    /// Every source on: the simulation proper.
    pub const ALL: TrueNoise = TrueNoise {
        start: true,
        motion: true,
        sensor: true,
    };
    /// Every source off: the truth follows the controls exactly.
    pub const NONE: TrueNoise = TrueNoise {
        start: false,
        motion: false,
        sensor: false,
    };
}

/// How missions are executed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Length of a straight step (m); the plan's, so that the nominal controls match.
    pub step_length: f64,
    /// When the filter applies readings (at the end of each edge, or after every step).
    pub update_at: UpdateAt,
    /// Sources of randomness of the simulated world.
    pub noise: TrueNoise,
    /// The steering controller.
    pub controller: WaypointController,
    /// Whether a collision ends the run (the robot has hit a wall; the remaining legs
    /// count as not reached). Otherwise the run goes on through the wall, which is useful
    /// only to look at where the traces would have gone.
    pub stop_on_collision: bool,
}

impl SimOptions {
    /// The scenario's step length and update policy, every noise source on, the default
    /// controller, and collisions ending the run.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        Self {
            step_length: scenario.planner.step_length,
            update_at: match scenario.planner.update_at {
                tmpnav_world::UpdateAt::Nodes => UpdateAt::Nodes,
                tmpnav_world::UpdateAt::Steps => UpdateAt::Steps,
            },
            noise: TrueNoise::ALL,
            controller: WaypointController::default(),
            stop_on_collision: true,
        }
    }
}

/// The filter's models as the scenario states them.
pub fn scenario_models(scenario: &Scenario) -> Models {
    let [alpha1, alpha2, alpha3, alpha4] = scenario.robot.alpha;
    Models {
        motion: MotionNoise {
            alpha1,
            alpha2,
            alpha3,
            alpha4,
        },
        sensor: SensorNoise {
            sigma_range: scenario.sensor.sigma_range,
            sigma_bearing: scenario.sensor.sigma_bearing,
        },
    }
}

/// Where the first collision of a run happened.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionEvent {
    /// Index of the leg being executed.
    pub leg: usize,
    /// True position of the robot's centre at the end of the colliding motion.
    pub position: [f64; 2],
}

/// The state at one node of a motion plan, after the node's update.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodeRecord {
    /// Index of the leg.
    pub leg: usize,
    /// True pose `[x, y, θ]`.
    pub truth: [f64; 3],
    /// Estimated mean `[x, y, θ]`.
    pub estimate: [f64; 3],
    /// Estimated covariance, row by row.
    pub covariance: [[f64; 3]; 3],
    /// NEES of the estimate against the truth (`null` when Σ is singular).
    pub nees: Option<f64>,
}

/// The outcome of one leg.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LegRecord {
    /// The action as in the plan.
    pub action: String,
    /// The goal region.
    pub region: String,
    /// Whether the true position was inside the goal region's polygon at the end of the
    /// leg (false when an earlier collision ended the run).
    pub reached: bool,
    /// For a cubicle that the robot started the leg outside of: whether it entered
    /// through the door (see [`Simulator`]); `null` for other legs.
    pub entered_through_door: Option<bool>,
    /// True pose at the end of the leg.
    pub truth: [f64; 3],
    /// Estimated mean at the end of the leg.
    pub estimate: [f64; 3],
    /// Distance from the true position to the leg's last planned node (m).
    pub goal_error: f64,
}

/// Everything recorded about one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    /// Index of the run (its noise stream under the master seed).
    pub run: usize,
    /// Every goal region reached and no collision.
    pub success: bool,
    /// Whether the true disc touched a wall or left the bounds.
    pub collided: bool,
    /// The first collision, if any.
    pub collision: Option<CollisionEvent>,
    /// One record per leg, in order.
    pub legs: Vec<LegRecord>,
    /// Distance from the final true position to the plan's final node (m).
    pub final_error: f64,
    /// Distance from the final true position to the final estimate (m).
    pub final_estimation_error: f64,
    /// One record per node reached (the node after each edge).
    pub nodes: Vec<NodeRecord>,
    /// The true positions, one after each control.
    pub trace: Vec<[f64; 2]>,
}

impl RunRecord {
    /// The NEES values of the run's nodes (those with a regular covariance).
    pub fn nees_values(&self) -> impl Iterator<Item = f64> + '_ {
        self.nodes.iter().filter_map(|n| n.nees)
    }
}

#[derive(Debug, Clone)]
struct PreparedEdge {
    from: Point2<f64>,
    to: Point2<f64>,
    steps: usize,
}

#[derive(Debug, Clone)]
struct PreparedLeg {
    region: usize,
    cubicle: bool,
    edges: Vec<PreparedEdge>,
    end: Point2<f64>,
}

/// Executes a [`Mission`] in a scenario, one run at a time.
///
/// Per run: the true start pose is drawn from the start belief; for every edge the
/// [`WaypointController`] computes a control from the estimate; the true robot executes
/// it corrupted by odometry noise drawn from M(u); the EKF predicts with the commanded
/// control; at the end of each edge (or after every step, per [`SimOptions::update_at`])
/// every landmark within sensor range, and in line of sight when the scenario's sensor
/// needs it, seen from the *true* position, gives a range-bearing reading with noise Q,
/// and the EKF updates with all of them stacked (known data association). After a node's
/// update the controller re-acquires the node when the estimate has moved off it
/// ([`WaypointController::arrival_tolerance`]); the node's [`NodeRecord`] is taken
/// before that, right after the update the plan predicted, and a leg's outcome after it.
///
/// **Collision**: after every control the disc swept between the previous and the new
/// true position is checked against the walls and bounds (`Scenario::robot_path_free`).
///
/// **Entered through the door**: for a leg whose goal region is a cubicle and which starts
/// outside it, the first control that carries the true centre from outside the cubicle's
/// polygon to inside must sweep the robot disc clear of every wall. The cubicle's walls
/// close it everywhere but at the door, so an entry step clear of walls passed through
/// the door gap; one that grazed the jamb or crossed a wall did not. A robot that never
/// gets in has not entered through the door.
#[derive(Debug, Clone)]
pub struct Simulator<'a> {
    scenario: &'a Scenario,
    mission: Mission,
    models: Models,
    options: SimOptions,
    legs: Vec<PreparedLeg>,
}

fn pose(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn xy(v: &Vector3<f64>) -> Point2<f64> {
    Point2::new(v.x, v.y)
}

struct RunState<'r> {
    rng: &'r mut ChaCha8Rng,
    truth: Vector3<f64>,
    estimate: Belief,
    trace: Vec<[f64; 2]>,
    collision: Option<CollisionEvent>,
}

impl<'a> Simulator<'a> {
    /// Prepares `mission` for execution in `scenario`, with the filter's models from the
    /// scenario. Fails on an unknown goal region, an empty leg or invalid models.
    pub fn new(
        scenario: &'a Scenario,
        mission: Mission,
        options: SimOptions,
    ) -> Result<Self, SimError> {
        Self::with_models(scenario, mission, options, scenario_models(scenario))
    }

    /// As [`Simulator::new`] with explicit filter models (the truth uses the same ones).
    pub fn with_models(
        scenario: &'a Scenario,
        mission: Mission,
        options: SimOptions,
        models: Models,
    ) -> Result<Self, SimError> {
        models.validate()?;
        if mission.legs.is_empty() {
            return Err(SimError::NoLegs);
        }
        let no_landmarks = VisibleWithinRange {
            landmarks: Vec::new(),
            range: 0.0,
        };
        let mut legs = Vec::with_capacity(mission.legs.len());
        for (i, leg) in mission.legs.iter().enumerate() {
            let region = scenario
                .regions
                .iter()
                .position(|r| r.name.eq_ignore_ascii_case(&leg.goal_region))
                .ok_or_else(|| SimError::UnknownRegion {
                    leg: i,
                    region: leg.goal_region.clone(),
                })?;
            let Some(last) = leg.nodes.last() else {
                return Err(SimError::EmptyLeg { leg: i });
            };
            if let Some(bad) = leg
                .nodes
                .iter()
                .position(|n| !(n.position.x.is_finite() && n.position.y.is_finite()))
            {
                return Err(SimError::NonFiniteNode { leg: i, node: bad });
            }
            let mut edges = Vec::new();
            for pair in leg.nodes.windows(2) {
                let (from, to) = (pair[0].position, pair[1].position);
                if from == to {
                    continue; // a repeated node is no edge to drive
                }
                // The same step count as the planner's edge model.
                let drive = EdgeDrive::new(
                    from,
                    to,
                    options.step_length,
                    UpdateAt::Nodes,
                    &no_landmarks,
                    0,
                )?;
                edges.push(PreparedEdge {
                    from,
                    to,
                    steps: drive.steps(),
                });
            }
            legs.push(PreparedLeg {
                region,
                cubicle: scenario.regions[region].kind == RegionKind::Cubicle,
                edges,
                end: last.position,
            });
        }
        Ok(Self {
            scenario,
            mission,
            models,
            options,
            legs,
        })
    }

    /// The mission being executed.
    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        self.scenario
    }

    /// The execution options.
    pub fn options(&self) -> &SimOptions {
        &self.options
    }

    /// The random stream of run `run` under `seed`: ChaCha8 seeded by the master seed,
    /// one stream per run, so a run's noise does not depend on which thread runs it or on
    /// how many runs there are.
    pub fn run_rng(seed: u64, run: usize) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(run as u64);
        rng
    }

    /// Executes run number `run` under the master `seed`.
    pub fn run(&self, seed: u64, run: usize) -> RunRecord {
        let mut rng = Self::run_rng(seed, run);
        let start = self.mission.start;
        let truth = if self.options.noise.start {
            sample_pose(&start.mean, &start.cov, &mut rng)
        } else {
            start.mean
        };
        let mut state = RunState {
            rng: &mut rng,
            truth,
            estimate: start,
            trace: vec![[truth.x, truth.y]],
            collision: None,
        };
        if !self.scenario.robot_free(&xy(&truth)) {
            state.collision = Some(CollisionEvent {
                leg: 0,
                position: [truth.x, truth.y],
            });
        }
        let mut legs = Vec::with_capacity(self.legs.len());
        let mut nodes = Vec::new();
        for (index, leg) in self.legs.iter().enumerate() {
            let stopped =
                |s: &RunState<'_>| self.options.stop_on_collision && s.collision.is_some();
            let region = &self.scenario.regions[leg.region];
            let needs_door = leg.cubicle && !region.contains(&xy(&state.truth));
            let mut door: Option<bool> = None;
            'edges: for (e, edge) in leg.edges.iter().enumerate() {
                if stopped(&state) {
                    break;
                }
                if let Some(turn) =
                    self.options
                        .controller
                        .turn(&state.estimate, &edge.from, &edge.to, edge.steps)
                {
                    self.apply(&mut state, &turn, index, leg, &mut door);
                }
                for k in 0..edge.steps {
                    if stopped(&state) {
                        break 'edges;
                    }
                    let remaining = edge.steps - k;
                    if let Some(u) = self.options.controller.step(
                        &state.estimate,
                        &edge.from,
                        &edge.to,
                        remaining,
                    ) {
                        self.apply(&mut state, &u, index, leg, &mut door);
                    }
                    if self.options.update_at == UpdateAt::Steps || remaining == 1 {
                        self.observe(&mut state);
                    }
                }
                nodes.push(NodeRecord {
                    leg: index,
                    truth: pose(&state.truth),
                    estimate: pose(&state.estimate.mean),
                    covariance: state.estimate.cov.transpose().into(),
                    nees: nees(&state.truth, &state.estimate.mean, &state.estimate.cov),
                });
                if e + 1 == leg.edges.len() {
                    self.reacquire(&mut state, &edge.to, index, leg, &mut door);
                }
            }
            let position = xy(&state.truth);
            legs.push(LegRecord {
                action: self.mission.legs[index].action.clone(),
                region: region.name.clone(),
                reached: !stopped(&state) && region.contains(&position),
                entered_through_door: needs_door.then_some(door.unwrap_or(false)),
                truth: pose(&state.truth),
                estimate: pose(&state.estimate.mean),
                goal_error: (position - leg.end).norm(),
            });
        }
        let position = xy(&state.truth);
        let final_error = self
            .legs
            .last()
            .map_or(f64::NAN, |l| (position - l.end).norm());
        RunRecord {
            run,
            success: state.collision.is_none() && legs.iter().all(|l| l.reached),
            collided: state.collision.is_some(),
            collision: state.collision,
            legs,
            final_error,
            final_estimation_error: (position - state.estimate.position()).norm(),
            nodes,
            trace: state.trace,
        }
    }

    /// After the update at node `target`: when the estimate has moved away from it, drive
    /// back to it (see [`WaypointController`]). With `update_at: steps` every step of the
    /// way observes, as every planned step does; with `nodes` the robot does not observe
    /// again until the next node, as the plan assumes.
    fn reacquire(
        &self,
        state: &mut RunState<'_>,
        target: &Point2<f64>,
        leg_index: usize,
        leg: &PreparedLeg,
        door: &mut Option<bool>,
    ) {
        let controller = &self.options.controller;
        let Some(plan) = controller.reacquire(&state.estimate, target, self.options.step_length)
        else {
            return;
        };
        let stopped = |s: &RunState<'_>| self.options.stop_on_collision && s.collision.is_some();
        if stopped(state) {
            return;
        }
        if let Some(turn) = controller.reacquire_turn(&state.estimate, target, plan.reverse) {
            self.apply(state, &turn, leg_index, leg, door);
        }
        for k in 0..plan.steps {
            if stopped(state) {
                return;
            }
            let remaining = plan.steps - k;
            if let Some(u) =
                controller.reacquire_step(&state.estimate, target, remaining, plan.reverse)
            {
                self.apply(state, &u, leg_index, leg, door);
            }
            if self.options.update_at == UpdateAt::Steps {
                self.observe(state);
            }
        }
    }

    /// The commanded control `u` executed by the true robot (with noise from M(u)) and
    /// predicted by the filter; checks collision and the door entry on the way.
    fn apply(
        &self,
        state: &mut RunState<'_>,
        u: &Control,
        leg_index: usize,
        leg: &PreparedLeg,
        door: &mut Option<bool>,
    ) {
        let motion_noise = &self.models.motion;
        let executed = if self.options.noise.motion {
            let m = motion_noise.control_covariance(u);
            Control {
                rot1: u.rot1 + m[(0, 0)].sqrt() * standard_normal(state.rng),
                trans: u.trans + m[(1, 1)].sqrt() * standard_normal(state.rng),
                rot2: u.rot2 + m[(2, 2)].sqrt() * standard_normal(state.rng),
            }
        } else {
            *u
        };
        let before = xy(&state.truth);
        state.truth = motion(&state.truth, &executed);
        state.estimate = predict(&state.estimate, u, motion_noise);
        let after = xy(&state.truth);
        state.trace.push([after.x, after.y]);
        let clear = self.scenario.robot_path_free(&before, &after);
        if !clear && state.collision.is_none() {
            state.collision = Some(CollisionEvent {
                leg: leg_index,
                position: [after.x, after.y],
            });
        }
        if leg.cubicle && door.is_none() {
            let region = &self.scenario.regions[leg.region];
            if !region.contains(&before) && region.contains(&after) {
                *door = Some(clear);
            }
        }
    }

    /// Readings of every landmark visible from the true position, and the stacked update.
    fn observe(&self, state: &mut RunState<'_>) {
        let position = xy(&state.truth);
        let sensor = &self.models.sensor;
        let mut readings: Vec<(Point2<f64>, Vector2<f64>)> = Vec::new();
        for landmark in &self.scenario.landmarks {
            if !self.scenario.landmark_visible(&position, landmark) {
                continue;
            }
            let mut z = observe(&state.truth, &landmark.position);
            if self.options.noise.sensor {
                z.x += sensor.sigma_range * standard_normal(state.rng);
                z.y += sensor.sigma_bearing * standard_normal(state.rng);
            }
            readings.push((landmark.position, z));
        }
        if !readings.is_empty() {
            state.estimate = update_stacked(&state.estimate, &readings, sensor);
        }
    }
}
