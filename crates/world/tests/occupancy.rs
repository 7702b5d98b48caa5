//! Occupancy maps: PGM reading, thresholds, tracing into walls, and a map-based scenario.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use tmpnav_world::occupancy::{MapYaml, OccupancyGrid, parse_pgm};
use tmpnav_world::{Point, Scenario};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-occ-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn yaml(image: &str) -> MapYaml {
    serde_yaml_ng::from_str(&format!(
        "image: {image}\nresolution: 1.0\norigin: [0.0, 0.0, 0.0]\n"
    ))
    .unwrap()
}

#[test]
fn ascii_and_binary_pgm_agree() {
    let ascii = b"P2\n# a comment\n3 2\n255\n0 128 255\n255 255 0\n";
    let mut binary = b"P5\n3 2\n255\n".to_vec();
    binary.extend_from_slice(&[0, 128, 255, 255, 255, 0]);
    let a = parse_pgm(ascii).unwrap();
    let b = parse_pgm(&binary).unwrap();
    assert_eq!(a, b);
    assert_eq!((a.width, a.height, a.max_value), (3, 2, 255));
    assert_eq!(a.pixels, vec![0, 128, 255, 255, 255, 0]);
    let mut wide = b"P5 1 1 1000 ".to_vec();
    wide.extend_from_slice(&1000u16.to_be_bytes());
    assert_eq!(parse_pgm(&wide).unwrap().pixels, vec![1000]);
}

#[test]
fn bad_pgm_files_are_explained() {
    assert_eq!(
        parse_pgm(b"P6\n1 1\n255\n").unwrap_err(),
        "not a PGM image (magic `P6`, expected P2 or P5)"
    );
    assert_eq!(
        parse_pgm(b"P2\n2 2\n255\n0 0 0\n").unwrap_err(),
        "4 pixels expected, found 3"
    );
    assert_eq!(
        parse_pgm(b"P2\n1 1\n255\n300\n").unwrap_err(),
        "pixel 0: 300 exceeds maxval 255"
    );
    assert_eq!(
        parse_pgm(b"P5\n2 2\n255\n\x00").unwrap_err(),
        "raster too short: 1 bytes for 4 pixels"
    );
}

#[test]
fn thresholds_and_negate_follow_map_server() {
    // Pixel 0 is black (occupancy 1), 255 white (0), 128 mid-grey (≈0.498: unknown).
    let image = parse_pgm(b"P2\n3 1\n255\n0 128 255\n").unwrap();
    let grid = OccupancyGrid::from_image(&image, &yaml("m.pgm"), Path::new("m.yaml")).unwrap();
    assert_eq!(
        grid.blocked,
        vec![true, true, false],
        "unknown counts as blocked"
    );
    let mut negated = yaml("m.pgm");
    negated.negate = 1;
    let grid = OccupancyGrid::from_image(&image, &negated, Path::new("m.yaml")).unwrap();
    assert_eq!(grid.blocked, vec![false, true, true]);
    let mut rotated = yaml("m.pgm");
    rotated.origin[2] = 0.5;
    let e = OccupancyGrid::from_image(&image, &rotated, Path::new("m.yaml")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "m.yaml: not supported: a rotated map origin (yaw must be 0)"
    );
}

#[test]
fn a_tiny_map_traces_into_merged_walls() {
    // 4 × 3 image, top row first:
    //   . . . .
    //   . # # .
    //   . . . .
    // One 2 × 1 obstacle in the middle row, columns 1–2 (row 1 from the bottom).
    let image =
        parse_pgm(b"P2\n4 3\n255\n255 255 255 255\n255 0 0 255\n255 255 255 255\n").unwrap();
    let grid = OccupancyGrid::from_image(&image, &yaml("m.pgm"), Path::new("m.yaml")).unwrap();
    assert!(grid.cell_blocked(1, 1) && grid.cell_blocked(2, 1));
    assert!(!grid.cell_blocked(0, 1) && !grid.cell_blocked(1, 0));
    assert!(grid.cell_blocked(-1, 0), "outside the image is blocked");
    let mut walls: Vec<[(f64, f64); 2]> = grid
        .trace_walls()
        .iter()
        .map(|[a, b]| [(a.x, a.y), (b.x, b.y)])
        .collect();
    walls.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut expected = vec![
        // The image border (outside is blocked, border cells are free).
        [(0.0, 0.0), (4.0, 0.0)],
        [(0.0, 3.0), (4.0, 3.0)],
        [(0.0, 0.0), (0.0, 3.0)],
        [(4.0, 0.0), (4.0, 3.0)],
        // The obstacle's outline, its top and bottom merged from two unit edges each.
        [(1.0, 1.0), (3.0, 1.0)],
        [(1.0, 2.0), (3.0, 2.0)],
        [(1.0, 1.0), (1.0, 2.0)],
        [(3.0, 1.0), (3.0, 2.0)],
    ];
    expected.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(walls, expected);
    assert!(grid.point_blocked(&Point::new(1.5, 1.5)));
    assert!(
        grid.point_blocked(&Point::new(1.0, 1.5)),
        "cell edges belong to the obstacle"
    );
    assert!(!grid.point_blocked(&Point::new(0.5, 1.5)));
}

