//! The C example against hand-computed costs, several plugins loaded at once and
//! unloaded again, and the listing behind `tmpnav plugins`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{
    c_euclid, c_euclid_1_0, c_euclid_1_1, c_euclid_1_2, c_fixture, compile_c, is_mapped,
    rust_fixture, scratch,
};
use std::path::Path;
use tmpnav_host::{LoadError, Plugin, PluginAttachment};
use tmpnav_task::attachment::{Attachment, Call, Request};

/// Regions whose centroids are easy by hand: a triangle with centroid (1, 1), an L of two
/// rectangles (4×1 at (2, 0.5) and 1×3 at (0.5, 2.5), so (9.5/7, 9.5/7)), and a square
/// centred on (11, 11). Other fields, escapes and exponents exercise the JSON scan.
const SCENARIO: &str = r#"{
  "name": "t\"est \\ scenario",
  "bounds": {"min": [0, 0], "max": [1e2, 5.0E1]},
  "walls": [[[0, 0], [1, 1]]],
  "regions": [
    {"kind": "start", "name": "s", "polygon": [[0, 0], [3, 0], [0, 3]],
     "extra": {"nested": [true, false, null, -1.5e-3]}},
    {"name": "l", "kind": "cubicle",
     "polygon": [[0, 0], [4, 0], [4, 1], [1, 1], [1, 4], [0, 4]]},
    {"name": "far", "kind": "goal", "polygon": [[10, 10], [12, 10], [12, 12], [10, 12]]}
  ],
  "landmarks": []
}"#;

fn motion<'a>(trigger: &'a [&'a str], state: &'a [u8]) -> Call<'a> {
    Call {
        action: "goto_region",
        args: trigger,
        trigger_args: trigger,
        state,
        is_heuristic: false,
    }
}

fn start(
    path: &Path,
    params: &[(&str, &str)],
    scenario: &str,
) -> Result<PluginAttachment, LoadError> {
    let params: Vec<(String, String)> = params
        .iter()
        .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
        .collect();
    Plugin::load_path(path)?.create(&params, scenario)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn c_euclid_costs_are_straight_lines_between_centroids() {
    let dir = scratch("euclid-costs");
    let path = c_euclid(&dir);
    let plugin = Plugin::load_path(&path).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 4));
    check_euclid_answers(&plugin);
}

/// The 1.2 source of c-euclid, compiled against the 1.2 header, loads on this (1.3) host
/// as a 1.2 plugin (no dominance_bounds: never asked for bounds) and answers every call as
/// the current example does, hand-computed.
#[test]
fn c_euclid_built_against_the_1_2_header_runs_unchanged() {
    let dir = scratch("euclid-1.2");
    let old = c_euclid_1_2(&dir);
    let plugin = Plugin::load_path(&old).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 2));
    check_euclid_answers(&plugin);
    answers_as_the_current_build(&plugin, &dir);
    let attachment = plugin.create(&[], SCENARIO).unwrap();
    let state = attachment.initial_state().unwrap();
    assert_eq!(attachment.dominance_bounds(&state).unwrap(), None);
}

/// The 1.0 source of c-euclid, compiled against the 1.0 header, loads on this (1.3) host
/// as a 1.0 plugin and answers every call as the current example does, hand-computed.
#[test]
fn c_euclid_built_against_the_1_0_header_runs_unchanged() {
    let dir = scratch("euclid-1.0");
    let old = c_euclid_1_0(&dir);
    let plugin = Plugin::load_path(&old).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 0));
    check_euclid_answers(&plugin);
    answers_as_the_current_build(&plugin, &dir);
}

/// The 1.1 source of c-euclid, compiled against the 1.1 header, loads on this (1.3) host
/// as a 1.1 plugin and answers every call as the current example does, hand-computed.
#[test]
fn c_euclid_built_against_the_1_1_header_runs_unchanged() {
    let dir = scratch("euclid-1.1");
    let old = c_euclid_1_1(&dir);
    let plugin = Plugin::load_path(&old).unwrap();
    assert_eq!(plugin.info().abi_version, (1, 1));
    check_euclid_answers(&plugin);
    answers_as_the_current_build(&plugin, &dir);
}

