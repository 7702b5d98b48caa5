//! End-to-end tests of `tmpnav solve` and `tmpnav validate`: what an optimum is claimed
//! over, required concurrency reported as not supported (exit 1, never 3), and the
//! validator's verdicts on the lifted model.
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

const CORPUS: &str = "crates/pddl/tests/corpus";

/// Write `files` into a fresh directory for this test.
fn scratch(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-cli-solve-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (file, content) in files {
        std::fs::write(dir.join(file), content).unwrap();
    }
    dir
}

#[test]
fn an_optimum_with_durative_actions_is_claimed_among_sequential_schedules_only() {
    // temporal/p02: two robots could work at once, and the metric is total-time.
    let d = format!("{CORPUS}/temporal/domain.pddl");
    let p = format!("{CORPUS}/temporal/p02.pddl");
    let out = tmpnav(&["solve", "--domain", &d, "--problem", &p]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("optimal among sequential schedules: cost"),
        "{stderr}"
    );
    let out = tmpnav(&["solve", "--domain", &d, "--problem", &p, "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["status"], "optimal");
    assert_eq!(json["optimal_among"], "sequential schedules");
    // Without durative actions the optimum is over all plans.
    let d = format!("{CORPUS}/numeric/domain.pddl");
    let p = format!("{CORPUS}/numeric/p01.pddl");
    let out = tmpnav(&["solve", "--domain", &d, "--problem", &p]);
    let stderr = text(&out.stderr);
    assert!(stderr.contains("\noptimal: cost"), "{stderr}");
    let out = tmpnav(&["solve", "--domain", &d, "--problem", &p, "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["optimal_among"], "all plans");
}

const OVERLAP: &str = "(define (domain overlap) (:requirements :durative-actions)
  (:predicates (pa) (pb) (done-a) (done-b))
  (:durative-action act-a :parameters () :duration (= ?duration 2)
    :condition (at end (pb)) :effect (and (at start (pa)) (at end (done-a))))
  (:durative-action act-b :parameters () :duration (= ?duration 2)
    :condition (at end (pa)) :effect (and (at start (pb)) (at end (done-b)))))";
const OVERLAP_PROBLEM: &str =
    "(define (problem o) (:domain overlap) (:init) (:goal (and (done-a) (done-b))))";

#[test]
fn a_problem_only_a_concurrent_plan_solves_is_not_supported_never_unsolvable() {
    let dir = scratch(
        "overlap",
        &[
            ("d.pddl", OVERLAP),
            ("p.pddl", OVERLAP_PROBLEM),
            (
                "overlapping.plan",
                "0.000: (act-a) [2.000]\n0.500: (act-b) [2.000]\n",
            ),
            (
                "sequential.plan",
                "0.000: (act-a) [2.000]\n2.001: (act-b) [2.000]\n",
            ),
        ],
    );
    let (d, p) = (dir.join("d.pddl"), dir.join("p.pddl"));
    let (d, p) = (d.to_str().unwrap(), p.to_str().unwrap());
    let out = tmpnav(&["solve", "--domain", d, "--problem", p]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("not supported: required concurrency"),
        "{stderr}"
    );
    // The overlapping plan is valid, the sequential one is not.
    let plan = dir.join("overlapping.plan");
    let out = tmpnav(&[
        "validate",
        "--domain",
        d,
        "--problem",
        p,
        "--plan",
        plan.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let plan = dir.join("sequential.plan");
    let out = tmpnav(&[
        "validate",
        "--domain",
        d,
        "--problem",
        p,
        "--plan",
        plan.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("sequential.plan:1:1: (act-a) cannot end at 2.000"),
        "{stderr}"
    );
}

#[test]
fn an_exhausted_sequential_search_on_durative_actions_is_not_a_proof_of_unsolvability() {
    // No relaxation rules the goal out, and no pattern of required concurrency is
    // matched, but `finish` needs `(lit)` and not `(blocked)`, and `burn` gives the first
    // at its start and the second at its end: only `finish` inside `burn` works. The
    // sequential search runs dry; a concurrent plan exists: exit 1, not 3.
    let domain = "(define (domain d) (:requirements :durative-actions :negative-preconditions)
      (:predicates (fuel) (lit) (done) (blocked))
      (:durative-action burn :parameters () :duration (= ?duration 3)
        :condition (at start (fuel))
        :effect (and (at start (not (fuel))) (at start (lit)) (at end (blocked))))
      (:durative-action finish :parameters () :duration (= ?duration 1)
        :condition (and (at start (lit)) (at start (not (blocked))))
        :effect (at end (done))))";
    let problem = "(define (problem p) (:domain d) (:init (fuel)) (:goal (done)))";
    let dir = scratch("exhausted", &[("d.pddl", domain), ("p.pddl", problem)]);
    let (d, p) = (dir.join("d.pddl"), dir.join("p.pddl"));
    let out = tmpnav(&[
        "solve",
        "--domain",
        d.to_str().unwrap(),
        "--problem",
        p.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "not supported: required concurrency: no sequential schedule reaches the goal"
        ),
        "{stderr}"
    );
    // An instantaneous dead end is still proven unsolvable.
    let domain = "(define (domain i) (:requirements :strips)
      (:predicates (a) (b)) (:action go :parameters () :precondition (a) :effect (b)))";
    let problem = "(define (problem q) (:domain i) (:init) (:goal (b)))";
    let dir = scratch("instant", &[("d.pddl", domain), ("p.pddl", problem)]);
    let (d, p) = (dir.join("d.pddl"), dir.join("p.pddl"));
    let out = tmpnav(&[
        "solve",
        "--domain",
        d.to_str().unwrap(),
        "--problem",
        p.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
}

#[test]
fn greedy_searches_default_to_lama_and_astar_refuses_it() {
    let d = format!("{CORPUS}/blocks/domain.pddl");
    let p = format!("{CORPUS}/blocks/p02.pddl");
    for (search, heuristic) in [
        ("gbfs", "lama"),
        ("lazy-gbfs", "lama"),
        ("astar", "lmcut"),
        ("wastar", "lmcut"),
    ] {
        let out = tmpnav(&[
            "solve",
            "--domain",
            &d,
            "--problem",
            &p,
            "--search",
            search,
            "--json",
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(json["heuristic"], heuristic, "{search}");
    }
    for search in ["astar", "wastar"] {
        let out = tmpnav(&[
            "solve",
            "--domain",
            &d,
            "--problem",
            &p,
            "--search",
            search,
            "--heuristic",
            "lama",
        ]);
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{search}: {stderr}");
        assert!(
            stderr.contains("heuristic `lama` is for the greedy searches"),
            "{search}: {stderr}"
        );
    }
}

#[test]
fn gbfs_on_a_temporal_task_reports_its_first_plan_and_the_plan_kept() {
    let run = |d: &str, p: &str| {
        let out = tmpnav(&[
            "solve",
            "--domain",
            d,
            "--problem",
            p,
            "--search",
            "gbfs",
            "--json",
        ]);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let d = format!("{CORPUS}/ipc-2002/zenotravel-time-automatic/domain.pddl");
    let p = format!("{CORPUS}/ipc-2002/zenotravel-time-automatic/instance-4.pddl");
    let json = run(&d, &p);
    let time = |k: &str| json[k].as_f64().unwrap_or_else(|| panic!("{k}: {json}"));
    let (first, kept, all) = (
        time("first_plan_time_s"),
        time("kept_plan_time_s"),
        time("time_s"),
    );
    assert!(first <= kept && kept <= all, "{first} {kept} {all}");
    // Without durative actions there is no continuation, and no such times.
    let d = format!("{CORPUS}/blocks/domain.pddl");
    let p = format!("{CORPUS}/blocks/p02.pddl");
    let json = run(&d, &p);
    assert!(json["first_plan_time_s"].is_null() && json["kept_plan_time_s"].is_null());
}
