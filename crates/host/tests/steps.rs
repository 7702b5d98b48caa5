//! ABI 1.2 stepwise actions through the host: a C plugin and a Rust SDK plugin that plan
//! an action step by step, exactly what the host's `evaluate_steps` returns (values,
//! states, flags, bounds, each step's own motion plan), "not stepwise" as `None`, the
//! host's checks of a step set, that every step set is freed, and that plugins without
//! the 1.2 entries (C and Rust 1.1 builds, a 1.2 table leaving them null) are never
//! stepwise.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_fixture, c_fixture_1_1, rust_fixture, scratch};
use std::path::Path;
use std::time::Duration;
use tmpnav_host::{Plugin, PluginAttachment, PluginOptions};
use tmpnav_task::attachment::{Attachment, Call, Request, Step};

const TRIGGER: [&str; 2] = ["s", "a"];

fn call(state: &[u8]) -> Call<'_> {
    Call {
        action: "goto_region",
        args: &TRIGGER,
        trigger_args: &TRIGGER,
        state,
        is_heuristic: false,
    }
}

fn start(path: &Path, params: &[(&str, &str)]) -> PluginAttachment {
    let params: Vec<(String, String)> = params
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    Plugin::load_path(path)
        .unwrap()
        .create(&params, "{}")
        .unwrap()
}

/// The C fixture's count of allocations handed out and not yet freed.
fn live_allocations(path: &Path) -> std::ffi::c_long {
    // SAFETY: the fixture exports `long fixture_live_allocations(void)`; opening the same
    // path again returns the already loaded library, so the counter is the plugin's.
    unsafe {
        let library = libloading::Library::new(path).unwrap();
        let count: libloading::Symbol<'_, unsafe extern "C" fn() -> std::ffi::c_long> =
            library.get("fixture_live_allocations").unwrap();
        count()
    }
}

/// `(feasible, values, state, remaining_bound, finished, has a motion plan)` of each step.
type Summary = (bool, Vec<f64>, Vec<u8>, f64, bool, bool);

fn summary(steps: &[Step]) -> Vec<Summary> {
    steps
        .iter()
        .map(|s| {
            (
                s.feasible,
                s.values.clone(),
                s.state.to_vec(),
                s.remaining_bound,
                s.finished,
                s.motion_plan.is_some(),
            )
        })
        .collect()
}

fn with_plans(weights: Vec<f64>) -> Request {
    Request {
        want_motion_plans: true,
        ..Request::everything(weights)
    }
}

