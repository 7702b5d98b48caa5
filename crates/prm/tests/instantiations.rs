//! Pose instantiations keep `planner.goal_margin` from their region's boundary, and a
//! region too small for the margin is refused with a message naming it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use nalgebra::Point2;
use tmpnav_prm::{NodeKind, Roadmap, scenario};
use tmpnav_world::Scenario;

fn distance_to_boundary(polygon: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    (0..polygon.len())
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % polygon.len()]);
            let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - p).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

fn build(scenario: &Scenario) -> Result<Roadmap, tmpnav_prm::PrmError> {
    Roadmap::build(
        scenario,
        &scenario::roadmap_config(scenario),
        scenario::start_position(scenario),
    )
}

#[test]
fn office_instantiations_keep_the_goal_margin() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut office = Scenario::load(&root.join("scenarios/office.json")).unwrap();
    assert_eq!(office.goal_margin, 0.5, "the default");
    office.planner.density = 1.0;
    let roadmap = build(&office).unwrap();
    let mut checked = 0;
    for node in &roadmap.nodes {
        if let NodeKind::Instance(r) = node.kind {
            let polygon: Vec<Point2<f64>> = office.regions[r]
                .polygon
                .iter()
                .map(|q| Point2::new(q.x, q.y))
                .collect();
            let depth = distance_to_boundary(&polygon, &node.position);
            assert!(
                office.regions[r].contains(&node.position) && depth >= 0.5,
                "{}: instantiation {:?} only {depth} m inside",
                office.regions[r].name,
                node.position
            );
            checked += 1;
        }
    }
    assert_eq!(
        checked,
        office.regions.len() * office.planner.instantiations
    );
}

#[test]
fn a_region_too_small_for_the_margin_is_refused_by_name() {
    let text = r#"{
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "regions": [
            { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] },
            { "name": "slot", "kind": "goal", "polygon": [[10,10],[10.8,10],[10.8,12],[10,12]] }
        ],
        "start": { "mean": [2, 2, 0] },
        "planner": { "density": 0.2 }
    }"#;
    let scenario = Scenario::from_json_str(text, Path::new("."), "small").unwrap();
    let error = build(&scenario).unwrap_err().to_string();
    assert!(
        error.contains("region `slot`") && error.contains("0.5 m inside"),
        "{error}"
    );
    let relaxed = text.replace(r#""density": 0.2"#, r#""density": 0.2, "goal_margin": 0.2"#);
    let scenario = Scenario::from_json_str(&relaxed, Path::new("."), "small").unwrap();
    assert!(build(&scenario).is_ok());
}
