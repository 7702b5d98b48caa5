//! The Rust SDK: a safe trait for plugin authors and the glue [`crate::export_plugin!`]
//! puts behind it.
//!
//! Every entry point of the C table is a generic `extern "C"` trampoline here. A
//! trampoline checks the host's pointers, converts them to Rust types, runs the author's
//! method inside `catch_unwind`, and converts the result back: `Err(message)` and panics
//! both become `STATUS_ERROR` with the message, so no unwinding ever crosses the boundary.

use crate::ffi;
use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// One request, as a plugin author sees it (mirrors `tmpnav_task::attachment::Call`).
#[derive(Debug, Clone, Copy)]
pub struct Call<'a> {
    /// Grounded action name, lower case (`goto_region`).
    pub action: &'a str,
    /// The action's arguments, in parameter order.
    pub args: &'a [&'a str],
    /// Arguments of the trigger fluent, e.g. `["s", "c4"]` for `(triggered s c4)`.
    pub trigger_args: &'a [&'a str],
    /// The attachment state of the node (empty for `lower_bound`).
    pub state: &'a [u8],
    /// True when the planner only guides its heuristic with this call.
    pub is_heuristic: bool,
}

/// An answer to [`MotionCostPlugin::evaluate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// False when no motion satisfies the action from this state.
    pub feasible: bool,
    /// One value per indirect fluent, in the order of
    /// [`MotionCostPlugin::indirect_fluents`]; finite and non-negative when feasible.
    pub values: Vec<f64>,
    /// The successor's attachment state.
    pub state: Vec<u8>,
}

/// A waypoint of a motion plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Mean pose `(x, y, θ)`.
    pub pose: [f64; 3],
    /// Row-major 3×3 covariance.
    pub covariance: [f64; 9],
    /// Roadmap node, if any.
    pub node: Option<u64>,
}

/// The motion plan behind an answer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MotionPlan {
    /// Label of the chosen goal instantiation.
    pub instantiation: String,
    /// Waypoints, start and goal included.
    pub waypoints: Vec<Waypoint>,
}

/// What the host asks of [`MotionCostPlugin::evaluate_alternatives`] besides the call
/// (ABI 1.1, `tmpnav_request`).
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The weight of each indirect fluent in the action's cost, in the order of
    /// [`MotionCostPlugin::indirect_fluents`]; empty when the host cannot weigh the values
    /// (then `floor` is 0 and `ceiling` infinite).
    pub cost_weights: Vec<f64>,
    /// Alternatives whose weighted cost is below this may be left out (the host has them).
    pub floor: f64,
    /// Alternatives whose weighted cost is above this may be left out (the host will not
    /// use them).
    pub ceiling: f64,
    /// Whether every alternative must carry its motion plan (the host shows it). It must
    /// not change which alternatives are returned, their order or their values.
    pub want_motion_plans: bool,
}

impl Request {
    /// Everything, without motion plans: what the task search asks.
    pub fn everything() -> Request {
        Request {
            cost_weights: Vec::new(),
            floor: 0.0,
            ceiling: f64::INFINITY,
            want_motion_plans: false,
        }
    }

    /// `Σ_i cost_weights[i] · values[i]`; 0 without weights.
    pub fn weighted_cost(&self, values: &[f64]) -> f64 {
        self.cost_weights
            .iter()
            .zip(values)
            .map(|(w, v)| w * v)
            .sum()
    }

    /// Whether an alternative with these values lies in `[floor, ceiling]` (always, without
    /// weights): the ones a plugin that leaves some out must return.
    pub fn wants(&self, values: &[f64]) -> bool {
        if self.cost_weights.is_empty() {
            return true;
        }
        let cost = self.weighted_cost(values);
        cost >= self.floor && cost <= self.ceiling
    }
}

/// One outcome of an action (ABI 1.1, `tmpnav_alternative`).
#[derive(Debug, Clone, PartialEq)]
pub struct Alternative {
    /// False when this outcome is not possible (it is then skipped).
    pub feasible: bool,
    /// One value per indirect fluent; finite and non-negative when feasible.
    pub values: Vec<f64>,
    /// The successor's attachment state.
    pub state: Vec<u8>,
    /// The motion of this outcome (needed when the request asks for motion plans).
    pub motion_plan: Option<MotionPlan>,
}

/// The answer to [`MotionCostPlugin::evaluate_alternatives`] (ABI 1.1,
/// `tmpnav_answer_set`).
#[derive(Debug, Clone, PartialEq)]
pub struct Alternatives {
    /// The outcomes; none feasible means the action is infeasible from this state.
    pub items: Vec<Alternative>,
    /// A lower bound on the weighted cost of every alternative left out (infinite when
    /// none was).
    pub omitted_bound: f64,
    /// True when nothing was left out.
    pub complete: bool,
}

impl Alternatives {
    /// The one answer of [`MotionCostPlugin::evaluate`] as a complete set.
    pub fn single(answer: Answer, motion_plan: Option<MotionPlan>) -> Alternatives {
        Alternatives {
            items: vec![Alternative {
                feasible: answer.feasible,
                values: answer.values,
                state: answer.state,
                motion_plan,
            }],
            omitted_bound: f64::INFINITY,
            complete: true,
        }
    }
}

/// One step of an action planned stepwise (ABI 1.2, `tmpnav_step`; see
/// [`MotionCostPlugin::evaluate_steps`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// False when this step is not possible (the host skips it).
    pub feasible: bool,
    /// One value per indirect fluent: a finished step's are what the action's effects
    /// read; in progress, what they would read so far (the weighted cost so far, which a
    /// step never lowers). Finite and non-negative when feasible.
    pub values: Vec<f64>,
    /// The state after the step: the successor's when finished, else the state the
    /// action continues from (the next call's state).
    pub state: Vec<u8>,
    /// The motion of this step alone (needed when the request asks for motion plans).
    pub motion_plan: Option<MotionPlan>,
    /// An admissible lower bound on the weighted cost the action still adds after this
    /// step (0 when finished; `f64::INFINITY` where the action cannot end from there).
    pub remaining_bound: f64,
    /// Whether the action ends with this step.
    pub finished: bool,
}