#[test]
fn a_c_plugin_plans_an_action_step_by_step_and_the_host_frees_every_set() {
    let dir = scratch("c-steps");
    let path = c_fixture(&dir, "steps", &["STEPS"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    let attachment = plugin.create(&[], "{}").unwrap();
    let state = attachment.initial_state().unwrap();
    assert_eq!(&state[..], [0]);
    let everything = Request::everything(vec![1.0]);

    // From the start: walk (in progress, 1 so far, at least 2 to come), jump (finished)
    // and the infeasible one, in the plugin's order, without motion plans.
    let first = attachment
        .evaluate_steps(&call(&state), &everything)
        .unwrap()
        .unwrap();
    assert_eq!(
        summary(&first),
        [
            (true, vec![1.0], vec![1], 2.0, false, false),
            (true, vec![5.0], vec![200], 0.0, true, false),
            (false, vec![1.0], vec![255], 0.0, false, false),
        ]
    );

    // From the walk's state the same call goes on; the walk finishes at the third step.
    let second = attachment
        .evaluate_steps(&call(&first[0].state), &everything)
        .unwrap()
        .unwrap();
    assert_eq!(
        summary(&second)[..2],
        [
            (true, vec![2.0], vec![2], 1.0, false, false),
            (true, vec![6.0], vec![200], 0.0, true, false),
        ]
    );
    let third = attachment
        .evaluate_steps(&call(&second[0].state), &everything)
        .unwrap()
        .unwrap();
    assert_eq!(
        summary(&third)[0],
        (true, vec![3.0], vec![3], 0.0, true, false)
    );

    // With motion plans: the same steps in the same order, each with its own motion.
    let planned = attachment
        .evaluate_steps(&call(&first[0].state), &with_plans(vec![1.0]))
        .unwrap()
        .unwrap();
    let without_plans: Vec<Summary> = summary(&planned)
        .into_iter()
        .map(|(f, v, s, b, d, _)| (f, v, s, b, d, false))
        .collect();
    assert_eq!(without_plans, summary(&second));
    let labels: Vec<&str> = planned
        .iter()
        .map(|s| s.motion_plan.as_ref().unwrap().instantiation.as_str())
        .collect();
    assert_eq!(labels, ["a#walk2", "a#jump", "never"]);
    let walk = planned[0].motion_plan.as_ref().unwrap();
    assert_eq!(walk.waypoints.len(), 2);
    assert_eq!(walk.waypoints[1].pose[0], 2.0);
    assert_eq!(walk.waypoints[1].covariance[8], 0.02);
    assert_eq!(walk.waypoints[1].node, None);

    // Another action is not planned stepwise: None, and evaluate still answers it.
    let collect = Call {
        action: "collect_document",
        ..call(&state)
    };
    assert_eq!(
        attachment.evaluate_steps(&collect, &everything).unwrap(),
        None
    );
    assert_eq!(attachment.evaluate(&call(&state)).unwrap().values, [1.0]);

    // A weight vector of the wrong length is the planner's bug, refused before the call.
    let message = attachment
        .evaluate_steps(&call(&state), &Request::everything(vec![1.0, 2.0]))
        .unwrap_err()
        .to_string();
    assert_eq!(
        message,
        "attachment `broken` failed in `evaluate_steps`: the planner passed 2 cost weights \
         for 1 indirect fluents"
    );
    drop((state, first, second, third, planned));
    assert_eq!(live_allocations(&path), 0, "every step set was freed");
}

#[test]
fn broken_step_sets_are_errors_naming_evaluate_steps_and_are_still_freed() {
    let dir = scratch("c-broken-steps");
    let prefix = "attachment `broken` failed in `evaluate_steps`: (goto_region s a): ";
    for (define, expected) in [
        (
            "FAULT_STEP_N_VALUES",
            "step 0: has 2 values for 1 indirect fluents",
        ),
        (
            "FAULT_NEGATIVE_REMAINING",
            "step 0: returned remaining_bound = -1, which must be non-negative (or infinite where the action cannot end)",
        ),
        (
            "FAULT_FINISHED_REMAINING",
            "step 1: is finished but returned remaining_bound = 0.5, which must then be 0",
        ),
        (
            "FAULT_FINISHED_FLAG",
            "step 1: has the finished flag 2 (0 or 1)",
        ),
        (
            "FAULT_TOO_MANY_STEPS",
            "returned a list of steps of 1048576 entries, more than the cap of 65536",
        ),
        (
            "FAULT_NOT_STEPWISE_WITH_STEPS",
            "answered not stepwise (stepwise = 0) with 3 steps, which must be none",
        ),
        (
            "FAULT_VALUE=NAN",
            "step 0: returned external = NaN; values of indirect fluents must be finite and \
             non-negative",
        ),
        (
            "FAULT_STEP_ERROR",
            "the roadmap edge 3-4 has no transfer matrix",
        ),
    ] {
        let stem = define.to_lowercase().replace('=', "_");
        let path = c_fixture(&dir, &stem, &["STEPS", define]);
        let attachment = start(&path, &[]);
        let state = attachment.initial_state().unwrap();
        let message = attachment
            .evaluate_steps(&call(&state), &Request::everything(vec![1.0]))
            .unwrap_err()
            .to_string();
        assert_eq!(message, format!("{prefix}{expected}"), "{define}");
        drop(state);
        assert_eq!(live_allocations(&path), 0, "{define}: the set was freed");
    }
}

#[test]
fn plugins_without_the_1_2_entries_are_never_stepwise() {
    let dir = scratch("c-no-steps");
    // A 1.2 table that leaves evaluate_steps null.
    let plain = start(&c_fixture(&dir, "plain", &["ALTERNATIVES"]), &[]);
    let state = plain.initial_state().unwrap();
    let request = Request::everything(vec![1.0]);
    assert_eq!(plain.evaluate_steps(&call(&state), &request).unwrap(), None);
    // The same source with STEPS built against the 1.1 header: the 1.2 part is not
    // compiled in, the table is a 1.1 table and its calls are answered as before.
    let path = c_fixture_1_1(&dir, "old11", &["ALTERNATIVES", "STEPS"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 1));
    let old = plugin.create(&[], "{}").unwrap();
    assert_eq!(old.evaluate_steps(&call(&state), &request).unwrap(), None);
    assert_eq!(
        old.evaluate_alternatives(&call(&state), &request).unwrap(),
        plain
            .evaluate_alternatives(&call(&state), &request)
            .unwrap()
    );
    drop(state);
    assert_eq!(live_allocations(&path), 0);
}

#[test]
fn a_rust_plugin_built_for_1_1_is_layout_checked_as_1_1_and_never_stepwise() {
    let old = Plugin::load_path(&rust_fixture("fixture_rust_1_1")).unwrap();
    assert_eq!(old.info().abi_version, (1, 1));
    assert!(old.info().layout_checked);
    // The plugin's code would answer stepwise, but its 1.1 table has no evaluate_steps.
    let params = [("steps", "3"), ("alternatives", "3")];
    let old = start(&old.info().path, &params);
    let new = start(&rust_fixture("fixture_rust_ok"), &params);
    let state = old.initial_state().unwrap();
    let request = with_plans(vec![1.0]);
    assert_eq!(old.evaluate_steps(&call(&state), &request).unwrap(), None);
    assert!(
        new.evaluate_steps(&call(&state), &request)
            .unwrap()
            .is_some()
    );
    // Its 1.1 entries answer as the 1.2 build's.
    let alternatives = old.evaluate_alternatives(&call(&state), &request).unwrap();
    assert_eq!(alternatives.items.len(), 3);
    assert_eq!(
        alternatives,
        new.evaluate_alternatives(&call(&state), &request).unwrap()
    );
    assert_eq!(old.dominance_key(b"start").unwrap(), b"s");
}

#[test]
fn a_rust_plugin_answers_steps_through_the_sdk() {
    let path = rust_fixture("fixture_rust_ok");
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    assert!(plugin.info().layout_checked);

    // Without the parameter the SDK's default: not stepwise.
    let plain = start(&path, &[]);
    let state = plain.initial_state().unwrap();
    let request = Request::everything(vec![1.0]);
    assert_eq!(plain.evaluate_steps(&call(&state), &request).unwrap(), None);

    // Three steps to the end: each step's values, state, bound and flag exactly, and the
    // jump that finishes at once beside it.
    let three = start(&path, &[("steps", "3")]);
    let mut at = state.clone();
    let mut walked = Vec::new();
    for k in 0..3u8 {
        let steps = three
            .evaluate_steps(&call(&at), &with_plans(vec![1.0]))
            .unwrap()
            .unwrap();
        assert_eq!(steps.len(), 2, "step {k}");
        let (walk, jump) = (&steps[0], &steps[1]);
        let finishes = k == 2;
        let walk_state = if finishes {
            "a".to_owned()
        } else {
            format!("a@{}", k + 1)
        };
        assert_eq!(
            (
                walk.feasible,
                walk.values.clone(),
                String::from_utf8(walk.state.to_vec()).unwrap(),
                walk.remaining_bound,
                walk.finished
            ),
            (
                true,
                vec![f64::from(k + 1)],
                walk_state.clone(),
                f64::from(2 - k),
                finishes
            ),
            "step {k}"
        );
        // Each step's motion is that step alone: from x = k to x = k + 1.
        let plan = walk.motion_plan.as_ref().unwrap();
        assert_eq!(plan.instantiation, walk_state);
        let xs: Vec<(f64, Option<u64>)> =
            plan.waypoints.iter().map(|w| (w.pose[0], w.node)).collect();
        assert_eq!(
            xs,
            [
                (f64::from(k), Some(u64::from(k))),
                (f64::from(k + 1), Some(u64::from(k + 1)))
            ]
        );
        assert_eq!(
            (
                jump.values.clone(),
                &jump.state[..],
                jump.remaining_bound,
                jump.finished
            ),
            (vec![10.0 + f64::from(k)], &b"a!"[..], 0.0, true)
        );
        walked.push(walk.values[0]);
        at = walk.state.clone();
    }
    // The weighted cost so far never decreases along the steps.
    assert!(walked.windows(2).all(|w| w[0] <= w[1]), "{walked:?}");

    // Without motion plans asked for: the same steps, no plans.
    let bare = three
        .evaluate_steps(&call(&state), &request)
        .unwrap()
        .unwrap();
    assert!(bare.iter().all(|s| s.motion_plan.is_none()));
    assert_eq!(bare[0].values, [1.0]);

    // A wrong number of values is refused by the SDK, naming evaluate_steps; a negative
    // remaining_bound by the host.
    let wrong = start(&path, &[("steps", "3"), ("bad_step", "n_values")]);
    assert_eq!(
        wrong
            .evaluate_steps(&call(&state), &request)
            .unwrap_err()
            .to_string(),
        "attachment `fixture-rust` failed in `evaluate_steps`: (goto_region s a): \
         evaluate_steps returned a step of 2 values for 1 indirect fluents"
    );
    let negative = start(&path, &[("steps", "3"), ("bad_step", "negative_bound")]);
    assert_eq!(
        negative
            .evaluate_steps(&call(&state), &request)
            .unwrap_err()
            .to_string(),
        "attachment `fixture-rust` failed in `evaluate_steps`: (goto_region s a): step 0: \
         returned remaining_bound = -0.5, which must be non-negative (or infinite where the action cannot end)"
    );

    // A panic in the new entry point is an error, like in the others.
    let panicking = start(&path, &[("steps", "2"), ("panic_in", "evaluate_steps")]);
    assert_eq!(
        panicking
            .evaluate_steps(&call(&state), &request)
            .unwrap_err()
            .to_string(),
        "attachment `fixture-rust` failed in `evaluate_steps`: (goto_region s a): \
         panicked: asked to panic in evaluate_steps"
    );
}

#[test]
fn an_evaluate_steps_past_the_time_limit_is_abandoned() {
    // A private copy, so that the leaked library does not pin the shared fixture.
    let dir = scratch("steps-timeout");
    let path = dir.join("libfixture_steps_timeout.so");
    std::fs::copy(rust_fixture("fixture_rust_ok"), &path).unwrap();
    let params: Vec<(String, String)> = [
        ("steps", "2"),
        ("sleep_in", "evaluate_steps"),
        ("sleep_ms", "20000"),
    ]
    .iter()
    .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
    .collect();
    let options = PluginOptions {
        call_timeout: Some(Duration::from_secs_f64(0.2)),
        threads: None,
    };
    let attachment = Plugin::load_path(&path)
        .unwrap()
        .create_with(&params, "{}", &options)
        .unwrap();
    let state = attachment.initial_state().unwrap();
    let error = attachment
        .evaluate_steps(&call(&state), &Request::everything(vec![1.0]))
        .unwrap_err();
    assert_eq!(error.call, "evaluate_steps");
    assert!(
        error
            .message
            .starts_with("(goto_region s a): did not return within the time limit of 0.2 s"),
        "{error}"
    );
    assert!(attachment.evaluate(&call(&state)).is_err());
}
