//! A plugin that crashes (here the `faults` plugin's `crash=ENTRY`, a load from address 0,
//! as a C plugin with a null-pointer bug does): `tmpnav solve` and `tmpnav plan` end with
//! one line naming the plugin, the signal and the call, and exit 1, instead of a bare
//! "Segmentation fault". Reported, not contained: the process cannot go on.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Command, Output};
use tmpnav_tests::{target_dir, tmpnav_binary, workspace_root};

fn faults_plugin() -> PathBuf {
    let path = target_dir().join("debug").join("libfaults.so");
    for file in [tmpnav_binary(), path.clone()] {
        assert!(
            file.is_file(),
            "{} is missing: run `cargo build --workspace` first (`cargo xtask test` does)",
            file.display()
        );
    }
    path
}

/// `tmpnav SUBCOMMAND` on the office c2 problem with the faults plugin, `params` and `extra`.
fn run(subcommand: &str, params: &[&str], extra: &[&str]) -> Output {
    let plugin = faults_plugin();
    let mut command = Command::new(tmpnav_binary());
    command.current_dir(workspace_root()).args([
        subcommand,
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--plugin",
        plugin.to_str().unwrap(),
    ]);
    if subcommand == "plan" {
        command.args(["--scenario", "scenarios/office.json"]);
    }
    for param in params {
        command.args(["--param", param]);
    }
    command.args(extra).output().unwrap()
}

fn assert_crash_reported(output: &Output, call: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(1),
        "{:?} (signal {:?})\n{stderr}",
        output.status,
        output.status.signal()
    );
    let expected = format!(
        "tmpnav: plugin `faults` crashed (SIGSEGV) during `{call}`; the process cannot \
         continue safely"
    );
    assert_eq!(
        stderr.lines().last(),
        Some(expected.as_str()),
        "the last line says what happened:\n{stderr}"
    );
    assert!(output.stdout.is_empty(), "no plan after a crash");
}

#[test]
fn the_same_runs_without_the_crash_succeed() {
    // The control: the plugin and the problem are fine, only `crash=` breaks them.
    for subcommand in ["solve", "plan"] {
        let output = run(subcommand, &[], &[]);
        assert_eq!(
            output.status.code(),
            Some(0),
            "{subcommand}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
}

#[test]
fn a_crash_in_evaluate_is_reported_by_solve_and_plan() {
    for subcommand in ["solve", "plan"] {
        assert_crash_reported(&run(subcommand, &["crash=evaluate"], &[]), "evaluate");
    }
}

#[test]
fn a_crash_in_create_and_initial_state_names_that_call() {
    assert_crash_reported(&run("solve", &["crash=create"], &[]), "create");
    assert_crash_reported(&run("plan", &["crash=initial_state"], &[]), "initial_state");
}

#[test]
fn a_crash_on_the_time_limit_worker_thread_is_reported_too() {
    // With --plugin-timeout every call runs on a worker thread of its own.
    assert_crash_reported(
        &run("solve", &["crash=evaluate"], &["--plugin-timeout", "30"]),
        "evaluate",
    );
}

#[test]
fn a_crash_after_some_good_calls_is_reported() {
    // `after=3`: the first evaluate calls (depth < 3) answer, then the plugin crashes
    // mid-search, possibly on a prefetch thread of the task search.
    assert_crash_reported(
        &run("solve", &["crash=evaluate", "after=3"], &[]),
        "evaluate",
    );
}
