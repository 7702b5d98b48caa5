//! A motion-cost plugin that misbehaves on demand, so that the host's containment can be
//! tested end to end through `tmpnav solve --plugin faults --param ...`.
//!
//! Without parameters it is a valid plugin: every motion costs 1 (`external = bound = 1`),
//! the attachment state is a counter of motions. Parameters choose one fault:
//!
//! | parameter | effect |
//! |---|---|
//! | `panic=create\|initial_state\|evaluate\|evaluate_steps\|dominance_bounds\|evaluate_step_family` | panics in that entry point |
//! | `crash=create\|initial_state\|evaluate\|evaluate_steps\|dominance_bounds\|evaluate_step_family` | dereferences a null pointer in that entry point (SIGSEGV, like a buggy C plugin; x86-64 and aarch64 only) |
//! | `fail=create\|initial_state\|evaluate\|evaluate_steps\|dominance_bounds\|evaluate_step_family` | returns an error (text from `message=...`) |
//! | `cost=nan\|inf\|-inf\|negative` | `evaluate` answers that value of `external` |
//! | `state=null\|oversized` | `evaluate` hands out a null state pointer with a non-zero length, or a state of 2 MiB |
//! | `sleep_ms=N` (with `sleep_in=` one of the entry points above, default `evaluate`) | sleeps N ms in that entry point |
//! | `steps=1` | navigation actions are answered stepwise (ABI 1.2): from a motion counter, one step in progress (`external` 0.5), then from there the finished step (`external = bound = 1`); ABI 1.4 step families answer the calls of a walk at once |
//! | `bad_family=counts` (with `steps=1`) | `evaluate_step_family` answers one finished count fewer than it has calls |
//! | `after=N` | `evaluate` faults only from its (N+1)-th call on (state-based: the fault hits at depth N) |
//!
//! `evaluate_steps` (ABI 1.2) answers "not stepwise" (the SDK's default) once it has not
//! faulted, so the host then asks `evaluate`; a fault placed there strikes in the first
//! call of a task search that asks for steps (from the first navigation action on, `after`
//! does not apply to it).
//!
//! `dominance_bounds` (ABI 1.3) answers "no bounds" (the SDK's default) once it has not
//! faulted; the host asks it for every new search node while dominance pruning is on, so a
//! fault placed there strikes at the initial node (`after` does not apply to it).
//!
//! `evaluate_step_family` (ABI 1.4) answers "not a family" without `steps=1`, and with it
//! each call's steps in one family; the host asks it when it expands a walk in progress,
//! so a fault placed there strikes at the first such expansion (with `steps=1`; `after`
//! does not apply to it).
//!
//! An unknown parameter or value fails `create`, like any plugin should.

use std::ffi::{CStr, c_char, c_void};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use tmpnav_abi::{Answer, Call, MotionCostPlugin, Request, Step, StepFamily, ffi};

/// Entry points a fault can be placed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Entry {
    Create,
    InitialState,
    Evaluate,
    EvaluateSteps,
    DominanceBounds,
    EvaluateStepFamily,
}

impl Entry {
    fn parse(key: &str, value: &str) -> Result<Entry, String> {
        match value {
            "create" => Ok(Entry::Create),
            "initial_state" => Ok(Entry::InitialState),
            "evaluate" => Ok(Entry::Evaluate),
            "evaluate_steps" => Ok(Entry::EvaluateSteps),
            "dominance_bounds" => Ok(Entry::DominanceBounds),
            "evaluate_step_family" => Ok(Entry::EvaluateStepFamily),
            other => Err(format!(
                "{key}={other}: expected create, initial_state, evaluate, evaluate_steps, \
                 dominance_bounds or evaluate_step_family"
            )),
        }
    }
}

/// One fault and where it strikes.
#[derive(Debug, Clone, PartialEq)]
enum Fault {
    None,
    Panic(Entry),
    Crash(Entry),
    Fail(Entry, String),
    Cost(f64),
    NullState,
    OversizedState,
    Sleep(Entry, Duration),
}

/// Size of the oversized state: twice the host's 1 MiB cap.
const OVERSIZED: usize = 2 << 20;

