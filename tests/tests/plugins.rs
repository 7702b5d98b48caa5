//! End to end: both example plugins (the C one and the Rust template) load in `tmpnav`,
//! plan the office problems through `tmpnav solve --plugin`, and the plan costs equal the
//! hand-computable optimum: the cheapest order of the requested cubicles, with straight-line
//! (c-euclid) or Manhattan (rust-template) distances between region centroids, plus 4 per
//! collected document. Both distances obey the triangle inequality, so no detour through
//! another region is ever cheaper and brute force over visiting orders is the oracle.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use tmpnav_tests::{target_dir, tmpnav_binary, workspace_root};

const COLLECT_COST: f64 = 4.0;

/// The binary and both example plugins come from `cargo build --workspace`, which
/// `cargo xtask test` runs before the tests (building here would race the other test
/// binaries that run `tmpnav` at the same time).
fn ensure_built() {
    for path in [
        tmpnav_binary(),
        plugin_file("c_euclid"),
        plugin_file("rust_template"),
    ] {
        assert!(
            path.is_file(),
            "{} is missing: run `cargo build --workspace` first (`cargo xtask test` does)",
            path.display()
        );
    }
}

fn tmpnav(args: &[&str]) -> Output {
    ensure_built();
    Command::new(tmpnav_binary())
        .current_dir(workspace_root())
        .args(args)
        .output()
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn plugin_file(name: &str) -> PathBuf {
    let path = target_dir().join("debug").join(format!("lib{name}.so"));
    // tmpnav prints canonical paths.
    path.canonicalize().unwrap_or(path)
}

/// Region centroids from the scenario file (the shoelace formula, written independently of
/// both plugins).
fn centroids(scenario: &Path) -> BTreeMap<String, [f64; 2]> {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scenario).unwrap()).unwrap();
    let mut centres = BTreeMap::new();
    for region in json["regions"].as_array().unwrap() {
        let points: Vec<[f64; 2]> = region["polygon"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()])
            .collect();
        let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for (i, p) in points.iter().enumerate() {
            let q = points[(i + 1) % points.len()];
            let cross = p[0] * q[1] - q[0] * p[1];
            a += cross;
            cx += (p[0] + q[0]) * cross;
            cy += (p[1] + q[1]) * cross;
        }
        centres.insert(
            region["name"].as_str().unwrap().to_owned(),
            [cx / (3.0 * a), cy / (3.0 * a)],
        );
    }
    centres
}

/// The cubicles a problem requests: `(= (get cX) 1)`.
fn requested(problem: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(problem).unwrap();
    text.match_indices("(= (get ")
        .filter_map(|(at, _)| {
            let rest = &text[at + "(= (get ".len()..];
            let (name, tail) = rest.split_once(')')?;
            tail.trim_start().starts_with('1').then(|| name.to_owned())
        })
        .collect()
}

fn permutations(items: &[String]) -> Vec<Vec<String>> {
    if items.len() <= 1 {
        return vec![items.to_vec()];
    }
    let mut all = Vec::new();
    for i in 0..items.len() {
        let mut rest = items.to_vec();
        let first = rest.remove(i);
        for mut tail in permutations(&rest) {
            tail.insert(0, first.clone());
            all.push(tail);
        }
    }
    all
}

