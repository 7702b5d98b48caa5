//! Every kind of bad value is refused with the path of its field and a precise message.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::{Value, json};
use std::path::Path;
use tmpnav_world::{Connection, Observations, Scenario, ScenarioError, UpdateAt, defaults};

/// A small valid scenario: a 10 × 8 m room split by a wall with a 2 m door.
fn base() -> Value {
    json!({
        "bounds": { "min": [0.0, 0.0], "max": [10.0, 8.0] },
        "walls": [ [[5.0, 0.0], [5.0, 3.0]], [[5.0, 5.0], [5.0, 8.0]] ],
        "regions": [
            { "name": "s", "kind": "start", "polygon": [[1,1],[3,1],[3,3],[1,3]] },
            { "name": "c1", "kind": "cubicle", "polygon": [[7,5],[9,5],[9,7],[7,7]] }
        ],
        "landmarks": [ { "id": 1, "position": [2.0, 6.0], "label": "printer" } ],
        "start": { "mean": [2.0, 2.0, 0.0] }
    })
}

fn load(v: &Value) -> Result<Scenario, ScenarioError> {
    Scenario::from_json_str(&v.to_string(), Path::new("."), "test")
}

fn error_of(v: &Value) -> String {
    load(v).expect_err("scenario should be refused").to_string()
}

fn with(mut v: Value, pointer: &str, new: Value) -> Value {
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let parent = v.pointer_mut(parent).unwrap();
    match parent {
        Value::Array(items) => items[key.parse::<usize>().unwrap()] = new,
        Value::Object(map) => {
            map.insert(key.to_string(), new);
        }
        _ => panic!("{pointer} is not inside an array or object"),
    }
    v
}

#[test]
fn the_base_scenario_loads_with_every_default() {
    let s = load(&base()).unwrap();
    assert_eq!(s.name, "test");
    assert_eq!(s.robot.radius, defaults::ROBOT_RADIUS);
    assert_eq!(
        s.robot.alpha,
        [
            defaults::ALPHA1,
            defaults::ALPHA2,
            defaults::ALPHA3,
            defaults::ALPHA4
        ]
    );
    assert_eq!(s.sensor.range, defaults::SENSOR_RANGE);
    assert_eq!(s.sensor.sigma_range, defaults::SIGMA_RANGE);
    assert_eq!(s.sensor.sigma_bearing, defaults::SIGMA_BEARING);
    assert!(s.sensor.line_of_sight);
    assert_eq!(s.planner.density, defaults::DENSITY);
    assert_eq!(s.planner.instantiations, defaults::INSTANTIATIONS);
    assert_eq!(
        s.planner.connection,
        Connection::Nearest(defaults::NEIGHBOURS_K)
    );
    assert_eq!(s.planner.step_length, defaults::STEP_LENGTH);
    assert_eq!(s.planner.eta, defaults::ETA);
    assert_eq!(s.planner.update_at, UpdateAt::Nodes);
    assert_eq!(s.planner.observations, Observations::Ml);
    assert_eq!(s.planner.seed, defaults::SEED);
    let diag = defaults::START_COVARIANCE_DIAGONAL;
    for (i, value) in diag.iter().enumerate() {
        assert_eq!(s.start.covariance[(i, i)], *value);
    }
    assert_eq!(s.landmarks[0].label, "printer");
    assert_eq!(s.world.walls().len(), 2);
}