/// Numbers that bound [`MotionCostPlugin::dominates`] from outside (ABI 1.3,
/// `dominance_bounds`): `lo` and `hi` have the same length `n`, and for two states `a`,
/// `b` of equal [`MotionCostPlugin::dominance_key`] whose bounds have the same `n`,
/// `dominates(a, b)` may be `Some(true)` only if `a.lo[i] <= b.hi[i]` for every `i`, and
/// is `Some(false)` (never `None` or an error) whenever `a.lo[i] > b.hi[i]` for some `i`.
/// The host rules such pairs out without calling `dominates`. No NaN (the host refuses
/// it); at most [`crate::ffi::BOUNDS_CAPACITY`] numbers each.
#[derive(Debug, Clone, PartialEq)]
pub struct DominanceBounds {
    /// The state's lower numbers (compared with another state's `hi`).
    pub lo: Vec<f64>,
    /// The state's upper numbers (compared with another state's `lo`).
    pub hi: Vec<f64>,
}

/// The steps of several calls of one action from one state, which differ only in their
/// arguments (ABI 1.4, `tmpnav_step_family`; see [`MotionCostPlugin::evaluate_step_family`]):
/// what [`MotionCostPlugin::evaluate_steps`] answers for each call, with the steps in
/// progress, the same for every call, once.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepFamily {
    /// The steps in progress (`finished` false), the same for every call; their own
    /// `remaining_bound` is not sent (see `bounds`).
    pub walks: Vec<Step>,
    /// The remaining bound of each walk under each call, row-major by call:
    /// `bounds[c * walks.len() + w]` (the rules of [`Step::remaining_bound`]).
    pub bounds: Vec<f64>,
    /// The finished steps of every call, call 0's first.
    pub finished: Vec<Step>,
    /// How many of `finished` belong to each call, in call order (one entry per call).
    pub finished_counts: Vec<usize>,
}

/// A motion-cost plugin, written in safe Rust. Export it with
/// [`export_plugin!`](crate::export_plugin).
///
/// Every method except `create` takes `&self`: a plugin is a pure function of the
/// [`Call`] it receives (what it must remember between calls travels in the attachment
/// state). `Send + Sync` is required because the host may destroy a context on another
/// thread and, when [`Self::THREAD_SAFE`] is true, call it from several threads at once.
pub trait MotionCostPlugin: Sized + Send + Sync + 'static {
    /// Plugin name, what `--plugin` selects and messages quote.
    const NAME: &'static CStr;
    /// Plugin version.
    const VERSION: &'static CStr;
    /// One-line description for `tmpnav plugins`.
    const DESCRIPTION: &'static CStr;
    /// Whether the host may call one context from several threads at once. Safe Rust
    /// with `Sync` makes that memory-safe, hence the default; set it to false if the
    /// plugin serialises internally anyway and gains nothing from concurrency.
    const THREAD_SAFE: bool = true;

    /// Build a context from the `key=value` parameters and the scenario text.
    fn create(params: &[(&str, &str)], scenario: &str) -> Result<Self, String>;
    /// The indirect fluents this plugin writes (e.g. `external`, `bound`).
    fn indirect_fluents(&self) -> Vec<String>;
    /// The trigger fluent (e.g. `triggered`).
    fn trigger_fluent(&self) -> String;
    /// The attachment state of the initial search node.
    fn initial_state(&self) -> Result<Vec<u8>, String>;
    /// Answer one call.
    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, String>;
    /// A lower bound of each indirect fluent for this action from any state (the call's
    /// state is empty), or `None`.
    fn lower_bound(&self, call: &Call<'_>) -> Result<Option<Vec<f64>>, String> {
        let _ = call;
        Ok(None)
    }
    /// Whether state `a` dominates state `b`, or `None` when the plugin cannot tell.
    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, String> {
        let _ = (a, b);
        Ok(None)
    }
    /// A key identifying states the plugin treats as equal (default: the bytes).
    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, String> {
        Ok(state.to_vec())
    }
    /// The class of states [`Self::dominates`] compares `state` with (ABI 1.1): `dominates(a,
    /// b)` may be `Some(true)` only when both keys are equal, and the host asks it only
    /// then. The default, empty for every state, puts all states in one class.
    fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, String> {
        let _ = state;
        Ok(Vec::new())
    }
    /// The motion plan behind the answer to `call`, or `None`.
    fn motion_plan(&self, call: &Call<'_>) -> Result<Option<MotionPlan>, String> {
        let _ = call;
        Ok(None)
    }
    /// Every outcome of `call` (ABI 1.1): the task planner makes each feasible one a
    /// successor. The default is the one answer of [`Self::evaluate`] (with the motion
    /// plan of [`Self::motion_plan`] when the request asks for motion plans); override it
    /// to offer several. Answer the same call the same way every time, in the same order:
    /// the planner records which alternative (by position) a plan takes.
    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, String> {
        let answer = self.evaluate(call)?;
        let plan = if request.want_motion_plans && answer.feasible {
            self.motion_plan(call)?
        } else {
            None
        };
        Ok(Alternatives::single(answer, plan))
    }
    /// The next steps of `call`'s action (ABI 1.2), or `None` (the default) when this
    /// call is not planned stepwise: the host then asks [`Self::evaluate_alternatives`].
    /// The call's state is the one the action starts from or an in-progress step's state
    /// this plugin returned for a call of the same action; answer every in-progress state
    /// of a call stepwise once its start is. The host shares walks between the calls of
    /// one start towards different targets and between starts whose actions end alike, so
    /// the steps in progress must not depend on the call's arguments (only the finished
    /// steps and the remaining bounds may; the header says more).
    fn evaluate_steps(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Option<Vec<Step>>, String> {
        let _ = (call, request);
        Ok(None)
    }
    /// Numbers that bound [`Self::dominates`] from outside (ABI 1.3), so that the host
    /// rules out most pairs of states without calling it: see [`DominanceBounds`] for the
    /// promise, which must hold for every two states of equal dominance key. `None` (the
    /// default): no bounds for this state, the host asks `dominates` for every pair with
    /// it. More than the host's capacity (at least 16) is an error, never truncated.
    fn dominance_bounds(&self, state: &[u8]) -> Result<Option<DominanceBounds>, String> {
        let _ = state;
        Ok(None)
    }
    /// Whether the table offers `evaluate_step_family` (ABI 1.4). False (the default):
    /// the entry is null and the host asks [`Self::evaluate_steps`] per call, as under
    /// 1.3; set it when overriding [`Self::evaluate_step_family`].
    const STEP_FAMILY: bool = false;
    /// The steps of `calls` (at least one; the same action and the same state bytes,
    /// differing in their arguments, each already answered stepwise by
    /// [`Self::evaluate_steps`]), each with its request (`requests[c]` for `calls[c]`), in
    /// one [`StepFamily`]: it must equal what `evaluate_steps` answers for each call, so
    /// the walks in the order and with the values and states `evaluate_steps` gives them,
    /// and each call's finished steps in their order. `None`: not answered as a family
    /// (the host then asks `evaluate_steps` per call). Called only when
    /// [`Self::STEP_FAMILY`] is true.
    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<Option<StepFamily>, String> {
        let _ = (calls, requests);
        Ok(None)
    }
}