/// Call for call, `plugin` (an older build) answers as the current build: evaluate, the
/// alternatives the host makes of it, lower bounds, motion plans, and (neither being
/// stepwise) no steps, along a chain of states.
fn answers_as_the_current_build(plugin: &Plugin, dir: &Path) {
    let new = Plugin::load_path(&c_euclid(dir)).unwrap();
    let (old, new) = (
        plugin.create(&[], SCENARIO).unwrap(),
        new.create(&[], SCENARIO).unwrap(),
    );
    let mut states = (old.initial_state().unwrap(), new.initial_state().unwrap());
    assert_eq!(states.0, states.1);
    let request = Request {
        want_motion_plans: true,
        ..Request::everything(vec![1.0, 0.0])
    };
    for hop in [
        ["s", "far"],
        ["far", "l"],
        ["l", "s"],
        ["s", "l"],
        ["l", "far"],
    ] {
        let (a, b) = (
            old.evaluate(&motion(&hop, &states.0)).unwrap(),
            new.evaluate(&motion(&hop, &states.1)).unwrap(),
        );
        assert_eq!(a, b, "{hop:?}");
        let (alt_a, alt_b) = (
            old.evaluate_alternatives(&motion(&hop, &states.0), &request)
                .unwrap(),
            new.evaluate_alternatives(&motion(&hop, &states.1), &request)
                .unwrap(),
        );
        assert_eq!(alt_a, alt_b, "{hop:?}");
        assert_eq!(alt_a.items.len(), 1);
        assert!(alt_a.complete);
        assert_eq!(alt_a.items[0].values, a.values);
        assert_eq!(alt_a.items[0].state, a.state);
        assert_eq!(
            alt_a.items[0].motion_plan,
            old.motion_plan(&motion(&hop, &states.0)).unwrap()
        );
        assert_eq!(
            old.lower_bound("goto_region", &hop, &hop).unwrap(),
            new.lower_bound("goto_region", &hop, &hop).unwrap()
        );
        assert_eq!(
            old.evaluate_steps(&motion(&hop, &states.0), &request)
                .unwrap(),
            None
        );
        assert_eq!(
            new.evaluate_steps(&motion(&hop, &states.1), &request)
                .unwrap(),
            None
        );
        states = (a.state, b.state);
    }
}

fn check_euclid_answers(plugin: &Plugin) {
    assert_eq!(plugin.info().name, "c-euclid");
    assert!(!plugin.info().layout_checked);
    let euclid = plugin.create(&[], SCENARIO).unwrap();
    assert_eq!(euclid.indirect_fluents(), ["external", "bound"]);
    assert_eq!(euclid.trigger_fluent(), "triggered");
    assert!(euclid.thread_safe());

    let at_s = euclid.initial_state().unwrap();
    let to_far = euclid.evaluate(&motion(&["s", "far"], &at_s)).unwrap();
    assert!(to_far.feasible);
    assert!(
        close(to_far.values[0], 200f64.sqrt()),
        "{:?}",
        to_far.values
    );
    assert_eq!(to_far.values[1], 0.0);
    let l_centre = 9.5 / 7.0;
    let to_l = euclid
        .evaluate(&motion(&["far", "l"], &to_far.state))
        .unwrap();
    assert!(
        close(to_l.values[0], 2f64.sqrt() * (11.0 - l_centre)),
        "{:?}",
        to_l.values
    );

    // The lower bound is exact for the state the planner hands over.
    let bound = euclid
        .lower_bound("goto_region", &["far", "l"], &["far", "l"])
        .unwrap()
        .unwrap();
    assert!(close(bound[0], to_l.values[0]));

    // The motion plan runs from the state's position to the centroid.
    let plan = euclid
        .motion_plan(&motion(&["far", "l"], &to_far.state))
        .unwrap()
        .unwrap();
    assert_eq!(plan.instantiation, "l#centre");
    assert_eq!(plan.waypoints.len(), 2);
    assert_eq!(&plan.waypoints[0].pose[..2], &[11.0, 11.0]);
    assert!(close(plan.waypoints[1].pose[0], l_centre));
    assert_eq!(plan.waypoints[1].node, None);

    // scale=2 doubles every cost; start=far moves the initial state.
    let scaled = plugin
        .create(
            &[("scale".into(), "2".into()), ("start".into(), "far".into())],
            SCENARIO,
        )
        .unwrap();
    let state = scaled.initial_state().unwrap();
    let answer = scaled.evaluate(&motion(&["far", "s"], &state)).unwrap();
    assert!(close(answer.values[0], 2.0 * 200f64.sqrt()));

    // An unknown target region is an error naming it.
    assert_eq!(
        euclid
            .evaluate(&motion(&["s", "c42"], &at_s))
            .unwrap_err()
            .to_string(),
        "attachment `c-euclid` failed in `evaluate`: (goto_region s c42): region `c42` is not in the scenario"
    );
}

