//! Pictures of plans: the scenario, each navigation action's route, and the 2σ position
//! ellipse at every node (drawn with `tmpnav-viz`).

use nalgebra::{Matrix3, Point2};
use tmpnav_viz::{Picture, xy_block};
use tmpnav_world::Scenario;

use crate::run::PlanRun;

fn add_run(picture: &mut Picture, label: &str, run: &PlanRun, per_action: bool) {
    let mut all_positions = Vec::new();
    let mut all_covariances = Vec::new();
    for (text, nav) in run.navigation() {
        let positions: Vec<Point2<f64>> = nav
            .waypoints
            .iter()
            .map(|w| Point2::new(w.pose[0], w.pose[1]))
            .collect();
        let covariances: Vec<_> = nav
            .waypoints
            .iter()
            .map(|w| xy_block(&Matrix3::from_row_slice(&w.covariance)))
            .collect();
        if per_action {
            let name = format!("{text} → {}", nav.instantiation.as_deref().unwrap_or("?"));
            picture.add_plan(&name, &positions, &covariances);
        } else {
            all_positions.extend(positions);
            all_covariances.extend(covariances);
        }
    }
    if !per_action {
        picture.add_plan(label, &all_positions, &all_covariances);
    }
}

/// The scenario with every navigation action of `run` in its own colour.
pub fn draw_plan(scenario: &Scenario, run: &PlanRun, title: &str) -> Picture {
    let mut picture = Picture::of_scenario(scenario);
    picture.set_title(title);
    add_run(&mut picture, title, run, true);
    picture
}

/// The scenario with several runs, one colour each (e.g. config1 against config4).
pub fn draw_routes(scenario: &Scenario, runs: &[(&str, &PlanRun)], title: &str) -> Picture {
    let mut picture = Picture::of_scenario(scenario);
    picture.set_title(title);
    for (label, run) in runs {
        add_run(&mut picture, label, run, false);
    }
    picture
}
