//! Crashes: a C plugin that faults inside a call ends the process with a message naming
//! the plugin, the signal and the call, and exit code `PLUGIN_CRASH_EXIT_CODE`; a fault
//! of the host itself, outside any plugin call, still ends it the way it always did.
//!
//! Every case runs in a child process (this test binary again, with `CRASH_CHILD` naming
//! the case), since each ends the process it happens in.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{c_fixture, scratch};
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;
use tmpnav_host::{PLUGIN_CRASH_EXIT_CODE, Plugin, PluginAttachment, PluginOptions};
use tmpnav_task::attachment::{Attachment, Call};

const CHILD: &str = "CRASH_CHILD";
const LIBRARY: &str = "CRASH_LIBRARY";
const GOOD: &str = "CRASH_GOOD_LIBRARY";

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

fn start(path: &Path, timeout: Option<Duration>) -> PluginAttachment {
    Plugin::load_path(path)
        .unwrap()
        .create_with(
            &[],
            "{}",
            &PluginOptions {
                call_timeout: timeout,
                threads: None,
            },
        )
        .unwrap()
}

/// Run this test binary's `test` alone with `case`, the fixture `library` and the intact
/// fixture `good` in the environment, and return how it ended.
fn in_child(test: &str, case: &str, library: &Path, good: &Path) -> Output {
    Command::new(std::env::current_exe().unwrap())
        .args([test, "--exact", "--nocapture", "--test-threads", "1"])
        .env(CHILD, case)
        .env(LIBRARY, library)
        .env(GOOD, good)
        .output()
        .unwrap()
}

/// A load from address 0 in host code (no plugin call in progress).
fn host_null_load() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: none; this faults on purpose, in a child process that is meant to die.
    unsafe {
        std::arch::asm!("mov {v}, qword ptr [{p}]", p = in(reg) 0usize, v = out(reg) _);
    }
    #[cfg(target_arch = "aarch64")]
    // SAFETY: as above.
    unsafe {
        std::arch::asm!("ldr {v}, [{p}]", p = in(reg) 0usize, v = out(reg) _);
    }
}

#[allow(unconditional_recursion)]
fn overflow(depth: u64) -> u64 {
    let frame = std::hint::black_box([depth; 512]);
    overflow(depth + 1) + frame[7]
}

/// The child side: what each case does. Returns only when not run as a child.
fn child_case() {
    let Ok(case) = std::env::var(CHILD) else {
        return;
    };
    let library = std::path::PathBuf::from(std::env::var_os(LIBRARY).unwrap());
    let good = std::path::PathBuf::from(std::env::var_os(GOOD).unwrap());
    let good = good.as_path();
    let state = [0u8];
    match case.as_str() {
        "evaluate" => {
            let _ = start(&library, None).evaluate(&call(&state));
        }
        "evaluate_alternatives" => {
            let request = tmpnav_task::attachment::Request::everything(vec![1.0]);
            let _ = start(&library, None).evaluate_alternatives(&call(&state), &request);
        }
        "evaluate_steps" => {
            let request = tmpnav_task::attachment::Request::everything(vec![1.0]);
            let _ = start(&library, None).evaluate_steps(&call(&state), &request);
        }
        "dominance_bounds" => {
            let _ = start(&library, None).dominance_bounds(&state);
        }
        "evaluate_on_worker" => {
            let _ = start(&library, Some(Duration::from_secs(30))).evaluate(&call(&state));
        }
        "host_fault_after_a_call"
        | "host_overflow_after_a_call"
        | "host_kill_after_a_call"
        | "host_kill_without_a_call" => {
            if case != "host_kill_without_a_call" {
                // A good call first, so that the handler is installed.
                let attachment = start(good, None);
                attachment.evaluate(&call(&state)).unwrap();
            }
            match case.as_str() {
                "host_fault_after_a_call" => host_null_load(),
                "host_overflow_after_a_call" => {
                    std::thread::Builder::new()
                        .stack_size(256 * 1024)
                        .spawn(|| overflow(0))
                        .unwrap()
                        .join()
                        .unwrap();
                }
                _ => {
                    // SAFETY: sends SIGSEGV to this process, which is meant to die.
                    unsafe { libc::kill(libc::getpid(), libc::SIGSEGV) };
                    std::thread::sleep(Duration::from_millis(500));
                }
            }
        }
        "load" => {
            let _ = Plugin::load_path(&library);
        }
        "create" => {
            let _ = Plugin::load_path(&library).unwrap().create_with(
                &[],
                "{}",
                &PluginOptions::default(),
            );
        }
        "initial_state" => {
            let _ = start(&library, None).initial_state();
        }
        other => panic!("unknown case {other}"),
    }
    // Reaching here means the crash was not reported: say so with a distinct code.
    std::process::exit(99);
}

