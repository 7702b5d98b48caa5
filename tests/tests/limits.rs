//! Search limits end to end: a problem far too big for blind A* stops at the node, time or
//! memory limit, or at Ctrl-C, and still prints the best plan found so far; and an anytime
//! `tmpnav plan` interrupted after its first plans prints the best of them.
//!
//! The problem: visit n cells one by one (cost 1 each, then `finish`, cost 1), or `give-up`
//! at once for 1000. Blind A* expands states in order of cost, so it generates the
//! `give-up` goal at the root (the incumbent) and then wades through the 2^n subsets of
//! visited cells, far more than any limit here allows; the best plan at any stop is
//! therefore exactly `(give-up)` at cost 1000, while the optimum (n + 1) is proven only
//! by a search that finishes (checked with LM-cut on the same problem).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;
use tmpnav_tests::tmpnav_binary;

const DOMAIN: &str = "(define (domain sweep)
  (:requirements :strips :typing :action-costs)
  (:types cell)
  (:predicates (visited ?c - cell) (done))
  (:functions (total-cost) - number)
  (:action visit
    :parameters (?c - cell)
    :precondition (not (visited ?c))
    :effect (and (visited ?c) (increase (total-cost) 1)))
  (:action finish
    :parameters ()
    :precondition (forall (?c - cell) (visited ?c))
    :effect (and (done) (increase (total-cost) 1)))
  (:action give-up
    :parameters ()
    :precondition ()
    :effect (and (done) (increase (total-cost) 1000))))
";

/// A directory with the domain and an `n`-cell problem.
fn sweep(name: &str, cells: usize) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("tmpnav-limits-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let objects: Vec<String> = (0..cells).map(|i| format!("c{i}")).collect();
    let problem = format!(
        "(define (problem sweep-{cells}) (:domain sweep)\n  (:objects {} - cell)\n  \
         (:init (= (total-cost) 0))\n  (:goal (done))\n  (:metric minimize (total-cost)))\n",
        objects.join(" ")
    );
    let (d, p) = (dir.join("domain.pddl"), dir.join("problem.pddl"));
    std::fs::write(&d, DOMAIN).unwrap();
    std::fs::write(&p, problem).unwrap();
    (d, p)
}

fn solve_command(domain: &Path, problem: &Path, extra: &[&str]) -> Command {
    let binary = tmpnav_binary();
    assert!(
        binary.is_file(),
        "{} is missing: run `cargo build --workspace` first (`cargo xtask test` does)",
        binary.display()
    );
    let mut command = Command::new(binary);
    command
        .arg("solve")
        .arg("--domain")
        .arg(domain)
        .arg("--problem")
        .arg(problem)
        .args(extra);
    command
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The run stopped with `code`, printed the give-up plan and said why on stderr.
fn assert_best_plan(output: &Output, code: i32, why: &str) {
    let (stdout, stderr) = (text(&output.stdout), text(&output.stderr));
    assert_eq!(output.status.code(), Some(code), "stderr:\n{stderr}");
    assert_eq!(
        stdout, "; cost = 1000\n0.000: (give-up)\n; makespan = 0.000\n",
        "the best plan so far"
    );
    assert!(stderr.contains(why), "stderr says `{why}`:\n{stderr}");
    assert!(stderr.contains("cost 1000"), "{stderr}");
}

#[test]
fn the_problem_is_solvable_at_n_plus_one() {
    // The oracle for the claim above: with a real heuristic the same problem is solved
    // optimally at 41, so the limited runs below really stop short of the optimum.
    let (d, p) = sweep("solvable", 40);
    let output = solve_command(&d, &p, &[]).output().unwrap();
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    assert!(text(&output.stdout).starts_with("; cost = 41\n"));
}

#[test]
fn the_node_limit_stops_with_the_best_plan_and_exit_4() {
    let (d, p) = sweep("nodes", 40);
    let output = solve_command(&d, &p, &["--heuristic", "blind", "--max-nodes", "2000"])
        .output()
        .unwrap();
    assert_best_plan(&output, 4, "limit-reached: node limit reached");
    assert!(text(&output.stderr).contains("expanded 2000 "));
}

#[test]
fn the_time_limit_stops_with_the_best_plan_and_exit_4() {
    let (d, p) = sweep("time", 40);
    let output = solve_command(&d, &p, &["--heuristic", "blind", "--time-limit", "0.3"])
        .output()
        .unwrap();
    assert_best_plan(&output, 4, "limit-reached: time limit reached");
}

#[test]
fn the_memory_limit_stops_with_the_best_plan_and_exit_4() {
    let (d, p) = sweep("memory", 40);
    let output = solve_command(&d, &p, &["--heuristic", "blind", "--max-memory", "1"])
        .output()
        .unwrap();
    assert_best_plan(&output, 4, "limit-reached: memory limit reached");
}

#[test]
fn the_json_report_names_the_limit() {
    let (d, p) = sweep("json", 40);
    let output = solve_command(
        &d,
        &p,
        &["--heuristic", "blind", "--max-nodes", "100", "--json"],
    )
    .output()
    .unwrap();
    assert_eq!(output.status.code(), Some(4));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["status"], "limit-reached");
    assert_eq!(json["limit"], "node limit");
    assert_eq!(json["metric"], 1000.0);
    assert_eq!(json["plan"][0]["action"], "give-up");
}

