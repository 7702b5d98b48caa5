//! Hostile scenario files through the CLI: `tmpnav roadmap --scenario` refuses each with
//! exit 1 and a message naming the file and the field path, never a panic, never a hang.
//! (The random mutations at library level are in crates/world/tests/mutations.rs.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::{Value, json};
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use tmpnav_tests::{tmpnav_binary, workspace_root};

/// Generous: a refusal takes milliseconds; this only turns a hang into a failure.
const HANG: Duration = Duration::from_secs(120);

fn office() -> Value {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/office.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Run `tmpnav` with `args`, killing it if it outlives [`HANG`].
fn run(args: &[&str]) -> Output {
    let binary = tmpnav_binary();
    assert!(
        binary.is_file(),
        "{} is missing: run `cargo build --workspace` first (`cargo xtask test` does)",
        binary.display()
    );
    let mut child = Command::new(binary)
        .current_dir(workspace_root())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > HANG {
            child.kill().unwrap();
            panic!("tmpnav {args:?} hung for {HANG:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-scenarios-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, text).unwrap();
    path
}

fn assert_refused(name: &str, text: &str, field: &str) {
    let path = write(name, text);
    let output = run(&["roadmap", "--scenario", path.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    let expected = format!("{}: {field}", path.display());
    assert!(
        stderr.contains(&expected),
        "{name}: expected `{expected}` in:\n{stderr}"
    );
}

#[test]
fn each_kind_of_bad_scenario_exits_1_with_the_field_path() {
    let cases: Vec<(&str, &str, Value)> = vec![
        ("negative-radius", "robot.radius", json!(-0.2)),
        ("zero-sigma", "sensor.sigma_range", json!(0.0)),
        ("negative-alpha", "robot.alpha4", json!(-1e-3)),
        ("zero-density", "planner.density", json!(0.0)),
        ("huge-density", "planner.density", json!(1e12)),
        // Used to panic in `tmpnav roadmap` with "capacity overflow" (exit 101).
        ("tiny-step", "planner.step_length", json!(1e-300)),
        (
            "not-pd",
            "start.covariance",
            json!([[0.01, 0, 0], [0, -0.01, 0], [0, 0, 0.0025]]),
        ),
    ];
    for (name, field, value) in cases {
        let mut v = office();
        let pointer = format!("/{}", field.replace('.', "/"));
        *v.pointer_mut(&pointer).unwrap() = value;
        assert_refused(name, &v.to_string(), field);
    }
}

#[test]
fn geometry_faults_exit_1_with_the_field_path() {
    // A bow-tie region, a region outside the map, a landmark on the outer wall.
    let mut v = office();
    v["regions"][0]["polygon"] = json!([[1, 1], [3, 3], [3, 1], [1, 3]]);
    assert_refused("bow-tie", &v.to_string(), "regions[0].polygon");
    let mut v = office();
    v["regions"][1]["polygon"] = json!([[40, 1], [42, 1], [42, 3], [40, 3]]);
    assert_refused("outside", &v.to_string(), "regions[1].polygon");
    let mut v = office();
    v["landmarks"][0]["position"] = json!([18.0, 0.0]);
    assert_refused("in-wall", &v.to_string(), "landmarks[0].position");
}

#[test]
fn missing_fields_and_unrepresentable_numbers_exit_1() {
    let mut v = office();
    v.as_object_mut().unwrap().remove("regions");
    assert_refused("no-regions", &v.to_string(), ".: missing field `regions`");
    let mut v = office();
    v["start"].as_object_mut().unwrap().remove("mean");
    assert_refused("no-mean", &v.to_string(), "start: missing field `mean`");
    let text = office()
        .to_string()
        .replacen("\"radius\":0.2", "\"radius\":1e999", 1);
    assert_refused("out-of-range", &text, "robot.radius");
    let mut v = office();
    v["robot"]["wheels"] = json!(4);
    assert_refused("unknown-field", &v.to_string(), "robot");
    // Cut inside the long description (serde_json writes keys in order).
    assert_refused(
        "truncated",
        &office().to_string()[..500],
        "description: EOF while parsing",
    );
}

#[test]
fn an_absurd_density_on_the_command_line_is_refused_not_sampled() {
    for density in ["1e12", "0", "-1", "NaN", "inf"] {
        let output = run(&[
            "roadmap",
            "--scenario",
            "scenarios/office.json",
            &format!("--density={density}"),
        ]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(
            output.status.code(),
            Some(2),
            "--density {density}: {stderr}"
        );
        assert!(stderr.contains("--density"), "{stderr}");
    }
}

/// `--param` reaches the plugin, which checks it with the scenario reader's limits: the
/// density cap and the step length hold on `tmpnav plan` and `tmpnav solve` too (the cap
/// was bypassed there, and sampling ran until memory was gone).
#[test]
fn the_planner_limits_hold_through_param_on_plan_and_solve() {
    let task = [
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--scenario",
        "scenarios/office.json",
        "--plugin",
        "config1",
    ];
    for (param, message) in [
        (
            "density=1e12",
            "parameter `density`: 1000000000000 samples per m² is beyond the limit of 50",
        ),
        (
            "step_length=1e-300",
            "parameter `step_length`: 1e-300 m is below the limit of 0.01 m",
        ),
        (
            "radius=1000",
            "parameter `radius`: 1000 m is beyond the limit of 100 m",
        ),
    ] {
        for command in ["plan", "solve"] {
            let mut args = vec![command];
            args.extend(task);
            args.extend(["--param", param]);
            let output = run(&args);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(1), "{command} {param}: {stderr}");
            assert!(stderr.contains(message), "{command} {param}: {stderr}");
        }
    }
    // `tmpnav plan --density` is the plugin's `density` too.
    let mut args = vec!["plan"];
    args.extend(task);
    args.extend(["--density", "1e12"]);
    let output = run(&args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_ne!(output.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("beyond the limit of 50"), "{stderr}");
}
