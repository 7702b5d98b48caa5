//! The temporal plan writer produces what VAL accepts: an office c2 plan, given as a
//! sequential plan plus the domain's constant durations, is scheduled back to back 0.001
//! apart and validated with VAL's `Validate -t 0.001` (VAL must be installed: `tmpnav-val`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use tmpnav_pddl::*;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const SEQUENTIAL: &str = "\
(goto_region r s c3)
(collect_document r c3)
(goto_region r c3 c6)
(collect_document r c6)
(prepare_delivery)
(goto_lift r c6 l)
";

/// The same plan, scheduled by hand: each step starts 0.001 after the previous one ends.
const TEMPORAL: &str = "\
0.000: (goto_region r s c3) [100.000]
100.001: (collect_document r c3) [20.000]
120.002: (goto_region r c3 c6) [100.000]
220.003: (collect_document r c6) [20.000]
240.004: (prepare_delivery) [1.000]
241.005: (goto_lift r c6 l) [100.000]
";

fn office_plan() -> String {
    let domain_text = std::fs::read_to_string(root().join("domains/office.pddl")).unwrap();
    let domain = parse_domain(&domain_text, "office.pddl").unwrap();
    let mut plan = parse_plan(SEQUENTIAL, "c2.plan").unwrap();
    for step in &mut plan.steps {
        let action = domain.action(step.action.as_str()).unwrap();
        let ActionBody::Durative { duration, .. } = &action.body else {
            panic!("office actions are durative")
        };
        let NumExprKind::Number(d) = duration[0].value.kind else {
            panic!("office durations are constants")
        };
        step.duration = Some(d);
    }
    plan.to_temporal()
}

#[test]
fn sequential_office_plan_is_scheduled_back_to_back() {
    assert_eq!(office_plan(), TEMPORAL);
    let reread = parse_plan(TEMPORAL, "t.plan").unwrap();
    assert_eq!(reread.format, PlanFormat::Temporal);
    assert_eq!(reread.to_temporal(), TEMPORAL);
}

#[test]
fn val_accepts_the_written_plan() {
    let Some(bin) = tmpnav_val::require() else {
        return;
    };
    let validate = bin.join("Validate");
    let dir = std::env::temp_dir().join(format!("tmpnav-pddl-val-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan_path = dir.join("c2.plan");
    std::fs::write(&plan_path, office_plan()).unwrap();
    let out = std::process::Command::new(&validate)
        .env("LD_LIBRARY_PATH", validate.parent().unwrap())
        .arg("-t")
        .arg("0.001")
        .arg(root().join("domains/office.pddl"))
        .arg(root().join("domains/office/c2.pddl"))
        .arg(&plan_path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let _ = std::fs::remove_dir_all(&dir);
    // act-cost: 4 per collected document, `external` is 0 without a motion planner.
    assert!(stdout.contains("Plan valid"), "{stdout}");
    assert!(stdout.contains("Value: 8"), "{stdout}");
}