/// What a context pointer points to: the author's value and the C strings the table
/// hands out with context lifetime.
struct Context<P> {
    plugin: P,
    indirect: Vec<CString>,
    indirect_ptrs: Vec<*const c_char>,
    trigger: CString,
}

/// Build the table for `P`. Used by [`crate::export_plugin!`]; not for direct use.
#[doc(hidden)]
pub const fn table<P: MotionCostPlugin>() -> ffi::PluginTable {
    let sizes = ffi::PluginTable::expected_sizes();
    ffi::PluginTable {
        abi_major: ffi::ABI_MAJOR,
        abi_minor: ffi::ABI_MINOR,
        size_of_table: sizes[0].1,
        size_of_param: sizes[1].1,
        size_of_buffer: sizes[2].1,
        size_of_fluents: sizes[3].1,
        size_of_call: sizes[4].1,
        size_of_answer: sizes[5].1,
        size_of_waypoint: sizes[6].1,
        size_of_motion_plan: sizes[7].1,
        size_of_request: sizes[8].1,
        size_of_alternative: sizes[9].1,
        size_of_answer_set: sizes[10].1,
        reserved_1_1: 0,
        size_of_step: sizes[11].1,
        size_of_step_set: sizes[12].1,
        size_of_bound: sizes[13].1,
        reserved_1_3: 0,
        size_of_step_family: sizes[14].1,
        reserved_1_4: 0,
        flags: if P::THREAD_SAFE {
            ffi::FLAG_THREAD_SAFE
        } else {
            0
        },
        reserved: 0,
        name: P::NAME.as_ptr(),
        version: P::VERSION.as_ptr(),
        description: P::DESCRIPTION.as_ptr(),
        create: Some(create::<P>),
        destroy: Some(destroy::<P>),
        fluents: Some(fluents::<P>),
        initial_state: Some(initial_state::<P>),
        evaluate: Some(evaluate::<P>),
        lower_bound: Some(lower_bound::<P>),
        dominates: Some(dominates::<P>),
        state_key: Some(state_key::<P>),
        motion_plan: Some(motion_plan::<P>),
        free_buffer: Some(free_buffer),
        free_error: Some(free_error),
        free_motion_plan: Some(free_motion_plan),
        evaluate_alternatives: Some(evaluate_alternatives::<P>),
        free_answer_set: Some(free_answer_set),
        dominance_key: Some(dominance_key::<P>),
        evaluate_steps: Some(evaluate_steps::<P>),
        free_step_set: Some(free_step_set),
        dominance_bounds: Some(dominance_bounds::<P>),
        evaluate_step_family: if P::STEP_FAMILY {
            Some(evaluate_step_family::<P>)
        } else {
            None
        },
        free_step_family: if P::STEP_FAMILY {
            Some(free_step_family)
        } else {
            None
        },
    }
}

/// Environment variable that restores Rust's default panic output (with a backtrace when
/// `RUST_BACKTRACE` asks for one) inside plugins.
pub const BACKTRACE_VAR: &str = "TMPNAV_PLUGIN_BACKTRACE";

/// Replace the plugin's panic hook (the plugin's own copy of std, not the host's) with
/// one that prints a single line. Panics are turned into error messages anyway; the
/// default hook's backtrace would cost a symbolisation cache that is never freed and,
/// with it, keep the library from being unloaded.
fn install_panic_hook(plugin: &'static CStr) {
    // The hook captures nothing, so boxing it allocates nothing: an allocation owned by
    // the plugin's std would be lost when the library is unloaded.
    static NAME: std::sync::OnceLock<&'static CStr> = std::sync::OnceLock::new();
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os(BACKTRACE_VAR).is_some() {
            return;
        }
        let _ = NAME.set(plugin);
        std::panic::set_hook(Box::new(|info| {
            let name = NAME.get().map(|n| n.to_string_lossy()).unwrap_or_default();
            let what = info
                .payload()
                .downcast_ref::<&str>()
                .copied()
                .or_else(|| info.payload().downcast_ref::<String>().map(String::as_str))
                .unwrap_or("a non-string payload");
            match info.location() {
                Some(at) => eprintln!(
                    "plugin `{name}` panicked at {}:{}:{}: {what} (set {BACKTRACE_VAR}=1 for a backtrace)",
                    at.file(),
                    at.line(),
                    at.column()
                ),
                None => eprintln!("plugin `{name}` panicked: {what}"),
            }
        }));
    });
}

/// Run `body`, turning `Err` and panics into `STATUS_ERROR` with a message.
fn guard(error_out: *mut *mut c_char, body: impl FnOnce() -> Result<(), String>) -> i32 {
    let outcome = catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a non-string payload".to_owned());
        Err(format!("panicked: {what}"))
    });
    match outcome {
        Ok(()) => ffi::STATUS_OK,
        Err(message) => {
            if !error_out.is_null() {
                // SAFETY: the host passes a valid `char **` (checked non-null above).
                unsafe { *error_out = into_c_string(message) };
            }
            ffi::STATUS_ERROR
        }
    }
}

fn into_c_string(text: String) -> *mut c_char {
    let bytes: Vec<u8> = text.into_bytes().into_iter().filter(|&b| b != 0).collect();
    CString::new(bytes).unwrap_or_default().into_raw()
}

fn into_buffer(bytes: Vec<u8>) -> ffi::Buffer {
    if bytes.is_empty() {
        return ffi::Buffer {
            data: std::ptr::null_mut(),
            len: 0,
        };
    }
    let boxed = bytes.into_boxed_slice();
    let len = boxed.len();
    ffi::Buffer {
        data: Box::into_raw(boxed).cast::<u8>(),
        len,
    }
}

/// # Safety
/// `ptr` is null or a NUL-terminated string valid for `'a`.
unsafe fn str_arg<'a>(ptr: *const c_char, what: &str) -> Result<&'a str, String> {
    if ptr.is_null() {
        return Err(format!("the host passed a null {what}"));
    }
    // SAFETY: non-null and NUL-terminated by the ABI contract.
    unsafe { CStr::from_ptr(ptr) }
        .to_str()
        .map_err(|_| format!("{what} is not UTF-8"))
}

