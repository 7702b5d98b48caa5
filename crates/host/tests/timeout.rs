//! The per-call time limit: a call past it fails naming the plugin and the call, the
//! plugin is not called again, and the abandoned context and library are leaked (never
//! destroyed or unloaded under the running call); calls within it behave as without one.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{is_mapped, rust_fixture, scratch};
use std::path::{Path, PathBuf};
use std::time::Duration;
use tmpnav_host::{Plugin, PluginAttachment, PluginOptions};
use tmpnav_task::attachment::{Attachment, Call};

/// A private copy of the fixture, so that whether it is mapped says what this test did.
fn private_copy(name: &str) -> PathBuf {
    let dir = scratch(name);
    let path = dir.join("libfixture_timeout.so");
    std::fs::copy(rust_fixture("fixture_rust_ok"), &path).unwrap();
    path
}

fn start(path: &Path, params: &[(&str, &str)], limit: f64) -> PluginAttachment {
    let params: Vec<(String, String)> = params
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    let options = PluginOptions {
        call_timeout: Some(Duration::from_secs_f64(limit)),
        threads: None,
    };
    Plugin::load_path(path)
        .unwrap()
        .create_with(&params, "{}", &options)
        .unwrap()
}

fn call(state: &[u8]) -> Call<'_> {
    Call {
        action: "goto_region",
        args: &["r", "s", "a"],
        trigger_args: &["s", "a"],
        state,
        is_heuristic: false,
    }
}

#[test]
fn calls_within_the_limit_answer_and_the_library_unloads() {
    let path = private_copy("within");
    let attachment = start(&path, &[("sleep_in", "evaluate"), ("sleep_ms", "5")], 30.0);
    assert_eq!(attachment.call_timeout(), Some(Duration::from_secs(30)));
    let state = attachment.initial_state().unwrap();
    for _ in 0..3 {
        let answer = attachment.evaluate(&call(&state)).unwrap();
        assert_eq!(answer.values, vec![2.0]);
        assert_eq!(&answer.state[..], b"a");
    }
    assert_eq!(attachment.dominates(b"x", b"x").unwrap(), Some(true));
    assert!(is_mapped(&path));
    drop(state);
    drop(attachment);
    assert!(!is_mapped(&path), "unloaded after the last attachment");
}

#[test]
fn a_call_past_the_limit_is_abandoned_and_the_plugin_is_not_called_again() {
    let path = private_copy("past");
    let attachment = start(
        &path,
        &[("sleep_in", "evaluate"), ("sleep_ms", "20000")],
        0.2,
    );
    let state = attachment.initial_state().unwrap();
    let error = attachment.evaluate(&call(&state)).unwrap_err();
    assert_eq!(error.attachment, "fixture-rust");
    assert_eq!(error.call, "evaluate");
    assert!(
        error
            .message
            .starts_with("(goto_region r s a): did not return within the time limit of 0.2 s"),
        "{error}"
    );
    // Every later call is refused without entering the plugin.
    let again = attachment.initial_state().unwrap_err();
    assert_eq!(again.call, "initial_state");
    assert!(
        again
            .message
            .contains("an earlier call exceeded the time limit")
    );
    assert!(attachment.evaluate(&call(&state)).is_err());
    // Dropping does not destroy the context or unload the library under the sleeping call.
    drop(attachment);
    assert!(
        is_mapped(&path),
        "the abandoned call still needs the library"
    );
}

#[test]
fn a_create_past_the_limit_fails_with_the_call_named() {
    let path = private_copy("create");
    let params = vec![
        ("sleep_in".to_owned(), "create".to_owned()),
        ("sleep_ms".to_owned(), "20000".to_owned()),
    ];
    let options = PluginOptions {
        call_timeout: Some(Duration::from_millis(200)),
        threads: None,
    };
    let error = Plugin::load_path(&path)
        .unwrap()
        .create_with(&params, "{}", &options)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("plugin `fixture-rust` failed to start: create() failed: did not return within the time limit of 0.2 s"),
        "{error}"
    );
    assert!(
        is_mapped(&path),
        "the abandoned create still needs the library"
    );
}
