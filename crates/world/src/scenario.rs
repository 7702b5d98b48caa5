//! The validated scenario: what the planners read. Built from a [`ScenarioSpec`] by
//! [`Scenario::from_spec`], which refuses bad values with the path of the field.

use crate::defaults::limits;
use crate::error::ScenarioError;
use crate::geometry::{self, Point, Rect};
use crate::occupancy::OccupancyGrid;
use crate::spec::{Observations, RegionKind, ScenarioSpec, UpdateAt};
use crate::world::{WallSegment, World};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;
use std::sync::OnceLock;

/// A named region of the map (a PDDL object such as `c4`).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Name as in the PDDL problem.
    pub name: String,
    /// What the region is.
    pub kind: RegionKind,
    /// Simple polygon (at least three vertices).
    pub polygon: Vec<Point>,
    bbox: Rect,
}

impl Region {
    /// Whether `p` is inside the polygon or on its boundary.
    pub fn contains(&self, p: &Point) -> bool {
        self.bbox.contains(p) && geometry::polygon_contains(&self.polygon, p)
    }

    /// Whether `p` is inside the polygon at least `margin` from its boundary.
    pub fn contains_with_margin(&self, p: &Point, margin: f64) -> bool {
        self.contains(p)
            && (0..self.polygon.len()).all(|i| {
                let (a, b) = (
                    &self.polygon[i],
                    &self.polygon[(i + 1) % self.polygon.len()],
                );
                geometry::point_segment_distance(p, a, b) >= margin
            })
    }

    /// Area of the polygon (m²).
    pub fn area(&self) -> f64 {
        geometry::signed_area(&self.polygon).abs()
    }

    /// Bounding box of the polygon.
    pub fn bounding_box(&self) -> Rect {
        self.bbox
    }

    /// Centroid of the polygon's area (a good place for its name in pictures).
    pub fn centroid(&self) -> Point {
        let n = self.polygon.len();
        let (mut cx, mut cy) = (0.0, 0.0);
        for i in 0..n {
            let (a, b) = (self.polygon[i], self.polygon[(i + 1) % n]);
            let w = a.x * b.y - b.x * a.y;
            cx += (a.x + b.x) * w;
            cy += (a.y + b.y) * w;
        }
        let six_area = 6.0 * geometry::signed_area(&self.polygon);
        Point::new(cx / six_area, cy / six_area)
    }

    /// Maps a pair of uniform numbers in [0, 1) to a point of the bounding box and returns
    /// it when it lies in the region; rejection sampling with any random source.
    pub fn point_from_unit(&self, u: f64, v: f64) -> Option<Point> {
        let p = Point::new(
            self.bbox.min.x + u * self.bbox.width(),
            self.bbox.min.y + v * self.bbox.height(),
        );
        self.contains(&p).then_some(p)
    }

    /// Draws a point of the region for which `accept` holds (e.g. "the robot disc is free
    /// there"), using `uniform` for numbers in [0, 1). Gives up after `max_tries` draws.
    pub fn sample_where(
        &self,
        mut uniform: impl FnMut() -> f64,
        max_tries: usize,
        mut accept: impl FnMut(&Point) -> bool,
    ) -> Option<Point> {
        (0..max_tries).find_map(|_| {
            let (u, v) = (uniform(), uniform());
            self.point_from_unit(u, v).filter(|p| accept(p))
        })
    }
}

/// A landmark the sensor can identify.
#[derive(Debug, Clone, PartialEq)]
pub struct Landmark {
    /// Identifier.
    pub id: u32,
    /// Position (m).
    pub position: Point,
    /// Text for pictures.
    pub label: String,
}

/// The robot's disc and odometry noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// Disc radius (m).
    pub radius: f64,
    /// α1..α4 of the odometry model, in order.
    pub alpha: [f64; 4],
}

/// The landmark sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Maximum range (m).
    pub range: f64,
    /// σ_r (m).
    pub sigma_range: f64,
    /// σ_φ (rad).
    pub sigma_bearing: f64,
    /// Whether walls hide landmarks.
    pub line_of_sight: bool,
}

/// The start belief.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Mean pose (x, y, θ) with θ wrapped to (-π, π].
    pub mean: Vector3<f64>,
    /// Symmetric positive-definite covariance.
    pub covariance: Matrix3<f64>,
}

/// How roadmap nodes are connected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Connection {
    /// To the k nearest nodes.
    Nearest(usize),
    /// To every node within this distance (m).
    Radius(f64),
}