/// # Safety
/// `ptr` is null (with `len == 0`) or points to `len` NUL-terminated strings valid for `'a`.
unsafe fn str_array<'a>(
    ptr: *const *const c_char,
    len: usize,
    what: &str,
) -> Result<Vec<&'a str>, String> {
    if len == 0 {
        return Ok(Vec::new());
    }
    if ptr.is_null() {
        return Err(format!("the host passed a null {what} array"));
    }
    // SAFETY: `len` valid entries by the ABI contract.
    let entries = unsafe { std::slice::from_raw_parts(ptr, len) };
    entries
        .iter()
        // SAFETY: each entry is a NUL-terminated string by the ABI contract.
        .map(|&entry| unsafe { str_arg(entry, what) })
        .collect()
}

/// # Safety
/// `ptr` is null (with `len == 0`) or points to `len` bytes valid for `'a`.
unsafe fn byte_arg<'a>(ptr: *const u8, len: usize, what: &str) -> Result<&'a [u8], String> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(format!("the host passed a null {what} of {len} bytes"));
    }
    // SAFETY: `len` readable bytes by the ABI contract.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// # Safety
/// `ctx` is null or was returned by `create::<P>` and not yet destroyed.
unsafe fn context<'a, P>(ctx: *mut c_void) -> Result<&'a Context<P>, String> {
    if ctx.is_null() {
        return Err("the host passed a null context".to_owned());
    }
    // SAFETY: by the contract above.
    Ok(unsafe { &*ctx.cast::<Context<P>>() })
}

/// Decode a call and run `body` on it.
///
/// # Safety
/// `call` is null or a valid `tmpnav_call` for the duration of this function.
unsafe fn with_call<R>(
    call: *const ffi::Call,
    body: impl FnOnce(&Call<'_>) -> Result<R, String>,
) -> Result<R, String> {
    if call.is_null() {
        return Err("the host passed a null call".to_owned());
    }
    // SAFETY: non-null and valid by the contract.
    let raw = unsafe { &*call };
    // SAFETY: the pointers inside a call are valid for the call (ABI contract).
    let (action, args, trigger_args, state) = unsafe {
        (
            str_arg(raw.action, "action name")?,
            str_array(raw.args, raw.n_args, "argument")?,
            str_array(raw.trigger_args, raw.n_trigger_args, "trigger argument")?,
            byte_arg(raw.state, raw.state_len, "state")?,
        )
    };
    body(&Call {
        action,
        args: &args,
        trigger_args: &trigger_args,
        state,
        is_heuristic: raw.is_heuristic != 0,
    })
}

fn write_out<T>(out: *mut T, value: T, what: &str) -> Result<(), String> {
    if out.is_null() {
        return Err(format!("the host passed a null {what} pointer"));
    }
    // SAFETY: non-null out-pointer the host provides for this call.
    unsafe { out.write(value) };
    Ok(())
}

unsafe extern "C" fn create<P: MotionCostPlugin>(
    params: *const ffi::Param,
    n_params: usize,
    scenario: *const c_char,
    scenario_len: usize,
    ctx_out: *mut *mut c_void,
    error_out: *mut *mut c_char,
) -> i32 {
    install_panic_hook(P::NAME);
    guard(error_out, || {
        let raw_params: &[ffi::Param] = if n_params == 0 {
            &[]
        } else if params.is_null() {
            return Err("the host passed a null parameter array".to_owned());
        } else {
            // SAFETY: `n_params` entries by the ABI contract.
            unsafe { std::slice::from_raw_parts(params, n_params) }
        };
        let mut pairs = Vec::with_capacity(raw_params.len());
        for param in raw_params {
            // SAFETY: keys and values are NUL-terminated strings valid during `create`.
            let pair = unsafe {
                (
                    str_arg(param.key, "parameter key")?,
                    str_arg(param.value, "parameter value")?,
                )
            };
            pairs.push(pair);
        }
        // SAFETY: `scenario_len` bytes valid during `create` by the ABI contract.
        let scenario_bytes = unsafe { byte_arg(scenario.cast::<u8>(), scenario_len, "scenario")? };
        let scenario =
            std::str::from_utf8(scenario_bytes).map_err(|e| format!("scenario text: {e}"))?;
        let plugin = P::create(&pairs, scenario)?;
        let indirect: Vec<CString> = plugin
            .indirect_fluents()
            .into_iter()
            .map(|name| CString::new(name).map_err(|_| "fluent name contains NUL".to_owned()))
            .collect::<Result<_, _>>()?;
        let trigger = CString::new(plugin.trigger_fluent())
            .map_err(|_| "trigger fluent name contains NUL".to_owned())?;
        let indirect_ptrs = indirect.iter().map(|name| name.as_ptr()).collect();
        let context = Box::new(Context {
            plugin,
            indirect,
            indirect_ptrs,
            trigger,
        });
        write_out(ctx_out, Box::into_raw(context).cast::<c_void>(), "context")
    })
}

unsafe extern "C" fn destroy<P: MotionCostPlugin>(ctx: *mut c_void) {
    if ctx.is_null() {
        return;
    }
    // A panicking Drop must not unwind into the host; the context is gone either way.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `ctx` came from `create::<P>` and the host destroys it once.
        drop(unsafe { Box::from_raw(ctx.cast::<Context<P>>()) });
    }));
}

unsafe extern "C" fn fluents<P: MotionCostPlugin>(
    ctx: *mut c_void,
    out: *mut ffi::Fluents,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context.
        let context = unsafe { context::<P>(ctx)? };
        write_out(
            out,
            ffi::Fluents {
                indirect: context.indirect_ptrs.as_ptr(),
                n_indirect: context.indirect.len(),
                trigger: context.trigger.as_ptr(),
            },
            "fluents",
        )
    })
}

unsafe extern "C" fn initial_state<P: MotionCostPlugin>(
    ctx: *mut c_void,
    state_out: *mut ffi::Buffer,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context.
        let context = unsafe { context::<P>(ctx)? };
        let state = context.plugin.initial_state()?;
        write_out(state_out, into_buffer(state), "state")
    })
}

