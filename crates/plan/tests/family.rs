//! ABI 1.4 step families end to end on the strip scenario with config4's stepwise exact
//! search (ε = 0.5): the task search with one `evaluate_step_family` call per walk expanded
//! and with one `evaluate_steps` call per target (`Options::family_steps` off) expands the
//! same nodes and writes the same plan.json but for the call counters, which say how many
//! calls the families saved.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use tmpnav_plan::{Session, load_problem, plan_json};
use tmpnav_task::search::Options;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn step_families_change_only_the_call_counters_of_plan_json() {
    let domain = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../domains/office.pddl");
    let problem = data("strip.pddl");
    let (d, p) = load_problem(&domain, &problem).unwrap();
    let params = [
        ("search".to_owned(), "exact".to_owned()),
        ("epsilon".to_owned(), "0.5".to_owned()),
    ];
    let session = Session::start("config4", &data("strip.json"), &params, false).unwrap();
    let run = |family_steps: bool| {
        let options = Options {
            threads: 1,
            family_steps,
            ..Options::default()
        };
        let run = session.plan(&d, &p, &options).unwrap();
        plan_json(&session, &run, &domain, &problem, &options)
    };
    let (mut with, mut without) = (run(true), run(false));
    let stats = |v: &serde_json::Value, key: &str| v["stats"][key].as_u64().unwrap();
    assert!(stats(&with, "family_calls") > 0, "families were asked");
    assert_eq!(stats(&without, "family_calls"), 0);
    assert_eq!(stats(&without, "family_answers"), 0);
    assert_eq!(stats(&with, "step_calls"), stats(&without, "step_calls"));
    assert_eq!(
        stats(&without, "plugin_calls"),
        stats(&without, "step_calls")
    );
    // Each family is one plugin call standing for its members' evaluate_steps calls.
    assert_eq!(
        stats(&with, "plugin_calls"),
        stats(&with, "step_calls") - stats(&with, "family_answers") + stats(&with, "family_calls")
    );
    assert!(stats(&with, "plugin_calls") < stats(&without, "plugin_calls"));
    for v in [&mut with, &mut without] {
        let stats = v["stats"].as_object_mut().unwrap();
        for key in ["plugin_calls", "family_calls", "family_answers"] {
            stats.remove(key);
        }
    }
    assert_eq!(with, without);
    assert!(with["stats"]["expanded"].as_u64().unwrap() > 100);
}
