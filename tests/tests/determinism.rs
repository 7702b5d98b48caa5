//! Determinism: the same inputs and seed give the same plan.json, byte for byte, across
//! runs and across thread counts (the task search calls thread-safe plugins from
//! `available_parallelism()` threads; `taskset -c 0` makes that 1).
//!
//! The one part of plan.json that cannot repeat is `timings_s` (wall-clock seconds);
//! it is cut out, as text, before the bytes are compared; everything else, the plan and
//! every statistic, is compared byte for byte.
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

/// Run `tmpnav plan` (under `taskset -c 0` when `one_cpu`) and return plan.json's text.
fn plan_json(config: &str, problem: &str, seed: &str, one_cpu: bool, out: &Path) -> String {
    let plugin = plugin(config);
    let mut command = if one_cpu {
        let mut c = Command::new("taskset");
        c.args(["-c", "0"]).arg(tmpnav_binary());
        c
    } else {
        Command::new(tmpnav_binary())
    };
    let output = command
        .current_dir(workspace_root())
        .args([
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
        ])
        .output()
        .unwrap();
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    std::fs::read_to_string(out).unwrap()
}

/// plan.json without its `"timings_s": { ... }` object.
fn without_timings(text: &str) -> String {
    let start = text
        .find("\"timings_s\": {")
        .expect("plan.json has timings_s");
    let end = start + text[start..].find('}').unwrap() + 1;
    let rest = text[end..].strip_prefix(',').unwrap_or(&text[end..]);
    format!("{}{}", &text[..start], rest)
}

fn taskset_works() -> bool {
    Command::new("taskset")
        .args(["-c", "0", "true"])
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn plan_json_repeats_byte_for_byte_across_runs_and_thread_counts() {
    let dir = std::env::temp_dir().join(format!("tmpnav-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (config, problem, seed) in [
        ("config3", "domains/office/c2.pddl", "3"),
        ("config1", "domains/office/c4.pddl", "11"),
    ] {
        let first = without_timings(&plan_json(
            config,
            problem,
            seed,
            false,
            &dir.join("a.json"),
        ));
        let again = without_timings(&plan_json(
            config,
            problem,
            seed,
            false,
            &dir.join("b.json"),
        ));
        assert!(first.contains("\"actions\""), "{first}");
        assert!(first == again, "{config}: two runs differ");
        if taskset_works() {
            let serial =
                without_timings(&plan_json(config, problem, seed, true, &dir.join("c.json")));
            assert!(first == serial, "{config}: one CPU differs from all CPUs");
        }
    }
}

#[test]
fn another_seed_gives_another_roadmap() {
    // The control: the comparison above is not vacuous, the seed does reach plan.json.
    let dir = std::env::temp_dir().join(format!("tmpnav-determinism-seed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let a = without_timings(&plan_json(
        "config3",
        "domains/office/c2.pddl",
        "3",
        false,
        &dir.join("a.json"),
    ));
    let b = without_timings(&plan_json(
        "config3",
        "domains/office/c2.pddl",
        "4",
        false,
        &dir.join("b.json"),
    ));
    assert!(a != b);
}
