//! Property test: random mutations of the shipped scenarios, each of which makes the file
//! invalid in one known way, are all refused with the path of the mutated field, never
//! accepted and never a panic. The generator is a seeded SplitMix64 (this crate has no
//! proptest dependency); a failure prints the seed and the mutation, so it replays exactly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use tmpnav_world::{Scenario, ScenarioError, parse_spec};

/// Deterministic generator; SplitMix64 (Steele, Lea, Flood 2014).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    /// A float in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// The shipped JSON scenarios (those without an occupancy map, whose walls are listed),
/// and the hand-drawn Willow floor kept as a fixture (`tests/data`) since the shipped
/// Willow scenario is traced from a scan.
fn shipped() -> Vec<(String, Value)> {
    let mut out = Vec::new();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let files = std::fs::read_dir(scenarios_dir())
        .unwrap()
        .chain(std::fs::read_dir(fixtures).unwrap());
    for entry in files {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let value: Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            if value.get("bounds").is_some() && value.get("walls").is_some() {
                out.push((path.display().to_string(), value));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 2, "office and willow at least");
    out
}

fn load(v: &Value) -> Result<Scenario, ScenarioError> {
    Scenario::from_json_str(&v.to_string(), &scenarios_dir(), "mutated")
}

/// One invalid variant of `base` and the field path its refusal must name.
fn mutate(rng: &mut Rng, base: &Value) -> (String, Value, String) {
    let mut v = base.clone();
    let n_regions = v["regions"].as_array().unwrap().len();
    let n_landmarks = v["landmarks"].as_array().map_or(0, Vec::len);
    let bounds_max = [
        v["bounds"]["max"][0].as_f64().unwrap(),
        v["bounds"]["max"][1].as_f64().unwrap(),
    ];
    match rng.below(14) {
        0 => {
            let field = *rng.pick(&["bounds", "regions"]);
            v.as_object_mut().unwrap().remove(field);
            // serde reports a missing field at its parent (the top level, `.`) with the
            // field's name; `bounds` is optional with an occupancy map, so the validator
            // reports it at its own path.
            let expected = if field == "bounds" {
                "bounds|missing".to_owned()
            } else {
                format!(".|missing field `{field}`")
            };
            (format!("remove {field}"), v, expected)
        }
        1 => {
            // A required field inside an object: the start mean, a region's polygon or
            // name, a landmark's position.
            let i = rng.below(n_regions);
            let (what, path) = *rng.pick(&[
                ("mean", "start"),
                ("polygon", "regions"),
                ("name", "regions"),
            ]);
            if path == "start" {
                v["start"].as_object_mut().unwrap().remove(what);
                (
                    format!("remove start.{what}"),
                    v,
                    format!("start|missing field `{what}`"),
                )
            } else {
                v["regions"][i].as_object_mut().unwrap().remove(what);
                (
                    format!("remove regions[{i}].{what}"),
                    v,
                    format!("regions[{i}]|missing field `{what}`"),
                )
            }
        }
        2 => {
            let (field, pointer) = *rng.pick(&[
                ("robot.radius", "/robot/radius"),
                ("robot.alpha1", "/robot/alpha1"),
                ("robot.alpha3", "/robot/alpha3"),
                ("sensor.range", "/sensor/range"),
                ("sensor.sigma_range", "/sensor/sigma_range"),
                ("sensor.sigma_bearing", "/sensor/sigma_bearing"),
                ("planner.step_length", "/planner/step_length"),
                ("planner.eta", "/planner/eta"),
            ]);
            let value = -rng.uniform(1e-9, 10.0);
            *v.pointer_mut(pointer).unwrap() = json!(value);
            (format!("{field} = {value}"), v, field.to_owned())
        }
        3 => {
            // Zero where a positive value is needed (alphas may be zero: exact odometry).
            let field = *rng.pick(&[
                "robot.radius",
                "sensor.range",
                "sensor.sigma_range",
                "planner.density",
            ]);
            let pointer = format!("/{}", field.replace('.', "/"));
            *v.pointer_mut(&pointer).unwrap() = json!(0.0);
            (format!("{field} = 0"), v, field.to_owned())
        }
        4 => {
            // A bow-tie: swap two neighbouring vertices of a region's quadrilateral.
            let i = rng.below(n_regions);
            let polygon = v["regions"][i]["polygon"].as_array_mut().unwrap();
            if polygon.len() != 4 {
                return mutate(rng, base);
            }
            let k = rng.below(4);
            polygon.swap(k, (k + 1) % 4);
            (
                format!("regions[{i}] polygon self-intersecting"),
                v,
                format!("regions[{i}].polygon"),
            )
        }
        5 => {
            let i = rng.below(n_regions);
            let shift = [
                bounds_max[0] * rng.uniform(1.05, 3.0),
                bounds_max[1] * rng.uniform(-1.0, 1.0),
            ];
            for p in v["regions"][i]["polygon"].as_array_mut().unwrap() {
                let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                *p = json!([x + shift[0], y + shift[1]]);
            }
            (
                format!("regions[{i}] moved by {shift:?}"),
                v,
                format!("regions[{i}].polygon"),
            )
        }
        6 if n_landmarks > 0 => {
            // Onto a random point of a random wall segment.
            let walls = v["walls"].as_array().unwrap().clone();
            let wall = rng.pick(&walls).as_array().unwrap().clone();
            let k = rng.below(wall.len() - 1);
            let t = rng.uniform(0.0, 1.0);
            let (a, b) = (&wall[k], &wall[k + 1]);
            let at = |c: usize| {
                a[c].as_f64().unwrap() + t * (b[c].as_f64().unwrap() - a[c].as_f64().unwrap())
            };
            let i = rng.below(n_landmarks);
            v["landmarks"][i]["position"] = json!([at(0), at(1)]);
            (
                format!("landmarks[{i}] onto a wall at t = {t}"),
                v,
                format!("landmarks[{i}].position"),
            )
        }
        7 => {
            // Not positive definite: a negative or zero eigenvalue, or asymmetric.
            let covariance = match rng.below(3) {
                0 => json!([[0.01, 0, 0], [0, -rng.uniform(1e-6, 1.0), 0], [0, 0, 0.01]]),
                1 => json!([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]]),
                _ => json!([[1.0, 0.5, 0], [0.0, 1.0, 0], [0, 0, 1.0]]),
            };
            v["start"]["covariance"] = covariance.clone();
            (
                format!("start.covariance = {covariance}"),
                v,
                "start.covariance".to_owned(),
            )
        }
        8 => {
            let density = 10f64.powf(rng.uniform(6.0, 300.0));
            v["planner"]["density"] = json!(density);
            (
                format!("planner.density = {density}"),
                v,
                "planner.density".to_owned(),
            )
        }
        9 => {
            // JSON has no NaN or infinity: a number out of range must still be refused
            // at the field it sits in.
            let (field, pointer) = *rng.pick(&[
                ("robot.radius", "/robot/radius"),
                ("sensor.range", "/sensor/range"),
                ("planner.density", "/planner/density"),
            ]);
            let key = pointer.rsplit('/').next().unwrap();
            let text = v.to_string().replacen(
                &format!("\"{key}\":{}", v.pointer(pointer).unwrap()),
                &format!("\"{key}\":1e999"),
                1,
            );
            (
                format!("{field} = 1e999 (text)"),
                Value::String(text),
                field.to_owned(),
            )
        }
        10 => {
            v["planner"]["k"] = json!(0);
            v["planner"].as_object_mut().unwrap().remove("radius");
            ("planner.k = 0".to_owned(), v, "planner.k".to_owned())
        }
        11 => {
            let i = rng.below(n_regions);
            v["regions"][i]["polygon"] = json!([[1.0, 1.0], [2.0, 2.0]]);
            (
                format!("regions[{i}] two vertices"),
                v,
                format!("regions[{i}].polygon"),
            )
        }
        12 => {
            let i = rng.below(n_regions);
            v["regions"][i]["kind"] = json!("kitchen");
            (
                format!("regions[{i}].kind"),
                v,
                format!("regions[{i}].kind"),
            )
        }
        _ => {
            let x = bounds_max[0] * rng.uniform(1.01, 5.0);
            v["start"]["mean"][0] = json!(x);
            (format!("start.mean.x = {x}"), v, "start.mean".to_owned())
        }
    }
}

