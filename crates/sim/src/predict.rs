//! The predicted success of a plan before it is executed: the a priori distribution of
//! the true state under the plan's controller and estimator (LQG-MP, van den Berg, Abbeel
//! and Goldberg, IJRR 2011), and the probability that it stays clear of the walls and ends
//! each navigation action in its goal region.
//!
//! **The model.** LQG-MP linearises the closed loop around the nominal path and carries
//! the joint Gaussian of the true state's and the estimate's deviations from it. Our
//! controller ([`crate::controller`]) aims every step at the nominal point where the step
//! should end, so it puts the *estimate* back on the nominal path at every step (up to
//! its steering limit), and re-acquires the goal node of each action. Under that ideal
//! tracker the estimate's deviation vanishes at the step positions and the true state's
//! deviation is the estimation error `e = x − x̂`, whose linearised dynamics are the
//! EKF's own: `e⁻ = F e + V m` for a control with noise `m ~ N(0, M(u))`, and
//! `e⁺ = (I − K H) e⁻ − K n` for readings with noise `n ~ N(0, Q)`, with F, V, H and the
//! gains K evaluated along the nominal path. So after each straight step the true
//! position is `p̄ + e⁻` (the prior error: the robot is where it is before its readings
//! arrive) and at the end of an action `p̄ + e⁺`. The turn in place that starts an edge
//! adds `V m` (its Jacobian in the state is the identity).
//!
//! **The probability.** LQG-MP turns the per-step Gaussians into a success probability
//! by a product of per-step terms, which treats the steps as independent and is far too
//! pessimistic here (the error at one step is almost the error at the next). We instead
//! draw trajectories of this linear-Gaussian model, with the steps' correlation, and
//! check each with the world's swept-disc test (`Scenario::robot_path_free`) and the goal
//! regions' polygons: the predicted success is the share of trajectories that stay clear
//! and end every action inside its region, and each action's prediction the share of the
//! trajectories that were still fine when it began and are after it. The draws are
//! seeded; no nonlinear model, controller or filter is run.
//!
//! **Where it stops.** The model ignores the steering limit (a cross-track error larger
//! than a step's reach takes several steps to remove), the distance the robot drives
//! back to a node, the nonlinearity of the filter (readings at close range with a wide
//! prior, where the EKF is over-confident) and the chance that the real estimate
//! overshoots a node. It is as good as the linearisation along the nominal path.

use nalgebra::{DMatrix, DVector, Matrix3, Point2, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use tmpnav_ekf::{
    Control, EdgeDrive, Models, UpdateAt, VisibleWithinRange,
    models::{motion_jacobians, observation_jacobian},
    wrap_angle,
};
use tmpnav_world::Scenario;

use crate::{SimError, mission::Mission, stats::standard_normal};

/// The prediction for one plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Prediction {
    /// Per navigation action, in order: the predicted probability that it ends in its
    /// goal region without collision, given that every action before it did.
    pub actions: Vec<f64>,
    /// The predicted probability that the whole plan succeeds (every goal reached, no
    /// collision): the product of `actions`.
    pub success: f64,
    /// The predicted probability of a collision before the plan ends.
    pub collision: f64,
    /// Per navigation action, in order: the predicted probability that the first collision
    /// happens during it (a share of all trajectories; these sum to `collision`).
    pub collisions: Vec<f64>,
    /// Trajectories drawn.
    pub samples: usize,
}

/// One step of the nominal closed loop: the control, the nominal pose before it, and
/// whether readings follow (with the landmarks seen from the nominal pose after it).
struct Step {
    control: Control,
    before: Vector3<f64>,
    after: Vector3<f64>,
    landmarks: Vec<Point2<f64>>,
    /// Whether the disc is checked after this control (straight steps; the turn in place
    /// does not move the nominal position).
    straight: bool,
}

