//! End-to-end tests of `tmpnav roadmap`: summary numbers, JSON, the picture, and the exit
//! codes of bad scenarios and bad flags.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmpnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-roadmap-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn json_summary(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["roadmap", "--json"];
    all.extend_from_slice(args);
    let out = tmpnav(&all);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn office_roadmap_summary_and_picture() {
    let dir = temp_dir("office");
    let svg = dir.join("office.svg");
    let out = tmpnav(&[
        "roadmap",
        "--scenario",
        "scenarios/office.json",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    for key in [
        "free area",
        "nodes",
        "reachable",
        "edges",
        "build time",
        "picture",
    ] {
        assert!(
            stdout.lines().any(|l| l.starts_with(key)),
            "no `{key}` line in\n{stdout}"
        );
    }
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(picture.starts_with("<svg "));
    for name in ["s", "c1", "c5", "c9", "l"] {
        assert!(
            picture.contains(&format!(">{name}</text>")),
            "region {name} not drawn"
        );
    }
    assert!(picture.contains("roadmap ("), "roadmap legend entry");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn counts_are_consistent_and_the_density_is_honoured() {
    let v = json_summary(&[
        "--scenario",
        "scenarios/lab.json",
        "--density",
        "3",
        "--seed",
        "4",
    ]);
    let nodes = v["nodes"].as_u64().unwrap();
    let samples = v["samples"].as_u64().unwrap();
    let instantiations = v["instantiations"].as_u64().unwrap();
    assert_eq!(1 + samples + instantiations, nodes);
    // The lab has no closed-off pocket, so every node is reachable from the start.
    assert_eq!(v["reachable_nodes"].as_u64(), Some(nodes));
    assert_eq!(
        v["directed_edges"].as_u64().unwrap(),
        2 * v["connections"].as_u64().unwrap()
    );
    // Four regions, five instantiations each (the lab's planner section).
    assert_eq!(instantiations, 20);
    // d samples per m² of the free area (checked against hand geometry below).
    let area = v["free_area_m2"].as_f64().unwrap();
    assert!(
        (samples as f64 - 3.0 * area).abs() <= 1.0,
        "{samples} samples for {area} m²"
    );
    assert_eq!(v["density"].as_f64(), Some(3.0));
    assert_eq!(v["seed"].as_u64(), Some(4));
    // Same seed, same roadmap; the build times are reported for each phase.
    let again = json_summary(&[
        "--scenario",
        "scenarios/lab.json",
        "--density",
        "3",
        "--seed",
        "4",
    ]);
    assert_eq!(again["connections"], v["connections"]);
    // Each phase did work, and the phases are parts of the total.
    let seconds = |phase: &str| v["build_seconds"][phase].as_f64().unwrap();
    for phase in ["sampling", "connection", "transfer_matrices"] {
        assert!(seconds(phase) > 0.0, "{phase} was not timed: {v:#}");
    }
    let parts = seconds("sampling")
        + seconds("connection")
        + seconds("observations")
        + seconds("transfer_matrices");
    assert!(parts <= seconds("total") + 1e-6, "{v:#}");
}

#[test]
fn the_office_roadmap_has_passage_nodes_and_the_flag_turns_them_off() {
    let v = json_summary(&["--scenario", "scenarios/office.json", "--density", "0.5"]);
    assert_eq!(
        v["passage_width"].as_f64(),
        Some(4.5),
        "the office's own setting"
    );
    assert_eq!(v["doors"].as_u64(), Some(10), "{v:#}");
    let count = |v: &serde_json::Value, key: &str| v[key].as_u64().unwrap();
    let passage_nodes = count(&v, "passage_nodes");
    // A centre and two axis nodes per door, and the corridor points.
    assert!(passage_nodes >= 30, "{v:#}");
    assert_eq!(
        1 + count(&v, "samples") + count(&v, "instantiations") + passage_nodes,
        count(&v, "nodes")
    );
    let uniform = json_summary(&[
        "--scenario",
        "scenarios/office.json",
        "--density",
        "0.5",
        "--passage-width",
        "0",
    ]);
    assert_eq!(count(&uniform, "passage_nodes"), 0);
    assert_eq!(count(&uniform, "samples"), count(&v, "samples"));
    assert_eq!(count(&uniform, "nodes") + passage_nodes, count(&v, "nodes"));
}

/// The free area the density multiplies, against hand geometry: a 10 × 8 m room with two
/// walls from the outer wall (x = 5, y in [0, 3] and [5, 8]) and a robot of radius 0.2.
/// The centre keeps 0.2 m from the outer walls, a (10 − 0.4) × (8 − 0.4) = 72.96 m²
/// rectangle; each wall takes a 0.4 × 2.8 m strip and a half disc of radius 0.2 at its
/// free end: 72.96 − 2 (1.12 + 0.02 π) = 70.594 m². The CLI estimates it on a 5 cm grid.
#[test]
fn the_free_area_matches_hand_geometry() {
    let dir = temp_dir("room");
    let file = dir.join("room.json");
    std::fs::write(
        &file,
        r#"{
  "bounds": { "min": [0.0, 0.0], "max": [10.0, 8.0] },
  "walls": [ [[5.0, 0.0], [5.0, 3.0]], [[5.0, 5.0], [5.0, 8.0]] ],
  "regions": [
    { "name": "s", "kind": "start", "polygon": [[1,1],[3,1],[3,3],[1,3]] },
    { "name": "c1", "kind": "cubicle", "polygon": [[7,5],[9,5],[9,7],[7,7]] }
  ],
  "landmarks": [ { "id": 1, "position": [2.0, 6.0], "label": "printer" } ],
  "robot": { "radius": 0.2 },
  "start": { "mean": [2.0, 2.0, 0.0] },
  "planner": { "clearance": 0.0, "density": 2.0 }
}"#,
    )
    .unwrap();
    let v = json_summary(&["--scenario", file.to_str().unwrap()]);
    let area = v["free_area_m2"].as_f64().unwrap();
    let expected = 72.96 - 2.0 * (1.12 + 0.02 * std::f64::consts::PI);
    assert!(
        (area - expected).abs() < 0.01 * expected,
        "free area {area} m², by hand {expected} m²"
    );
    let samples = v["samples"].as_u64().unwrap() as f64;
    assert!((samples - 2.0 * area).abs() <= 1.0, "{samples} samples");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scenario_errors_exit_1_with_the_field_path() {
    let dir = temp_dir("bad");
    let file = dir.join("bad.json");
    std::fs::write(
        &file,
        r#"{
  "bounds": { "min": [0, 0], "max": [10, 10] },
  "regions": [ { "name": "s", "kind": "start", "polygon": [[1, 1], [3, 1]] } ],
  "start": { "mean": [2, 2, 0] }
}"#,
    )
    .unwrap();
    let out = tmpnav(&["roadmap", "--scenario", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("bad.json: regions[0].polygon: fewer than 3 points"),
        "{stderr}"
    );
    std::fs::write(
        &file,
        r#"{ "bounds": { "min": [0, 0], "max": [10, 10] }, "robots": 1 }"#,
    )
    .unwrap();
    let out = tmpnav(&["roadmap", "--scenario", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("robots: unknown field `robots`"),
        "{}",
        text(&out.stderr)
    );
    let out = tmpnav(&["roadmap", "--scenario", "scenarios/no-such-file.json"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("no-such-file.json: cannot read"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_region_behind_closed_walls_is_reported() {
    let dir = temp_dir("closed");
    let file = dir.join("closed.json");
    // Region c1 sits in a room with no door.
    std::fs::write(
        &file,
        r#"{
  "bounds": { "min": [0, 0], "max": [10, 10] },
  "walls": [ [[6, 6], [9, 6], [9, 9], [6, 9], [6, 6]] ],
  "regions": [
    { "name": "s", "kind": "start", "polygon": [[1, 1], [3, 1], [3, 3], [1, 3]] },
    { "name": "c1", "kind": "cubicle", "polygon": [[6.5, 6.5], [8.5, 6.5], [8.5, 8.5], [6.5, 8.5]] }
  ],
  "start": { "mean": [2, 2, 0] },
  "planner": { "density": 2 }
}"#,
    )
    .unwrap();
    let out = tmpnav(&["roadmap", "--scenario", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("not reachable") && stderr.contains("c1"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_flags_are_usage_errors() {
    let out = tmpnav(&[
        "roadmap",
        "--scenario",
        "scenarios/lab.json",
        "--density",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--density: must be positive (got 0)"));
    let out = tmpnav(&[
        "roadmap",
        "--scenario",
        "scenarios/lab.json",
        "--density",
        "-2",
    ]);
    assert_eq!(out.status.code(), Some(2));
    for (width, message) in [
        ("-1", "--passage-width: must not be negative (got -1)"),
        ("20", "--passage-width: 20 m is beyond the limit of 10 m"),
    ] {
        let out = tmpnav(&[
            "roadmap",
            "--scenario",
            "scenarios/lab.json",
            "--passage-width",
            width,
        ]);
        assert_eq!(out.status.code(), Some(2), "{width}");
        assert!(text(&out.stderr).contains(message), "{}", text(&out.stderr));
    }
    let out = tmpnav(&["roadmap", "--scenario", "scenarios/lab.json", "--seed", "x"]);
    assert_eq!(out.status.code(), Some(2));
    let out = tmpnav(&["roadmap"]);
    assert_eq!(out.status.code(), Some(2));
}

/// The office promises (scenarios/README.md): at the default d = 1.5, config-4 finds a
/// motion plan within η for most cubicles, and the short route through the landmark-poor
/// south corridor is far worse in c_Σ + c_Σg than the informed route.
#[test]
fn office_has_information_rich_and_poor_routes() {
    use tmpnav_prm::{
        ExactOptions, Prepared, Query, RegionOutcome, Roadmap, Uncertainty, exact, scenario,
        shortest_length,
    };
    let office = tmpnav_world::Scenario::load(&root().join("scenarios/office.json")).unwrap();
    let roadmap = Roadmap::build(
        &office,
        &scenario::roadmap_config(&office),
        scenario::start_position(&office),
    )
    .unwrap();
    let estimator = tmpnav_ekf::TransferEstimator::new(scenario::models(&office)).unwrap();
    let prepared = Prepared::new(estimator, &roadmap).unwrap();
    let query = Query {
        start: roadmap.start,
        belief: scenario::start_belief(&office),
        eta: office.planner.eta,
        targets: None,
        collision_budget: f64::INFINITY,
    };
    // A coarse ε keeps the test quick (ε = 0.1 took 138 s here in a debug build); the
    // answers stay within 1.5^h of the optimum, and the promise below holds by far.
    let options = ExactOptions {
        epsilon: 0.5,
        ..ExactOptions::default()
    };
    // The paper's search reaches most cubicles within η; the exact search then answers the
    // two routes compared below (each has a cost ceiling from bfs; a region with no walk
    // within η has none, and c8's search alone takes minutes).
    let reached = tmpnav_prm::bfs(&roadmap, &prepared, &Uncertainty, &query).unwrap();
    let compared = ["c5", "l"].map(|name| roadmap.region_index(name).unwrap());
    let targeted = Query {
        targets: Some(compared.to_vec()),
        ..query.clone()
    };
    let informed = exact(&roadmap, &prepared, &Uncertainty, &targeted, &options).unwrap();
    let unbounded = Query {
        eta: f64::INFINITY,
        ..query.clone()
    };
    let shortest = shortest_length(&roadmap, &prepared, &unbounded).unwrap();
    let goals: Vec<usize> = (0..roadmap.region_names.len())
        .filter(|&i| roadmap.region_names[i] != "s")
        .collect();
    let feasible = goals
        .iter()
        .filter(|&&i| matches!(reached.outcomes[i], RegionOutcome::Feasible(_)))
        .count();
    assert!(
        feasible >= 8,
        "config 4 feasible for only {feasible} of 10 goals"
    );
    // c_Σ + c_Σg of a plan: trace(Σ) summed over its nodes after the start, plus the goal's.
    let uncertainty = |outcome: &RegionOutcome| match outcome {
        RegionOutcome::Feasible(a) => {
            a.beliefs[1..].iter().map(|b| b.cov.trace()).sum::<f64>() + a.goal_trace
        }
        other => panic!("no plan: {other:?}"),
    };
    for name in ["c5", "l"] {
        let i = roadmap.region_index(name).unwrap();
        let poor = uncertainty(&shortest.outcomes[i]);
        let rich = uncertainty(&informed.outcomes[i]);
        assert!(
            poor > 3.0 * rich,
            "{name}: shortest route costs {poor:.2}, informed {rich:.2}"
        );
    }
}