#[test]
fn c_euclid_refuses_what_it_cannot_parse() {
    let dir = scratch("euclid-parse");
    let path = c_euclid(&dir);
    let failure = |params: &[(&str, &str)], scenario: &str| {
        let message = start(&path, params, scenario).unwrap_err().to_string();
        let prefix = format!(
            "{}: plugin `c-euclid` failed to start: create() failed: ",
            path.display()
        );
        message
            .strip_prefix(&prefix)
            .unwrap_or_else(|| panic!("{message}"))
            .to_owned()
    };
    assert_eq!(
        failure(
            &[],
            r#"{"regions": [{"name": "s", "polygon": [[0,0],[1,0]]}]}"#
        ),
        "scenario JSON, line 1, column 52: a polygon needs at least three points"
    );
    assert_eq!(
        failure(&[], r#"{"regions": ["#),
        "scenario JSON, line 1, column 14: expected `{`"
    );
    assert_eq!(
        failure(&[], "{\n  \"regions\": [],\n  \"x\": tru\n}"),
        "scenario JSON, line 3, column 8: expected a JSON value"
    );
    assert_eq!(
        failure(&[], r#"{"walls": []}"#),
        "scenario JSON, line 1, column 14: the scenario has no `regions`"
    );
    assert_eq!(
        failure(&[], r#"{"regions": [{"name": "s"}]}"#).as_str(),
        "scenario JSON, line 1, column 27: a region needs a name and a polygon"
    );
    assert_eq!(
        failure(
            &[],
            r#"{"regions": [{"name": "a", "polygon": [[0,0],[1,0],[0,1]]}]}"#
        ),
        "no region of kind \"start\" (give start=NAME)"
    );
    assert_eq!(
        failure(&[("speed", "3")], SCENARIO),
        "unknown parameter `speed` (known: scale, start)"
    );
    assert_eq!(
        failure(&[("scale", "-1")], SCENARIO),
        "parameter scale=-1: expected a positive number"
    );
    assert_eq!(
        failure(&[("start", "nowhere")], SCENARIO),
        "parameter start=nowhere: no such region"
    );
}

#[test]
fn several_plugins_are_loaded_at_once_and_unloaded_again() {
    let dir = scratch("several");
    let euclid_a = c_euclid(&dir);
    let euclid_b = compile_c(
        &common::workspace_root().join("plugins/examples/c-euclid/c_euclid.c"),
        &[],
        &dir.join("libc_euclid_copy.so"),
    );
    let counter = c_fixture(&dir, "counter", &[]);
    let rust = rust_fixture("fixture_rust_ok");
    // A second Rust plugin, with its own copy of std, loaded beside the first.
    let rust_copy = dir.join("libfixture_rust_copy.so");
    std::fs::copy(&rust, &rust_copy).unwrap();

    for round in 0..2 {
        let attachments = [
            start(&euclid_a, &[], SCENARIO).unwrap(),
            start(&euclid_b, &[("scale", "3")], SCENARIO).unwrap(),
            start(&counter, &[], "{}").unwrap(),
            start(&rust, &[], "").unwrap(),
            start(&rust_copy, &[], "").unwrap(),
        ];
        for path in [&euclid_a, &euclid_b, &counter, &rust, &rust_copy] {
            assert!(
                is_mapped(path),
                "round {round}: {} is loaded",
                path.display()
            );
        }
        // Interleaved calls from several threads: each plugin answers with its own code.
        std::thread::scope(|scope| {
            for _ in 0..4 {
                scope.spawn(|| {
                    for _ in 0..50 {
                        for (attachment, expected) in attachments.iter().zip([
                            200f64.sqrt(),
                            3.0 * 200f64.sqrt(),
                            1.0,
                            2.0,
                            2.0,
                        ]) {
                            let state = attachment.initial_state().unwrap();
                            let answer =
                                attachment.evaluate(&motion(&["s", "far"], &state)).unwrap();
                            assert!(close(answer.values[0], expected), "{}", attachment.name());
                        }
                    }
                });
            }
        });
        drop(attachments);
        for path in [&euclid_a, &euclid_b, &counter, &rust, &rust_copy] {
            assert!(
                !is_mapped(path),
                "round {round}: {} was unloaded",
                path.display()
            );
        }
    }
}

#[test]
fn a_plugin_stays_loaded_while_a_context_lives() {
    let dir = scratch("lifetime");
    let path = c_euclid(&dir);
    let plugin = Plugin::load_path(&path).unwrap();
    let attachment = plugin.create(&[], SCENARIO).unwrap();
    drop(plugin);
    assert!(is_mapped(&path));
    assert!(attachment.initial_state().is_ok());
    drop(attachment);
    assert!(!is_mapped(&path));
}

#[test]
fn the_listing_shows_plugins_and_refusals_and_skips_other_libraries() {
    let dir = scratch("listing");
    c_euclid(&dir);
    c_fixture(&dir, "counter", &[]);
    let v2 = c_fixture(&dir, "future", &["FAULT_V2_ENTRY"]);
    let other = dir.join("libother.so");
    let source = dir.join("other.c");
    std::fs::write(&source, "int other_library_symbol(void) { return 1; }\n").unwrap();
    compile_c(&source, &[], &other);

    let listings = tmpnav_host::list_plugins_in(std::slice::from_ref(&dir));
    assert_eq!(listings.len(), 3, "{listings:#?}");
    let euclid = listings[0].as_ref().unwrap();
    assert_eq!(
        (
            euclid.name.as_str(),
            euclid.version.as_str(),
            euclid.abi_version
        ),
        ("c-euclid", "0.1.0", (1, 4))
    );
    assert_eq!(euclid.path, dir.join("libc_euclid.so"));
    assert_eq!(
        euclid.description,
        "straight-line distance between region centres (C example)"
    );
    assert_eq!(listings[1].as_ref().unwrap().name, "broken");
    let refused = listings[2].as_ref().unwrap_err();
    assert!(
        matches!(refused, LoadError::MissingEntrySymbol { other_major: Some(2), path } if *path == v2)
    );

    // Lookup by name finds `lib<name>.so`, with `-` also tried as `_`.
    assert_eq!(
        tmpnav_host::find_plugin_in("c-euclid", std::slice::from_ref(&dir)).unwrap(),
        dir.join("libc_euclid.so")
    );
}