/// Set by `create` when `state=null` is asked for; read by the `evaluate` wrapper below,
/// which is the only way to hand out a null pointer through the SDK. Process-wide (per
/// loaded copy of the library), which is fine for a test plugin.
static NULL_STATE: AtomicBool = AtomicBool::new(false);

/// The fault-injection plugin.
pub struct Faults {
    fault: Fault,
    after: u64,
    /// Whether navigation actions are answered stepwise (`steps=1`).
    steps: bool,
    /// Whether step families answer one finished count too few (`bad_family=counts`).
    bad_family: bool,
}

impl Faults {
    fn strike(&self, here: Entry) -> Result<(), String> {
        match &self.fault {
            Fault::Panic(entry) if *entry == here => {
                panic!("injected panic in {}", entry_name(here))
            }
            Fault::Crash(entry) if *entry == here => {
                load_from_null();
                Err("the null load did not fault".to_owned())
            }
            Fault::Fail(entry, message) if *entry == here => Err(message.clone()),
            Fault::Sleep(entry, duration) if *entry == here => {
                std::thread::sleep(*duration);
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// A load from address 0, as a C plugin with a null-pointer bug does. Written in assembly:
/// in Rust a null dereference is undefined behaviour, and debug builds turn it into a
/// panic, which the SDK would catch and report as an ordinary error.
fn load_from_null() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: none intended: this faults (SIGSEGV), which is the point of `crash=`.
    unsafe {
        std::arch::asm!("mov {v}, qword ptr [{p}]", p = in(reg) 0usize, v = out(reg) _);
    }
    #[cfg(target_arch = "aarch64")]
    // SAFETY: as above.
    unsafe {
        std::arch::asm!("ldr {v}, [{p}]", p = in(reg) 0usize, v = out(reg) _);
    }
}

/// Whether [`load_from_null`] faults on this target.
const CAN_CRASH: bool = cfg!(any(target_arch = "x86_64", target_arch = "aarch64"));

fn entry_name(entry: Entry) -> &'static str {
    match entry {
        Entry::Create => "create",
        Entry::InitialState => "initial_state",
        Entry::Evaluate => "evaluate",
        Entry::EvaluateSteps => "evaluate_steps",
        Entry::DominanceBounds => "dominance_bounds",
        Entry::EvaluateStepFamily => "evaluate_step_family",
    }
}

/// `steps=1` and `bad_family=counts`, which combine with a fault.
fn parse_steps(params: &[(&str, &str)]) -> Result<(bool, bool), String> {
    let (mut steps, mut bad_family) = (false, false);
    for &(key, value) in params {
        match (key, value) {
            ("steps", "1") => steps = true,
            ("steps", other) => return Err(format!("steps={other}: expected 1")),
            ("bad_family", "counts") => bad_family = true,
            ("bad_family", other) => return Err(format!("bad_family={other}: expected counts")),
            _ => {}
        }
    }
    if bad_family && !steps {
        return Err("bad_family=counts needs steps=1".to_owned());
    }
    Ok((steps, bad_family))
}

fn parse_fault(params: &[(&str, &str)]) -> Result<(Fault, u64), String> {
    let mut fault = Fault::None;
    let mut message = "injected failure".to_owned();
    let mut sleep_ms = None;
    let mut sleep_in = Entry::Evaluate;
    let mut after = 0;
    let set = |new: Fault, fault: &mut Fault| -> Result<(), String> {
        if *fault != Fault::None {
            return Err("give one fault at a time".to_owned());
        }
        *fault = new;
        Ok(())
    };
    for &(key, value) in params {
        match key {
            "panic" => set(Fault::Panic(Entry::parse(key, value)?), &mut fault)?,
            "crash" if !CAN_CRASH => {
                return Err("not supported: crash= on this architecture".to_owned());
            }
            "crash" => set(Fault::Crash(Entry::parse(key, value)?), &mut fault)?,
            "fail" => set(
                Fault::Fail(Entry::parse(key, value)?, String::new()),
                &mut fault,
            )?,
            "message" => message = value.to_owned(),
            "cost" => {
                let cost = match value {
                    "nan" => f64::NAN,
                    "inf" => f64::INFINITY,
                    "-inf" => f64::NEG_INFINITY,
                    "negative" => -1.0,
                    other => {
                        return Err(format!("cost={other}: expected nan, inf, -inf or negative"));
                    }
                };
                set(Fault::Cost(cost), &mut fault)?;
            }
            "state" => match value {
                "null" => set(Fault::NullState, &mut fault)?,
                "oversized" => set(Fault::OversizedState, &mut fault)?,
                other => return Err(format!("state={other}: expected null or oversized")),
            },
            "sleep_ms" => {
                sleep_ms = Some(
                    value
                        .parse::<u64>()
                        .map_err(|e| format!("sleep_ms={value}: {e}"))?,
                );
            }
            "sleep_in" => sleep_in = Entry::parse(key, value)?,
            "after" => {
                after = value
                    .parse::<u64>()
                    .map_err(|e| format!("after={value}: {e}"))?;
            }
            // Read by `parse_steps`.
            "steps" | "bad_family" => {}
            // The host's own parameters (tmpnav_plugin.h): not used here.
            reserved if reserved.starts_with("tmpnav.") => {}
            other => return Err(format!("unknown parameter `{other}`")),
        }
    }
    if let Some(ms) = sleep_ms {
        set(
            Fault::Sleep(sleep_in, Duration::from_millis(ms)),
            &mut fault,
        )?;
    }
    if let Fault::Fail(_, text) = &mut fault {
        *text = message;
    }
    Ok((fault, after))
}

fn depth(state: &[u8]) -> u64 {
    state.try_into().map(u64::from_le_bytes).unwrap_or_default()
}

impl MotionCostPlugin for Faults {
    const NAME: &'static CStr = c"faults";
    const VERSION: &'static CStr = c"0.1.0";
    const DESCRIPTION: &'static CStr =
        c"misbehaves on demand (panics, crashes, bad costs and states, sleeps, failures) to test the host";

    fn create(params: &[(&str, &str)], _scenario: &str) -> Result<Self, String> {
        let (fault, after) = parse_fault(params)?;
        let (steps, bad_family) = parse_steps(params)?;
        let plugin = Faults {
            fault,
            after,
            steps,
            bad_family,
        };
        plugin.strike(Entry::Create)?;
        NULL_STATE.store(plugin.fault == Fault::NullState, Ordering::SeqCst);
        Ok(plugin)
    }

    fn indirect_fluents(&self) -> Vec<String> {
        vec!["external".to_owned(), "bound".to_owned()]
    }

    fn trigger_fluent(&self) -> String {
        "triggered".to_owned()
    }

    fn initial_state(&self) -> Result<Vec<u8>, String> {
        self.strike(Entry::InitialState)?;
        Ok(0u64.to_le_bytes().to_vec())
    }

    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, String> {
        let depth = depth(call.state);
        let next = (depth + 1).to_le_bytes().to_vec();
        if depth < self.after {
            return Ok(Answer {
                feasible: true,
                values: vec![1.0, 1.0],
                state: next,
            });
        }
        self.strike(Entry::Evaluate)?;
        let (values, state) = match self.fault {
            Fault::Cost(cost) => (vec![cost, 1.0], next),
            Fault::OversizedState => (vec![1.0, 1.0], vec![0; OVERSIZED]),
            _ => (vec![1.0, 1.0], next),
        };
        Ok(Answer {
            feasible: true,
            values,
            state,
        })
    }

    /// Not stepwise (`None`) without `steps=1`, after the fault placed in
    /// `evaluate_steps`, if any. With it: from a counter (8 bytes) one step in progress to
    /// the counter and a marker byte, and from there the step that finishes the action,
    /// counting one motion more.
    fn evaluate_steps(
        &self,
        call: &Call<'_>,
        _request: &Request,
    ) -> Result<Option<Vec<Step>>, String> {
        self.strike(Entry::EvaluateSteps)?;
        if !self.steps {
            return Ok(None);
        }
        let depth = depth(&call.state[..call.state.len().min(8)]);
        let step = if call.state.len() == 8 {
            let mut state = call.state.to_vec();
            state.push(1);
            Step {
                feasible: true,
                values: vec![0.5, 0.0],
                state,
                motion_plan: None,
                remaining_bound: 0.0,
                finished: false,
            }
        } else {
            Step {
                feasible: true,
                values: vec![1.0, 1.0],
                state: (depth + 1).to_le_bytes().to_vec(),
                motion_plan: None,
                remaining_bound: 0.0,
                finished: true,
            }
        };
        Ok(Some(vec![step]))
    }

    const STEP_FAMILY: bool = true;

    /// Each call's steps in one family (with `steps=1`; else not a family), after the
    /// fault placed in `evaluate_step_family`, if any; one finished count too few with
    /// `bad_family=counts`.
    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<Option<StepFamily>, String> {
        self.strike(Entry::EvaluateStepFamily)?;
        if !self.steps {
            return Ok(None);
        }
        let mut family = StepFamily::default();
        for (c, (call, request)) in calls.iter().zip(requests).enumerate() {
            let steps = self.evaluate_steps(call, request)?.unwrap_or_default();
            let (walks, finished): (Vec<Step>, Vec<Step>) =
                steps.into_iter().partition(|s| !s.finished);
            family
                .bounds
                .extend(walks.iter().map(|w| w.remaining_bound));
            if c == 0 {
                family.walks = walks;
            }
            family.finished_counts.push(finished.len());
            family.finished.extend(finished);
        }
        if self.bad_family {
            family.finished_counts.pop();
        }
        Ok(Some(family))
    }

    /// No bounds (`None`), after the fault placed in `dominance_bounds`, if any.
    fn dominance_bounds(
        &self,
        _state: &[u8],
    ) -> Result<Option<tmpnav_abi::DominanceBounds>, String> {
        self.strike(Entry::DominanceBounds)?;
        Ok(None)
    }
}

/// The SDK's table, with `evaluate` wrapped for the one fault the SDK cannot express, and
/// without the 1.1 `evaluate_alternatives` (which would answer without the wrapper): the
/// host then asks `evaluate` for the one answer. The 1.2 `evaluate_steps` is the SDK's
/// (it answers "not stepwise" unless a fault strikes there).
const SDK_TABLE: ffi::PluginTable = tmpnav_abi::sdk::table::<Faults>();

static TABLE: ffi::PluginTable = ffi::PluginTable {
    evaluate: Some(evaluate_with_null_state),
    evaluate_alternatives: None,
    free_answer_set: None,
    ..SDK_TABLE
};

/// The SDK's `evaluate`; with `state=null`, the state it handed out is released and
/// replaced by a null pointer that claims 16 bytes.
unsafe extern "C" fn evaluate_with_null_state(
    ctx: *mut c_void,
    call: *const ffi::Call,
    answer: *mut ffi::Answer,
    error_out: *mut *mut c_char,
) -> i32 {
    let (Some(evaluate), Some(free_buffer)) = (SDK_TABLE.evaluate, SDK_TABLE.free_buffer) else {
        return ffi::STATUS_ERROR;
    };
    // SAFETY: the host's arguments, passed on unchanged.
    let status = unsafe { evaluate(ctx, call, answer, error_out) };
    if status == ffi::STATUS_OK && NULL_STATE.load(Ordering::SeqCst) && !answer.is_null() {
        // SAFETY: the SDK filled the host's answer; its state is ours to release.
        unsafe {
            let state = &mut (*answer).state;
            free_buffer(state.data, state.len);
            state.data = std::ptr::null_mut();
            state.len = 16;
        }
    }
    status
}

/// The plugin's entry point (ABI 1).
#[unsafe(no_mangle)]
pub extern "C" fn tmpnav_plugin_v1() -> *const ffi::PluginTable {
    &TABLE
}

/// abi_stable's description of this plugin's view of the ABI types.
#[unsafe(no_mangle)]
pub static tmpnav_plugin_v1_rust_layout: ffi::RustLayout = ffi::RustLayout::CURRENT;

#[cfg(test)]
mod tests {
    use super::*;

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
    fn a_fault_in_evaluate_steps_strikes_there_and_nowhere_else() {
        let request = Request::everything();
        let plain = Faults::create(&[], "").expect("no fault");
        let state = plain.initial_state().expect("a state");
        assert_eq!(plain.evaluate_steps(&call(&state), &request), Ok(None));

        let failing = Faults::create(&[("fail", "evaluate_steps"), ("message", "no edge")], "")
            .expect("fails later");
        assert_eq!(
            failing.evaluate_steps(&call(&state), &request),
            Err("no edge".to_owned())
        );
        // evaluate is untouched by a fault placed in evaluate_steps.
        assert!(failing.evaluate(&call(&state)).is_ok());

        let panicking = Faults::create(&[("panic", "evaluate_steps")], "").expect("panics later");
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            panicking.evaluate_steps(&call(&state), &request)
        }));
        assert!(caught.is_err(), "panicked");
        assert!(panicking.evaluate(&call(&state)).is_ok());

