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
        stderr.contains("(goto_region r s a)") && stderr.contains("η = 0.0001 cannot be met"),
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
