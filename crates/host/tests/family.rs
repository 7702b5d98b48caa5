//! ABI 1.4 step families through the host: the Rust SDK fixture answers several calls of
//! one action from one state in one `evaluate_step_family`, which the host reads as what
//! `evaluate_steps` answers per call (the walks once, a bound per call, each call's
//! finished steps); bad families are refused naming `evaluate_step_family` and the call;
//! a panic and a call past the time limit are contained; and plugins built for ABI 1.3
//! (a Rust table of minor 3, c-euclid's 1.3 source against the 1.3 header) load as 1.3
//! and are never asked for a family.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_euclid_1_3, rust_fixture, scratch};
use std::path::Path;
use std::time::Duration;
use tmpnav_host::{Plugin, PluginAttachment, PluginOptions};
use tmpnav_task::attachment::{Attachment, Call, FamilySteps, Request, Step, StepFamily};

/// The trigger arguments of the family's calls: one target, three starts (the fixture's
/// in-progress states depend on the target alone, so they share their walks).
const TRIGGERS: [[&str; 2]; 3] = [["s", "a"], ["b", "a"], ["c", "a"]];
/// The calls' arguments (robot, from, to): other strings than the triggers', so that a
/// family whose pointers were mixed up would answer for another target.
const ARGS: [[&str; 3]; 3] = [["r", "s", "a"], ["r", "b", "a"], ["r", "c", "a"]];

fn calls(state: &[u8]) -> Vec<Call<'_>> {
    TRIGGERS
        .iter()
        .zip(&ARGS)
        .map(|(t, a)| Call {
            action: "goto_region",
            args: a,
            trigger_args: t,
            state,
            is_heuristic: false,
        })
        .collect()
}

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

/// The family `evaluate_steps` answers call by call (the oracle: the 1.2 entry).
fn family_of(per_call: &[Vec<Step>]) -> StepFamily {
    let mut family = StepFamily::default();
    for (c, steps) in per_call.iter().enumerate() {
        let walks: Vec<Step> = steps.iter().filter(|s| !s.finished).cloned().collect();
        family
            .bounds
            .extend(walks.iter().map(|w| w.remaining_bound));
        if c == 0 {
            family.walks = walks;
        }
        let finished: Vec<Step> = steps.iter().filter(|s| s.finished).cloned().collect();
        family.finished_counts.push(finished.len());
        family.finished.extend(finished);
    }
    family
}

fn shared(answer: FamilySteps) -> StepFamily {
    match answer {
        FamilySteps::Shared(family) => family,
        FamilySteps::PerCall(_) => panic!("answered per call, not as a family"),
    }
}

#[test]
fn a_rust_plugin_answers_a_step_family_as_its_steps_per_call() {
    let path = rust_fixture("fixture_rust_ok");
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    let three = start(&path, &[("steps", "3")], None);
    let mut state = three.initial_state().unwrap();
    for k in 0..3 {
        let calls = calls(&state);
        for want_motion_plans in [false, true] {
            let request = Request {
                want_motion_plans,
                ..Request::everything(vec![1.0])
            };
            let requests = vec![request.clone(); calls.len()];
            let per_call: Vec<Vec<Step>> = calls
                .iter()
                .map(|c| three.evaluate_steps(c, &request).unwrap().unwrap())
                .collect();
            let family = shared(three.evaluate_step_family(&calls, &requests).unwrap());
            let mut expected = family_of(&per_call);
            // The walks' own bound is not sent in a family (the host reads `bounds`).
            for walk in &mut expected.walks {
                walk.remaining_bound = 0.0;
            }
            assert_eq!(
                family, expected,
                "step {k}, motion plans {want_motion_plans}"
            );
            assert_eq!(family.walks.len() + family.finished_counts[0], 2);
            for (c, steps) in per_call.iter().enumerate() {
                let finished: Vec<Step> = steps.iter().filter(|s| s.finished).cloned().collect();
                assert_eq!(family.finished_of(c), finished.as_slice(), "call {c}");
            }
        }
        let request = Request::everything(vec![1.0]);
        let steps = three.evaluate_steps(&calls[0], &request).unwrap().unwrap();
        match steps.iter().find(|s| !s.finished) {
            Some(walk) => state = walk.state.clone(),
            None => assert_eq!(k, 2, "the walk finishes at its third step"),
        }
    }
    // Not stepwise: not a family either; the host asks each call, which declines too.
    let plain = start(&path, &[], None);
    let state = plain.initial_state().unwrap();
    let requests = vec![Request::everything(vec![1.0]); TRIGGERS.len()];
    assert_eq!(
        plain
            .evaluate_step_family(&calls(&state), &requests)
            .unwrap(),
        FamilySteps::PerCall(vec![None, None, None])
    );
}

#[test]
fn a_family_larger_than_the_host_reads_at_once_is_asked_call_by_call() {
    let path = rust_fixture("fixture_rust_ok");
    let three = start(&path, &[("steps", "3")], None);
    let state = three.initial_state().unwrap();
    let one = calls(&state).swap_remove(0);
    let many = vec![one; tmpnav_host::limits::MAX_FAMILY + 1];
    let request = Request::everything(vec![1.0]);
    let requests = vec![request.clone(); many.len()];
    let expected = three.evaluate_steps(&one, &request).unwrap();
    match three.evaluate_step_family(&many, &requests).unwrap() {
        FamilySteps::PerCall(answers) => {
            assert_eq!(answers.len(), many.len());
            assert!(answers.iter().all(|a| *a == expected));
        }
        FamilySteps::Shared(_) => panic!("a family over the limit was asked at once"),
    }
    // A family of exactly the limit is still asked at once.
    let within = &many[..tmpnav_host::limits::MAX_FAMILY];
    assert!(matches!(
        three
            .evaluate_step_family(within, &requests[..within.len()])
            .unwrap(),
        FamilySteps::Shared(_)
    ));
}

