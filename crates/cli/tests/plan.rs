//! `tmpnav plan` end to end on the small strip scenario (the plugins must be built:
//! `cargo build -p tmpnav-plugin-config4`; `cargo xtask test` does).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn plan(extra: &[&str]) -> std::process::Output {
    let data = root().join("crates/plan/tests/data");
    Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .arg("plan")
        .arg("--domain")
        .arg(root().join("domains/office.pddl"))
        .arg("--problem")
        .arg(data.join("strip.pddl"))
        .arg("--scenario")
        .arg(data.join("strip.json"))
        .args(["--plugin", "config4"])
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn plan_writes_the_ipc_plan_and_a_checkable_plan_json() {
    let dir = std::env::temp_dir().join(format!("tmpnav-plan-test-{}", std::process::id()));
    let out = dir.join("plan.json");
    let svg = dir.join("plan.svg");
    let result = plan(&[
        "--seed",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&result.stdout);
    // config4 may detour (to l, say) to localise before a; the plan starts from s and
    // collects a's document whatever the roadmap.
    assert!(
        stdout.contains("0.000: (goto_region r s ") && stdout.contains("(collect_document r a)"),
        "{stdout}"
    );
    assert!(stdout.contains("(goto_lift r a l)"), "{stdout}");
    assert!(
        stderr.contains("total cost") && stderr.contains("instantiation a#"),
        "{stderr}"
    );
    assert!(
        stderr.contains("plugin calls") && stderr.contains("roadmap"),
        "{stderr}"
    );

    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(json["format"], "tmpnav-plan/1");
    assert_eq!(json["plugin"]["name"], "config4");
    assert_eq!(json["parameters"]["seed"], 4);
    assert_eq!(json["parameters"]["eta"], 1.0);
    let actions = json["actions"].as_array().unwrap();
    assert_eq!(
        actions.len(),
        stdout.lines().filter(|l| l.contains(": (")).count()
    );
    let mut total_motion = 0.0;
    for action in actions {
        let Some(nav) = action["navigation"].as_object() else {
            continue;
        };
        let waypoints = nav["waypoints"].as_array().unwrap();
        assert!(waypoints.len() >= 2);
        // config4: external = c_Σ + c_Σg recomputed from the waypoints' covariances.
        let trace = |w: &serde_json::Value| {
            (0..3)
                .map(|i| w["covariance"][i][i].as_f64().unwrap())
                .sum::<f64>()
        };
        let c_sigma: f64 = waypoints[1..].iter().map(trace).sum();
        let goal = trace(waypoints.last().unwrap());
        let external = nav["external"].as_f64().unwrap();
        assert!(
            (external - (c_sigma + goal)).abs() < 1e-9,
            "{external} vs {}",
            c_sigma + goal
        );
        assert!((nav["bound"].as_f64().unwrap() - goal).abs() < 1e-12);
        assert!(goal <= 1.0, "η = 1 respected");
        assert_eq!(
            nav["controls"].as_array().unwrap().len(),
            waypoints.len() - 1
        );
        total_motion += external;
    }
    // The metric is act-cost: motion costs plus the collect action's 4.
    let metric = json["metric"].as_f64().unwrap();
    assert!(
        (metric - (total_motion + 4.0)).abs() < 1e-6,
        "{metric} vs {total_motion} + 4"
    );
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unmeetable_eta_exits_3_naming_the_action_and_the_reason() {
    let result = plan(&["--eta", "0.0001"]);
    assert_eq!(result.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        // Which action is named depends on the search's order (s → a, or s → l): any
        // navigation from the start is infeasible at this η.
        (stderr.contains("(goto_region r s a)") || stderr.contains("(goto_region r s l)"))
            && stderr.contains("η = 0.0001 cannot be met"),
        "{stderr}"
    );
    assert!(result.stdout.is_empty(), "no plan presented");
}

#[test]
fn an_unknown_plugin_parameter_exits_1() {
    let result = plan(&["--param", "densty=2"]);
    assert_eq!(result.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&result.stderr).contains("unknown parameter `densty`"));
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tmpnav-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Reads a YAML number (serde_yaml_ng's generic value).
fn num(v: &serde_yaml_ng::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v:?}"))
}

#[test]
fn the_nav2_yaml_and_the_csv_give_back_plan_json_poses_and_covariances() {
    let dir = temp_dir("nav2");
    let (out, nav2, csv) = (dir.join("plan.json"), dir.join("a.yaml"), dir.join("a.csv"));
    let result = plan(&[
        "--seed",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--nav2",
        nav2.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    // `tmpnav export` on the plan.json writes the same files.
    let (nav2_again, csv_again) = (dir.join("b.yaml"), dir.join("b.csv"));
    let export = Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .args(["export", "--plan"])
        .arg(&out)
        .arg("--nav2")
        .arg(&nav2_again)
        .arg("--csv")
        .arg(&csv_again)
        .output()
        .unwrap();
    assert!(export.status.success(), "{export:?}");
    let read = |p: &Path| std::fs::read_to_string(p).unwrap();
    assert_eq!(read(&nav2), read(&nav2_again));
    assert_eq!(read(&csv), read(&csv_again));

    let json: serde_json::Value = serde_json::from_str(&read(&out)).unwrap();
    let yaml: serde_yaml_ng::Value = serde_yaml_ng::from_str(&read(&nav2)).unwrap();
    assert_eq!(yaml["format"].as_str(), Some("tmpnav-nav2/1"));
    assert_eq!(yaml["frame_id"].as_str(), Some("map"));
    let navigation: Vec<(usize, &serde_json::Value)> = json["actions"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
        .filter(|(_, a)| !a["navigation"].is_null())
        .collect();
    let goals = yaml["actions"].as_sequence().unwrap();
    assert_eq!(goals.len(), navigation.len());
    assert!(!goals.is_empty());
    let mut csv_rows = 0;
    for (goal, (index, action)) in goals.iter().zip(&navigation) {
        assert_eq!(goal["index"].as_u64(), Some(*index as u64));
        assert_eq!(goal["action"].as_str(), action["text"].as_str());
        assert_eq!(goal["to"].as_str(), action["navigation"]["to"].as_str());
        let waypoints = action["navigation"]["waypoints"].as_array().unwrap();
        csv_rows += waypoints.len();
        let mut poses = vec![&goal["start_pose"]];
        poses.extend(goal["poses"].as_sequence().unwrap());
        assert_eq!(poses.len(), waypoints.len());
        for (pose, w) in poses.iter().zip(waypoints) {
            let p = &pose["pose"];
            let (x, y) = (num(&p["position"]["x"]), num(&p["position"]["y"]));
            let q = &p["orientation"];
            assert_eq!((num(&q["x"]), num(&q["y"])), (0.0, 0.0));
            let (qz, qw) = (num(&q["z"]), num(&q["w"]));
            assert!((qz * qz + qw * qw - 1.0).abs() < 1e-12, "unit quaternion");
            let theta = 2.0 * qz.atan2(qw);
            let expected = w["pose"].as_array().unwrap();
            let e = |i: usize| expected[i].as_f64().unwrap();
            assert!((x - e(0)).abs() < 1e-12 && (y - e(1)).abs() < 1e-12);
            let dtheta = (theta - e(2)).sin().abs();
            assert!(dtheta < 1e-12, "θ {theta} vs {}", e(2));
            // Row-major 6×6 over (x, y, z, roll, pitch, yaw).
            let cov: Vec<f64> = pose["covariance"]
                .as_sequence()
                .unwrap()
                .iter()
                .map(num)
                .collect();
            assert_eq!(cov.len(), 36);
            let ros = [0, 1, 5];
            for i in 0..6 {
                for j in 0..6 {
                    let want = match (
                        ros.iter().position(|&r| r == i),
                        ros.iter().position(|&r| r == j),
                    ) {
                        (Some(a), Some(b)) => w["covariance"][a][b].as_f64().unwrap(),
                        _ => 0.0,
                    };
                    assert_eq!(cov[i * 6 + j], want, "covariance ({i}, {j})");
                }
            }
        }
    }
    // The CSV: every waypoint, start ones included, with the 3×3 row by row.
    let mut reader = csv::Reader::from_path(&csv).unwrap();
    let headers = reader.headers().unwrap().clone();
    let first: Vec<&str> = headers.iter().take(7).collect();
    assert_eq!(
        first,
        [
            "action_index",
            "action",
            "waypoint",
            "node",
            "x",
            "y",
            "theta"
        ]
    );
    assert_eq!(headers.len(), 16);
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), csv_rows);
    for row in &rows {
        let action = &json["actions"][row[0].parse::<usize>().unwrap()];
        assert_eq!(&row[1], action["text"].as_str().unwrap());
        let w = &action["navigation"]["waypoints"][row[2].parse::<usize>().unwrap()];
        for k in 0..3 {
            assert_eq!(
                row[4 + k].parse::<f64>().unwrap(),
                w["pose"][k].as_f64().unwrap()
            );
        }
        for k in 0..9 {
            let value: f64 = row[7 + k].parse().unwrap();
            assert_eq!(value, w["covariance"][k / 3][k % 3].as_f64().unwrap());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_refuses_a_file_that_is_not_a_plan_naming_the_field() {
    let dir = temp_dir("export-bad");
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"format": "tmpnav-plan/1", "actions": [{"start": 0}]}"#,
    )
    .unwrap();
    let result = Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .args(["export", "--plan"])
        .arg(&bad)
        .arg("--nav2")
        .arg(dir.join("x.yaml"))
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("bad.json") && stderr.contains("actions[0]"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plan_json_goes_to_stdout_with_json_and_flags_have_one_meaning() {
    let result = plan(&["--json", "--motion-search", "exact", "--search", "astar"]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    assert_eq!(json["parameters"]["search"], "exact");
    assert_eq!(json["task_search"]["search"], "AStar");
    // `--search` is the task search: a motion search's name is refused, listing the values.
    let result = plan(&["--search", "bfs"]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("astar") && stderr.contains("wastar"),
        "{stderr}"
    );
    // Numbers are checked while parsing, naming the flag.
    let result = plan(&["--density", "-1"]);
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("--density"));
}

#[test]
fn quiet_leaves_only_the_plan_and_verbose_adds_the_plugin_log() {
    let quiet = plan(&["-q"]);
    assert!(quiet.status.success());
    assert!(
        quiet.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&quiet.stderr)
    );
    assert!(String::from_utf8_lossy(&quiet.stdout).contains("(goto_lift r a l)"));
    let normal = plan(&[]);
    let verbose = plan(&["-v"]);
    let roadmap_log = "config4: roadmap";
    assert!(!String::from_utf8_lossy(&normal.stderr).contains(roadmap_log));
    assert!(String::from_utf8_lossy(&verbose.stderr).contains(roadmap_log));
}

#[test]
fn completions_are_generated_for_every_subcommand() {
    let out = Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .args(["completions", "bash"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let script = String::from_utf8_lossy(&out.stdout);
    for word in [
        "plan",
        "solve",
        "export",
        "simulate",
        "--motion-search",
        "--nav2",
    ] {
        assert!(script.contains(word), "{word} missing");
    }
}

#[test]
fn every_plugin_gets_the_scenario_path_and_directory_as_reserved_parameters() {
    let result = plan(&["--json"]);
    assert!(result.status.success());
    let json: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let params = json["plugin"]["params"].as_array().unwrap();
    let value = |key: &str| {
        params
            .iter()
            .find(|p| p[0] == key)
            .and_then(|p| p[1].as_str())
            .map(str::to_owned)
    };
    let scenario = root().join("crates/plan/tests/data/strip.json");
    assert_eq!(
        value("tmpnav.scenario_path"),
        Some(scenario.display().to_string())
    );
    assert_eq!(
        value("tmpnav.scenario_dir"),
        Some(scenario.parent().unwrap().display().to_string())
    );
    // A user cannot pass them.
    let result = plan(&["--param", "tmpnav.scenario_dir=/elsewhere"]);
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("reserved"));
}

#[test]
fn a_map_scenario_run_from_another_directory_finds_its_map_through_tmpnav_scenario_dir() {
    // lab.json names `maps/lab.yaml` relative to itself; the plugin gets only the text,
    // so it must resolve the map against the reserved `tmpnav.scenario_dir`.
    let dir = temp_dir("elsewhere");
    let result = Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .current_dir(&dir)
        .arg("plan")
        .arg("--domain")
        .arg(root().join("domains/office.pddl"))
        .arg("--problem")
        .arg(root().join("crates/plan/tests/data/lab.pddl"))
        .arg("--scenario")
        .arg(root().join("scenarios/lab.json"))
        .args(["--plugin", "config1", "-q"])
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
}

/// `tmpnav validate --plugin` on the strip problem: the metric of `plan`.
fn validated_metric(plugin: &str, plan: &str) -> f64 {
    let dir = temp_dir(&format!("self-move-{plugin}-{}", plan.len()));
    let file = dir.join("plan.txt");
    std::fs::write(&file, plan).unwrap();
    let data = root().join("crates/plan/tests/data");
    let out = Command::new(env!("CARGO_BIN_EXE_tmpnav"))
        .arg("validate")
        .arg("--domain")
        .arg(root().join("domains/office.pddl"))
        .arg("--problem")
        .arg(data.join("strip.pddl"))
        .arg("--plan")
        .arg(&file)
        .args(["--plugin", plugin, "--json", "--scenario"])
        .arg(data.join("strip.json"))
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(json["metric_checked"], true);
    json["metric"].as_f64().unwrap()
}

#[test]
fn our_plugins_answer_a_self_move_with_the_same_state() {
    // README, "Self-moves": staying on the instantiation costs 0 (config1) or the goal
    // trace there (config4), and leaves the state as it was, so what follows costs the same.
    let direct = "0.000: (goto_region r s a) [100.000]\n100.001: (collect_document r a) [20.000]\n\
                  120.002: (prepare_delivery) [1.000]\n121.003: (goto_lift r a l) [100.000]\n";
    let with_self_move = "0.000: (goto_region r s a) [100.000]\n100.001: (goto_region r a a) [100.000]\n\
                          200.002: (collect_document r a) [20.000]\n220.003: (prepare_delivery) [1.000]\n\
                          221.004: (goto_lift r a l) [100.000]\n";
    let c1 = (
        validated_metric("config1", direct),
        validated_metric("config1", with_self_move),
    );
    assert!((c1.1 - c1.0).abs() < 1e-9, "config1: {c1:?}");
    // config4: the goal trace at `a` from plan.json.
    let result = plan(&["--json"]);
    let json: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let goal_trace = json["actions"][0]["navigation"]["goal_trace"]
        .as_f64()
        .unwrap();
    assert_eq!(json["actions"][0]["text"], "(goto_region r s a)");
    let c4 = (
        validated_metric("config4", direct),
        validated_metric("config4", with_self_move),
    );
    assert!((c4.0 - json["metric"].as_f64().unwrap()).abs() < 1e-9);
    assert!(
        (c4.1 - c4.0 - goal_trace).abs() < 1e-9,
        "config4: {c4:?}, trace {goal_trace}"
    );
}

/// "optimal" only where proven: config4's default belief dominance with one walk per action (bfs) makes an A* plan
/// `solved` with the reason; with `dominance=off` the plan is `optimal` among the plans
/// whose navigation actions take the plugin's motion, and costs no more.
#[test]
fn optimal_is_reported_only_without_the_next_action_dominance() {
    let run = |extra: &[&str]| {
        let mut args = vec!["--json", "--seed", "4"];
        args.extend_from_slice(extra);
        let output = plan(&args);
        let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
        assert!(output.status.success(), "{stderr}");
        let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
        (json, stderr)
    };
    let (heuristic, stderr) = run(&[]);
    assert_eq!(heuristic["status"], "solved", "{heuristic:#}");
    assert!(heuristic["optimal_among"].is_null());
    let why = heuristic["optimality_not_proven"].as_str().unwrap();
    assert!(why.contains("dominance=1"), "{why}");
    assert!(stderr.contains("optimality is not proven"), "{stderr}");

    let (proven, stderr) = run(&["--param", "dominance=off"]);
    assert_eq!(proven["status"], "optimal", "{proven:#}");
    assert!(proven["optimality_not_proven"].is_null());
    let among = proven["optimal_among"].as_str().unwrap();
    assert!(among.contains("take the plugin's motion"), "{among}");
    assert!(stderr.contains("optimal among"), "{stderr}");
    let (h, p) = (
        heuristic["metric"].as_f64().unwrap(),
        proven["metric"].as_f64().unwrap(),
    );
    assert!(
        p <= h + 1e-9,
        "proven optimum {p} above the heuristic plan {h}"
    );
}