unsafe extern "C" fn evaluate<P: MotionCostPlugin>(
    ctx: *mut c_void,
    call: *const ffi::Call,
    answer: *mut ffi::Answer,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context.
        let context = unsafe { context::<P>(ctx)? };
        if answer.is_null() {
            return Err("the host passed a null answer".to_owned());
        }
        // SAFETY: the call is valid during this function.
        let result = unsafe { with_call(call, |call| context.plugin.evaluate(call))? };
        // SAFETY: non-null answer owned by the host for this call.
        let out = unsafe { &mut *answer };
        if result.values.len() != out.n_values {
            return Err(format!(
                "evaluate returned {} values for {} indirect fluents",
                result.values.len(),
                out.n_values
            ));
        }
        if out.n_values > 0 {
            if out.values.is_null() {
                return Err("the host passed a null value array".to_owned());
            }
            // SAFETY: `n_values` writable doubles owned by the host.
            unsafe { std::slice::from_raw_parts_mut(out.values, out.n_values) }
                .copy_from_slice(&result.values);
        }
        out.feasible = u8::from(result.feasible);
        out.state = into_buffer(result.state);
        Ok(())
    })
}

unsafe extern "C" fn lower_bound<P: MotionCostPlugin>(
    ctx: *mut c_void,
    call: *const ffi::Call,
    values_out: *mut f64,
    n_values: usize,
    known_out: *mut u8,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context.
        let context = unsafe { context::<P>(ctx)? };
        // SAFETY: the call is valid during this function.
        let bound = unsafe { with_call(call, |call| context.plugin.lower_bound(call))? };
        let Some(bound) = bound else {
            return write_out(known_out, 0, "known");
        };
        if bound.len() != n_values {
            return Err(format!(
                "lower_bound returned {} values for {n_values} indirect fluents",
                bound.len()
            ));
        }
        if n_values > 0 {
            if values_out.is_null() {
                return Err("the host passed a null value array".to_owned());
            }
            // SAFETY: `n_values` writable doubles owned by the host.
            unsafe { std::slice::from_raw_parts_mut(values_out, n_values) }.copy_from_slice(&bound);
        }
        write_out(known_out, 1, "known")
    })
}

unsafe extern "C" fn dominates<P: MotionCostPlugin>(
    ctx: *mut c_void,
    a: *const u8,
    a_len: usize,
    b: *const u8,
    b_len: usize,
    verdict_out: *mut i32,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context and two states valid during the call.
        let (context, a, b) = unsafe {
            (
                context::<P>(ctx)?,
                byte_arg(a, a_len, "state")?,
                byte_arg(b, b_len, "state")?,
            )
        };
        let verdict = match context.plugin.dominates(a, b)? {
            Some(true) => ffi::VERDICT_YES,
            Some(false) => ffi::VERDICT_NO,
            None => ffi::VERDICT_UNKNOWN,
        };
        write_out(verdict_out, verdict, "verdict")
    })
}

unsafe extern "C" fn state_key<P: MotionCostPlugin>(
    ctx: *mut c_void,
    state: *const u8,
    state_len: usize,
    key_out: *mut ffi::Buffer,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context and a state valid during the call.
        let (context, state) =
            unsafe { (context::<P>(ctx)?, byte_arg(state, state_len, "state")?) };
        let key = context.plugin.state_key(state)?;
        write_out(key_out, into_buffer(key), "key")
    })
}

unsafe extern "C" fn dominance_key<P: MotionCostPlugin>(
    ctx: *mut c_void,
    state: *const u8,
    state_len: usize,
    key_out: *mut ffi::Buffer,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context and a state valid during the call.
        let (context, state) =
            unsafe { (context::<P>(ctx)?, byte_arg(state, state_len, "state")?) };
        let key = context.plugin.dominance_key(state)?;
        write_out(key_out, into_buffer(key), "key")
    })
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn dominance_bounds<P: MotionCostPlugin>(
    ctx: *mut c_void,
    state: *const u8,
    state_len: usize,
    lo_out: *mut f64,
    hi_out: *mut f64,
    capacity: usize,
    count_out: *mut usize,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context and a state valid during the call.
        let (context, state) =
            unsafe { (context::<P>(ctx)?, byte_arg(state, state_len, "state")?) };
        let Some(bounds) = context.plugin.dominance_bounds(state)? else {
            return write_out(count_out, 0, "count");
        };
        let n = bounds.lo.len();
        if bounds.hi.len() != n {
            return Err(format!(
                "dominance_bounds returned {n} lower and {} upper numbers (they must be as many)",
                bounds.hi.len()
            ));
        }
        if n > capacity {
            return Err(format!(
                "dominance_bounds returned {n} numbers, more than the host's capacity {capacity}"
            ));
        }
        if n > 0 {
            if lo_out.is_null() || hi_out.is_null() {
                return Err("the host passed a null bounds array".to_owned());
            }
            // SAFETY: the host passes two writable arrays of `capacity >= n` doubles.
            unsafe {
                std::slice::from_raw_parts_mut(lo_out, n).copy_from_slice(&bounds.lo);
                std::slice::from_raw_parts_mut(hi_out, n).copy_from_slice(&bounds.hi);
            }
        }
        write_out(count_out, n, "count")
    })
}

unsafe extern "C" fn motion_plan<P: MotionCostPlugin>(
    ctx: *mut c_void,
    call: *const ffi::Call,
    plan_out: *mut ffi::MotionPlan,
    has_plan_out: *mut u8,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context.
        let context = unsafe { context::<P>(ctx)? };
        // SAFETY: the call is valid during this function.
        let plan = unsafe { with_call(call, |call| context.plugin.motion_plan(call))? };
        let Some(plan) = plan else {
            return write_out(has_plan_out, 0, "has_plan");
        };
        if plan_out.is_null() || has_plan_out.is_null() {
            return Err("the host passed a null motion plan pointer".to_owned());
        }
        write_out(plan_out, into_ffi_motion_plan(plan), "motion plan")?;
        write_out(has_plan_out, 1, "has_plan")
    })
}

/// # Safety
/// `request` is null or a valid `tmpnav_request` for the duration of the call.
unsafe fn request_arg(request: *const ffi::Request) -> Result<Request, String> {
    if request.is_null() {
        return Err("the host passed a null request".to_owned());
    }
    // SAFETY: non-null and valid by the contract.
    let raw = unsafe { &*request };
    let cost_weights = if raw.n_weights == 0 {
        Vec::new()
    } else if raw.cost_weights.is_null() {
        return Err("the host passed a null weight array".to_owned());
    } else {
        // SAFETY: `n_weights` doubles valid during the call by the ABI contract.
        unsafe { std::slice::from_raw_parts(raw.cost_weights, raw.n_weights) }.to_vec()
    };
    Ok(Request {
        cost_weights,
        floor: raw.floor,
        ceiling: raw.ceiling,
        want_motion_plans: raw.want_motion_plans != 0,
    })
}