/// Roadmap and search parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planner {
    /// Samples per m² of free space.
    pub density: f64,
    /// Pose instantiations per region.
    pub instantiations: usize,
    /// Neighbour rule.
    pub connection: Connection,
    /// Length of one odometry step (m).
    pub step_length: f64,
    /// Bound on trace(Σ) at the goal.
    pub eta: f64,
    /// When observations are applied.
    pub update_at: UpdateAt,
    /// Which observations the planner assumes.
    pub observations: Observations,
    /// Seed of sampling and sampled observations.
    pub seed: u64,
    /// Bound on the collision-risk bound of each motion plan (the sum over its steps of
    /// the probability that the robot disc touches a wall, `tmpnav_prm::risk`), in
    /// (0, 1]; 1 switches the constraint off, and so does `None`, the default: under a
    /// bound the exact search with ε > 0 is not complete (a walk kept within ε may exceed
    /// the bound where the one it pruned would not), and on the office it found no plan
    /// at most bounds tried (ε 0.5: none at 0.2 and 0.3 per action at d 0.5 or 0.4 at
    /// d 1, one at 0.4 at d 0.5; README, "Why the exact search has no collision budget by
    /// default").
    pub collision_probability: Option<f64>,
    /// Factor (at least 1) on every position covariance the collision-risk model reads
    /// (`tmpnav_prm::risk`): 1 prices risk with the filter's own covariance, more plans as
    /// if the robot were that much less certain (a safety margin on the risk model; also
    /// what the belief plugins' stepwise bound at ε > 0 under a budget is stated against).
    pub risk_inflation: f64,
    /// Gaps between walls up to this wide (m, wall to wall) get passage nodes: a node at
    /// each door's centre and on its axis either side, nodes along narrow corridors' axes,
    /// and roadmap edges cross a door only near its centre (`tmpnav_prm::sampling`);
    /// 0: uniform samples only, as the paper's roadmap.
    pub passage_width: f64,
}

impl Planner {
    /// Replaces the density after checking it like the scenario file's value.
    pub fn set_density(&mut self, density: f64) -> Result<(), ScenarioError> {
        Planner { density, ..*self }.validate()?;
        self.density = density;
        Ok(())
    }

    /// The one check of every planner parameter against its limits (`scenarios/README.md`
    /// lists them), whichever way the values came in: the scenario reader, a plugin's
    /// `--param` overrides and the CLI flags all call it. Errors name the field as in the
    /// scenario file (`planner.density`). What depends on the world (a step no longer
    /// than the world) is checked by the scenario reader on top.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check_density("planner.density", self.density)?;
        if self.instantiations == 0 || self.instantiations > limits::MAX_INSTANTIATIONS {
            return Err(ScenarioError::invalid(
                "planner.instantiations",
                format!(
                    "must be in 1..={} (got {})",
                    limits::MAX_INSTANTIATIONS,
                    self.instantiations
                ),
            ));
        }
        match self.connection {
            Connection::Nearest(k) if k == 0 || k > limits::MAX_NEIGHBOURS => {
                return Err(ScenarioError::invalid(
                    "planner.k",
                    format!("must be in 1..={} (got {k})", limits::MAX_NEIGHBOURS),
                ));
            }
            Connection::Radius(r) => {
                check_positive("planner.radius", r)?;
                if r > limits::MAX_RADIUS {
                    return Err(ScenarioError::invalid(
                        "planner.radius",
                        format!("{r} m is beyond the limit of {} m", limits::MAX_RADIUS),
                    ));
                }
            }
            Connection::Nearest(_) => {}
        }
        check_positive("planner.step_length", self.step_length)?;
        if self.step_length < limits::MIN_STEP_LENGTH {
            return Err(ScenarioError::invalid(
                "planner.step_length",
                format!(
                    "{:?} m is below the limit of {} m",
                    self.step_length,
                    limits::MIN_STEP_LENGTH
                ),
            ));
        }
        check_positive("planner.eta", self.eta)?;
        if let Some(p) = self.collision_probability
            && !(p.is_finite() && p > 0.0 && p <= 1.0)
        {
            return Err(ScenarioError::invalid(
                "planner.collision_probability",
                format!("must be in (0, 1] (got {p})"),
            ));
        }
        if !(self.risk_inflation.is_finite()
            && (1.0..=limits::MAX_RISK_INFLATION).contains(&self.risk_inflation))
        {
            return Err(ScenarioError::invalid(
                "planner.risk_inflation",
                format!(
                    "must be in [1, {}] (got {})",
                    limits::MAX_RISK_INFLATION,
                    self.risk_inflation
                ),
            ));
        }
        check_non_negative("planner.passage_width", self.passage_width)?;
        if self.passage_width > limits::MAX_PASSAGE_WIDTH {
            return Err(ScenarioError::invalid(
                "planner.passage_width",
                format!(
                    "{} m is beyond the limit of {} m (a passage is a door or a narrow corridor)",
                    self.passage_width,
                    limits::MAX_PASSAGE_WIDTH
                ),
            ));
        }
        Ok(())
    }
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Display name.
    pub name: String,
    /// Bounds, walls, obstacle cells and the collision queries.
    pub world: World,
    /// Regions in file order.
    pub regions: Vec<Region>,
    /// Landmarks in file order.
    pub landmarks: Vec<Landmark>,
    /// Robot model.
    pub robot: Robot,
    /// Sensor model.
    pub sensor: Sensor,
    /// Start belief.
    pub start: Start,
    /// Planner parameters.
    pub planner: Planner,
    /// `planner.clearance` of the file: the margin (m) beyond the robot radius that roadmap
    /// nodes and edges keep from walls (kept here, not in [`Planner`], so that code building
    /// a `Planner` by hand keeps compiling).
    pub clearance: f64,
    /// `planner.goal_margin` of the file: the least distance (m) from a region's boundary
    /// to its pose instantiations (kept here for the same reason).
    pub goal_margin: f64,
    free_area: OnceLock<f64>,
    planning_free_area: OnceLock<f64>,
}