        assert_eq!(
            Faults::create(&[("fail", "lower_bound")], "").err(),
            Some(
                "fail=lower_bound: expected create, initial_state, evaluate, evaluate_steps, \
                 dominance_bounds or evaluate_step_family"
                    .to_owned()
            )
        );
    }

    #[test]
    fn a_fault_in_dominance_bounds_strikes_there_and_nowhere_else() {
        let plain = Faults::create(&[], "").expect("no fault");
        let state = plain.initial_state().expect("a state");
        assert_eq!(plain.dominance_bounds(&state), Ok(None));
        let failing = Faults::create(
            &[("fail", "dominance_bounds"), ("message", "no bounds")],
            "",
        )
        .expect("fails later");
        assert_eq!(
            failing.dominance_bounds(&state),
            Err("no bounds".to_owned())
        );
        assert!(failing.evaluate(&call(&state)).is_ok());
        let panicking = Faults::create(&[("panic", "dominance_bounds")], "").expect("panics later");
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            panicking.dominance_bounds(&state)
        }));
        assert!(caught.is_err(), "panicked");
        assert!(panicking.evaluate(&call(&state)).is_ok());
    }

    #[test]
    fn steps_and_families_answer_alike_and_faults_strike_in_the_family() {
        let request = Request::everything();
        let stepwise = Faults::create(&[("steps", "1")], "").expect("valid");
        let start = stepwise.initial_state().expect("a state");
        let calls = [call(&start), call(&start)];
        let requests = [request.clone(), request.clone()];
        let walk = stepwise
            .evaluate_steps(&calls[0], &request)
            .expect("answers")
            .expect("stepwise");
        assert_eq!(walk.len(), 1);
        assert!(!walk[0].finished);
        let family = stepwise
            .evaluate_step_family(&calls, &requests)
            .expect("answers")
            .expect("a family");
        assert_eq!(family.walks, walk);
        assert_eq!(family.bounds, vec![0.0, 0.0]);
        assert_eq!(family.finished_counts, vec![0, 0]);
        // From the walk in progress: each call finishes, one motion more.
        let on = [call(&walk[0].state), call(&walk[0].state)];
        let family = stepwise
            .evaluate_step_family(&on, &requests)
            .expect("answers")
            .expect("a family");
        assert!(family.walks.is_empty());
        assert_eq!(family.finished_counts, vec![1, 1]);
        assert_eq!(family.finished[0].state, 1u64.to_le_bytes().to_vec());
        // Not stepwise: no family.
        let plain = Faults::create(&[], "").expect("no fault");
        assert_eq!(plain.evaluate_step_family(&calls, &requests), Ok(None));
        // The bad family has one count too few.
        let bad = Faults::create(&[("steps", "1"), ("bad_family", "counts")], "").expect("ok");
        let family = bad
            .evaluate_step_family(&on, &requests)
            .expect("answers")
            .expect("a family");
        assert_eq!(family.finished_counts.len(), 1);
        assert!(Faults::create(&[("bad_family", "counts")], "").is_err());
        // A failure placed in the family strikes there and not in evaluate_steps.
        let failing = Faults::create(&[("steps", "1"), ("fail", "evaluate_step_family")], "")
            .expect("fails later");
        assert_eq!(
            failing.evaluate_step_family(&calls, &requests),
            Err("injected failure".to_owned())
        );
        assert!(failing.evaluate_steps(&calls[0], &request).is_ok());
    }
}
