//! End to end: `tmpnav plan` writes a plan.json, `tmpnav simulate` executes it, and the
//! JSON report agrees with itself: every aggregate (`success_rate`, `collision_rate`,
//! `final_error_mean`, `final_error_p95`, `nees_mean`) is recomputed here from the
//! per-run `records`, and every record is consistent with the plan (one leg record per
//! navigation action, success iff no collision and every goal reached). Bad plan files
//! exit 1 with the file named, usage errors exit 2.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tmpnav_tests::{target_dir, tmpnav_binary, workspace_root};

const RUNS: usize = 6;

fn plugin(name: &str) -> PathBuf {
    let path = target_dir().join("debug").join(format!("lib{name}.so"));
    for file in [tmpnav_binary(), path.clone()] {
        assert!(
            file.is_file(),
            "{} is missing: run `cargo build --workspace` first (`cargo xtask test` does)",
            file.display()
        );
    }
    path
}

fn tmpnav(args: &[&str]) -> Output {
    Command::new(tmpnav_binary())
        .current_dir(workspace_root())
        .args(args)
        .output()
        .unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = target_dir().join("tmp").join("simulate-e2e").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The office c = 2 task with config1 (path length: fast, and always feasible).
fn plan(dir: &Path) -> PathBuf {
    let out = dir.join("plan.json");
    let config1 = plugin("config1");
    let output = tmpnav(&[
        "plan",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--scenario",
        "scenarios/office.json",
        "--plugin",
        config1.to_str().unwrap(),
        // Density 1, as in determinism.rs: every door is connected at this seed.
        "--density",
        "1.0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    out
}

fn simulate(plan: &Path, json: &Path, threads: &str) -> Output {
    tmpnav(&[
        "simulate",
        "--plan",
        plan.to_str().unwrap(),
        "--runs",
        &RUNS.to_string(),
        "--seed",
        "3",
        "--threads",
        threads,
        "--json-out",
        json.to_str().unwrap(),
    ])
}

fn number(value: &serde_json::Value, what: &str) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {value}"))
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs())),
        "{what}: report says {a}, records give {b}"
    );
}

#[test]
fn the_report_agrees_with_its_records_and_with_the_plan() {
    let dir = scratch("report");
    let plan_path = plan(&dir);
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan_path).unwrap()).unwrap();
    let navigation: Vec<&serde_json::Value> = plan["actions"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|a| a.get("navigation").is_some_and(|n| !n.is_null()))
        .collect();
    assert!(!navigation.is_empty(), "the plan has navigation actions");

    let json_path = dir.join("sim.json");
    let output = simulate(&plan_path, &json_path, "2");
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let text = std::fs::read_to_string(&json_path).unwrap();
    let report: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "runs",
        "success_rate",
        "collision_rate",
        "final_error_mean",
        "final_error_p95",
        "nees_mean",
        "records",
    ] {
        assert!(report.get(key).is_some(), "top-level key `{key}` missing");
    }
    assert_eq!(report["runs"].as_u64(), Some(RUNS as u64));
    let records = report["records"].as_array().unwrap();
    assert_eq!(records.len(), RUNS);

    let mut successes = 0;
    let mut collisions = 0;
    let mut finals = Vec::new();
    let mut nees = Vec::new();
    for (i, record) in records.iter().enumerate() {
        assert_eq!(
            record["run"].as_u64(),
            Some(i as u64),
            "records in run order"
        );
        let legs = record["legs"].as_array().unwrap();
        assert_eq!(
            legs.len(),
            navigation.len(),
            "one leg record per navigation action"
        );
        for (leg, action) in legs.iter().zip(&navigation) {
            assert_eq!(leg["region"], action["navigation"]["to"]);
        }
        let collided = record["collided"].as_bool().unwrap();
        assert_eq!(collided, !record["collision"].is_null());
        let all_reached = legs.iter().all(|l| l["reached"].as_bool().unwrap());
        assert_eq!(
            record["success"].as_bool().unwrap(),
            all_reached && !collided,
            "run {i}: success iff every goal reached and no collision"
        );
        // The final error is the distance from the last true pose to the plan's last node.
        let last_leg = legs.last().unwrap();
        let truth = &last_leg["truth"];
        let waypoints = navigation.last().unwrap()["navigation"]["waypoints"]
            .as_array()
            .unwrap();
        let end = &waypoints.last().unwrap()["pose"];
        let final_error = (number(&truth[0], "truth x") - number(&end[0], "end x"))
            .hypot(number(&truth[1], "truth y") - number(&end[1], "end y"));
        close(
            number(&record["final_error"], "final_error"),
            final_error,
            "final_error",
        );
        successes += usize::from(record["success"].as_bool().unwrap());
        collisions += usize::from(collided);
        finals.push(final_error);
        for node in record["nodes"].as_array().unwrap() {
            if !node["nees"].is_null() {
                nees.push(number(&node["nees"], "nees"));
            }
        }
    }
    close(
        number(&report["success_rate"], "success_rate"),
        successes as f64 / RUNS as f64,
        "success_rate",
    );
    close(
        number(&report["collision_rate"], "collision_rate"),
        collisions as f64 / RUNS as f64,
        "collision_rate",
    );
    close(
        number(&report["final_error_mean"], "final_error_mean"),
        finals.iter().sum::<f64>() / RUNS as f64,
        "final_error_mean",
    );
    // Nearest rank: the smallest value with at least 95% of the values at or below it.
    finals.sort_by(f64::total_cmp);
    let rank = (0.95 * RUNS as f64).ceil() as usize;
    close(
        number(&report["final_error_p95"], "final_error_p95"),
        finals[rank - 1],
        "final_error_p95",
    );
    assert!(!nees.is_empty());
    close(
        number(&report["nees_mean"], "nees_mean"),
        nees.iter().sum::<f64>() / nees.len() as f64,
        "nees_mean",
    );

    // Per leg: the reached rate, and where the collisions happened (each collided run
    // counts once, on the leg of its first collision).
    let regions = report["regions"].as_array().unwrap();
    assert_eq!(regions.len(), navigation.len());
    let mut per_leg_collisions = 0.0;
    for (leg, region) in regions.iter().enumerate() {
        let reached = records
            .iter()
            .filter(|r| r["legs"][leg]["reached"].as_bool().unwrap())
            .count();
        close(
            number(&region["reached_rate"], "reached_rate"),
            reached as f64 / RUNS as f64,
            "reached_rate",
        );
        let collided = records
            .iter()
            .filter(|r| r["collision"]["leg"].as_u64() == Some(leg as u64))
            .count();
        close(
            number(&region["collision_rate"], "collision_rate"),
            collided as f64 / RUNS as f64,
            "per-leg collision_rate",
        );
        per_leg_collisions += number(&region["collision_rate"], "collision_rate");
    }
    close(
        per_leg_collisions,
        number(&report["collision_rate"], "collision_rate"),
        "per-leg collision rates add up",
    );

    // stdout prints the same success rate.
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = format!(
        "success rate     {:.3} ({successes}/{RUNS})",
        successes as f64 / RUNS as f64
    );
    assert!(stdout.contains(&line), "`{line}` not in:\n{stdout}");

    // Same seed, one thread: the same report byte for byte.
    let again = dir.join("sim-1-thread.json");
    let output = simulate(&plan_path, &again, "1");
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        std::fs::read_to_string(&again).unwrap() == text,
        "the report depends on --threads"
    );
}