/// Wraps an angle to (-π, π].
pub fn wrap_angle(theta: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut t = theta % TAU;
    if t <= -PI {
        t += TAU;
    } else if t > PI {
        t -= TAU;
    }
    t
}

fn check_finite(field: &str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("must be finite (got {value})"),
        ))
    }
}

fn check_positive(field: &str, value: f64) -> Result<(), ScenarioError> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("must be positive (got {value})"),
        ))
    }
}

fn check_non_negative(field: &str, value: f64) -> Result<(), ScenarioError> {
    check_finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("must not be negative (got {value})"),
        ))
    }
}

fn check_density(field: &str, density: f64) -> Result<(), ScenarioError> {
    check_positive(field, density)?;
    if density > limits::MAX_DENSITY {
        return Err(ScenarioError::invalid(
            field,
            format!(
                "{density} samples per m² is beyond the limit of {}",
                limits::MAX_DENSITY
            ),
        ));
    }
    Ok(())
}

fn point(field: &str, p: [f64; 2]) -> Result<Point, ScenarioError> {
    if p.iter().all(|v| v.is_finite()) {
        Ok(Point::new(p[0], p[1]))
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("coordinates must be finite (got {p:?})"),
        ))
    }
}

/// A simple polygon of non-zero area inside the bounds.
fn polygon(field: &str, raw: &[[f64; 2]], bounds: &Rect) -> Result<Vec<Point>, ScenarioError> {
    if raw.len() < 3 {
        return Err(ScenarioError::invalid(field, "fewer than 3 points"));
    }
    let polygon = raw
        .iter()
        .enumerate()
        .map(|(j, &p)| point(&format!("{field}[{j}]"), p))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(j) = polygon.iter().position(|p| !bounds.contains(p)) {
        return Err(ScenarioError::invalid(
            format!("{field}[{j}]"),
            "outside the bounds",
        ));
    }
    if let Some((a, b)) = geometry::self_intersection(&polygon) {
        return Err(ScenarioError::invalid(
            field,
            format!("self-intersecting (edges {a} and {b} touch or cross)"),
        ));
    }
    if geometry::signed_area(&polygon) == 0.0 {
        return Err(ScenarioError::invalid(field, "zero area"));
    }
    Ok(polygon)
}

/// A PDDL name: a letter, then letters, digits, `-` or `_`.
fn is_pddl_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