#[test]
fn bad_families_are_refused_naming_evaluate_step_family() {
    let path = rust_fixture("fixture_rust_ok");
    let cases = [
        (
            "counts",
            "(goto_region r s a): returned n_counts = 2 finished counts for 3 calls (one per call)",
        ),
        (
            "bounds",
            "(goto_region r s a): returned n_bounds = 2 for 3 calls and n_walks = 1 (one per call \
             and step in progress)",
        ),
        (
            "nan_bound",
            "(goto_region r c a): step in progress 0: returned remaining bound NaN (bounds[2]), \
             which must be non-negative (or infinite where the action cannot end)",
        ),
        (
            "finished_walk",
            "(goto_region r s a): evaluate_step_family returned step in progress 0 marked finished",
        ),
        (
            "inf_value",
            "(goto_region r s a): step in progress 0: returned external = inf; values of \
             indirect fluents must be finite and non-negative",
        ),
    ];
    for (fault, message) in cases {
        let attachment = start(&path, &[("steps", "3"), ("bad_family", fault)], None);
        let state = attachment.initial_state().unwrap();
        let requests = vec![Request::everything(vec![1.0]); TRIGGERS.len()];
        let error = attachment
            .evaluate_step_family(&calls(&state), &requests)
            .expect_err(fault);
        assert_eq!(
            error.to_string(),
            format!("attachment `fixture-rust` failed in `evaluate_step_family`: {message}"),
            "bad_family={fault}"
        );
        // The plugin stays usable after a refused answer (it was released).
        assert!(
            attachment
                .evaluate_steps(&calls(&state)[0], &requests[0])
                .unwrap()
                .is_some()
        );
    }
}

#[test]
fn a_panic_or_a_late_family_call_is_contained() {
    let path = rust_fixture("fixture_rust_ok");
    let requests = vec![Request::everything(vec![1.0]); TRIGGERS.len()];
    let panicking = start(
        &path,
        &[("steps", "3"), ("panic_in", "evaluate_step_family")],
        None,
    );
    let state = panicking.initial_state().unwrap();
    let error = panicking
        .evaluate_step_family(&calls(&state), &requests)
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with(
            "attachment `fixture-rust` failed in `evaluate_step_family`: (goto_region r s a): "
        ) && error.contains("asked to panic in evaluate_step_family"),
        "{error}"
    );
    let sleeping = start(
        &path,
        &[
            ("steps", "3"),
            ("sleep_in", "evaluate_step_family"),
            ("sleep_ms", "1000"),
        ],
        Some(Duration::from_millis(100)),
    );
    let state = sleeping.initial_state().unwrap();
    let error = sleeping
        .evaluate_step_family(&calls(&state), &requests)
        .unwrap_err()
        .to_string();
    assert!(
        error.starts_with(
            "attachment `fixture-rust` failed in `evaluate_step_family`: (goto_region r s a): \
             did not return within the time limit of 0.1 s"
        ),
        "{error}"
    );
    // Abandoned: not called again.
    let again = sleeping
        .evaluate_steps(&calls(&state)[0], &requests[0])
        .unwrap_err()
        .to_string();
    assert!(again.contains("not called"), "{again}");
}

#[test]
fn a_rust_plugin_built_for_1_3_is_never_asked_for_a_family() {
    let path = rust_fixture("fixture_rust_1_3");
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 3));
    assert!(plugin.info().layout_checked);
    // Its code would panic in evaluate_step_family: a 1.3 table has no such entry.
    let old = start(
        &path,
        &[("steps", "3"), ("panic_in", "evaluate_step_family")],
        None,
    );
    let new = start(&rust_fixture("fixture_rust_ok"), &[("steps", "3")], None);
    let state = old.initial_state().unwrap();
    let requests = vec![Request::everything(vec![1.0]); TRIGGERS.len()];
    let FamilySteps::PerCall(answers) =
        old.evaluate_step_family(&calls(&state), &requests).unwrap()
    else {
        panic!("a 1.3 plugin answered a family");
    };
    let per_call: Vec<Vec<Step>> = answers.into_iter().map(Option::unwrap).collect();
    let mut expected = family_of(&per_call);
    for walk in &mut expected.walks {
        walk.remaining_bound = 0.0;
    }
    // What it answers per call is what the 1.4 build answers as a family.
    assert_eq!(
        shared(new.evaluate_step_family(&calls(&state), &requests).unwrap()),
        expected
    );
    // Asked call by call, a request short is refused as it is of a 1.4 plugin, not
    // answered for the calls it pairs with.
    for plugin in [&old, &new] {
        let Err(e) = plugin.evaluate_step_family(&calls(&state), &requests[..2]) else {
            panic!("3 calls with 2 requests were answered");
        };
        assert!(e.to_string().contains("3 calls and 2 requests"), "{e}");
    }
}

#[test]
fn c_euclid_built_against_the_1_3_header_loads_as_1_3_without_families() {
    let dir = scratch("euclid-1.3");
    let old = c_euclid_1_3(&dir);
    let plugin = Plugin::load_path(&old).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 3));
    let attachment = plugin
        .create(&[], common::office_scenario().as_str())
        .unwrap();
    let state = attachment.initial_state().unwrap();
    let requests = vec![Request::everything(vec![1.0]); TRIGGERS.len()];
    assert_eq!(
        attachment
            .evaluate_step_family(&calls(&state), &requests)
            .unwrap(),
        FamilySteps::PerCall(vec![None, None, None])
    );
    std::fs::remove_dir_all(dir).ok();
}
