//! ABI 1.3 dominance bounds through the host: a C plugin (`broken.c -DBOUNDS`) and the
//! Rust SDK fixture (`bounds=N`) answer them; bad answers (NaN, more than the capacity,
//! `lo` and `hi` of different lengths, an error, a panic, a call past the time limit) are
//! refused naming `dominance_bounds`; a C plugin built against the 1.2 header and a Rust
//! plugin exporting a 1.2 table load as 1.2 and are never asked. (A crash inside `dominance_bounds` is `crash.rs`'s.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_fixture, c_fixture_1_2, rust_fixture, scratch};
use std::path::Path;
use std::time::Duration;
use tmpnav_host::{Plugin, PluginAttachment, PluginOptions};
use tmpnav_task::attachment::{Attachment, DominanceBounds};

fn start(path: &Path, params: &[(&str, &str)], timeout: Option<Duration>) -> PluginAttachment {
    let params: Vec<(String, String)> = params
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    Plugin::load_path(path)
        .unwrap()
        .create_with(
            &params,
            "{}",
            &PluginOptions {
                call_timeout: timeout,
                threads: None,
            },
        )
        .unwrap()
}

/// `fixture_bounds_calls()` of the C fixture: how often it was asked for bounds.
fn bounds_calls(path: &Path) -> usize {
    // SAFETY: the fixture is our own test library; the symbol is `size_t (void)`.
    unsafe {
        let library = libloading::Library::new(path).unwrap();
        let calls: libloading::Symbol<unsafe extern "C" fn() -> usize> =
            library.get(b"fixture_bounds_calls").unwrap();
        calls()
    }
}

#[test]
fn a_c_plugin_answers_bounds_that_agree_with_its_dominates() {
    let dir = scratch("c-bounds");
    let path = c_fixture(&dir, "bounds", &["BOUNDS"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    let attachment = plugin.create(&[], "{}").unwrap();
    let before = bounds_calls(&path);
    for (a, b) in [(2u8, 5u8), (5, 2), (3, 3)] {
        let (ba, bb) = (
            attachment.dominance_bounds(&[a]).unwrap().unwrap(),
            attachment.dominance_bounds(&[b]).unwrap().unwrap(),
        );
        assert_eq!(
            ba,
            DominanceBounds {
                lo: vec![f64::from(a)],
                hi: vec![f64::from(a)]
            }
        );
        // The promise: dominates(a, b) is yes only where lo_a <= hi_b, no elsewhere.
        assert_eq!(
            attachment.dominates(&[a], &[b]).unwrap(),
            Some(ba.may_dominate(&bb))
        );
    }
    assert_eq!(bounds_calls(&path) - before, 6);
}

#[test]
fn a_plugin_built_against_the_1_2_header_is_never_asked_for_bounds() {
    let dir = scratch("c-bounds-1.2");
    // The same source with BOUNDS: against the 1.2 header it has no dominance_bounds.
    let path = c_fixture_1_2(&dir, "bounds12", &["BOUNDS", "STEPS"]);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 2));
    let attachment = plugin.create(&[], "{}").unwrap();
    assert_eq!(attachment.dominance_bounds(&[3]).unwrap(), None);
    // Its 1.2 entries still answer.
    let request = tmpnav_task::attachment::Request::everything(vec![1.0]);
    let call = tmpnav_task::attachment::Call {
        action: "goto_region",
        args: &["r", "s", "a"],
        trigger_args: &["s", "a"],
        state: &[0],
        is_heuristic: false,
    };
    assert!(
        attachment
            .evaluate_steps(&call, &request)
            .unwrap()
            .is_some()
    );
}

#[test]
fn bad_bounds_from_a_c_plugin_are_refused_naming_dominance_bounds() {
    let dir = scratch("c-bounds-bad");
    for (fault, expected) in [
        (
            "FAULT_BOUNDS_NAN",
            "attachment `broken` failed in `dominance_bounds`: returned hi[0] = NaN (of 1 \
             numbers); bounds must not be NaN",
        ),
        (
            "FAULT_BOUNDS_OVER_CAPACITY",
            "attachment `broken` failed in `dominance_bounds`: returned count = 17, more than \
             the capacity 16 it was given",
        ),
        (
            "FAULT_BOUNDS_ERROR",
            "attachment `broken` failed in `dominance_bounds`: no bounds today",
        ),
    ] {
        let path = c_fixture(&dir, &fault.to_lowercase(), &["BOUNDS", fault]);
        let attachment = start(&path, &[], None);
        let error = attachment.dominance_bounds(&[1]).unwrap_err();
        assert_eq!(error.to_string(), expected, "{fault}");
    }
}