impl Scenario {
    /// Reads and validates a scenario file; errors name the file and the field.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base = path.parent().unwrap_or_else(|| Path::new("."));
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scenario");
        Self::from_json_str(&text, base, stem).map_err(|inner| match inner {
            // I/O errors of map files already name their own file.
            e @ (ScenarioError::Io { .. } | ScenarioError::Map { .. }) => e,
            other => ScenarioError::InFile {
                file: path.to_path_buf(),
                inner: Box::new(other),
            },
        })
    }

    /// Parses and validates scenario JSON. `base_dir` resolves a relative `occupancy_map`;
    /// `default_name` is used when the file has no `name`.
    pub fn from_json_str(
        text: &str,
        base_dir: &Path,
        default_name: &str,
    ) -> Result<Scenario, ScenarioError> {
        let spec = parse_spec(text)?;
        Self::from_spec(spec, base_dir, default_name)
    }

    /// Validates a spec (e.g. one built in code by a test).
    pub fn from_spec(
        spec: ScenarioSpec,
        base_dir: &Path,
        default_name: &str,
    ) -> Result<Scenario, ScenarioError> {
        let occupancy = match &spec.occupancy_map {
            Some(file) => Some(OccupancyGrid::load(&base_dir.join(file))?),
            None => None,
        };
        let bounds = match (&spec.bounds, &occupancy) {
            (Some(b), _) => {
                let min = point("bounds.min", b.min)?;
                let max = point("bounds.max", b.max)?;
                if max.x <= min.x || max.y <= min.y {
                    return Err(ScenarioError::invalid(
                        "bounds",
                        "max must exceed min in x and in y",
                    ));
                }
                if (max.x - min.x).max(max.y - min.y) > limits::MAX_WORLD_SIDE {
                    return Err(ScenarioError::invalid(
                        "bounds",
                        format!("a side longer than {} m", limits::MAX_WORLD_SIDE),
                    ));
                }
                Rect { min, max }
            }
            (None, Some(grid)) => grid.extent(),
            (None, None) => {
                return Err(ScenarioError::invalid(
                    "bounds",
                    "missing (required unless `occupancy_map` is given)",
                ));
            }
        };

        let mut walls: Vec<WallSegment> = Vec::new();
        for (i, line) in spec.walls.iter().enumerate() {
            if line.len() < 2 {
                return Err(ScenarioError::invalid(
                    format!("walls[{i}]"),
                    "a polyline needs at least 2 points",
                ));
            }
            let mut previous: Option<Point> = None;
            for (j, &raw) in line.iter().enumerate() {
                let field = format!("walls[{i}][{j}]");
                let p = point(&field, raw)?;
                if !bounds.contains(&p) {
                    return Err(ScenarioError::invalid(field, "outside the bounds"));
                }
                if let Some(q) = previous {
                    if q == p {
                        return Err(ScenarioError::invalid(
                            field,
                            "repeats the previous point (zero-length wall)",
                        ));
                    }
                    walls.push([q, p]);
                }
                previous = Some(p);
            }
        }
        if let Some(grid) = &occupancy {
            walls.extend(grid.trace_walls());
        }
        let mut obstacles = Vec::new();
        for (i, raw) in spec.obstacles.iter().enumerate() {
            obstacles.push(polygon(&format!("obstacles[{i}]"), raw, &bounds)?);
        }
        let world = World::new(bounds, walls, occupancy).with_obstacles(obstacles);

        let mut regions: Vec<Region> = Vec::new();
        for (i, r) in spec.regions.iter().enumerate() {
            let field = format!("regions[{i}]");
            if !is_pddl_name(&r.name) {
                return Err(ScenarioError::invalid(
                    format!("{field}.name"),
                    format!(
                        "`{}` is not a PDDL name (a letter, then letters, digits, - or _)",
                        r.name
                    ),
                ));
            }
            if regions.iter().any(|o| o.name.eq_ignore_ascii_case(&r.name)) {
                return Err(ScenarioError::invalid(
                    format!("{field}.name"),
                    format!("duplicate region `{}` (PDDL names ignore case)", r.name),
                ));
            }
            let polygon = polygon(&format!("{field}.polygon"), &r.polygon, &bounds)?;
            let bbox = Rect::around(&polygon).unwrap_or(bounds);
            regions.push(Region {
                name: r.name.clone(),
                kind: r.kind,
                polygon,
                bbox,
            });
        }
        if regions.is_empty() {
            return Err(ScenarioError::invalid(
                "regions",
                "at least one region is needed",
            ));
        }

        let mut landmarks: Vec<Landmark> = Vec::new();
        for (i, l) in spec.landmarks.iter().enumerate() {
            let field = format!("landmarks[{i}]");
            if landmarks.iter().any(|o| o.id == l.id) {
                return Err(ScenarioError::invalid(
                    format!("{field}.id"),
                    format!("duplicate landmark id {}", l.id),
                ));
            }
            let pfield = format!("{field}.position");
            let position = point(&pfield, l.position)?;
            if !bounds.contains(&position) {
                return Err(ScenarioError::invalid(pfield, "outside the bounds"));
            }
            let in_cell = world
                .occupancy()
                .is_some_and(|g| g.point_blocked(&position));
            if in_cell || world.wall_distance(&position) < limits::LANDMARK_WALL_CLEARANCE {
                return Err(ScenarioError::invalid(
                    pfield,
                    format!(
                        "inside a wall (keep landmarks at least {} m from walls)",
                        limits::LANDMARK_WALL_CLEARANCE
                    ),
                ));
            }
            landmarks.push(Landmark {
                id: l.id,
                position,
                label: l.label.clone().unwrap_or_else(|| l.id.to_string()),
            });
        }

        let rs = &spec.robot;
        check_positive("robot.radius", rs.radius)?;
        if rs.radius * 2.0 >= bounds.width().min(bounds.height()) {
            return Err(ScenarioError::invalid(
                "robot.radius",
                "the robot does not fit in the bounds",
            ));
        }
        for (name, value) in [
            ("robot.alpha1", rs.alpha1),
            ("robot.alpha2", rs.alpha2),
            ("robot.alpha3", rs.alpha3),
            ("robot.alpha4", rs.alpha4),
        ] {
            check_non_negative(name, value)?;
        }
        let robot = Robot {
            radius: rs.radius,
            alpha: [rs.alpha1, rs.alpha2, rs.alpha3, rs.alpha4],
        };

        let ss = &spec.sensor;
        check_positive("sensor.range", ss.range)?;
        check_positive("sensor.sigma_range", ss.sigma_range)?;
        check_positive("sensor.sigma_bearing", ss.sigma_bearing)?;
        let sensor = Sensor {
            range: ss.range,
            sigma_range: ss.sigma_range,
            sigma_bearing: ss.sigma_bearing,
            line_of_sight: ss.line_of_sight,
        };

        let start = validate_start(&spec, &world, &robot, &regions)?;

        let ps = &spec.planner;
        let connection = match (ps.k, ps.radius) {
            (Some(_), Some(_)) => {
                return Err(ScenarioError::invalid(
                    "planner",
                    "give either `k` or `radius`, not both",
                ));
            }
            (Some(k), None) => Connection::Nearest(k),
            (None, Some(r)) => Connection::Radius(r),
            (None, None) => Connection::Nearest(crate::defaults::NEIGHBOURS_K),
        };
        let planner = Planner {
            density: ps.density,
            instantiations: ps.instantiations,
            connection,
            step_length: ps.step_length,
            eta: ps.eta,
            update_at: ps.update_at,
            observations: ps.observations,
            seed: ps.seed,
            collision_probability: ps.collision_probability,
            risk_inflation: ps.risk_inflation,
            passage_width: ps.passage_width,
        };
        planner.validate()?;
        if ps.step_length > bounds.width().max(bounds.height()) {
            return Err(ScenarioError::invalid(
                "planner.step_length",
                format!("{} m is longer than the world", ps.step_length),
            ));
        }
        check_non_negative("planner.clearance", ps.clearance)?;
        check_non_negative("planner.goal_margin", ps.goal_margin)?;
        if (robot.radius + ps.clearance) * 2.0 >= bounds.width().min(bounds.height()) {
            return Err(ScenarioError::invalid(
                "planner.clearance",
                "the robot with this clearance does not fit in the bounds",
            ));
        }
        Ok(Scenario {
            name: spec
                .name
                .clone()
                .unwrap_or_else(|| default_name.to_string()),
            world,
            regions,
            landmarks,
            robot,
            sensor,
            start,
            planner,
            clearance: ps.clearance,
            goal_margin: ps.goal_margin,
            free_area: OnceLock::new(),
            planning_free_area: OnceLock::new(),
        })
    }

    /// The region called `name` (PDDL names ignore case).
    pub fn region(&self, name: &str) -> Option<&Region> {
        self.regions
            .iter()
            .find(|r| r.name.eq_ignore_ascii_case(name))
    }

    /// Whether the robot disc centred at `p` is collision free.
    pub fn robot_free(&self, p: &Point) -> bool {
        self.world.disc_free(p, self.robot.radius)
    }

    /// Whether the robot can drive straight from `a` to `b` without touching a wall.
    pub fn robot_path_free(&self, a: &Point, b: &Point) -> bool {
        self.world.swept_disc_free(a, b, self.robot.radius)
    }

    /// The radius planning checks against: robot radius plus `planner.clearance`.
    pub fn planning_radius(&self) -> f64 {
        self.robot.radius + self.clearance
    }

    /// Whether a roadmap node may sit at `p`: the disc of [`Scenario::planning_radius`] is
    /// free. With zero clearance this is [`Scenario::robot_free`].
    pub fn planning_free(&self, p: &Point) -> bool {
        self.world.disc_free(p, self.planning_radius())
    }

    /// Whether a roadmap edge may run from `a` to `b`: the disc of
    /// [`Scenario::planning_radius`] swept along it touches no wall. Execution (the robot
    /// really hitting a wall) is [`Scenario::robot_path_free`].
    pub fn planning_path_free(&self, a: &Point, b: &Point) -> bool {
        self.world.swept_disc_free(a, b, self.planning_radius())
    }

    /// Free area (m²) for the planning disc, the area the density applies to when nodes are
    /// placed with [`Scenario::planning_free`]; equals [`Scenario::free_area`] without
    /// clearance.
    pub fn planning_free_area(&self) -> f64 {
        if self.clearance == 0.0 {
            return self.free_area();
        }
        *self
            .planning_free_area
            .get_or_init(|| self.world.free_area(self.planning_radius()))
    }

    /// Whether the sensor at `p` sees `landmark`: within range and, when the sensor needs a
    /// line of sight, not hidden by a wall.
    pub fn landmark_visible(&self, p: &Point, landmark: &Landmark) -> bool {
        (landmark.position - p).norm() <= self.sensor.range
            && (!self.sensor.line_of_sight || self.world.line_of_sight(p, &landmark.position))
    }

    /// Indices (into [`Scenario::landmarks`]) of the landmarks visible from `p`.
    pub fn visible_landmarks(&self, p: &Point) -> Vec<usize> {
        (0..self.landmarks.len())
            .filter(|&i| self.landmark_visible(p, &self.landmarks[i]))
            .collect()
    }

    /// Free configuration-space area for the robot disc (m²), computed once; see
    /// [`World::free_area`] for how.
    pub fn free_area(&self) -> f64 {
        *self
            .free_area
            .get_or_init(|| self.world.free_area(self.robot.radius))
    }
}