fn fixtures(name: &str) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let dir = scratch(name);
    (
        c_fixture(&dir, "good", &[]),
        c_fixture(&dir, "crash", &["FAULT_CRASH"]),
        c_fixture(&dir, "divide", &["FAULT_DIVIDE"]),
    )
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn assert_reported(output: &Output, signal: &str, call: &str) {
    let text = stderr(output);
    assert_eq!(
        output.status.code(),
        Some(PLUGIN_CRASH_EXIT_CODE),
        "{:?}\n{text}",
        output.status
    );
    assert!(
        text.contains(&format!(
            "tmpnav: plugin `broken` crashed ({signal}) during `{call}`; the process cannot \
             continue safely\n"
        )),
        "{text}"
    );
}

#[test]
fn a_null_dereference_in_evaluate_is_reported_with_the_plugin_and_the_call() {
    child_case();
    let (good, crash, _) = fixtures("segv");
    let output = in_child(
        "a_null_dereference_in_evaluate_is_reported_with_the_plugin_and_the_call",
        "evaluate",
        &crash,
        &good,
    );
    assert_reported(&output, "SIGSEGV", "evaluate");
}

#[test]
fn a_crash_on_the_timeout_worker_thread_is_reported_too() {
    child_case();
    let (good, crash, _) = fixtures("worker");
    let output = in_child(
        "a_crash_on_the_timeout_worker_thread_is_reported_too",
        "evaluate_on_worker",
        &crash,
        &good,
    );
    assert_reported(&output, "SIGSEGV", "evaluate");
}

#[test]
fn a_stack_overflow_inside_the_plugin_is_reported_from_the_alternate_stack() {
    // The handler cannot run on the exhausted stack: this is what SA_ONSTACK is for.
    child_case();
    let dir = scratch("recurse");
    let good = c_fixture(&dir, "good", &[]);
    let recurse = c_fixture(&dir, "recurse", &["FAULT_RECURSE"]);
    for case in ["evaluate", "evaluate_on_worker"] {
        let output = in_child(
            "a_stack_overflow_inside_the_plugin_is_reported_from_the_alternate_stack",
            case,
            &recurse,
            &good,
        );
        assert_reported(&output, "SIGSEGV", "evaluate");
    }
}

#[test]
#[cfg(target_arch = "x86_64")]
fn a_division_by_zero_is_reported_as_sigfpe() {
    child_case();
    let (good, _, divide) = fixtures("fpe");
    let output = in_child(
        "a_division_by_zero_is_reported_as_sigfpe",
        "evaluate",
        &divide,
        &good,
    );
    assert_reported(&output, "SIGFPE", "evaluate");
}

#[test]
#[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
fn a_host_fault_outside_plugin_calls_keeps_the_default_behaviour() {
    child_case();
    let (good, _, _) = fixtures("host");
    let output = in_child(
        "a_host_fault_outside_plugin_calls_keeps_the_default_behaviour",
        "host_fault_after_a_call",
        &good,
        &good,
    );
    assert_eq!(output.status.signal(), Some(11), "{:?}", output.status);
    assert!(!stderr(&output).contains("crashed"), "{}", stderr(&output));
}

