//! Faults at call time: each becomes an `AttachmentError` naming the plugin and the call,
//! and every buffer the plugin handed out is still freed.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_fixture, rust_fixture, scratch};
use std::path::Path;
use tmpnav_host::{Plugin, PluginAttachment};
use tmpnav_task::attachment::{Attachment, AttachmentState, Call};

const TRIGGER: [&str; 2] = ["s", "a"];
const ARGS: [&str; 3] = ["r", "s", "a"];

fn call(state: &[u8]) -> Call<'_> {
    Call {
        action: "goto_region",
        args: &ARGS,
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

/// The C fixture's count of buffers handed out and not yet freed.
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

fn evaluate_error(path: &Path) -> String {
    let attachment = start(path, &[]);
    let state: AttachmentState = attachment.initial_state().unwrap();
    let message = attachment.evaluate(&call(&state)).unwrap_err().to_string();
    drop(state);
    assert_eq!(live_allocations(path), 0, "the host freed every buffer");
    message
}

#[test]
fn an_intact_c_plugin_works_and_every_buffer_is_freed() {
    let dir = scratch("intact");
    let path = c_fixture(&dir, "intact", &[]);
    let attachment = start(&path, &[]);
    assert_eq!(attachment.indirect_fluents(), ["external"]);
    assert_eq!(attachment.trigger_fluent(), "triggered");
    assert!(!attachment.thread_safe());
    let mut state = attachment.initial_state().unwrap();
    for motion in 1..=3u8 {
        let answer = attachment.evaluate(&call(&state)).unwrap();
        assert!(answer.feasible);
        assert_eq!(answer.values, vec![1.0]);
        assert_eq!(&answer.state[..], &[motion]);
        state = answer.state;
    }
    // Optional entry points the fixture leaves null fall back to the trait's defaults.
    assert_eq!(
        attachment
            .lower_bound("goto_region", &ARGS, &TRIGGER)
            .unwrap(),
        None
    );
    assert_eq!(attachment.dominates(&[1], &[1]).unwrap(), None);
    assert_eq!(attachment.state_key(&[7, 8]).unwrap(), vec![7, 8]);
    assert_eq!(attachment.motion_plan(&call(&state)).unwrap(), None);
    assert_eq!(live_allocations(&path), 0);
}

#[test]
fn an_error_return_carries_the_plugins_message() {
    let dir = scratch("error-return");
    let path = c_fixture(&dir, "errorreturn", &["FAULT_ERROR_RETURN"]);
    assert_eq!(
        evaluate_error(&path),
        "attachment `broken` failed in `evaluate`: (goto_region r s a): the roadmap has no node \
         near (3, 4)"
    );
}

#[test]
fn nan_infinite_and_negative_costs_are_errors() {
    let dir = scratch("values");
    for (stem, value, shown) in [
        ("nan", "(0.0/0.0)", "NaN"),
        ("inf", "(1.0/0.0)", "inf"),
        ("negative", "(-2.5)", "-2.5"),
    ] {
        let path = c_fixture(&dir, stem, &[&format!("FAULT_VALUE={value}")]);
        assert_eq!(
            evaluate_error(&path),
            format!(
                "attachment `broken` failed in `evaluate`: (goto_region r s a): returned \
                 external = {shown}; values of indirect fluents must be finite and non-negative"
            )
        );
    }
}

#[test]
fn a_null_state_with_a_length_is_an_error() {
    let dir = scratch("null-state");
    let path = c_fixture(&dir, "nullstate", &["FAULT_NULL_STATE"]);
    assert_eq!(
        evaluate_error(&path),
        "attachment `broken` failed in `evaluate`: (goto_region r s a): returned a null state \
         pointer with a length of 16 bytes"
    );
}

#[test]
fn an_oversized_state_is_refused_and_still_freed() {
    let dir = scratch("oversized");
    let path = c_fixture(&dir, "oversized", &["FAULT_OVERSIZED"]);
    assert_eq!(
        evaluate_error(&path),
        format!(
            "attachment `broken` failed in `evaluate`: (goto_region r s a): returned a state of \
             {} bytes, more than the cap of {} bytes",
            2 << 20,
            tmpnav_host::limits::MAX_STATE_BYTES
        )
    );
}

#[test]
fn panics_in_a_rust_plugin_become_errors_and_the_plugin_stays_usable() {
    let path = rust_fixture("fixture_rust_ok");
    let evaluating = start(&path, &[("panic_in", "evaluate")]);
    let state = evaluating.initial_state().unwrap();
    assert_eq!(
        evaluating.evaluate(&call(&state)).unwrap_err().to_string(),
        "attachment `fixture-rust` failed in `evaluate`: (goto_region r s a): panicked: asked to \
         panic in evaluate"
    );
    // The context is intact: the other entry points still answer.
    assert_eq!(evaluating.dominates(b"a", b"a").unwrap(), Some(true));
    // And it panics again, the same way, when asked again.
    assert!(evaluating.evaluate(&call(&state)).is_err());

    let initial = start(&path, &[("panic_in", "initial_state")]);
    assert_eq!(
        initial.initial_state().unwrap_err().to_string(),
        "attachment `fixture-rust` failed in `initial_state`: panicked: asked to panic in \
         initial_state"
    );
    let dominating = start(&path, &[("panic_in", "dominates")]);
    assert_eq!(
        dominating.dominates(b"a", b"b").unwrap_err().to_string(),
        "attachment `fixture-rust` failed in `dominates`: panicked: asked to panic in dominates"
    );

    // A context that does not panic answers normally.
    let fine = start(&path, &[]);
    let answer = fine.evaluate(&call(b"start")).unwrap();
    assert_eq!(answer.values, vec![2.0]);
    assert_eq!(&answer.state[..], b"a");
    assert!(fine.thread_safe());

    // A plugin that panicked can still be unloaded.
    drop((evaluating, initial, dominating, fine));
    assert!(
        !common::is_mapped(&path),
        "{} is still loaded",
        path.display()
    );
}
