//! Determinism: the same inputs and seed give the same plan.json, byte for byte, across
//! runs and across thread counts (`--threads N`: the task search calls thread-safe plugins
//! from N threads per expansion; the default is one per core).
//!
//! The whole file is compared, nothing is cut out: wall-clock timings are not in plan.json
//! (they go to stderr and `--timings-json`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;
use tmpnav_tests::{target_dir, tmpnav_binary, workspace_root};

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

/// Run `tmpnav plan` (with `--threads N` when given) and return plan.json's bytes.
fn plan_json(
    config: &str,
    problem: &str,
    seed: &str,
    threads: Option<&str>,
    out: &Path,
) -> Vec<u8> {
    let plugin = plugin(config);
    let mut command = Command::new(tmpnav_binary());
    command.current_dir(workspace_root()).args([
        "plan",
        "--domain",
        "domains/office.pddl",
        "--problem",
        problem,
        "--scenario",
        "scenarios/office.json",
        "--plugin",
        plugin.to_str().unwrap(),
        "--density",
        // Density 1: with the office's 0.15 m clearance, sparser roadmaps can leave a
        // door unconnected for some seeds, and this test is about repeatability.
        "1.0",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
    ]);
    if let Some(threads) = threads {
        command.args(["--threads", threads]);
    }
    let output = command.output().unwrap();
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read(out).unwrap()
}

/// Where two byte strings first differ, with some context, for the failure message.
fn first_difference(a: &[u8], b: &[u8]) -> String {
    let at = a
        .iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len()));
    let context = |s: &[u8]| {
        let from = at.saturating_sub(80);
        String::from_utf8_lossy(&s[from..(at + 80).min(s.len())]).into_owned()
    };
    format!(
        "first difference at byte {at} (lengths {} and {}):\n{}\n---\n{}",
        a.len(),
        b.len(),
        context(a),
        context(b)
    )
}

#[test]
fn plan_json_repeats_byte_for_byte_across_runs_and_thread_counts() {
    let dir = std::env::temp_dir().join(format!("tmpnav-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (config, problem, seed) in [
        ("config3", "domains/office/c2.pddl", "3"),
        ("config1", "domains/office/c4.pddl", "11"),
    ] {
        let first = plan_json(config, problem, seed, None, &dir.join("a.json"));
        let text = String::from_utf8(first.clone()).unwrap();
        assert!(text.contains("\"actions\""), "{text}");
        assert!(
            !text.contains("timings"),
            "plan.json holds no clock readings"
        );
        let again = plan_json(config, problem, seed, None, &dir.join("b.json"));
        assert!(
            first == again,
            "{config}: two runs differ: {}",
            first_difference(&first, &again)
        );
        for threads in ["1", "4"] {
            let other = plan_json(config, problem, seed, Some(threads), &dir.join("c.json"));
            assert!(
                first == other,
                "{config}: --threads {threads} differs from the default: {}",
                first_difference(&first, &other)
            );
        }
    }
}

#[test]
fn another_seed_gives_another_roadmap() {
    // The control: the comparison above is not vacuous, the seed does reach plan.json.
    let dir = std::env::temp_dir().join(format!("tmpnav-determinism-seed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = plan_json(
        "config3",
        "domains/office/c2.pddl",
        "3",
        None,
        &dir.join("a.json"),
    );
    let b = plan_json(
        "config3",
        "domains/office/c2.pddl",
        "4",
        None,
        &dir.join("b.json"),
    );
    assert!(a != b);
}

#[test]
fn timings_go_to_their_own_file_on_request() {
    let dir = std::env::temp_dir().join(format!("tmpnav-determinism-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let timings = dir.join("timings.json");
    let output = Command::new(tmpnav_binary())
        .current_dir(workspace_root())
        .args([
            "plan",
            "--domain",
            "domains/office.pddl",
            "--problem",
            "domains/office/c2.pddl",
            "--scenario",
            "scenarios/office.json",
            "--plugin",
            plugin("config2").to_str().unwrap(),
            "--timings-json",
            timings.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let value: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&timings).unwrap()).unwrap();
    let secs = |key: &str| {
        value[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key}: {value}"))
    };
    for key in ["plugin_create", "task_search", "motion_search", "total"] {
        assert!(secs(key) >= 0.0, "{key}: {value}");
    }
    // total covers create and the task search (motion search is summed over threads).
    assert!(secs("total") >= secs("plugin_create") + secs("task_search") - 1e-9);
}