/// The nominal steps of each leg, as the controller drives them noise-free: per edge a
/// turn in place onto its heading, then ⌈L / step⌉ straight steps.
fn nominal_legs(
    scenario: &Scenario,
    mission: &Mission,
    step_length: f64,
    update_at: UpdateAt,
) -> Result<Vec<Vec<Step>>, SimError> {
    let none = VisibleWithinRange {
        landmarks: Vec::new(),
        range: 0.0,
    };
    let mut pose = mission.start.mean;
    let mut legs = Vec::with_capacity(mission.legs.len());
    for leg in &mission.legs {
        let mut steps = Vec::new();
        for pair in leg.nodes.windows(2) {
            let (from, to) = (pair[0].position, pair[1].position);
            if from == to {
                continue;
            }
            let drive = EdgeDrive::new(from, to, step_length, UpdateAt::Nodes, &none, 0)?;
            pose = Vector3::new(from.x, from.y, pose.z);
            let turn = wrap_angle(drive.heading - pose.z);
            if turn.abs() > tmpnav_ekf::drive::TURN_EPSILON {
                let after = Vector3::new(from.x, from.y, drive.heading);
                steps.push(Step {
                    control: Control::turn(turn),
                    before: pose,
                    after,
                    landmarks: Vec::new(),
                    straight: false,
                });
                pose = after;
            }
            let n = drive.steps();
            for i in 0..n {
                let p = drive.step_position(i);
                let after = Vector3::new(p.x, p.y, drive.heading);
                let landmarks = if update_at == UpdateAt::Steps || i + 1 == n {
                    scenario
                        .landmarks
                        .iter()
                        .filter(|l| scenario.landmark_visible(&p, l))
                        .map(|l| l.position)
                        .collect()
                } else {
                    Vec::new()
                };
                steps.push(Step {
                    control: Control::straight(drive.step),
                    before: pose,
                    after,
                    landmarks,
                    straight: true,
                });
                pose = after;
            }
        }
        legs.push(steps);
    }
    Ok(legs)
}

/// A draw from N(0, cov) (3×3, positive semidefinite) by its eigen-decomposition, robust
/// to the singular noise of a pure turn or a pure translation.
fn draw3(cov: &Matrix3<f64>, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let eig = cov.symmetric_eigen();
    let mut out = Vector3::zeros();
    for k in 0..3 {
        let lambda = eig.eigenvalues[k].max(0.0);
        out += eig.eigenvectors.column(k) * (lambda.sqrt() * standard_normal(rng));
    }
    out
}

/// The gain and the error map of the stacked update at a nominal pose, given the prior
/// covariance; returns `(I − K H, K, posterior covariance)`.
fn update_maps(
    p: &Matrix3<f64>,
    pose: &Vector3<f64>,
    landmarks: &[Point2<f64>],
    models: &Models,
) -> Option<(Matrix3<f64>, DMatrix<f64>, Matrix3<f64>)> {
    let rows: Vec<_> = landmarks
        .iter()
        .filter_map(|l| observation_jacobian(pose, l))
        .collect();
    if rows.is_empty() {
        return None;
    }
    let m = rows.len() * 2;
    let mut h = DMatrix::<f64>::zeros(m, 3);
    for (i, r) in rows.iter().enumerate() {
        h.view_mut((2 * i, 0), (2, 3)).copy_from(r);
    }
    let q = models.sensor.covariance();
    let mut big_q = DMatrix::<f64>::zeros(m, m);
    for i in 0..rows.len() {
        big_q.view_mut((2 * i, 2 * i), (2, 2)).copy_from(&q);
    }
    let pd = DMatrix::from_column_slice(3, 3, p.as_slice());
    let s = &h * &pd * h.transpose() + &big_q;
    let k = &pd * h.transpose() * s.try_inverse()?;
    let ikh = DMatrix::<f64>::identity(3, 3) - &k * &h;
    let post = &ikh * &pd * ikh.transpose() + &k * &big_q * k.transpose();
    let ikh3 = Matrix3::from_fn(|i, j| ikh[(i, j)]);
    let post3 = Matrix3::from_fn(|i, j| 0.5 * (post[(i, j)] + post[(j, i)]));
    Some((ikh3, k, post3))
}