#[test]
fn a_c_plugin_past_the_time_limit_in_dominance_bounds_is_abandoned() {
    let dir = scratch("c-bounds-slow");
    let path = c_fixture(&dir, "slowbounds", &["BOUNDS", "FAULT_BOUNDS_SLEEP"]);
    let attachment = start(&path, &[], Some(Duration::from_millis(200)));
    let error = attachment.dominance_bounds(&[1]).unwrap_err();
    assert_eq!(error.call, "dominance_bounds");
    assert!(
        error
            .message
            .contains("did not return within the time limit"),
        "{error}"
    );
    // Not called again.
    let again = attachment.dominance_bounds(&[1]).unwrap_err();
    assert_eq!(again.call, "dominance_bounds");
}

#[test]
fn a_rust_plugin_answers_bounds_through_the_sdk() {
    let path = rust_fixture("fixture_rust_ok");
    let none = start(&path, &[], None);
    assert_eq!(none.dominance_bounds(b"abc").unwrap(), None);
    let two = start(&path, &[("bounds", "2")], None);
    assert_eq!(
        two.dominance_bounds(b"abc").unwrap(),
        Some(DominanceBounds {
            lo: vec![3.0; 2],
            hi: vec![3.0; 2]
        })
    );
    // Sixteen numbers fit the host's capacity; seventeen are an error, not truncated.
    let full = start(&path, &[("bounds", "16")], None);
    assert_eq!(full.dominance_bounds(b"a").unwrap().unwrap().lo.len(), 16);
    let over = start(&path, &[("bounds", "17")], None);
    assert_eq!(
        over.dominance_bounds(b"a").unwrap_err().to_string(),
        "attachment `fixture-rust` failed in `dominance_bounds`: dominance_bounds returned 17 \
         numbers, more than the host's capacity 16"
    );
    let uneven = start(&path, &[("bounds", "uneven")], None);
    assert_eq!(
        uneven.dominance_bounds(b"a").unwrap_err().to_string(),
        "attachment `fixture-rust` failed in `dominance_bounds`: dominance_bounds returned 3 \
         lower and 2 upper numbers (they must be as many)"
    );
    let panics = start(
        &path,
        &[("bounds", "2"), ("panic_in", "dominance_bounds")],
        None,
    );
    let error = panics.dominance_bounds(b"a").unwrap_err();
    assert_eq!(error.call, "dominance_bounds");
    assert!(
        error
            .message
            .contains("panicked: asked to panic in dominance_bounds"),
        "{error}"
    );
}

/// A Rust plugin exporting a 1.2 table and abi_stable's layout of the frozen 1.2 table
/// loads as 1.2, layout-checked (against the 1.2 layout: checked against 1.3's it would be
/// refused), answers its 1.2 entries as the 1.3 build and is never asked for bounds,
/// though its code has them.
#[test]
fn a_rust_plugin_built_for_1_2_is_layout_checked_as_1_2_and_never_asked_for_bounds() {
    let old = Plugin::load_path(&rust_fixture("fixture_rust_1_2")).unwrap();
    assert_eq!(old.info().abi_version, (1, 2));
    assert!(old.info().layout_checked);
    let params = [("steps", "3"), ("bounds", "2")];
    let old = start(&old.info().path, &params, None);
    let new = start(&rust_fixture("fixture_rust_ok"), &params, None);
    let state = old.initial_state().unwrap();
    assert_eq!(old.dominance_bounds(&state).unwrap(), None);
    assert!(new.dominance_bounds(&state).unwrap().is_some());
    let request = tmpnav_task::attachment::Request::everything(vec![1.0]);
    let call = tmpnav_task::attachment::Call {
        action: "goto_region",
        args: &["r", "s", "a"],
        trigger_args: &["s", "a"],
        state: &state,
        is_heuristic: false,
    };
    let steps = old.evaluate_steps(&call, &request).unwrap();
    assert!(steps.is_some());
    assert_eq!(steps, new.evaluate_steps(&call, &request).unwrap());
}
