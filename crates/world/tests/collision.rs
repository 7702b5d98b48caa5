//! Collision, free-area and visibility queries against hand-derived answers and brute force.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::json;
use std::path::Path;
use tmpnav_world::geometry::segment_segment_distance;
use tmpnav_world::{Point, Rect, Scenario, World};

fn p(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

fn big_box() -> Rect {
    Rect {
        min: p(0.0, 0.0),
        max: p(20.0, 20.0),
    }
}

#[test]
fn disc_touching_a_wall_end_collides_and_a_hair_away_is_free() {
    let world = World::new(big_box(), vec![[p(5.0, 5.0), p(10.0, 5.0)]], None);
    // Beyond the end (10, 5) along the wall's direction: distance is to the end point.
    assert!(!world.disc_free(&p(10.5, 5.0), 0.5), "touching the end");
    assert!(world.disc_free(&p(10.5 + 1e-9, 5.0), 0.5));
    // Diagonally off the end: (10 + 0.375, 5 + 0.5) is exactly 0.625 from the end point
    // (all three numbers are exact in binary).
    assert!(!world.disc_free(&p(10.375, 5.5), 0.625));
    assert!(world.disc_free(&p(10.375, 5.5), 0.625 - 1e-9));
    // Beside the middle.
    assert!(!world.disc_free(&p(7.0, 5.5), 0.5));
    assert!(world.disc_free(&p(7.0, 5.5 + 1e-9), 0.5));
}

#[test]
fn disc_must_stay_inside_the_bounds() {
    let world = World::new(big_box(), vec![], None);
    assert!(world.disc_free(&p(0.2, 10.0), 0.2));
    assert!(!world.disc_free(&p(0.19, 10.0), 0.2));
    assert!(!world.disc_free(&p(10.0, 19.9), 0.2));
    assert!(!world.swept_disc_free(&p(10.0, 10.0), &p(10.0, 19.9), 0.2));
}

/// A wall across x = 10 with a door of exactly 2 m between y = 9 and y = 11.
fn door_world() -> World {
    World::new(
        big_box(),
        vec![[p(10.0, 0.0), p(10.0, 9.0)], [p(10.0, 11.0), p(10.0, 20.0)]],
        None,
    )
}

#[test]
fn passing_through_a_two_metre_door() {
    let world = door_world();
    // Straight through the middle with radius 0.2: 1 m of clearance on each side.
    assert!(world.swept_disc_free(&p(5.0, 10.0), &p(15.0, 10.0), 0.2));
    // Hugging the jamb: the centre line 0.2 m from the jamb end touches it.
    assert!(!world.swept_disc_free(&p(5.0, 9.2), &p(15.0, 9.2), 0.2));
    assert!(world.swept_disc_free(&p(5.0, 9.2001), &p(15.0, 9.2001), 0.2));
    // A robot 2 m wide (radius 1) touches both jambs.
    assert!(!world.swept_disc_free(&p(5.0, 10.0), &p(15.0, 10.0), 1.0));
    assert!(world.swept_disc_free(&p(5.0, 10.0), &p(15.0, 10.0), 0.999));
    // Through the wall itself.
    assert!(!world.swept_disc_free(&p(5.0, 5.0), &p(15.0, 5.0), 0.2));
    // Diagonal through the door: from (8, 8) to (12, 12) passes (10, 10).
    assert!(world.swept_disc_free(&p(8.0, 8.0), &p(12.0, 12.0), 0.2));
    // Diagonal through the door near the jamb end (10, 9): the line y = x - 0.5 crosses
    // x = 10 at y = 9.5 and passes 0.5/√2 ≈ 0.354 m from the jamb end.
    assert!(!world.swept_disc_free(&p(8.0, 7.5), &p(12.0, 11.5), 0.36));
    assert!(world.swept_disc_free(&p(8.0, 7.5), &p(12.0, 11.5), 0.35));
}

#[test]
fn segment_distance_agrees_with_brute_force() {
    // A deterministic pseudo-random wall set; parry's BVH query against the exhaustive
    // closed-form distance.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut walls = Vec::new();
    for _ in 0..60 {
        let a = p(20.0 * uniform(), 20.0 * uniform());
        let b = p(a.x + 4.0 * uniform() - 2.0, a.y + 4.0 * uniform() - 2.0);
        walls.push([a, b]);
    }
    let world = World::new(big_box(), walls.clone(), None);
    for _ in 0..500 {
        let a = p(20.0 * uniform(), 20.0 * uniform());
        let b = p(20.0 * uniform(), 20.0 * uniform());
        let brute = walls
            .iter()
            .map(|[c, d]| segment_segment_distance(&a, &b, c, d))
            .fold(f64::INFINITY, f64::min);
        let fast = world.segment_wall_distance(&a, &b);
        assert!((brute - fast).abs() < 1e-9, "{a} {b}: {brute} vs {fast}");
        let point_brute = walls
            .iter()
            .map(|[c, d]| tmpnav_world::geometry::point_segment_distance(&a, c, d))
            .fold(f64::INFINITY, f64::min);
        assert!((point_brute - world.wall_distance(&a)).abs() < 1e-9);
        let crosses = walls
            .iter()
            .any(|[c, d]| tmpnav_world::geometry::segments_intersect(&a, &b, c, d));
        assert_eq!(world.line_of_sight(&a, &b), !crosses, "{a} {b}");
    }
}

#[test]
fn free_area_matches_exact_areas() {
    let r = 0.2;
    // Empty box: (20 - 2r)².
    let empty = World::new(big_box(), vec![], None);
    let exact = (20.0 - 2.0 * r) * (20.0 - 2.0 * r);
    assert!(
        (empty.free_area(r) - exact).abs() < 0.5,
        "{}",
        empty.free_area(r)
    );
    // One free-standing wall of length 6 in the middle removes a stadium 2r × 6 + πr².
    let one = World::new(big_box(), vec![[p(7.0, 10.0), p(13.0, 10.0)]], None);
    let stadium = 2.0 * r * 6.0 + std::f64::consts::PI * r * r;
    let got = exact - one.free_area(r);
    assert!(
        (got - stadium).abs() < 0.05,
        "removed {got}, exact {stadium}"
    );
}

fn visibility_scenario(line_of_sight: bool) -> Scenario {
    let v = json!({
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "walls": [ [[10, 0], [10, 9]], [[10, 11], [10, 20]] ],
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] } ],
        "landmarks": [ { "id": 7, "position": [12.0, 5.0], "label": "printer" } ],
        "sensor": { "range": 5.0, "line_of_sight": line_of_sight },
        "start": { "mean": [2, 2, 0] }
    });
    Scenario::from_json_str(&v.to_string(), Path::new("."), "vis").unwrap()
}

