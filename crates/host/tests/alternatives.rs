//! ABI 1.1 alternatives through the host: a C plugin and a Rust SDK plugin that answer
//! with several outcomes, what the request's weights, floor and ceiling do, the host's
//! checks of an answer set, and that every answer set is freed; a 1.0 plugin answers with
//! its one outcome.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_fixture, c_fixture_1_0, rust_fixture, scratch};
use std::path::Path;
use tmpnav_host::{Plugin, PluginAttachment};
use tmpnav_task::attachment::{Attachment, Call, Request};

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

#[test]
fn a_c_plugin_answers_every_outcome_and_the_host_frees_them_all() {
    let dir = scratch("c-alternatives");
    let path = c_fixture(&dir, "alternatives", &["ALTERNATIVES"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    let attachment = plugin.create(&[], "{}").unwrap();
    let state = attachment.initial_state().unwrap();
    assert_eq!(&state[..], [0]);

    // Everything, without motion plans: fast, slow and the infeasible one, in order.
    let all = attachment
        .evaluate_alternatives(&call(&state), &Request::everything(vec![1.0]))
        .unwrap();
    assert!(all.complete);
    assert_eq!(all.omitted_bound, f64::INFINITY);
    let summary: Vec<(bool, Vec<f64>, Vec<u8>, bool)> = all
        .items
        .iter()
        .map(|a| {
            (
                a.feasible,
                a.values.clone(),
                a.state.to_vec(),
                a.motion_plan.is_some(),
            )
        })
        .collect();
    assert_eq!(
        summary,
        [
            (true, vec![1.0], vec![1], false),
            (true, vec![3.0], vec![0], false),
            (false, vec![1.0], vec![255], false),
        ]
    );

    // With motion plans: each outcome its own, labelled by the plugin.
    let with_plans = attachment
        .evaluate_alternatives(
            &call(&state),
            &Request {
                want_motion_plans: true,
                ..Request::everything(vec![1.0])
            },
        )
        .unwrap();
    let labels: Vec<String> = with_plans
        .items
        .iter()
        .map(|a| a.motion_plan.as_ref().unwrap().instantiation.clone())
        .collect();
    assert_eq!(labels, ["a#fast", "a#slow", "never"]);
    let slow = with_plans.items[1].motion_plan.as_ref().unwrap();
    assert_eq!(slow.waypoints.len(), 2);
    assert_eq!(slow.waypoints[1].pose[0], 3.0);
    assert_eq!(slow.waypoints[1].covariance[4], 0.03);
    assert_eq!(slow.waypoints[1].node, None);

    // The request reaches the plugin: a ceiling of 2 leaves slow out and says so (its
    // weighted cost 3 × the weight 1.5), and the floor then asks for the rest.
    let weights = vec![1.5];
    let cheap = attachment
        .evaluate_alternatives(
            &call(&state),
            &Request {
                ceiling: 2.0,
                ..Request::everything(weights.clone())
            },
        )
        .unwrap();
    assert!(!cheap.complete);
    assert_eq!(cheap.omitted_bound, 4.5);
    assert_eq!(cheap.items.len(), 2);
    assert_eq!(cheap.items[0].values, [1.0]);
    let rest = attachment
        .evaluate_alternatives(
            &call(&state),
            &Request {
                floor: cheap.omitted_bound,
                ..Request::everything(weights)
            },
        )
        .unwrap();
    assert!(rest.complete);
    assert_eq!(rest.items[0].values, [3.0]);

    // evaluate (1.0's entry point) still answers on its own.
    assert_eq!(attachment.evaluate(&call(&state)).unwrap().values, [1.0]);
    drop((state, all, with_plans, cheap, rest));
    assert_eq!(live_allocations(&path), 0, "every answer set was freed");
}

#[test]
fn a_1_0_plugin_answers_with_its_one_outcome() {
    let dir = scratch("c-1.0-single");
    // The same source built against the 1.0 header: no alternatives in its table.
    let path = c_fixture_1_0(&dir, "single", &["ALTERNATIVES"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 0));
    let attachment = plugin.create(&[], "{}").unwrap();
    let state = attachment.initial_state().unwrap();
    let set = attachment
        .evaluate_alternatives(&call(&state), &Request::everything(vec![1.0]))
        .unwrap();
    let answer = attachment.evaluate(&call(&state)).unwrap();
    assert_eq!(set.items.len(), 1);
    assert!(set.complete);
    assert_eq!(
        (
            set.items[0].feasible,
            &set.items[0].values,
            &set.items[0].state
        ),
        (answer.feasible, &answer.values, &answer.state)
    );
    drop((state, set, answer));
    assert_eq!(live_allocations(&path), 0);
}

#[test]
fn broken_answer_sets_are_errors_and_are_still_freed() {
    let dir = scratch("c-broken-sets");
    for (define, expected) in [
        (
            "FAULT_TOO_MANY_ALTERNATIVES",
            "attachment `broken` failed in `evaluate_alternatives`: (goto_region s a): returned \
             a list of alternatives of 1048576 entries, more than the cap of 65536",
        ),
        (
            "FAULT_LYING_N_VALUES",
            "attachment `broken` failed in `evaluate_alternatives`: (goto_region s a): \
             alternative 0: has 2 values for 1 indirect fluents",
        ),
        (
            "FAULT_OMITTED_BELOW_FLOOR",
            "attachment `broken` failed in `evaluate_alternatives`: (goto_region s a): returned \
             an incomplete set with omitted_bound -1, which must be a number no smaller than \
             the request's floor 0",
        ),
        (
            "FAULT_VALUE=NAN",
            "attachment `broken` failed in `evaluate_alternatives`: (goto_region s a): \
             alternative 0: returned external = NaN; values of indirect fluents must be finite \
             and non-negative",
        ),
    ] {
        let stem = define.to_lowercase().replace('=', "_");
        let path = c_fixture(&dir, &stem, &["ALTERNATIVES", define]);
        let attachment = start(&path, &[]);
        let state = attachment.initial_state().unwrap();
        let message = attachment
            .evaluate_alternatives(&call(&state), &Request::everything(vec![1.0]))
            .unwrap_err()
            .to_string();
        assert_eq!(message, expected, "{define}");
        drop(state);
        assert_eq!(live_allocations(&path), 0, "{define}: the set was freed");
    }
}

#[test]
fn a_rust_plugin_gets_the_1_1_entries_from_the_sdk() {
    let path = rust_fixture("fixture_rust_ok");
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    assert!(plugin.info().layout_checked);

    // Without the parameter the SDK's default: the one answer of evaluate.
    let single = start(&path, &[]);
    let state = single.initial_state().unwrap();
    let set = single
        .evaluate_alternatives(&call(&state), &Request::everything(vec![1.0]))
        .unwrap();
    assert_eq!(set.items.len(), 1);
    assert_eq!(set.items[0].values, [2.0]);
    assert_eq!(&set.items[0].state[..], b"a");

    // Three outcomes, each its own values, state and motion plan.
    let three = start(&path, &[("alternatives", "3")]);
    let set = three
        .evaluate_alternatives(
            &call(&state),
            &Request {
                want_motion_plans: true,
                ..Request::everything(vec![1.0])
            },
        )
        .unwrap();
    assert!(set.complete);
    let got: Vec<(f64, String, String, usize)> = set
        .items
        .iter()
        .map(|a| {
            let plan = a.motion_plan.as_ref().unwrap();
            (
                a.values[0],
                String::from_utf8(a.state.to_vec()).unwrap(),
                plan.instantiation.clone(),
                plan.waypoints.len(),
            )
        })
        .collect();
    assert_eq!(
        got,
        [
            (2.0, "a#0".into(), "a#0".into(), 1),
            (3.0, "a#1".into(), "a#1".into(), 2),
            (4.0, "a#2".into(), "a#2".into(), 3),
        ]
    );
    assert_eq!(
        set.items[2].motion_plan.as_ref().unwrap().waypoints[2].node,
        Some(2)
    );

    // The ceiling reaches the SDK's Request: what lies above it is left out and bounded.
    let capped = three
        .evaluate_alternatives(
            &call(&state),
            &Request {
                ceiling: 3.0,
                ..Request::everything(vec![1.0])
            },
        )
        .unwrap();
    assert_eq!(capped.items.len(), 2);
    assert!(!capped.complete);
    assert_eq!(capped.omitted_bound, 4.0);

    // dominance_key (1.1) reaches the plugin's method: the state's first byte.
    assert_eq!(three.dominance_key(b"start").unwrap(), b"s");
    assert_eq!(three.dominance_key(b"").unwrap(), b"");
    // A C plugin without the entry: every state in one class.
    let dir = scratch("c-no-dominance-key");
    let c = start(&c_fixture(&dir, "nokey", &["ALTERNATIVES"]), &[]);
    assert_eq!(c.dominance_key(&[7]).unwrap(), b"");

    // A panic in the new entry point is an error, like in the others.
    let panicking = start(
        &path,
        &[("alternatives", "2"), ("panic_in", "evaluate_alternatives")],
    );
    let message = panicking
        .evaluate_alternatives(&call(&state), &Request::everything(vec![1.0]))
        .unwrap_err()
        .to_string();
    assert_eq!(
        message,
        "attachment `fixture-rust` failed in `evaluate_alternatives`: (goto_region s a): \
         panicked: asked to panic in evaluate_alternatives"
    );
}