#[test]
fn every_mutation_is_refused_with_its_field_path() {
    let bases = shipped();
    for (name, base) in &bases {
        load(base).unwrap_or_else(|e| panic!("{name} must load: {e}"));
    }
    for seed in 0..2000u64 {
        let mut rng = Rng(seed);
        let (name, base) = rng.pick(&bases);
        let (what, mutated, field) = mutate(&mut rng, base);
        let result = match &mutated {
            Value::String(text) => Scenario::from_json_str(text, &scenarios_dir(), "mutated"),
            other => load(other),
        };
        let error = match result {
            Ok(_) => panic!("seed {seed}, {name}: `{what}` was accepted"),
            Err(e) => e,
        };
        // `path` or `path|words the message must contain`.
        let (field, words) = field.split_once('|').unwrap_or((&field, ""));
        let named = error.field().unwrap_or_default();
        assert!(
            named.starts_with(field) && error.to_string().contains(words),
            "seed {seed}, {name}: `{what}` refused at `{named}`, expected `{field}`: {error}"
        );
    }
}

#[test]
fn non_finite_values_anywhere_in_a_spec_are_refused_at_their_field() {
    // NaN and infinities cannot be written in JSON, but a spec built in code can hold
    // them; every float field is tried with each.
    let text = std::fs::read_to_string(scenarios_dir().join("office.json")).unwrap();
    type Setter = fn(&mut tmpnav_world::ScenarioSpec, f64);
    let fields: [(&str, Setter); 12] = [
        ("bounds.max", |s, x| s.bounds.as_mut().unwrap().max[0] = x),
        ("walls[1][0]", |s, x| s.walls[1][0][1] = x),
        ("regions[0].polygon", |s, x| s.regions[0].polygon[2][0] = x),
        ("landmarks[0].position", |s, x| {
            s.landmarks[0].position[1] = x
        }),
        ("robot.radius", |s, x| s.robot.radius = x),
        ("robot.alpha2", |s, x| s.robot.alpha2 = x),
        ("sensor.sigma_bearing", |s, x| s.sensor.sigma_bearing = x),
        ("start.mean", |s, x| s.start.mean[2] = x),
        ("start.covariance", |s, x| s.start.covariance[1][1] = x),
        ("planner.density", |s, x| s.planner.density = x),
        ("planner.step_length", |s, x| s.planner.step_length = x),
        ("planner.eta", |s, x| s.planner.eta = x),
    ];
    for (field, set) in fields {
        for value in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut spec = parse_spec(&text).unwrap();
            set(&mut spec, value);
            let error = Scenario::from_spec(spec, &scenarios_dir(), "office")
                .err()
                .unwrap_or_else(|| panic!("{field} = {value} was accepted"));
            let named = error.field().unwrap_or_default();
            assert!(
                named.starts_with(field),
                "{field} = {value} refused at `{named}`: {error}"
            );
        }
    }
}