#[test]
fn visibility_with_and_without_line_of_sight() {
    let seen = visibility_scenario(true);
    let blind = visibility_scenario(false);
    let lm = &seen.landmarks[0];
    // Same side of the wall, 3 m away: visible either way.
    assert!(seen.landmark_visible(&p(15.0, 5.0), lm));
    // Behind the wall, 4 m away: hidden only with line of sight.
    assert!(!seen.landmark_visible(&p(8.0, 5.0), lm));
    assert!(blind.landmark_visible(&p(8.0, 5.0), &blind.landmarks[0]));
    assert!(blind.visible_landmarks(&p(8.0, 5.0)) == vec![0]);
    assert!(seen.visible_landmarks(&p(8.0, 5.0)).is_empty());
    // From (8, 10) the line to (12, 5) crosses x = 10 at y = 7.5, which is wall.
    assert!(!seen.landmark_visible(&p(8.0, 10.0), lm));
    assert!(seen.landmark_visible(&p(11.0, 9.5), lm));
    // Exactly at range counts as visible, just beyond does not.
    assert!(seen.landmark_visible(&p(17.0, 5.0), lm));
    assert!(!seen.landmark_visible(&p(17.0001, 5.0), lm));
}

#[test]
fn visibility_through_a_door() {
    let v = json!({
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "walls": [ [[10, 0], [10, 9]], [[10, 11], [10, 20]] ],
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] } ],
        "landmarks": [ { "id": 1, "position": [12.0, 10.0] } ],
        "start": { "mean": [2, 2, 0] }
    });
    let s = Scenario::from_json_str(&v.to_string(), Path::new("."), "door").unwrap();
    let lm = &s.landmarks[0];
    assert_eq!(lm.label, "1");
    assert!(
        s.landmark_visible(&p(8.0, 10.0), lm),
        "straight through the door"
    );
    // From (8, 7) the line to (12, 10) crosses x = 10 at y = 8.5: wall.
    assert!(!s.landmark_visible(&p(8.0, 7.0), lm));
    // From (8, 8) it crosses at y = 9: exactly the jamb end, which blocks.
    assert!(!s.landmark_visible(&p(8.0, 8.0), lm));
}