fn empty_motion_plan() -> ffi::MotionPlan {
    ffi::MotionPlan {
        instantiation: std::ptr::null_mut(),
        waypoints: std::ptr::null_mut(),
        n_waypoints: 0,
    }
}

fn into_ffi_motion_plan(plan: MotionPlan) -> ffi::MotionPlan {
    let waypoints: Box<[ffi::Waypoint]> = plan
        .waypoints
        .iter()
        .map(|w| ffi::Waypoint {
            pose: w.pose,
            covariance: w.covariance,
            node: w.node.unwrap_or(ffi::NO_NODE),
        })
        .collect();
    let n_waypoints = waypoints.len();
    ffi::MotionPlan {
        instantiation: into_c_string(plan.instantiation),
        waypoints: Box::into_raw(waypoints).cast::<ffi::Waypoint>(),
        n_waypoints,
    }
}

unsafe extern "C" fn evaluate_alternatives<P: MotionCostPlugin>(
    ctx: *mut c_void,
    call: *const ffi::Call,
    request: *const ffi::Request,
    set_out: *mut ffi::AnswerSet,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context and a request valid during the call.
        let (context, request) = unsafe { (context::<P>(ctx)?, request_arg(request)?) };
        if set_out.is_null() {
            return Err("the host passed a null answer set".to_owned());
        }
        // SAFETY: the call is valid during this function.
        let set = unsafe {
            with_call(call, |call| {
                context.plugin.evaluate_alternatives(call, &request)
            })?
        };
        let n_indirect = context.indirect.len();
        if let Some(bad) = set.items.iter().find(|a| a.values.len() != n_indirect) {
            return Err(format!(
                "evaluate_alternatives returned an alternative of {} values for {n_indirect} indirect fluents",
                bad.values.len()
            ));
        }
        let alternatives: Box<[ffi::Alternative]> = set
            .items
            .into_iter()
            .map(|a| into_ffi_alternative(a.feasible, a.values, a.state, a.motion_plan))
            .collect();
        let n_alternatives = alternatives.len();
        let complete = set.complete;
        write_out(
            set_out,
            ffi::AnswerSet {
                alternatives: Box::into_raw(alternatives).cast::<ffi::Alternative>(),
                n_alternatives,
                omitted_bound: if complete {
                    f64::INFINITY
                } else {
                    set.omitted_bound
                },
                complete: u8::from(complete),
                plugin_data: std::ptr::null_mut(),
            },
            "answer set",
        )
    })
}

unsafe extern "C" fn free_answer_set(set: *mut ffi::AnswerSet) {
    if set.is_null() {
        return;
    }
    // SAFETY: the host passes back the set `evaluate_alternatives` filled, exactly once.
    let set = unsafe { &mut *set };
    if set.alternatives.is_null() {
        return;
    }
    // SAFETY: from a boxed slice of exactly `n_alternatives` entries.
    let alternatives = unsafe {
        Box::from_raw(std::ptr::slice_from_raw_parts_mut(
            set.alternatives,
            set.n_alternatives,
        ))
    };
    for mut a in alternatives {
        // SAFETY: from `into_ffi_alternative`, released once here.
        unsafe { free_alternative(&mut a) };
    }
    set.alternatives = std::ptr::null_mut();
    set.n_alternatives = 0;
}

/// An outcome as the C ABI hands it out: every pointer a boxed allocation of this SDK,
/// released by [`free_alternative`]. `values` has one entry per indirect fluent (checked
/// by the caller).
fn into_ffi_alternative(
    feasible: bool,
    values: Vec<f64>,
    state: Vec<u8>,
    motion_plan: Option<MotionPlan>,
) -> ffi::Alternative {
    let n_values = values.len();
    ffi::Alternative {
        values: Box::into_raw(values.into_boxed_slice()).cast::<f64>(),
        n_values,
        state: into_buffer(state),
        motion_plan: motion_plan.map_or_else(empty_motion_plan, into_ffi_motion_plan),
        feasible: u8::from(feasible),
    }
}

/// Release what [`into_ffi_alternative`] allocated.
///
/// # Safety
/// `a` came from [`into_ffi_alternative`] and is released once.
unsafe fn free_alternative(a: &mut ffi::Alternative) {
    if !a.values.is_null() {
        // SAFETY: from a boxed slice of exactly `n_values` doubles.
        drop(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(a.values, a.n_values)) });
        a.values = std::ptr::null_mut();
    }
    // SAFETY: from `into_buffer` and `into_ffi_motion_plan`, released once here.
    unsafe {
        free_buffer(a.state.data, a.state.len);
        free_motion_plan(&mut a.motion_plan);
    }
    a.state = ffi::Buffer {
        data: std::ptr::null_mut(),
        len: 0,
    };
}

unsafe extern "C" fn evaluate_steps<P: MotionCostPlugin>(
    ctx: *mut c_void,
    call: *const ffi::Call,
    request: *const ffi::Request,
    set_out: *mut ffi::StepSet,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context and a request valid during the call.
        let (context, request) = unsafe { (context::<P>(ctx)?, request_arg(request)?) };
        if set_out.is_null() {
            return Err("the host passed a null step set".to_owned());
        }
        // SAFETY: the call is valid during this function.
        let steps =
            unsafe { with_call(call, |call| context.plugin.evaluate_steps(call, &request))? };
        let Some(steps) = steps else {
            return write_out(
                set_out,
                ffi::StepSet {
                    steps: std::ptr::null_mut(),
                    n_steps: 0,
                    stepwise: 0,
                    plugin_data: std::ptr::null_mut(),
                },
                "step set",
            );
        };
        let n_indirect = context.indirect.len();
        if let Some(bad) = steps.iter().find(|s| s.values.len() != n_indirect) {
            return Err(format!(
                "evaluate_steps returned a step of {} values for {n_indirect} indirect fluents",
                bad.values.len()
            ));
        }
        let steps: Box<[ffi::Step]> = steps
            .into_iter()
            .map(|s| ffi::Step {
                outcome: into_ffi_alternative(s.feasible, s.values, s.state, s.motion_plan),
                remaining_bound: s.remaining_bound,
                finished: u8::from(s.finished),
            })
            .collect();
        let n_steps = steps.len();
        write_out(
            set_out,
            ffi::StepSet {
                steps: Box::into_raw(steps).cast::<ffi::Step>(),
                n_steps,
                stepwise: 1,
                plugin_data: std::ptr::null_mut(),
            },
            "step set",
        )
    })
}