#[test]
fn a_scenario_on_a_map_file() {
    let dir = temp_dir("scenario");
    // 6 × 4 cells of 0.5 m, a solid block in columns 2–3 of rows 1–2 (from the top).
    std::fs::write(
        dir.join("m.pgm"),
        "P2\n6 4\n255\n\
         255 255 255 255 255 255\n\
         255 255 0 0 255 255\n\
         255 255 0 0 255 255\n\
         255 255 255 255 255 255\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("m.yaml"),
        "image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let json = r#"{
        "occupancy_map": "m.yaml",
        "regions": [ { "name": "s", "kind": "start", "polygon": [[1.1,2.1],[1.9,2.1],[1.9,2.9],[1.1,2.9]] } ],
        "landmarks": [ { "id": 1, "position": [2.5, 3.0] } ],
        "robot": { "radius": 0.1 },
        "start": { "mean": [1.5, 2.5, 0.0] }
    }"#;
    let e = Scenario::from_json_str(json, &dir, "map").unwrap_err();
    assert_eq!(
        e.to_string(),
        "landmarks[0].position: inside a wall (keep landmarks at least 0.01 m from walls)"
    );
    let json = json.replace("[2.5, 3.0]", "[3.75, 3.75]");
    let s = Scenario::from_json_str(&json, &dir, "map").unwrap();
    let b = s.world.bounds();
    assert_eq!((b.min.x, b.min.y, b.max.x, b.max.y), (1.0, 2.0, 4.0, 4.0));
    // Block occupies x ∈ [2, 3], y ∈ [2.5, 3.5].
    assert!(!s.robot_free(&Point::new(2.5, 3.0)), "inside the block");
    assert!(
        !s.robot_free(&Point::new(1.95, 3.0)),
        "disc overlaps the block"
    );
    assert!(s.robot_free(&Point::new(1.5, 3.0)));
    assert!(!s.robot_path_free(&Point::new(1.5, 3.0), &Point::new(3.5, 3.0)));
    assert!(s.robot_path_free(&Point::new(1.5, 2.2), &Point::new(3.5, 2.2)));
    // Free area: centres range over x ∈ [1.1, 3.9], y ∈ [2.1, 3.9] (2.8 × 1.8), minus the
    // unit block dilated by 0.1 m (1 + 4 · 0.1 + π · 0.01), which lies wholly inside it.
    let exact = 2.8 * 1.8 - (1.0 + 4.0 * 0.1 + std::f64::consts::PI * 0.01);
    assert!(
        (s.free_area() - exact).abs() < 0.03,
        "{} vs {exact}",
        s.free_area()
    );
    // The wall hides the landmark from the far side of the block.
    assert!(!s.landmark_visible(&Point::new(1.5, 3.0), &s.landmarks[0]));
    assert!(s.landmark_visible(&Point::new(3.5, 2.2), &s.landmarks[0]));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn map_file_errors_name_the_file() {
    let dir = temp_dir("errors");
    std::fs::write(
        dir.join("m.yaml"),
        "image: m.png\nresolution: 0.5\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    let e = OccupancyGrid::load(&dir.join("m.yaml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.ends_with("m.yaml: not supported: map image `m.png` (only PGM, P2 or P5)"),
        "{e}"
    );
    std::fs::write(
        dir.join("m.yaml"),
        "image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\ncolour: 3\n",
    )
    .unwrap();
    let e = OccupancyGrid::load(&dir.join("m.yaml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `colour`"), "{e}");
    std::fs::write(
        dir.join("m.yaml"),
        "image: m.pgm\nresolution: -0.5\norigin: [0, 0, 0]\n",
    )
    .unwrap();
    std::fs::write(dir.join("m.pgm"), "P2 1 1 255 255").unwrap();
    let e = OccupancyGrid::load(&dir.join("m.yaml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.ends_with("m.yaml: resolution: must be a positive number (got -0.5)"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
