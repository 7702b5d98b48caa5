//! End-to-end tests of `tmpnav check`: exit codes, summary, diagnostics text and JSON.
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

#[test]
fn office_domain_and_problem_check_clean() {
    let out = tmpnav(&[
        "check",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c4.pddl",
    ]);
    let stdout = text(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}{}", text(&out.stderr));
    assert!(
        stdout.contains("domain office (domains/office.pddl)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("predicates    3  robot_in/2, collected/1, reached/1"),
        "{stdout}"
    );
    assert!(stdout.contains("actions       4 (4 durative)"), "{stdout}");
    // 1 fact, 11 `get`, 5 scalars, 11 x 11 `triggered`.
    assert!(
        stdout.contains("init          138  (1 fact, 137 fluent values, 0 timed literals)"),
        "{stdout}"
    );
    assert!(stdout.contains("goal          (reached l)"), "{stdout}");
    assert!(
        stdout.contains("metric        minimize (act-cost)"),
        "{stdout}"
    );
    assert!(stdout.contains("ok: no errors, 0 warnings"), "{stdout}");
}

#[test]
fn verbatim_figure_fails_with_the_unclosed_parenthesis() {
    let out = tmpnav(&[
        "check",
        "--domain",
        "crates/pddl/tests/corpus/office/fig2-verbatim.pddl",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains(
            "error: unclosed parenthesis: the `(` of `(:durative-action goto_region` is never closed"
        ),
        "{stderr}"
    );
    assert!(
        stderr.contains("crates/pddl/tests/corpus/office/fig2-verbatim.pddl:2:1"),
        "{stderr}"
    );
    assert!(
        stderr.contains("2 │ (:durative-action goto_region"),
        "{stderr}"
    );
    assert!(
        stderr.contains("^ this `(` has no matching `)`"),
        "{stderr}"
    );
    assert!(stderr.contains("1 error, 0 warnings"), "{stderr}");
    assert!(out.stdout.is_empty());
}

#[test]
fn undeclared_predicate_in_a_problem_is_reported_with_its_position() {
    let out = tmpnav(&[
        "check",
        "--domain",
        "crates/pddl/tests/corpus/numeric/domain.pddl",
        "--problem",
        "crates/pddl/tests/corpus/malformed/45-p-function-as-fact.pddl",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("error: predicate `fuel` is not declared in this domain"),
        "{stderr}"
    );
    assert!(
        stderr.contains("45-p-function-as-fact.pddl:6:27"),
        "{stderr}"
    );
}

#[test]
fn json_summary_and_json_diagnostics() {
    let out = tmpnav(&[
        "check",
        "--domain",
        "crates/pddl/tests/corpus/temporal/domain.pddl",
        "--problem",
        "crates/pddl/tests/corpus/temporal/p01.pddl",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["ok"], true);
    assert_eq!(v["domain"]["name"], "battery-delivery");
    assert_eq!(v["domain"]["actions"].as_array().unwrap().len(), 4);
    assert_eq!(v["problem"]["init_timed_literals"], 2);
    assert_eq!(v["problem"]["metric"], "minimize (total-time)");

    let out = tmpnav(&[
        "check",
        "--domain",
        "crates/pddl/tests/corpus/malformed/18-undeclared-predicate.pddl",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["ok"], false);
    let d = &v["diagnostics"][0];
    assert_eq!(d["line"], 8);
    assert_eq!(d["column"], 38);
    assert_eq!(d["severity"], "error");
    assert_eq!(
        d["message"],
        "predicate `holding` is not declared in this domain"
    );
}

#[test]
fn warnings_do_not_fail() {
    let out = tmpnav(&[
        "check",
        "--domain",
        "crates/pddl/tests/corpus/malformed/32-missing-disjunctive.pddl",
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert!(
        text(&out.stderr)
            .contains("warning: `or` needs the requirement `:disjunctive-preconditions`")
    );
    assert!(text(&out.stdout).contains("ok: no errors, 1 warning"));
}

#[test]
fn missing_file_is_invalid_input_and_bad_flags_are_usage_errors() {
    let out = tmpnav(&["check", "--domain", "no/such/file.pddl"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("error: cannot read no/such/file.pddl"));
    let out = tmpnav(&["check"]);
    assert_eq!(out.status.code(), Some(2));
}