#[test]
fn ctrl_c_prints_the_best_plan_and_exits_130() {
    let (d, p) = sweep("sigint", 40);
    // The time limit only keeps a broken signal path from running forever; Ctrl-C comes
    // long before it.
    let child = solve_command(&d, &p, &["--heuristic", "blind", "--time-limit", "120"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Long enough for the handler to be installed (before the search starts).
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill -INT");
    let output = child.wait_with_output().unwrap();
    assert_best_plan(&output, 130, "interrupted: stopped by Ctrl-C");
}

#[test]
fn a_second_ctrl_c_exits_even_while_a_plugin_call_hangs() {
    // The faults plugin sleeps 60 s in its first evaluate and no --plugin-timeout is set:
    // the first SIGINT only asks the search to stop, the second must end the process.
    let plugin = tmpnav_tests::target_dir()
        .join("debug")
        .join("libfaults.so");
    assert!(
        plugin.is_file(),
        "{} is missing: run `cargo build --workspace`",
        plugin.display()
    );
    let root = tmpnav_tests::workspace_root();
    let mut child = solve_command(
        &root.join("domains/office.pddl"),
        &root.join("domains/office/c2.pddl"),
        &[
            "--plugin",
            plugin.to_str().unwrap(),
            "--param",
            "sleep_ms=60000",
        ],
    )
    .stdout(Stdio::piped())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let started = std::time::Instant::now();
    for _ in 0..2 {
        std::thread::sleep(Duration::from_millis(1500));
        let sent = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success(), "kill -INT");
    }
    // Wait at most 30 s (half the sleep) for the exit, so a hang fails instead of passing.
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("a second Ctrl-C did not end tmpnav");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(130));
    assert!(text(&output.stderr).contains("interrupted again"));
}

#[test]
fn ctrl_c_stops_tmpnav_plan_with_exit_130() {
    // Office, all nine cubicles, config4: far longer than the 2 s before the signal.
    let root = tmpnav_tests::workspace_root();
    let plugin = tmpnav_tests::target_dir()
        .join("debug")
        .join("libconfig4.so");
    assert!(
        plugin.is_file(),
        "{} missing: run `cargo build --workspace`",
        plugin.display()
    );
    let child = Command::new(tmpnav_binary())
        .current_dir(&root)
        .args([
            "plan",
            "--domain",
            "domains/office.pddl",
            "--problem",
            "domains/office/c9.pddl",
            "--scenario",
            "scenarios/office.json",
            "--plugin",
            plugin.to_str().unwrap(),
            "--time-limit",
            "120",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2000));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success(), "kill -INT");
    let output = child.wait_with_output().unwrap();
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
}

