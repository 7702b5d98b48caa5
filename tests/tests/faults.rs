//! Fault injection end to end: the `faults` plugin misbehaves in every way the host must
//! contain, through `tmpnav solve --plugin`. Each case must exit 1 (never crash, never
//! hang) with a message that names the plugin and the call it failed in.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Output};
use tmpnav_tests::{target_dir, tmpnav_binary, workspace_root};

/// `cargo build --workspace` (run by `cargo xtask test`) builds the binary and the plugin.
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

/// `tmpnav solve` on the office c2 problem with the faults plugin and `params`.
fn solve(params: &[&str], extra: &[&str]) -> Output {
    let plugin = faults_plugin();
    let mut command = Command::new(tmpnav_binary());
    command.current_dir(workspace_root()).args([
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--plugin",
        plugin.to_str().unwrap(),
    ]);
    for param in params {
        command.args(["--param", param]);
    }
    command.args(extra).output().unwrap()
}

/// Exit 1 and the error line names the plugin, the call and `detail`.
fn assert_fault(output: &Output, call: &str, detail: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "stderr:\n{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line in:\n{stderr}"));
    assert!(line.contains("`faults`"), "names the plugin: {line}");
    assert!(
        line.contains(&format!("`{call}`")) || line.contains(&format!("{call}() failed")),
        "names the call {call}: {line}"
    );
    assert!(line.contains(detail), "says `{detail}`: {line}");
    assert!(
        output.stdout.is_empty(),
        "no plan is printed after a fault: {}",
        String::from_utf8_lossy(&output.stdout)
    );
}

#[test]
fn without_a_fault_the_plugin_plans() {
    // The control case: every motion costs 1, so visiting c1 and c2 and going back ends
    // at a known cost; the faults below are therefore the only reason for failing.
    let output = solve(&[], &[]);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("goto_region"));
}

#[test]
fn panics_are_reported_with_the_call() {
    for call in ["create", "initial_state", "evaluate"] {
        let output = solve(&[&format!("panic={call}")], &[]);
        assert_fault(
            &output,
            call,
            &format!("panicked: injected panic in {call}"),
        );
    }
}

#[test]
fn a_failing_create_passes_its_message_on() {
    let output = solve(&["fail=create", "message=no map in the scenario"], &[]);
    assert_fault(&output, "create", "no map in the scenario");
    let output = solve(&["fail=evaluate", "message=roadmap exhausted"], &[]);
    assert_fault(
        &output,
        "evaluate",
        "(goto_region r s c1): roadmap exhausted",
    );
    let output = solve(&["fail=initial_state"], &[]);
    assert_fault(&output, "initial_state", "injected failure");
}

/// ABI 1.3: a fault in `dominance_bounds` (asked for every new node while dominance
/// pruning is on, first for the initial node) stops the search naming that call.
#[test]
fn a_fault_in_dominance_bounds_is_reported_with_the_call() {
    let output = solve(&["fail=dominance_bounds", "message=no bounds here"], &[]);
    assert_fault(&output, "dominance_bounds", "no bounds here");
    let output = solve(&["panic=dominance_bounds"], &[]);
    assert_fault(
        &output,
        "dominance_bounds",
        "panicked: injected panic in dominance_bounds",
    );
}

/// ABI 1.4: with navigation answered stepwise (`steps=1`) the search asks each walk in
/// progress for its family's steps in one `evaluate_step_family` call; a panic, a call
/// past the time limit and a bad answer there stop it naming that call, and without a
/// fault it plans.
#[test]
fn faults_in_evaluate_step_family_are_reported_with_the_call() {
    let output = solve(&["steps=1"], &[]);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("goto_region"));
    let output = solve(&["steps=1", "panic=evaluate_step_family"], &[]);
    assert_fault(
        &output,
        "evaluate_step_family",
        "panicked: injected panic in evaluate_step_family",
    );
    let output = solve(
        &["steps=1", "sleep_ms=30000", "sleep_in=evaluate_step_family"],
        &["--plugin-timeout", "0.5"],
    );
    assert_fault(
        &output,
        "evaluate_step_family",
        "did not return within the time limit of 0.5 s",
    );
    let output = solve(&["steps=1", "bad_family=counts"], &[]);
    assert_fault(&output, "evaluate_step_family", "finished counts for");
}

#[test]
fn an_unknown_parameter_fails_create() {
    let output = solve(&["colour=blue"], &[]);
    assert_fault(&output, "create", "unknown parameter `colour`");
}

#[test]
fn bad_costs_are_refused() {
    for (cost, shown) in [
        ("nan", "external = NaN"),
        ("inf", "external = inf"),
        ("-inf", "external = -inf"),
        ("negative", "external = -1"),
    ] {
        let output = solve(&[&format!("cost={cost}")], &[]);
        assert_fault(&output, "evaluate", shown);
        assert_fault(&output, "evaluate", "must be finite and non-negative");
    }
}

#[test]
fn a_fault_deep_in_the_search_is_still_reported() {
    // The first two levels of evaluate calls are sound; the fault comes from a state two
    // motions deep, after the search has stored nodes and cached answers.
    let output = solve(&["cost=nan", "after=2"], &[]);
    assert_fault(&output, "evaluate", "external = NaN");
}

#[test]
fn null_and_oversized_states_are_refused() {
    let output = solve(&["state=null"], &[]);
    assert_fault(
        &output,
        "evaluate",
        "returned a null state pointer with a length of 16 bytes",
    );
    let output = solve(&["state=oversized"], &[]);
    assert_fault(
        &output,
        "evaluate",
        "returned a state of 2097152 bytes, more than the cap of 1048576 bytes",
    );
}

#[test]
fn a_call_past_the_time_limit_is_abandoned_and_reported() {
    // The sleeps are far longer than the limit, so the verdict does not depend on the
    // machine's speed; the process must exit without waiting for them.
    for call in ["create", "initial_state", "evaluate"] {
        let output = solve(
            &["sleep_ms=30000", &format!("sleep_in={call}")],
            &["--plugin-timeout", "0.5"],
        );
        assert_fault(
            &output,
            call,
            "did not return within the time limit of 0.5 s",
        );
    }
}

#[test]
fn a_slow_call_within_the_time_limit_is_answered() {
    let output = solve(
        &["sleep_ms=1", "sleep_in=evaluate"],
        &["--plugin-timeout", "60"],
    );
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn a_bad_time_limit_is_a_usage_error() {
    for value in ["0", "-1", "nan", "inf"] {
        let output = solve(&[], &[&format!("--plugin-timeout={value}")]);
        assert_eq!(output.status.code(), Some(2), "--plugin-timeout {value}");
        assert!(String::from_utf8_lossy(&output.stderr).contains("--plugin-timeout"));
    }
}

#[test]
fn tmpnav_plan_honours_the_plugin_time_limit_too() {
    let plugin = faults_plugin();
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
            plugin.to_str().unwrap(),
            "--param",
            "sleep_ms=30000",
            "--param",
            "sleep_in=evaluate",
            "--plugin-timeout",
            "0.5",
        ])
        .output()
        .unwrap();
    assert_fault(
        &output,
        "evaluate",
        "did not return within the time limit of 0.5 s",
    );
}