unsafe extern "C" fn free_step_set(set: *mut ffi::StepSet) {
    if set.is_null() {
        return;
    }
    // SAFETY: the host passes back the set `evaluate_steps` filled, exactly once.
    let set = unsafe { &mut *set };
    if set.steps.is_null() {
        return;
    }
    // SAFETY: from a boxed slice of exactly `n_steps` entries.
    let steps =
        unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(set.steps, set.n_steps)) };
    for mut step in steps {
        // SAFETY: from `into_ffi_alternative`, released once here.
        unsafe { free_alternative(&mut step.outcome) };
    }
    set.steps = std::ptr::null_mut();
    set.n_steps = 0;
}

/// What a [`ffi::StepFamily`] of this SDK points into: the values and states of every
/// step in one allocation each (a family is answered per expansion of the task search),
/// the steps, the bounds and the counts; `plugin_data` owns it, and
/// [`free_step_family`] drops it (and each step's motion plan, allocated apart).
struct FamilyArena {
    /// Owned for the steps' `values` pointers (read through them, never by name). A `Vec`,
    /// not a `Box<[f64]>`: moving a box into the arena would assert unique access to its
    /// buffer and so invalidate the pointers into it, under Rust's aliasing rules.
    _values: Vec<f64>,
    /// Owned for the steps' `state` pointers (a `Vec` for the same reason).
    _states: Vec<u8>,
    walks: Box<[ffi::Step]>,
    finished: Box<[ffi::Step]>,
    bounds: Box<[f64]>,
    counts: Box<[usize]>,
}

/// `values` as a pointer into an arena (null when empty).
fn arena_ptr<T>(items: &mut [T]) -> *mut T {
    if items.is_empty() {
        std::ptr::null_mut()
    } else {
        items.as_mut_ptr()
    }
}

/// `base + offset` as a pointer to `len` items of an arena buffer (null when `len` is 0).
///
/// # Safety
/// `offset + len` is at most the length of the buffer `base` starts.
unsafe fn offset_ptr<T>(base: *mut T, offset: usize, len: usize) -> *mut T {
    if len == 0 {
        std::ptr::null_mut()
    } else {
        // SAFETY: within the buffer, by the caller's promise.
        unsafe { base.add(offset) }
    }
}

/// The arena of a family: every step's values and state copied into two buffers, the
/// steps pointing into them.
fn family_arena(family: StepFamily) -> Box<FamilyArena> {
    let all = || family.walks.iter().chain(&family.finished);
    let mut values: Vec<f64> = all().flat_map(|s| s.values.iter().copied()).collect();
    let mut states: Vec<u8> = all().flat_map(|s| s.state.iter().copied()).collect();
    // One base pointer per buffer, taken without making a reference to the buffer (as
    // `Vec::as_mut_ptr` guarantees), so that no later borrow invalidates the pointers
    // derived from it.
    let (values_base, states_base) = (values.as_mut_ptr(), states.as_mut_ptr());
    let (mut v, mut b) = (0, 0);
    let mut convert = |s: Step, finished: bool| {
        let (n_values, len) = (s.values.len(), s.state.len());
        let step = ffi::Step {
            outcome: ffi::Alternative {
                // SAFETY (both): `v + n_values` and `b + len` are within their buffers,
                // whose lengths are the steps' lengths summed.
                values: unsafe { offset_ptr(values_base, v, n_values) },
                n_values,
                state: ffi::Buffer {
                    data: unsafe { offset_ptr(states_base, b, len) },
                    len,
                },
                motion_plan: s
                    .motion_plan
                    .map_or_else(empty_motion_plan, into_ffi_motion_plan),
                feasible: u8::from(s.feasible),
            },
            remaining_bound: if finished { 0.0 } else { s.remaining_bound },
            finished: u8::from(finished),
        };
        v += n_values;
        b += len;
        step
    };
    let walks: Box<[ffi::Step]> = family
        .walks
        .into_iter()
        .map(|s| convert(s, false))
        .collect();
    let finished: Box<[ffi::Step]> = family
        .finished
        .into_iter()
        .map(|s| convert(s, true))
        .collect();
    Box::new(FamilyArena {
        _values: values,
        _states: states,
        walks,
        finished,
        bounds: family.bounds.into_boxed_slice(),
        counts: family.finished_counts.into_boxed_slice(),
    })
}

