//! The shipped scenarios load and have the properties their descriptions promise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use tmpnav_world::{Point, RegionKind, Scenario};

fn scenario(name: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name);
    Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn p(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

/// Every region has room for the robot: some grid point inside it is collision free.
fn assert_regions_have_room(s: &Scenario) {
    for region in &s.regions {
        let b = region.bounding_box();
        let mut free = 0;
        for i in 0..20 {
            for j in 0..20 {
                let q = p(
                    b.min.x + (i as f64 + 0.5) / 20.0 * b.width(),
                    b.min.y + (j as f64 + 0.5) / 20.0 * b.height(),
                );
                if region.contains(&q) && s.robot_free(&q) {
                    free += 1;
                }
            }
        }
        assert!(
            free > 50,
            "{}: region {} has little free room",
            s.name,
            region.name
        );
    }
}

#[test]
fn office_matches_the_paper_layout() {
    let s = scenario("office.json");
    let b = s.world.bounds();
    assert_eq!((b.width(), b.height()), (36.0, 25.0));
    let names: Vec<&str> = s.regions.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "s", "c1", "c2", "c3", "c4", "c5", "c6", "c7", "c8", "c9", "l"
        ]
    );
    assert_eq!(s.region("s").unwrap().kind, RegionKind::Start);
    assert_eq!(s.region("L").unwrap().kind, RegionKind::Lift);
    assert!(s.landmarks.len() >= 3);
    assert_regions_have_room(&s);
    // Each door is exactly 2 m: the robot passes through its middle, and a 1 m-radius disc
    // (2 m across) does not.
    for (x, y) in [
        (3.0, 19.0),
        (9.0, 19.0),
        (15.0, 19.0),
        (21.0, 19.0),
        (27.0, 19.0),
        (33.0, 19.0),
        (13.0, 6.0),
        (19.0, 6.0),
        (25.0, 6.0),
        (31.0, 6.0),
    ] {
        let (a, c) = (p(x, y - 1.5), p(x, y + 1.5));
        assert!(s.robot_path_free(&a, &c), "door at ({x}, {y})");
        assert!(
            !s.world.swept_disc_free(&a, &c, 1.0),
            "door at ({x}, {y}) too wide"
        );
        assert!(
            s.world.swept_disc_free(&a, &c, 0.999),
            "door at ({x}, {y}) too narrow"
        );
    }
    // The south corridor between x = 11 and x = 25 sees no landmark; the north one always
    // sees at least one: the information-poor and information-rich routes.
    for i in 0..=28 {
        let x = 11.0 + 0.5 * i as f64;
        assert!(
            s.visible_landmarks(&p(x, 8.0)).is_empty(),
            "south corridor at x = {x}"
        );
        assert!(
            !s.visible_landmarks(&p(x, 17.0)).is_empty(),
            "north corridor at x = {x}"
        );
    }
    // Free area: the 900 m² rectangle less the 90 m² block of meeting rooms and a margin
    // of 0.2 m around some 200 m of walls (each side), so roughly 730 m².
    let area = s.free_area();
    assert!(area > 700.0 && area < 780.0, "free area {area}");
    assert!(
        !s.robot_free(&p(18.0, 12.5)),
        "inside the block of meeting rooms"
    );
}

#[test]
fn willow_has_nine_objects_and_a_goal() {
    let s = scenario("willow.json");
    // Traced from ROS Stage's willow-full-0.05.pgm: 1165 x 945 cells of 0.05 m.
    let grid = s.world.occupancy().expect("willow is map-based");
    assert_eq!((grid.width, grid.height), (1165, 945));
    let b = s.world.bounds();
    assert!((b.width() - 58.25).abs() < 1e-9 && (b.height() - 47.25).abs() < 1e-9);
    let objects = s
        .regions
        .iter()
        .filter(|r| r.kind == RegionKind::Object)
        .count();
    assert_eq!(objects, 9);
    for i in 1..=9 {
        assert!(s.region(&format!("o{i}")).is_some());
    }
    assert_eq!(s.region("goal").unwrap().kind, RegionKind::Goal);
    assert_regions_have_room(&s);
    // The scan's free cells are about 44 % of 2752 m²; the disc's free space is less.
    let area = s.free_area();
    assert!(area > 700.0 && area < 1210.0, "free area {area}");
}

#[test]
fn lab_is_traced_from_its_occupancy_map() {
    let s = scenario("lab.json");
    let grid = s.world.occupancy().expect("lab is map-based");
    assert_eq!((grid.width, grid.height, grid.resolution), (200, 120, 0.1));
    let b = s.world.bounds();
    assert!((b.width() - 20.0).abs() < 1e-9 && (b.height() - 12.0).abs() < 1e-9);
    assert!(
        s.world.walls().len() > 20,
        "traced walls: {}",
        s.world.walls().len()
    );
    assert_regions_have_room(&s);
    // Inside a pillar (centre (9, 3.5)), in the unmapped corner, and in the open hall.
    assert!(!s.robot_free(&p(9.0, 3.5)));
    assert!(!s.robot_free(&p(17.0, 10.0)));
    assert!(s.robot_free(&p(10.0, 2.0)));
    // The 2 m door between west room and hall at x = 6.1, y ∈ [4, 6].
    assert!(s.robot_path_free(&p(5.0, 5.0), &p(7.5, 5.0)));
    assert!(!s.robot_path_free(&p(5.0, 2.0), &p(7.5, 2.0)));
}

/// The grid estimate of the free area agrees with a Monte Carlo estimate made with the
/// collision query itself (an independent path: parry distances, not the rasteriser).
#[test]
fn free_area_agrees_with_monte_carlo_of_the_collision_query() {
    for name in ["office.json", "willow.json", "lab.json"] {
        let s = scenario(name);
        let b = s.world.bounds();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 100_000;
        let free = (0..n)
            .filter(|_| {
                let q = p(
                    b.min.x + uniform() * b.width(),
                    b.min.y + uniform() * b.height(),
                );
                s.robot_free(&q)
            })
            .count();
        let fraction = free as f64 / n as f64;
        let monte_carlo = fraction * b.area();
        let sigma = b.area() * (fraction * (1.0 - fraction) / n as f64).sqrt();
        let grid = s.free_area();
        assert!(
            (grid - monte_carlo).abs() < 4.0 * sigma + 0.002 * grid,
            "{name}: grid {grid:.2} m², Monte Carlo {monte_carlo:.2} ± {sigma:.2} m²"
        );
    }
}
