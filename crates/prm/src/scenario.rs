//! The roadmap's view of a [`tmpnav_world::Scenario`]: its geometry as a [`Space`], and its
//! robot, sensor, start and planner sections as filter models and roadmap parameters.

use nalgebra::Point2;
use tmpnav_ekf::{Belief, Models, MotionNoise, Observations, SensorNoise, UpdateAt};
use tmpnav_world::Scenario;

use crate::{
    PrmError,
    risk::RiskModel,
    roadmap::{Connection, Roadmap, RoadmapConfig},
    space::Space,
};

/// The roadmap plans for the robot disc grown by the scenario's `planner.clearance`
/// ([`Scenario::planning_radius`]): edges that only just clear a wall by the bare radius are
/// grazed in execution once the pose is uncertain. The simulator keeps the bare radius for
/// real collisions.
impl Space for Scenario {
    fn sample_bounds(&self) -> (Point2<f64>, Point2<f64>) {
        let b = self.world.bounds();
        (b.min, b.max)
    }

    fn free_area(&self) -> f64 {
        self.planning_free_area()
    }

    fn disc_free(&self, p: &Point2<f64>) -> bool {
        self.planning_free(p)
    }

    fn path_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        self.planning_path_free(a, b)
    }

    fn sweep_free(&self, a: &Point2<f64>, b: &Point2<f64>) -> bool {
        // `planning_path_free` is both end tests and this sweep.
        self.world.sweep_clear(a, b, self.planning_radius())
    }

    fn visible_landmarks(&self, p: &Point2<f64>, out: &mut Vec<Point2<f64>>) {
        out.extend(
            self.landmarks
                .iter()
                .filter(|l| self.landmark_visible(p, l))
                .map(|l| l.position),
        );
    }

    fn region_count(&self) -> usize {
        self.regions.len()
    }

    fn region_name(&self, i: usize) -> &str {
        &self.regions[i].name
    }

    fn region_bounds(&self, i: usize) -> (Point2<f64>, Point2<f64>) {
        let b = self.regions[i].bounding_box();
        (b.min, b.max)
    }

    fn region_contains(&self, i: usize, p: &Point2<f64>) -> bool {
        self.regions[i].contains(p)
    }

    fn instantiable(&self, i: usize, p: &Point2<f64>) -> bool {
        self.regions[i].contains_with_margin(p, self.goal_margin)
    }

    fn instantiation_margin(&self) -> f64 {
        self.goal_margin
    }

    /// The world's walls (obstacle edges and traced map boundaries included) and the four
    /// sides of its bounds.
    fn wall_segments(&self) -> Vec<crate::risk::Segment> {
        let b = self.world.bounds();
        let mut out: Vec<crate::risk::Segment> = self.world.walls().to_vec();
        out.extend(crate::space::rectangle_sides(&(b.min, b.max)));
        out
    }

    fn robot_radius(&self) -> f64 {
        self.robot.radius
    }
}

/// The filter models of the scenario's robot and sensor.
pub fn models(scenario: &Scenario) -> Models {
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

/// The scenario's observation mode (sampled readings use `planner.seed`).
pub fn observations(scenario: &Scenario) -> Observations {
    match scenario.planner.observations {
        tmpnav_world::Observations::Ml => Observations::MaximumLikelihood,
        tmpnav_world::Observations::Sampled => Observations::Sampled {
            seed: scenario.planner.seed,
        },
    }
}

/// The roadmap parameters of the scenario's `planner` section.
pub fn roadmap_config(scenario: &Scenario) -> RoadmapConfig {
    let p = &scenario.planner;
    RoadmapConfig {
        density: p.density,
        instantiations: p.instantiations,
        connection: match p.connection {
            tmpnav_world::Connection::Nearest(k) => Connection::Nearest(k),
            tmpnav_world::Connection::Radius(r) => Connection::Radius(r),
        },
        step_length: p.step_length,
        update_at: match p.update_at {
            tmpnav_world::UpdateAt::Nodes => UpdateAt::Nodes,
            tmpnav_world::UpdateAt::Steps => UpdateAt::Steps,
        },
        seed: p.seed,
        passage_width: p.passage_width,
    }
}

/// The start belief of the scenario.
pub fn start_belief(scenario: &Scenario) -> Belief {
    Belief::new(scenario.start.mean, scenario.start.covariance)
}

/// The start position of the scenario (where the roadmap's start node goes).
pub fn start_position(scenario: &Scenario) -> Point2<f64> {
    Point2::new(scenario.start.mean.x, scenario.start.mean.y)
}

/// The scenario's roadmap: [`Roadmap::build`] with its planner section
/// ([`roadmap_config`]) from its start ([`start_position`]), on every core.
pub fn roadmap(scenario: &Scenario) -> Result<Roadmap, PrmError> {
    Roadmap::build(
        scenario,
        &roadmap_config(scenario),
        start_position(scenario),
    )
}

/// The collision-risk model of the scenario's walls, bare robot radius and filter models
/// on `roadmap`, its covariances inflated by `planner.risk_inflation`.
pub fn risk_model(scenario: &Scenario, roadmap: &Roadmap) -> RiskModel {
    RiskModel::new(
        roadmap,
        scenario.wall_segments(),
        scenario.robot_radius(),
        models(scenario),
    )
    .with_inflation(scenario.planner.risk_inflation)
}