/// The optimal metric: motions s → (some order of the cubicles) → l, plus the collections.
fn optimum(problem: &Path, distance: impl Fn([f64; 2], [f64; 2]) -> f64) -> f64 {
    let centres = centroids(&workspace_root().join("scenarios/office.json"));
    let cubicles = requested(problem);
    assert!(!cubicles.is_empty());
    permutations(&cubicles)
        .iter()
        .map(|order| {
            let mut stops = vec!["s".to_owned()];
            stops.extend(order.iter().cloned());
            stops.push("l".to_owned());
            stops
                .windows(2)
                .map(|w| distance(centres[&w[0]], centres[&w[1]]))
                .sum::<f64>()
                + COLLECT_COST * cubicles.len() as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn euclidean(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn manhattan(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).abs() + (a[1] - b[1]).abs()
}

/// Solve an office problem with a plugin; the JSON report's status and metric.
fn solve(problem: &str, plugin: &str, params: &[&str]) -> (String, f64, serde_json::Value) {
    let problem = format!("domains/office/{problem}.pddl");
    let mut args = vec![
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        &problem,
        "--scenario",
        "scenarios/office.json",
        "--plugin",
        plugin,
        "--json",
    ];
    for param in params {
        args.extend(["--param", param]);
    }
    let output = tmpnav(&args);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stderr: {}",
        text(&output.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    (
        report["status"].as_str().unwrap().to_owned(),
        report["metric"].as_f64().unwrap(),
        report,
    )
}

fn assert_close(found: f64, expected: f64) {
    // The planner prints metrics with 6 decimals.
    assert!(
        (found - expected).abs() <= 1e-5 * expected.max(1.0),
        "found {found}, expected {expected}"
    );
}

#[test]
fn the_c_plugin_plans_the_office_problems_at_the_euclidean_optimum() {
    for problem in ["c2", "c4"] {
        let expected = optimum(
            &workspace_root().join(format!("domains/office/{problem}.pddl")),
            euclidean,
        );
        let (status, metric, report) = solve(problem, "c-euclid", &[]);
        assert_eq!(status, "optimal", "{report:#}");
        assert_close(metric, expected);
    }
    // c2 by hand: centroids s (5, 3), c6 (13, 3), c3 (15, 22), l (33, 22):
    // 8 + √365 + 18, plus two documents.
    let (_, metric, report) = solve("c2", "c-euclid", &[]);
    assert_close(metric, 8.0 + 365f64.sqrt() + 18.0 + 8.0);
    let actions: Vec<String> = report["plan"]
        .as_array()
        .unwrap()
        .iter()
        .map(|step| {
            let args: Vec<&str> = step["args"]
                .as_array()
                .unwrap()
                .iter()
                .map(|a| a.as_str().unwrap())
                .collect();
            format!("{} {}", step["action"].as_str().unwrap(), args.join(" "))
        })
        .collect();
    assert_eq!(actions[0], "goto_region r s c6");
    assert_eq!(actions[2], "goto_region r c6 c3");
}

#[test]
fn the_rust_template_plans_the_office_problems_at_the_manhattan_optimum() {
    for problem in ["c2", "c4"] {
        let expected = optimum(
            &workspace_root().join(format!("domains/office/{problem}.pddl")),
            manhattan,
        );
        let (status, metric, report) = solve(problem, "rust-template", &[]);
        assert_eq!(status, "optimal", "{report:#}");
        assert_close(metric, expected);
    }
    // c2 by hand: |8| + (|2| + |19|) + |18| = 47, plus two documents.
    let (_, metric, _) = solve("c2", "rust-template", &[]);
    assert_close(metric, 55.0);
}

/// The optimum with the template's `pace=1` (ABI 1.1 alternatives): over visiting orders
/// and a pace per trip, fast costing `d · (1 + 0.2 f)` and tiring by 2, slow costing
/// `d · (1.3 + 0.2 f)` (the template's docs). Detours never help: fatigue only grows, so
/// by the triangle inequality a detour costs at least the direct trip.
fn paced_optimum(problem: &Path, allowed: &[bool]) -> f64 {
    let centres = centroids(&workspace_root().join("scenarios/office.json"));
    let cubicles = requested(problem);
    let mut best = f64::INFINITY;
    for order in permutations(&cubicles) {
        let mut stops = vec!["s".to_owned()];
        stops.extend(order.iter().cloned());
        stops.push("l".to_owned());
        let trips = stops.len() - 1;
        for choice in 0..allowed.len().pow(trips as u32) {
            let (mut fatigue, mut total, mut rest) = (0.0, 0.0, choice);
            for w in stops.windows(2) {
                let d = manhattan(centres[&w[0]], centres[&w[1]]);
                let fast = allowed[rest % allowed.len()];
                rest /= allowed.len();
                if fast {
                    total += d * (1.0 + 0.2 * fatigue);
                    fatigue += 2.0;
                } else {
                    total += d * (1.3 + 0.2 * fatigue);
                }
            }
            best = best.min(total + COLLECT_COST * cubicles.len() as f64);
        }
    }
    best
}

#[test]
fn the_rust_templates_alternatives_are_planned_over_and_validated() {
    let dir = std::env::temp_dir().join(format!("tmpnav-pace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for problem in ["c2", "c4"] {
        let path = workspace_root().join(format!("domains/office/{problem}.pddl"));
        let expected = paced_optimum(&path, &[true, false]);
        let (status, metric, report) = solve(problem, "rust-template", &["pace=1"]);
        assert_eq!(status, "optimal", "{report:#}");
        assert_close(metric, expected);
        // Both paces matter: the optimum is below every fast-only and every slow-only
        // plan, so the plan takes the slow pace somewhere, which the validator must find
        // (the first alternative of every call is the fast one).
        let fast_only = paced_optimum(&path, &[true]);
        let slow_only = paced_optimum(&path, &[false]);
        assert!(
            metric < fast_only.min(slow_only) - 1e-6,
            "{problem}: {metric} vs fast {fast_only}, slow {slow_only}"
        );
        // `tmpnav validate --plugin` re-evaluates the plan, whose file does not say which
        // pace each trip took, and finds the planner's cost (the cheapest chain of paces).
        let plan_file = dir.join(format!("{problem}.plan"));
        let output = tmpnav(&[
            "solve",
            "--domain",
            "domains/office.pddl",
            "--problem",
            &format!("domains/office/{problem}.pddl"),
            "--scenario",
            "scenarios/office.json",
            "--plugin",
            "rust-template",
            "--param",
            "pace=1",
        ]);
        assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
        std::fs::write(&plan_file, &output.stdout).unwrap();
        let output = tmpnav(&[
            "validate",
            "--domain",
            "domains/office.pddl",
            "--problem",
            &format!("domains/office/{problem}.pddl"),
            "--plan",
            plan_file.to_str().unwrap(),
            "--scenario",
            "scenarios/office.json",
            "--plugin",
            "rust-template",
            "--param",
            "pace=1",
            "--json",
        ]);
        assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
        let validation: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        assert_eq!(validation["valid"], true);
        assert_close(validation["metric"].as_f64().unwrap(), metric);
    }
    std::fs::remove_dir_all(dir).ok();
}

/// c-euclid's source as it was under ABI 1.0 (the host's frozen test fixture), compiled
/// against the copy of the 1.0 header, into `dir`.
fn c_euclid_built_against_1_0(dir: &Path) -> PathBuf {
    let include = dir.join("include-1.0");
    std::fs::create_dir_all(&include).unwrap();
    std::fs::copy(
        workspace_root().join("crates/abi/tests/fixtures/tmpnav_plugin_1_0.h"),
        include.join("tmpnav_plugin.h"),
    )
    .unwrap();
    let library = dir.join("libc_euclid_1_0.so");
    let output = Command::new("cc")
        .args([
            "-std=c99", "-O2", "-shared", "-fPIC", "-Wall", "-Wextra", "-Werror",
        ])
        .arg("-I")
        .arg(&include)
        .arg(workspace_root().join("crates/host/tests/fixtures/c_euclid_1_0.c"))
        .arg("-o")
        .arg(&library)
        .arg("-lm")
        .output()
        .expect("a C compiler `cc` on PATH");
    assert!(output.status.success(), "{}", text(&output.stderr));
    library
}

#[test]
fn a_c_plugin_built_against_the_1_0_header_runs_unchanged() {
    let dir = std::env::temp_dir().join(format!("tmpnav-abi-1-0-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let old = c_euclid_built_against_1_0(&dir);
    let output = tmpnav(&["plugins", old.to_str().unwrap(), "--json"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let listing: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let entry = &listing.as_array().unwrap()[0];
    assert_eq!(entry["abi_version"], "1.0", "{listing:#}");
    for problem in ["c2", "c4"] {
        let (status, metric, report) = solve(problem, old.to_str().unwrap(), &[]);
        let (_, metric_1_1, report_1_1) = solve(problem, "c-euclid", &[]);
        assert_eq!(status, "optimal");
        assert_eq!(metric, metric_1_1);
        assert_eq!(report["plan"], report_1_1["plan"]);
        assert_close(
            metric,
            optimum(
                &workspace_root().join(format!("domains/office/{problem}.pddl")),
                euclidean,
            ),
        );
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn plugin_parameters_reach_the_plugin() {
    // scale=2 doubles the motions, not the collections.
    let (_, metric, _) = solve("c2", "c-euclid", &["scale=2"]);
    assert_close(metric, 2.0 * (8.0 + 365f64.sqrt() + 18.0) + 8.0);
    let (_, metric, _) = solve("c2", "rust-template", &["scale=0.5"]);
    assert_close(metric, 0.5 * 47.0 + 8.0);
}

#[test]
fn a_plugin_given_by_path_works_like_one_given_by_name() {
    let path = plugin_file("c_euclid");
    let (_, by_path, _) = solve("c2", path.to_str().unwrap(), &[]);
    let (_, by_name, _) = solve("c2", "c-euclid", &[]);
    assert_eq!(by_path, by_name);
}

#[test]
fn plugin_failures_exit_1_with_the_reason() {
    let output = tmpnav(&[
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--plugin",
        "no-such-plugin",
    ]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = text(&output.stderr);
    assert!(
        stderr.starts_with(
            "error: plugin `no-such-plugin` not found: looked for libno-such-plugin.so or \
             libno_such_plugin.so in "
        ),
        "{stderr}"
    );

    let output = tmpnav(&[
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--plugin",
        "c-euclid",
        "--scenario",
        "scenarios/office.json",
        "--param",
        "speed=3",
    ]);
    assert_eq!(output.status.code(), Some(1));
    assert_eq!(
        text(&output.stderr),
        format!(
            "error: {}: plugin `c-euclid` failed to start: create() failed: unknown parameter \
             `speed` (known: scale, start)\n",
            plugin_file("c_euclid").display()
        )
    );

    // Without a scenario the C plugin has nothing to read.
    let output = tmpnav(&[
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--plugin",
        "rust-template",
    ]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        text(&output.stderr).contains("create() failed: scenario JSON: EOF while parsing"),
        "{}",
        text(&output.stderr)
    );

    // --scenario without --plugin is a usage error.
    let output = tmpnav(&[
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--scenario",
        "scenarios/office.json",
    ]);
    assert_eq!(output.status.code(), Some(2));
}

#[test]
fn tmpnav_plugins_describes_both_examples() {
    let output = tmpnav(&["plugins", "c-euclid", "rust-template"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 6, "{stdout}");
    assert!(!stdout.contains("/../"), "canonical paths: {stdout}");
    assert_eq!(
        lines[0],
        format!(
            "c-euclid       0.1.0  ABI 1.4  {}  (C, version and sizes checked, thread-safe)",
            plugin_file("c_euclid").display()
        )
    );
    assert_eq!(
        lines[1].trim(),
        "straight-line distance between region centres (C example)"
    );
    // `--plugin` selects by file name; the table name is what the plugin calls itself.
    assert_eq!(
        lines[2].trim(),
        "--plugin c_euclid (file libc_euclid.so; the plugin's table names it `c-euclid`)"
    );
    assert_eq!(
        lines[3],
        format!(
            "rust-template  0.1.0  ABI 1.4  {}  (Rust, layout checked, thread-safe)",
            plugin_file("rust_template").display()
        )
    );

    // The listing over a directory of our own (plus the ones beside the binary).
    let dir = std::env::temp_dir().join(format!("tmpnav-plugins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(plugin_file("c_euclid"), dir.join("libmy_euclid.so")).unwrap();
    ensure_built();
    let output = Command::new(tmpnav_binary())
        .env("TMPNAV_PLUGIN_PATH", &dir)
        .args(["plugins", "--json"])
        .output()
        .unwrap();
    let listing: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let entries = listing.as_array().unwrap();
    let mine = entries
        .iter()
        .find(|e| {
            e["path"]
                == dir
                    .canonicalize()
                    .unwrap()
                    .join("libmy_euclid.so")
                    .display()
                    .to_string()
        })
        .unwrap_or_else(|| panic!("{listing:#}"));
    assert_eq!(mine["name"], "c-euclid");
    assert_eq!(mine["file_name"], "libmy_euclid.so");
    assert_eq!(mine["select_as"], "my_euclid");
    assert_eq!(mine["abi_version"], "1.4");
    assert_eq!(mine["layout_checked"], false);
    assert!(entries.iter().any(|e| e["name"] == "rust-template"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn tmpnav_plugins_refuses_a_broken_file_with_exit_1() {
    let dir = std::env::temp_dir().join(format!("tmpnav-broken-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text_file = dir.join("libnotes.so");
    std::fs::write(&text_file, "not a library").unwrap();
    let output = tmpnav(&["plugins", text_file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1));
    assert_eq!(
        text(&output.stderr),
        format!(
            "error: {}: not a shared object (no ELF header)\n",
            text_file.display()
        )
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn validate_prices_plugin_costs_only_with_the_plugin_and_says_so_without() {
    // The IPC plan of office c2 with the C plugin.
    let output = tmpnav(&[
        "solve",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--scenario",
        "scenarios/office.json",
        "--plugin",
        "c-euclid",
        "-q",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let dir = std::env::temp_dir().join(format!("tmpnav-validate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan = dir.join("c2.plan");
    std::fs::write(&plan, &output.stdout).unwrap();
    let plan = plan.to_str().unwrap();
    let base = [
        "validate",
        "--domain",
        "domains/office.pddl",
        "--problem",
        "domains/office/c2.pddl",
        "--plan",
        plan,
    ];
    // Without the plugin: valid, but the metric is not checked, and why.
    let output = tmpnav(&base);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    assert!(
        text(&output.stdout).starts_with("plan valid: metric not checked"),
        "{}",
        text(&output.stdout)
    );
    let note = text(&output.stderr);
    assert!(
        note.contains("`external`") && note.contains("--plugin"),
        "{note}"
    );
    let mut json_args = base.to_vec();
    json_args.push("--json");
    let json: serde_json::Value = serde_json::from_slice(&tmpnav(&json_args).stdout).unwrap();
    assert_eq!(json["metric_checked"], false);
    assert!(json["metric"].is_null());
    // With it: every navigation action re-evaluated, the metric is the plan's cost.
    let mut with_plugin = json_args.clone();
    with_plugin.extend([
        "--plugin",
        "c-euclid",
        "--scenario",
        "scenarios/office.json",
    ]);
    let output = tmpnav(&with_plugin);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["metric_checked"], true);
    assert_close(
        json["metric"].as_f64().unwrap(),
        8.0 + 365f64.sqrt() + 18.0 + 8.0,
    );
    std::fs::remove_dir_all(&dir).ok();
}