unsafe extern "C" fn evaluate_step_family<P: MotionCostPlugin>(
    ctx: *mut c_void,
    calls: *const ffi::Call,
    n_calls: usize,
    requests: *const ffi::Request,
    family_out: *mut ffi::StepFamily,
    error_out: *mut *mut c_char,
) -> i32 {
    guard(error_out, || {
        // SAFETY: the host passes a live context.
        let context = unsafe { context::<P>(ctx)? };
        if family_out.is_null() {
            return Err("the host passed a null step family".to_owned());
        }
        if n_calls == 0 || calls.is_null() || requests.is_null() {
            return Err(format!(
                "the host passed {n_calls} calls (null calls or requests, or none)"
            ));
        }
        // SAFETY: `n_calls` calls and requests valid during the call (ABI contract).
        let (raw_calls, raw_requests) = unsafe {
            (
                std::slice::from_raw_parts(calls, n_calls),
                std::slice::from_raw_parts(requests, n_calls),
            )
        };
        let requests = raw_requests
            .iter()
            // SAFETY: each request is valid during the call.
            .map(|r| unsafe { request_arg(r) })
            .collect::<Result<Vec<_>, _>>()?;
        // The calls' strings, decoded once each (the pointers are valid during the call).
        let mut decoded = Vec::with_capacity(n_calls);
        for raw in raw_calls {
            // SAFETY: the pointers inside a call are valid for the call (ABI contract).
            decoded.push(unsafe {
                (
                    str_arg(raw.action, "action name")?,
                    str_array(raw.args, raw.n_args, "argument")?,
                    str_array(raw.trigger_args, raw.n_trigger_args, "trigger argument")?,
                    byte_arg(raw.state, raw.state_len, "state")?,
                    raw.is_heuristic != 0,
                )
            });
        }
        let calls: Vec<Call<'_>> = decoded
            .iter()
            .map(|(action, args, trigger_args, state, is_heuristic)| Call {
                action,
                args,
                trigger_args,
                state,
                is_heuristic: *is_heuristic,
            })
            .collect();
        let Some(family) = context.plugin.evaluate_step_family(&calls, &requests)? else {
            return write_out(
                family_out,
                ffi::StepFamily {
                    walks: std::ptr::null_mut(),
                    n_walks: 0,
                    bounds: std::ptr::null_mut(),
                    n_bounds: 0,
                    finished: std::ptr::null_mut(),
                    n_finished: 0,
                    finished_counts: std::ptr::null_mut(),
                    n_counts: 0,
                    stepwise: 0,
                    plugin_data: std::ptr::null_mut(),
                },
                "step family",
            );
        };
        let n_indirect = context.indirect.len();
        if let Some(bad) = family
            .walks
            .iter()
            .chain(&family.finished)
            .find(|s| s.values.len() != n_indirect)
        {
            return Err(format!(
                "evaluate_step_family returned a step of {} values for {n_indirect} indirect fluents",
                bad.values.len()
            ));
        }
        if let Some(w) = family.walks.iter().position(|s| s.finished) {
            return Err(format!(
                "evaluate_step_family returned step in progress {w} marked finished"
            ));
        }
        if let Some(f) = family.finished.iter().position(|s| !s.finished) {
            return Err(format!(
                "evaluate_step_family returned finished step {f} not marked finished"
            ));
        }
        let mut arena = family_arena(family);
        let out = ffi::StepFamily {
            walks: arena_ptr(&mut arena.walks),
            n_walks: arena.walks.len(),
            bounds: arena_ptr(&mut arena.bounds),
            n_bounds: arena.bounds.len(),
            finished: arena_ptr(&mut arena.finished),
            n_finished: arena.finished.len(),
            finished_counts: arena_ptr(&mut arena.counts),
            n_counts: arena.counts.len(),
            stepwise: 1,
            plugin_data: Box::into_raw(arena).cast::<c_void>(),
        };
        if let Err(e) = write_out(family_out, out, "step family") {
            // SAFETY: the arena was just leaked into `out.plugin_data`; reclaimed once.
            drop(unsafe { Box::from_raw(out.plugin_data.cast::<FamilyArena>()) });
            return Err(e);
        }
        Ok(())
    })
}

unsafe extern "C" fn free_step_family(family: *mut ffi::StepFamily) {
    if family.is_null() {
        return;
    }
    // SAFETY: the host passes back the family `evaluate_step_family` filled, exactly once.
    let family = unsafe { &mut *family };
    if family.plugin_data.is_null() {
        return;
    }
    // SAFETY: from `Box::into_raw` in `evaluate_step_family`, released once here.
    let mut arena = unsafe { Box::from_raw(family.plugin_data.cast::<FamilyArena>()) };
    for step in arena.walks.iter_mut().chain(arena.finished.iter_mut()) {
        // SAFETY: from `into_ffi_motion_plan` (or empty), released once here.
        unsafe { free_motion_plan(&mut step.outcome.motion_plan) };
    }
    drop(arena);
    *family = ffi::StepFamily {
        walks: std::ptr::null_mut(),
        n_walks: 0,
        bounds: std::ptr::null_mut(),
        n_bounds: 0,
        finished: std::ptr::null_mut(),
        n_finished: 0,
        finished_counts: std::ptr::null_mut(),
        n_counts: 0,
        stepwise: 0,
        plugin_data: std::ptr::null_mut(),
    };
}

unsafe extern "C" fn free_buffer(data: *mut u8, len: usize) {
    if data.is_null() {
        return;
    }
    // SAFETY: `data`/`len` came from `into_buffer` (a boxed slice of exactly `len`).
    drop(unsafe { Box::from_raw(std::ptr::slice_from_raw_parts_mut(data, len)) });
}

unsafe extern "C" fn free_error(message: *mut c_char) {
    if message.is_null() {
        return;
    }
    // SAFETY: `message` came from `CString::into_raw` in `into_c_string`.
    drop(unsafe { CString::from_raw(message) });
}

unsafe extern "C" fn free_motion_plan(plan: *mut ffi::MotionPlan) {
    if plan.is_null() {
        return;
    }
    // SAFETY: the host passes back the plan `motion_plan` filled, exactly once.
    let plan = unsafe { &mut *plan };
    if !plan.instantiation.is_null() {
        // SAFETY: from `CString::into_raw`.
        drop(unsafe { CString::from_raw(plan.instantiation) });
        plan.instantiation = std::ptr::null_mut();
    }
    if !plan.waypoints.is_null() {
        // SAFETY: from a boxed slice of exactly `n_waypoints` entries.
        drop(unsafe {
            Box::from_raw(std::ptr::slice_from_raw_parts_mut(
                plan.waypoints,
                plan.n_waypoints,
            ))
        });
        plan.waypoints = std::ptr::null_mut();
        plan.n_waypoints = 0;
    }
}

/// Export a [`MotionCostPlugin`] from a `cdylib`: defines the entry symbol
/// `tmpnav_plugin_v1` (the C contract) and `tmpnav_plugin_v1_rust_layout` (abi_stable's
/// description of the types, so the host can refuse a plugin built against another
/// layout). Use it once per library:
///
/// ```text
/// tmpnav_abi::export_plugin!(MyPlugin);
/// ```
#[macro_export]
macro_rules! export_plugin {
    ($plugin:ty) => {
        $crate::__export_plugin_with_layout!($plugin, $crate::ffi::RustLayout::CURRENT);
    };
}

/// Not part of the API: [`export_plugin!`] with a chosen layout description (the host's
/// tests use it to build a plugin that lies about its layout).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_plugin_with_layout {
    ($plugin:ty, $layout:expr) => {
        const _: () = {
            static TABLE: $crate::ffi::PluginTable = $crate::sdk::table::<$plugin>();

            /// The plugin's entry point (ABI 1).
            #[unsafe(no_mangle)]
            pub extern "C" fn tmpnav_plugin_v1() -> *const $crate::ffi::PluginTable {
                &TABLE
            }

            /// abi_stable's description of this plugin's view of the ABI types.
            #[unsafe(no_mangle)]
            pub static tmpnav_plugin_v1_rust_layout: $crate::ffi::RustLayout = $layout;
        };
    };
}