#[test]
fn a_segv_sent_by_another_process_is_not_taken_for_a_plugin_crash() {
    // The oracle is the same process without the handler: a signal sent with kill(2)
    // must end (or not end) the process exactly as it would had no plugin been called.
    child_case();
    let (good, _, _) = fixtures("kill");
    let test = "a_segv_sent_by_another_process_is_not_taken_for_a_plugin_crash";
    let without = in_child(test, "host_kill_without_a_call", &good, &good);
    let with = in_child(test, "host_kill_after_a_call", &good, &good);
    assert_eq!(with.status, without.status, "{}", stderr(&with));
    assert!(!stderr(&with).contains("crashed"), "{}", stderr(&with));
}

#[test]
fn a_host_stack_overflow_is_still_reported_by_rust() {
    child_case();
    let (good, _, _) = fixtures("overflow");
    let output = in_child(
        "a_host_stack_overflow_is_still_reported_by_rust",
        "host_overflow_after_a_call",
        &good,
        &good,
    );
    let text = stderr(&output);
    assert!(text.contains("has overflowed its stack"), "{text}");
    assert_eq!(
        output.status.signal(),
        Some(6),
        "{:?}\n{text}",
        output.status
    );
    assert!(!text.contains("crashed"), "{text}");
}

/// A plugin lying about its memory: every read the host makes of it is guarded, so a read
/// past the plugin's memory is reported like a crash in a call (exit 1, the plugin and
/// the call named), not a bare SIGSEGV (exit 139, no message). Faults inside the calls
/// themselves (an abort in `evaluate`, a null load in `evaluate_steps`) are reported the
/// same way.
#[test]
fn reads_of_lying_plugin_memory_are_reported_not_bare_faults() {
    child_case();
    let dir = scratch("lying");
    let good = c_fixture(&dir, "good", &[]);
    for (define, case, call) in [
        ("FAULT_LYING_FLUENTS", "create", "fluents"),
        ("FAULT_UNTERMINATED", "create", "fluents"),
        (
            "FAULT_LYING_STATE",
            "initial_state",
            "reading a returned buffer",
        ),
        ("FAULT_ABORT", "evaluate", "evaluate"),
        (
            "FAULT_LYING_ALTERNATIVES",
            "evaluate_alternatives",
            "reading an answer set",
        ),
        ("FAULT_LYING_STEPS", "evaluate_steps", "reading a step set"),
        ("FAULT_CRASH_STEPS", "evaluate_steps", "evaluate_steps"),
        ("FAULT_BOUNDS_CRASH", "dominance_bounds", "dominance_bounds"),
    ] {
        let library = c_fixture(
            &dir,
            &define.to_lowercase(),
            &["ALTERNATIVES", "STEPS", "BOUNDS", define],
        );
        let output = in_child(
            "reads_of_lying_plugin_memory_are_reported_not_bare_faults",
            case,
            &library,
            &good,
        );
        let signal = if define == "FAULT_ABORT" {
            "SIGABRT"
        } else {
            "SIGSEGV"
        };
        assert_reported(&output, signal, call);
    }
}

/// A table shorter than its size word says is reported while it is read; a table at a
/// misaligned address is read unaligned and the plugin works.
#[test]
fn short_and_misaligned_tables() {
    child_case();
    let dir = scratch("tables");
    let good = c_fixture(&dir, "good", &[]);
    let short = c_fixture(&dir, "short", &["FAULT_SHORT_TABLE"]);
    let output = in_child("short_and_misaligned_tables", "load", &short, &good);
    let text = stderr(&output);
    assert_eq!(output.status.code(), Some(PLUGIN_CRASH_EXIT_CODE), "{text}");
    assert!(
        text.contains("crashed (SIGSEGV) during `tmpnav_plugin_v1`"),
        "{text}"
    );
    let misaligned = c_fixture(&dir, "misaligned", &["FAULT_MISALIGNED_TABLE"]);
    let attachment = start(&misaligned, None);
    let state = [0u8];
    attachment.evaluate(&call(&state)).unwrap();
}