fn validate_start(
    spec: &ScenarioSpec,
    world: &World,
    robot: &Robot,
    regions: &[Region],
) -> Result<Start, ScenarioError> {
    let m = spec.start.mean;
    if m.iter().any(|v| !v.is_finite()) {
        return Err(ScenarioError::invalid(
            "start.mean",
            format!("must be finite (got {m:?})"),
        ));
    }
    let position = Point::new(m[0], m[1]);
    if !world.disc_free(&position, robot.radius) {
        return Err(ScenarioError::invalid(
            "start.mean",
            "the robot disc there touches a wall or leaves the bounds",
        ));
    }
    if let Some(region) = regions.iter().find(|r| r.kind == RegionKind::Start)
        && !region.contains(&position)
    {
        return Err(ScenarioError::invalid(
            "start.mean",
            format!("not inside the start region `{}`", region.name),
        ));
    }
    let c = spec.start.covariance;
    if c.iter().flatten().any(|v| !v.is_finite()) {
        return Err(ScenarioError::invalid("start.covariance", "must be finite"));
    }
    let covariance = Matrix3::from_fn(|i, j| c[i][j]);
    let scale = covariance.abs().max().max(f64::MIN_POSITIVE);
    if (covariance - covariance.transpose()).abs().max()
        > limits::COVARIANCE_SYMMETRY_TOLERANCE * scale
    {
        return Err(ScenarioError::invalid("start.covariance", "not symmetric"));
    }
    if covariance.cholesky().is_none() {
        return Err(ScenarioError::invalid(
            "start.covariance",
            "not positive definite",
        ));
    }
    Ok(Start {
        mean: Vector3::new(m[0], m[1], wrap_angle(m[2])),
        covariance,
    })
}

/// Parses scenario JSON into a spec; schema errors carry the field path and line:column.
pub fn parse_spec(text: &str) -> Result<ScenarioSpec, ScenarioError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let spec: ScenarioSpec = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        syntax_error(field, &inner)
    })?;
    de.end().map_err(|e| syntax_error(".".to_string(), &e))?;
    Ok(spec)
}

fn syntax_error(field: String, e: &serde_json::Error) -> ScenarioError {
    let message = e.to_string();
    // serde_json appends the position, which the error carries separately.
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = message
        .strip_suffix(&suffix)
        .unwrap_or(&message)
        .to_string();
    ScenarioError::Syntax {
        field,
        line: e.line(),
        column: e.column(),
        message,
    }
}