#[test]
fn defaults_table_agrees_with_the_constants() {
    let value_of = |field: &str| {
        defaults::DEFAULTS
            .iter()
            .find(|r| r.field == field)
            .unwrap_or_else(|| panic!("no row for {field}"))
            .value
            .parse::<f64>()
            .unwrap()
    };
    assert_eq!(value_of("robot.radius"), defaults::ROBOT_RADIUS);
    assert_eq!(value_of("robot.alpha1"), defaults::ALPHA1);
    assert_eq!(value_of("robot.alpha2"), defaults::ALPHA2);
    assert_eq!(value_of("robot.alpha3"), defaults::ALPHA3);
    assert_eq!(value_of("robot.alpha4"), defaults::ALPHA4);
    assert_eq!(value_of("sensor.range"), defaults::SENSOR_RANGE);
    assert_eq!(value_of("sensor.sigma_range"), defaults::SIGMA_RANGE);
    assert_eq!(value_of("sensor.sigma_bearing"), defaults::SIGMA_BEARING);
    assert_eq!(value_of("planner.density"), defaults::DENSITY);
    assert_eq!(
        value_of("planner.instantiations"),
        defaults::INSTANTIATIONS as f64
    );
    assert_eq!(value_of("planner.k"), defaults::NEIGHBOURS_K as f64);
    assert_eq!(value_of("planner.step_length"), defaults::STEP_LENGTH);
    assert_eq!(value_of("planner.eta"), defaults::ETA);
    assert_eq!(value_of("planner.seed"), defaults::SEED as f64);
}

#[test]
fn unknown_fields_are_named_with_their_path() {
    let mut v = base();
    v["regions"][1]["colour"] = json!("red");
    let e = error_of(&v);
    assert!(
        e.starts_with("regions[1].colour: unknown field `colour`"),
        "{e}"
    );
    let mut v = base();
    v["robot"] = json!({ "radius": 0.2, "alpha5": 0.1 });
    assert!(
        error_of(&v).starts_with("robot.alpha5: unknown field `alpha5`"),
        "{}",
        error_of(&v)
    );
    let mut v = base();
    v["planer"] = json!({});
    assert!(error_of(&v).starts_with("planer: unknown field `planer`"));
}