/// Predicts the success of `mission` in `scenario` with `samples` trajectories of the
/// linear-Gaussian closed loop (see the module docs), the filter's `models`, straight
/// steps of at most `step_length` and readings as `update_at` says (the simulator's
/// default is after every step). Deterministic for a `seed`.
pub fn predict(
    scenario: &Scenario,
    mission: &Mission,
    models: &Models,
    step_length: f64,
    update_at: UpdateAt,
    samples: usize,
    seed: u64,
) -> Result<Prediction, SimError> {
    if samples == 0 {
        return Err(SimError::NoRuns);
    }
    models.validate()?;
    let legs = nominal_legs(scenario, mission, step_length, update_at)?;
    let mut regions = Vec::with_capacity(mission.legs.len());
    for (i, leg) in mission.legs.iter().enumerate() {
        regions.push(
            scenario
                .regions
                .iter()
                .find(|r| r.name.eq_ignore_ascii_case(&leg.goal_region))
                .ok_or_else(|| SimError::UnknownRegion {
                    leg: i,
                    region: leg.goal_region.clone(),
                })?,
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let sensor_cov = models.sensor.covariance();
    // Every trajectory's error, advanced together step by step (the gains are shared).
    let mut errors: Vec<Vector3<f64>> = (0..samples)
        .map(|_| draw3(&mission.start.cov, &mut rng))
        .collect();
    // Every trajectory's true position less the nominal one, where the next straight
    // step starts from: the prior error after a step with readings (the readings move the
    // estimate, not the robot), the posterior one after a re-acquisition.
    let mut truth: Vec<Vector3<f64>> = errors.clone();
    let mut alive = vec![true; samples];
    let mut collided = vec![false; samples];
    let mut p = mission.start.cov;
    let mut actions = Vec::with_capacity(legs.len());
    let mut collisions = Vec::with_capacity(legs.len());
    for (leg, region) in legs.iter().zip(&regions) {
        let before = alive.iter().filter(|a| **a).count();
        let collided_before = collided.iter().filter(|c| **c).count();
        for step in leg {
            let (f, v) = motion_jacobians(&step.before, &step.control);
            let m = models.motion.control_covariance(&step.control);
            let process = v * m * v.transpose();
            p = f * p * f.transpose() + process;
            let update = update_maps(&p, &step.after, &step.landmarks, models);
            for i in 0..samples {
                if !alive[i] {
                    continue;
                }
                let old = errors[i];
                let prior = f * old + draw3(&process, &mut rng);
                if step.straight {
                    let from = truth[i];
                    let a = Point2::new(step.before.x + from.x, step.before.y + from.y);
                    let b = Point2::new(step.after.x + prior.x, step.after.y + prior.y);
                    if !scenario.robot_path_free(&a, &b) {
                        alive[i] = false;
                        collided[i] = true;
                    }
                }
                errors[i] = match &update {
                    Some((ikh, k, _)) => {
                        let mut noise = DVector::<f64>::zeros(k.ncols());
                        for j in 0..k.ncols() / 2 {
                            noise[2 * j] = sensor_cov[(0, 0)].sqrt() * standard_normal(&mut rng);
                            noise[2 * j + 1] =
                                sensor_cov[(1, 1)].sqrt() * standard_normal(&mut rng);
                        }
                        let kn = k * noise;
                        ikh * prior - Vector3::new(kn[0], kn[1], kn[2])
                    }
                    None => prior,
                };
                truth[i] = prior;
            }
            if let Some((_, _, post)) = update {
                p = post;
            }
        }
        // The action ends with the estimate re-acquired on its last node: the robot drives
        // from where it is (the node plus the prior error) by what the readings moved the
        // estimate, so the truth ends at the node plus the posterior error.
        let end = leg.last().map(|s| s.after);
        for i in 0..samples {
            if !alive[i] {
                continue;
            }
            if let Some(end) = end {
                let from = Point2::new(end.x + truth[i].x, end.y + truth[i].y);
                let at = Point2::new(end.x + errors[i].x, end.y + errors[i].y);
                if from != at && !scenario.robot_path_free(&from, &at) {
                    alive[i] = false;
                    collided[i] = true;
                } else if !region.contains(&at) {
                    alive[i] = false;
                }
            }
            truth[i] = errors[i];
        }
        let after = alive.iter().filter(|a| **a).count();
        let collided_after = collided.iter().filter(|c| **c).count();
        collisions.push((collided_after - collided_before) as f64 / samples as f64);
        actions.push(if before == 0 {
            0.0
        } else {
            after as f64 / before as f64
        });
    }
    let success = alive.iter().filter(|a| **a).count() as f64 / samples as f64;
    let collision = collided.iter().filter(|c| **c).count() as f64 / samples as f64;
    Ok(Prediction {
        actions,
        success,
        collision,
        collisions,
        samples,
    })
}