#[test]
fn anytime_greedy_solve_improves_its_first_plan_to_the_proven_optimum() {
    // Greedy FF takes `give-up` (one action) first; without --anytime that is the answer,
    // with it the search goes on to the optimum n + 1 and proves it.
    let (d, p) = sweep("anytime", 8);
    let greedy = ["--search", "gbfs", "--heuristic", "ff"];
    let plain = solve_command(&d, &p, &greedy).output().unwrap();
    assert_eq!(plain.status.code(), Some(0), "{}", text(&plain.stderr));
    assert!(text(&plain.stdout).starts_with("; cost = 1000\n"));
    let output = solve_command(&d, &p, &[&greedy[..], &["--anytime"]].concat())
        .output()
        .unwrap();
    let stderr = text(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    assert!(text(&output.stdout).starts_with("; cost = 9\n"), "{stderr}");
    assert_eq!(reported_costs(&stderr), [1000.0, 9.0], "{stderr}");
    assert!(stderr.contains("optimal: cost 9"), "{stderr}");
}

/// The costs of the `plan found: cost X, ...` lines of stderr, in order.
fn reported_costs(stderr: &str) -> Vec<f64> {
    stderr
        .lines()
        .filter_map(|l| l.strip_prefix("plan found: cost "))
        .map(|rest| rest.split(',').next().unwrap().parse().unwrap())
        .collect()
}

#[test]
fn ctrl_c_after_a_plan_prints_the_best_plan_of_an_anytime_tmpnav_plan() {
    // Office, all nine cubicles, config2 (straight-line motions, no roadmap), greedy FF in
    // anytime mode: the first plan comes after some 100 expansions, proving the optimum
    // takes minutes (measured: still improving after 60 s). Ctrl-C as soon as stderr
    // reports the first plan must print the best plan reported so far, exit 130, and
    // write plan.json with status `interrupted`.
    use std::io::{BufRead, BufReader, Read};
    let root = tmpnav_tests::workspace_root();
    let plugin = tmpnav_tests::target_dir()
        .join("debug")
        .join("libconfig2.so");
    assert!(
        plugin.is_file(),
        "{} missing: run `cargo build --workspace`",
        plugin.display()
    );
    let dir = std::env::temp_dir().join(format!("tmpnav-limits-{}-anytime", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan_json = dir.join("plan.json");
    let mut child = Command::new(tmpnav_binary())
        .current_dir(&root)
        .args([
            "plan",
            "--domain",
            "domains/office.pddl",
            "--problem",
            "domains/office/c9.pddl",
            "--scenario",
            "scenarios/office.json",
            "--plugin",
            plugin.to_str().unwrap(),
            "--search",
            "gbfs",
            "--heuristic",
            "ff",
            "--anytime",
            // Only keeps a broken signal path from running forever.
            "--time-limit",
            "300",
            "--out",
            plan_json.to_str().unwrap(),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let reading = std::thread::spawn(move || {
        let mut text = String::new();
        stdout.read_to_string(&mut text).unwrap();
        text
    });
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut before = String::new();
    loop {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap() == 0 {
            panic!("tmpnav plan ended before reporting a plan:\n{before}");
        }
        before.push_str(&line);
        if line.starts_with("plan found: ") {
            break;
        }
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success(), "kill -INT");
    let mut after = String::new();
    stderr.read_to_string(&mut after).unwrap();
    let status = child.wait().unwrap();
    let stdout = reading.join().unwrap();
    let all = format!("{before}{after}");
    assert_eq!(status.code(), Some(130), "{all}");
    assert!(
        all.contains("the search stopped early (interrupted)"),
        "{all}"
    );

    // The plan printed is the last one reported, and a valid plan of the problem.
    let costs = reported_costs(&all);
    assert!(costs.windows(2).all(|w| w[1] < w[0]), "{costs:?}");
    let printed: f64 = stdout
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("; cost = "))
        .unwrap_or_else(|| panic!("no plan on stdout:\n{stdout}\n{all}"))
        .parse()
        .unwrap();
    let last = *costs.last().unwrap();
    assert!(
        (printed - last).abs() <= 1e-6 * last.abs().max(1.0),
        "printed {printed}, last reported {last}"
    );
    let plan_file = dir.join("plan.txt");
    std::fs::write(&plan_file, &stdout).unwrap();
    let validated = Command::new(tmpnav_binary())
        .current_dir(&root)
        .args([
            "validate",
            "--domain",
            "domains/office.pddl",
            "--problem",
            "domains/office/c9.pddl",
            "--plan",
        ])
        .arg(&plan_file)
        .output()
        .unwrap();
    assert_eq!(
        validated.status.code(),
        Some(0),
        "{}\n{stdout}",
        text(&validated.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&plan_json).unwrap()).unwrap();
    assert_eq!(json["status"], "interrupted");
    assert_eq!(json["task_search"]["anytime"], true);
    let metric = json["metric"].as_f64().unwrap();
    assert!((metric - printed).abs() <= 1e-9 * printed.abs().max(1.0));
    let steps = stdout.lines().filter(|l| !l.starts_with(';')).count();
    assert_eq!(json["actions"].as_array().unwrap().len(), steps);
}