#[test]
fn syntax_errors_carry_line_and_column() {
    let err = Scenario::from_json_str("{\n  \"bounds\": 3\n}", Path::new("."), "t").unwrap_err();
    match &err {
        ScenarioError::Syntax {
            field,
            line,
            column,
            ..
        } => {
            assert_eq!(field, "bounds");
            assert_eq!(*line, 2);
            assert!(*column > 0);
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn wrong_types_and_enum_values_are_named() {
    let v = with(base(), "/regions/0/kind", json!("kitchen"));
    assert!(error_of(&v).starts_with("regions[0].kind: unknown variant `kitchen`"));
    let mut v = base();
    v["planner"] = json!({ "update_at": "sometimes" });
    assert!(error_of(&v).starts_with("planner.update_at: unknown variant `sometimes`"));
}

#[test]
fn polygon_errors() {
    let v = with(base(), "/regions/1/polygon", json!([[7, 5], [9, 5]]));
    assert_eq!(error_of(&v), "regions[1].polygon: fewer than 3 points");
    let v = with(
        base(),
        "/regions/1/polygon",
        json!([[7, 5], [9, 7], [9, 5], [7, 7]]),
    );
    assert_eq!(
        error_of(&v),
        "regions[1].polygon: self-intersecting (edges 0 and 2 touch or cross)"
    );
    let v = with(
        base(),
        "/regions/1/polygon",
        json!([[7, 5], [11, 5], [9, 7]]),
    );
    assert_eq!(error_of(&v), "regions[1].polygon[1]: outside the bounds");
    let v = with(
        base(),
        "/regions/1/polygon",
        json!([[7, 5], [8, 5], [9, 5]]),
    );
    assert!(error_of(&v).starts_with("regions[1].polygon: self-intersecting"));
}

#[test]
fn region_names_must_be_pddl_names_and_unique() {
    let v = with(base(), "/regions/1/name", json!("S"));
    assert_eq!(
        error_of(&v),
        "regions[1].name: duplicate region `S` (PDDL names ignore case)"
    );
    let v = with(base(), "/regions/1/name", json!("4c"));
    assert!(error_of(&v).starts_with("regions[1].name: `4c` is not a PDDL name"));
}

#[test]
fn negative_and_zero_noise_and_radius() {
    let mut v = base();
    v["robot"] = json!({ "radius": -0.1 });
    assert_eq!(error_of(&v), "robot.radius: must be positive (got -0.1)");
    let mut v = base();
    v["robot"] = json!({ "alpha3": -0.01 });
    assert_eq!(
        error_of(&v),
        "robot.alpha3: must not be negative (got -0.01)"
    );
    let mut v = base();
    v["sensor"] = json!({ "sigma_bearing": 0.0 });
    assert_eq!(
        error_of(&v),
        "sensor.sigma_bearing: must be positive (got 0)"
    );
    let mut v = base();
    v["sensor"] = json!({ "range": -5.0 });
    assert_eq!(error_of(&v), "sensor.range: must be positive (got -5)");
}

#[test]
fn non_finite_values_built_in_code_are_refused() {
    // JSON cannot spell NaN or infinity (serde_json refuses 1e999), but a spec built in
    // code can carry them.
    let mut spec = tmpnav_world::parse_spec(&base().to_string()).unwrap();
    spec.sensor.sigma_range = f64::NAN;
    let e = Scenario::from_spec(spec.clone(), Path::new("."), "t").unwrap_err();
    assert_eq!(
        e.to_string(),
        "sensor.sigma_range: must be finite (got NaN)"
    );
    spec.sensor.sigma_range = 0.1;
    spec.regions[0].polygon[2] = [f64::INFINITY, 3.0];
    let e = Scenario::from_spec(spec, Path::new("."), "t").unwrap_err();
    assert_eq!(
        e.to_string(),
        "regions[0].polygon[2]: coordinates must be finite (got [inf, 3.0])"
    );
    let text = base().to_string().replace("10.0", "1e999");
    let e = Scenario::from_json_str(&text, Path::new("."), "t").unwrap_err();
    assert!(e.to_string().contains("number out of range"), "{e}");
}

#[test]
fn covariance_must_be_symmetric_positive_definite() {
    let v = with(
        base(),
        "/start/covariance",
        json!([[0.1, 0.0, 0.0], [0.0, -0.1, 0.0], [0.0, 0.0, 0.1]]),
    );
    assert_eq!(error_of(&v), "start.covariance: not positive definite");
    let v = with(
        base(),
        "/start/covariance",
        json!([[0.1, 0.05, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]),
    );
    assert_eq!(error_of(&v), "start.covariance: not symmetric");
    // Positive diagonal but indefinite: correlation above 1.
    let v = with(
        base(),
        "/start/covariance",
        json!([[0.1, 0.2, 0.0], [0.2, 0.1, 0.0], [0.0, 0.0, 0.1]]),
    );
    assert_eq!(error_of(&v), "start.covariance: not positive definite");
}

#[test]
fn landmark_errors() {
    let v = with(base(), "/landmarks/0/position", json!([5.0, 1.0]));
    assert_eq!(
        error_of(&v),
        "landmarks[0].position: inside a wall (keep landmarks at least 0.01 m from walls)"
    );
    let mut v = base();
    v["landmarks"] = json!([
        { "id": 3, "position": [2.0, 6.0] },
        { "id": 3, "position": [8.0, 2.0] }
    ]);
    assert_eq!(error_of(&v), "landmarks[1].id: duplicate landmark id 3");
    let v = with(base(), "/landmarks/0/position", json!([12.0, 1.0]));
    assert_eq!(error_of(&v), "landmarks[0].position: outside the bounds");
}

#[test]
fn planner_errors() {
    let mut v = base();
    v["planner"] = json!({ "density": 0.0 });
    assert_eq!(error_of(&v), "planner.density: must be positive (got 0)");
    v["planner"] = json!({ "density": 500.0 });
    assert_eq!(
        error_of(&v),
        "planner.density: 500 samples per m² is beyond the limit of 50"
    );
    v["planner"] = json!({ "k": 5, "radius": 2.0 });
    assert_eq!(
        error_of(&v),
        "planner: give either `k` or `radius`, not both"
    );
    v["planner"] = json!({ "k": 0 });
    assert_eq!(error_of(&v), "planner.k: must be in 1..=200 (got 0)");
    v["planner"] = json!({ "instantiations": 0 });
    assert_eq!(
        error_of(&v),
        "planner.instantiations: must be in 1..=1000 (got 0)"
    );
    v["planner"] = json!({ "step_length": -1.0 });
    assert_eq!(
        error_of(&v),
        "planner.step_length: must be positive (got -1)"
    );
    v["planner"] = json!({ "eta": 0.0 });
    assert_eq!(error_of(&v), "planner.eta: must be positive (got 0)");
    v["planner"] = json!({ "radius": 2.5, "observations": "sampled", "update_at": "steps" });
    let s = load(&v).unwrap();
    assert_eq!(s.planner.connection, Connection::Radius(2.5));
    assert_eq!(s.planner.observations, Observations::Sampled);
    assert_eq!(s.planner.update_at, UpdateAt::Steps);
    let mut p = s.planner;
    assert_eq!(
        p.set_density(-1.0).unwrap_err().to_string(),
        "planner.density: must be positive (got -1)"
    );
    p.set_density(2.0).unwrap();
    assert_eq!(p.density, 2.0);
}

#[test]
fn start_errors() {
    let v = with(base(), "/start/mean", json!([5.0, 1.0, 0.0]));
    assert_eq!(
        error_of(&v),
        "start.mean: the robot disc there touches a wall or leaves the bounds"
    );
    let v = with(base(), "/start/mean", json!([4.0, 6.5, 0.0]));
    assert_eq!(error_of(&v), "start.mean: not inside the start region `s`");
    let v = with(base(), "/start/mean", json!([2.0, 2.0, 7.0]));
    let s = load(&v).unwrap();
    assert!((s.start.mean.z - (7.0 - std::f64::consts::TAU)).abs() < 1e-12);
}

#[test]
fn bounds_and_wall_errors() {
    let v = with(base(), "/bounds/max", json!([0.0, 8.0]));
    assert_eq!(error_of(&v), "bounds: max must exceed min in x and in y");
    let mut v = base();
    v.as_object_mut().unwrap().remove("bounds");
    assert_eq!(
        error_of(&v),
        "bounds: missing (required unless `occupancy_map` is given)"
    );
    let v = with(base(), "/walls/1", json!([[5.0, 5.0]]));
    assert_eq!(error_of(&v), "walls[1]: a polyline needs at least 2 points");
    let v = with(base(), "/walls/1", json!([[5.0, 5.0], [5.0, 5.0]]));
    assert_eq!(
        error_of(&v),
        "walls[1][1]: repeats the previous point (zero-length wall)"
    );
    let v = with(base(), "/walls/1/1", json!([5.0, 9.0]));
    assert_eq!(error_of(&v), "walls[1][1]: outside the bounds");
}

#[test]
fn file_errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("tmpnav-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.json");
    let mut v = base();
    v["robot"] = json!({ "radius": -0.1 });
    std::fs::write(&file, v.to_string()).unwrap();
    let e = Scenario::load(&file).unwrap_err();
    assert_eq!(e.field(), Some("robot.radius"));
    assert_eq!(
        e.to_string(),
        format!(
            "{}: robot.radius: must be positive (got -0.1)",
            file.display()
        )
    );
    let missing = dir.join("missing.json");
    assert!(
        Scenario::load(&missing)
            .unwrap_err()
            .to_string()
            .contains("cannot read")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scenario_readme_shows_every_default_row() {
    let readme = std::fs::read_to_string(
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/README.md"),
    )
    .unwrap();
    for row in defaults::DEFAULTS {
        let line = format!("| `{}` | {} | {} |", row.field, row.value, row.meaning);
        assert!(
            readme.contains(&line),
            "scenarios/README.md lacks the row\n{line}"
        );
    }
}

#[test]
fn goal_margin_must_be_finite_and_not_negative() {
    for (value, message) in [
        (
            "-0.1",
            "planner.goal_margin: must not be negative (got -0.1)",
        ),
        ("1e999", "planner.goal_margin"),
    ] {
        let text = format!(
            r#"{{"bounds": {{"min": [0, 0], "max": [20, 20]}},
                "regions": [{{"name": "s", "kind": "start", "polygon": [[1,1],[4,1],[4,4],[1,4]]}}],
                "start": {{"mean": [2, 2, 0]}},
                "planner": {{"goal_margin": {value}}}}}"#
        );
        let error = tmpnav_world::Scenario::from_json_str(&text, std::path::Path::new("."), "m")
            .unwrap_err()
            .to_string();
        assert!(error.contains(message), "{error}");
    }
}

/// Every planner parameter has limits (scenarios/README.md), enforced by the one check,
/// `Planner::validate`, that the reader, `--param` and the CLI flags share.
#[test]
fn every_planner_limit_is_enforced_with_the_field_named() {
    let cases: &[(&str, Value, &str)] = &[
        ("density", json!(0.0), "planner.density: must be positive"),
        (
            "density",
            json!(51.0),
            "planner.density: 51 samples per m² is beyond the limit of 50",
        ),
        ("density", json!(1e12), "beyond the limit of 50"),
        (
            "instantiations",
            json!(0),
            "planner.instantiations: must be in 1..=1000 (got 0)",
        ),
        (
            "instantiations",
            json!(1001),
            "planner.instantiations: must be in 1..=1000",
        ),
        ("k", json!(0), "planner.k: must be in 1..=200 (got 0)"),
        ("k", json!(201), "planner.k: must be in 1..=200"),
        ("radius", json!(0.0), "planner.radius: must be positive"),
        (
            "radius",
            json!(101.0),
            "planner.radius: 101 m is beyond the limit of 100 m",
        ),
        (
            "step_length",
            json!(0.0),
            "planner.step_length: must be positive",
        ),
        (
            "step_length",
            json!(1e-300),
            "planner.step_length: 1e-300 m is below the limit of 0.01 m",
        ),
        ("step_length", json!(0.001), "below the limit"),
        (
            "step_length",
            json!(11.0),
            "planner.step_length: 11 m is longer than the world",
        ),
        ("eta", json!(0.0), "planner.eta: must be positive"),
        ("eta", json!(-1.0), "planner.eta: must be positive"),
        (
            "collision_probability",
            json!(0.0),
            "planner.collision_probability: must be in (0, 1] (got 0)",
        ),
        (
            "collision_probability",
            json!(1.01),
            "planner.collision_probability: must be in (0, 1] (got 1.01)",
        ),
        (
            "risk_inflation",
            json!(0.5),
            "planner.risk_inflation: must be in [1, 1000] (got 0.5)",
        ),
        (
            "risk_inflation",
            json!(1e4),
            "planner.risk_inflation: must be in [1, 1000] (got 10000)",
        ),
        (
            "passage_width",
            json!(-0.5),
            "planner.passage_width: must not be negative",
        ),
        (
            "passage_width",
            json!(25.0),
            "planner.passage_width: 25 m is beyond the limit of 10 m",
        ),
        (
            "clearance",
            json!(-0.1),
            "planner.clearance: must not be negative",
        ),
        (
            "goal_margin",
            json!(-0.1),
            "planner.goal_margin: must not be negative",
        ),
    ];
    for (key, value, message) in cases {
        let mut v = base();
        v["planner"] = json!({ *key: value });
        let err = error_of(&v);
        assert!(err.contains(message), "{key} = {value}: {err}");
    }
    // A planner built in code goes through the same check.
    let mut planner = load(&base()).unwrap().planner;
    planner.step_length = 1e-300;
    assert!(
        planner
            .validate()
            .unwrap_err()
            .to_string()
            .contains("below the limit")
    );
    let mut planner = load(&base()).unwrap().planner;
    assert!(planner.set_density(1e12).is_err());
    assert!(planner.set_density(2.0).is_ok());
}