#[test]
fn solid_obstacles_are_not_free_inside() {
    let v = json!({
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "obstacles": [ [[5, 5], [15, 5], [15, 10], [5, 10]] ],
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] } ],
        "robot": { "radius": 0.2 },
        "start": { "mean": [2, 2, 0] }
    });
    let s = Scenario::from_json_str(&v.to_string(), Path::new("."), "obs").unwrap();
    assert!(!s.robot_free(&p(10.0, 7.5)), "deep inside the block");
    assert!(
        !s.robot_free(&p(10.0, 10.1)),
        "disc overlaps the block's edge"
    );
    assert!(s.robot_free(&p(10.0, 10.25)));
    assert!(!s.robot_path_free(&p(2.0, 7.5), &p(18.0, 7.5)));
    assert!(!s.world.line_of_sight(&p(2.0, 7.5), &p(18.0, 7.5)));
    // Free area: (20 − 0.4)² minus the 10 × 5 block dilated by 0.2 m.
    let exact = 19.6 * 19.6 - (50.0 + 2.0 * 0.2 * (10.0 + 5.0) + std::f64::consts::PI * 0.04);
    assert!(
        (s.free_area() - exact).abs() < 0.3,
        "{} vs {exact}",
        s.free_area()
    );
    let bad = json!({
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "obstacles": [ [[5, 5], [15, 5]] ],
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] } ],
        "start": { "mean": [2, 2, 0] }
    });
    let e = Scenario::from_json_str(&bad.to_string(), Path::new("."), "obs").unwrap_err();
    assert_eq!(e.to_string(), "obstacles[0]: fewer than 3 points");
}

#[test]
fn planning_clearance_narrows_doors_but_not_execution() {
    let v = json!({
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "walls": [ [[10, 0], [10, 9]], [[10, 11], [10, 20]] ],
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] } ],
        "robot": { "radius": 0.2 },
        "start": { "mean": [2, 2, 0] },
        "planner": { "clearance": 0.3 }
    });
    let s = Scenario::from_json_str(&v.to_string(), Path::new("."), "gap").unwrap();
    assert_eq!(s.planning_radius(), 0.5);
    // 0.6 m from the jamb end (10, 9): free for the robot and for planning.
    let (a, b) = (p(5.0, 9.6), p(15.0, 9.6));
    assert!(s.robot_path_free(&a, &b) && s.planning_path_free(&a, &b));
    // 0.4 m from it: the robot passes, planning keeps away.
    let (a, b) = (p(5.0, 9.4), p(15.0, 9.4));
    assert!(s.robot_path_free(&a, &b));
    assert!(!s.planning_path_free(&a, &b));
    assert!(s.robot_free(&p(10.0, 9.4)) && !s.planning_free(&p(10.0, 9.4)));
    // The planning free area is that of a 0.5 m disc.
    assert!((s.planning_free_area() - s.world.free_area(0.5)).abs() < 1e-12);
    assert!(s.planning_free_area() < s.free_area());
    let bad = json!({
        "bounds": { "min": [0, 0], "max": [20, 20] },
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]] } ],
        "start": { "mean": [2, 2, 0] },
        "planner": { "clearance": -0.1 }
    });
    let e = Scenario::from_json_str(&bad.to_string(), Path::new("."), "gap").unwrap_err();
    assert_eq!(
        e.to_string(),
        "planner.clearance: must not be negative (got -0.1)"
    );
}

/// `sweep_clear` must give exactly `segment_wall_distance > radius`, the definition it
/// short-cuts, including segments that pass a wall at exactly the radius.
fn assert_sweep_matches_definition(world: &World, segments: &[(Point, Point)], radius: f64) {
    for (a, b) in segments {
        assert_eq!(
            world.sweep_clear(a, b, radius),
            world.segment_wall_distance(a, b) > radius,
            "{a} → {b}, radius {radius}: distance {}",
            world.segment_wall_distance(a, b)
        );
    }
}

#[test]
fn sweep_clear_agrees_with_the_wall_distance() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut walls = Vec::new();
    for _ in 0..80 {
        let a = p(20.0 * uniform(), 20.0 * uniform());
        let b = p(a.x + 6.0 * uniform() - 3.0, a.y + 6.0 * uniform() - 3.0);
        walls.push([a, b]);
    }
    // Axis-aligned walls on a 0.25 m lattice, passed at exactly 0.5 below.
    walls.push([p(2.0, 2.0), p(6.0, 2.0)]);
    walls.push([p(15.0, 3.0), p(15.0, 8.0)]);
    let world = World::new(big_box(), walls, None);
    let mut segments: Vec<(Point, Point)> = (0..3000)
        .map(|_| {
            let a = p(20.0 * uniform(), 20.0 * uniform());
            (
                a,
                p(a.x + 8.0 * uniform() - 4.0, a.y + 8.0 * uniform() - 4.0),
            )
        })
        .collect();
    segments.push((p(1.0, 2.5), p(7.0, 2.5)));
    segments.push((p(1.0, 1.5), p(3.0, 1.5)));
    segments.push((p(14.5, 1.0), p(14.5, 9.0)));
    segments.push((p(6.5, 2.0), p(9.0, 2.0)));
    for radius in [0.05, 0.35, 0.5, 1.0] {
        assert_sweep_matches_definition(&world, &segments, radius);
    }
    // Every decision is also the same as with no grid help at all: an empty world is clear.
    let empty = World::new(big_box(), vec![], None);
    assert!(empty.sweep_clear(&p(1.0, 1.0), &p(19.0, 19.0), 0.5));
}