#[test]
fn bad_plan_files_exit_1_and_name_the_file() {
    let dir = scratch("bad");
    let json = dir.join("out.json");
    let missing = dir.join("no-such-plan.json");
    let output = simulate(&missing, &json, "1");
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("no-such-plan.json"),
        "{}",
        stderr(&output)
    );

    // Truncated JSON: file:line:column.
    let garbled = dir.join("garbled.json");
    std::fs::write(
        &garbled,
        "{\n  \"format\": \"tmpnav-plan/1\",\n  \"scenario\": ",
    )
    .unwrap();
    let output = simulate(&garbled, &json, "1");
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(message.contains("garbled.json:3:"), "{message}");

    // A well-formed file with a field of the wrong shape: the field path.
    let shape = dir.join("shape.json");
    std::fs::write(
        &shape,
        r#"{"scenario": "scenarios/office.json", "parameters": {"step_length": 0.5},
            "start": {"mean": [8, 3], "covariance": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
            "actions": []}"#,
    )
    .unwrap();
    let output = simulate(&shape, &json, "1");
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("start.mean"),
        "{}",
        stderr(&output)
    );
    assert!(!json.exists(), "no report is written for a bad plan");
}

#[test]
fn usage_errors_exit_2() {
    let output = tmpnav(&["simulate", "--runs", "3"]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let output = tmpnav(&["simulate", "--plan", "plan.json", "--runs", "0"]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let output = tmpnav(&[
        "simulate",
        "--plan",
        "plan.json",
        "--arrival-tolerance",
        "-1",
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
}

#[test]
fn json_goes_to_stdout_and_json_out_to_a_file_with_the_same_text() {
    let dir = scratch("json-stdout");
    let plan_path = plan(&dir);
    let file = dir.join("report.json");
    let to_file = simulate(&plan_path, &file, "1");
    assert_eq!(to_file.status.code(), Some(0), "{}", stderr(&to_file));
    let to_stdout = tmpnav(&[
        "simulate",
        "--plan",
        plan_path.to_str().unwrap(),
        "--runs",
        &RUNS.to_string(),
        "--seed",
        "3",
        "--threads",
        "2",
        "--json",
    ]);
    assert_eq!(to_stdout.status.code(), Some(0), "{}", stderr(&to_stdout));
    let written = std::fs::read_to_string(&file).unwrap();
    assert_eq!(String::from_utf8_lossy(&to_stdout.stdout), written);
    // serde's JSON, the summary's fields then one record per line.
    let report: serde_json::Value = serde_json::from_str(&written).unwrap();
    assert_eq!(report["records"].as_array().unwrap().len(), RUNS);
    let record_lines = written
        .lines()
        .filter(|l| l.trim_start().starts_with("{\""))
        .count();
    assert_eq!(record_lines, RUNS, "{written}");
    let _ = std::fs::remove_dir_all(&dir);
}