#[test]
fn sweep_clear_agrees_with_the_wall_distance_on_the_shipped_maps() {
    for name in ["office.json", "willow.json", "lab.json"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name);
        let scenario = Scenario::load(&path).unwrap();
        let bounds = scenario.world.bounds();
        let mut state = 0xd1b5_4a32_d192_ed03u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let segments: Vec<(Point, Point)> = (0..4000)
            .map(|_| {
                let a = p(
                    bounds.min.x + bounds.width() * uniform(),
                    bounds.min.y + bounds.height() * uniform(),
                );
                (
                    a,
                    p(a.x + 6.0 * uniform() - 3.0, a.y + 6.0 * uniform() - 3.0),
                )
            })
            .collect();
        assert_sweep_matches_definition(&scenario.world, &segments, scenario.planning_radius());
    }
}

/// The free-area estimate cell by cell, as its definition states it: a cell counts when
/// its centre is inside the bounds shrunk by the radius, in no obstacle and farther than
/// the radius from every wall (the exhaustive oracle for the row-wise count).
fn free_area_cell_by_cell(world: &World, radius: f64) -> f64 {
    let cell = tmpnav_world::defaults::limits::FREE_AREA_CELL;
    let b = world.bounds();
    let columns = (b.width() / cell).ceil() as usize;
    let rows = (b.height() / cell).ceil() as usize;
    let mut free = 0usize;
    for r in 0..rows {
        let y = b.min.y + (r as f64 + 0.5) * cell;
        // Only walls whose vertical extent comes within the radius of this row can be
        // within the radius of one of its cells: the same exhaustive test, without measuring
        // the traced Willow map's thousands of walls at every one of its million cells.
        let near_row: Vec<&[Point; 2]> = world
            .walls()
            .iter()
            .filter(|[s, t]| s.y.min(t.y) - radius <= y && y <= s.y.max(t.y) + radius)
            .collect();
        for c in 0..columns {
            let p = p(b.min.x + (c as f64 + 0.5) * cell, y);
            let inside = p.x - radius >= b.min.x
                && p.x + radius <= b.max.x
                && p.y - radius >= b.min.y
                && p.y + radius <= b.max.y
                && b.contains(&p);
            if inside
                && !world.in_obstacle(&p)
                && near_row
                    .iter()
                    .all(|[s, t]| tmpnav_world::geometry::point_segment_distance(&p, s, t) > radius)
            {
                free += 1;
            }
        }
    }
    free as f64 * cell * cell
}

#[test]
fn free_area_counts_exactly_the_free_cells() {
    // Solid polygons (convex, concave, slanted edges) and free-standing walls.
    let world = World::new(
        big_box(),
        vec![[p(1.0, 1.0), p(6.0, 3.3)], [p(12.0, 18.0), p(19.0, 18.0)]],
        None,
    )
    .with_obstacles(vec![
        vec![p(3.0, 5.0), p(8.0, 5.5), p(7.0, 9.0), p(3.5, 8.0)],
        vec![
            p(10.0, 2.0),
            p(16.0, 2.0),
            p(16.0, 8.0),
            p(14.0, 8.0),
            p(14.0, 4.0),
            p(12.0, 4.0),
            p(12.0, 8.0),
            p(10.0, 8.0),
        ],
        vec![p(4.0, 12.0), p(9.0, 16.5), p(2.5, 17.3)],
    ]);
    for radius in [0.0, 0.1, 0.2, 0.35, 1.3] {
        assert_eq!(
            world.free_area(radius),
            free_area_cell_by_cell(&world, radius),
            "radius {radius}"
        );
    }
    for name in ["office.json", "willow.json", "lab.json"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(name);
        let scenario = Scenario::load(&path).unwrap();
        let radius = scenario.planning_radius();
        assert_eq!(
            scenario.world.free_area(radius),
            free_area_cell_by_cell(&scenario.world, radius),
            "{name}"
        );
    }
}
