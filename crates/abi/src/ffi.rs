//! The `#[repr(C)]` types of ABI 1.4, field for field the types of
//! `include/tmpnav_plugin.h` (a test compiles the header and compares every `sizeof` and
//! `offsetof` with these), and in [`v1_0`], [`v1_1`], [`v1_2`] and [`v1_3`] the tables of
//! ABI 1.0, 1.1, 1.2 and 1.3, frozen, which the host still reads (a test compares each
//! with a copy of its header).
//!
//! ABI 1.1 adds *alternatives*: `evaluate_alternatives` answers a call with an
//! [`AnswerSet`], several [`Alternative`]s each with its own indirect values,
//! feasibility, successor state and motion plan, of which the task planner makes one
//! successor each. The host asks with a [`Request`] (the weight of each indirect fluent
//! in the action's cost, a floor and a ceiling on that weighted cost); the set says a
//! lower bound on the weighted cost of whatever it left out (`omitted_bound`) and whether
//! it left out nothing (`complete`).
//!
//! ABI 1.2 adds *stepwise actions*: `evaluate_steps` answers a call with a [`StepSet`],
//! the next [`Step`]s of the action (for a navigation action: one roadmap edge further),
//! each an outcome as an alternative is, plus a lower bound on the weighted cost still to
//! come and whether the action ends with it. The task search makes every feasible step a
//! node; one in progress continues only the same call, from the step's state. A set that
//! says it is not stepwise sends the host to `evaluate_alternatives` / `evaluate`.
//!
//! ABI 1.3 adds *dominance bounds*: `dominance_bounds` answers a state with `n` numbers
//! `lo` and `n` numbers `hi` such that `dominates(a, b)` says yes only if `lo_a[i] <=
//! hi_b[i]` for every `i` (and says no whenever that fails), so that a host can rule out
//! most pairs of stored states without calling `dominates` ([`DominanceBoundsFn`]).
//!
//! ABI 1.4 adds *step families*: `evaluate_step_family` answers several calls of one
//! action from one state (they differ in their arguments: the target) in one
//! [`StepFamily`]: the steps in progress once, with one remaining bound per call for
//! each, and per call its finished steps; what `evaluate_steps` would answer for each
//! call, without building, copying and checking the shared steps once per call
//! ([`EvaluateStepFamilyFn`]).
//!
//! Version rules (also written in the header): a host reads tables of its own major and
//! of any minor up to its own; a table of minor `m` has exactly the size of minor `m`'s
//! table (checked, like every struct size the table declares), and the entries added
//! after `m` are absent (null). A table of another major, or of a newer minor, is refused
//! with a message naming both versions.
//!
//! Ownership is written on every pointer field. Three words are used throughout:
//! - **host-owned**: allocated by the host, valid for the duration of the one call it is
//!   passed to; the plugin must copy what it wants to keep.
//! - **plugin-owned, freed by the host**: allocated by the plugin, handed to the host,
//!   which releases it exactly once with the matching free function of the table
//!   (`free_buffer`, `free_error`, `free_motion_plan`); the plugin never touches it again.
//! - **plugin-owned, static / context lifetime**: allocated by the plugin and valid until
//!   the library is unloaded (static) or until `destroy(ctx)` (context); the host never
//!   frees it.

use abi_stable::StableAbi;
use std::ffi::{c_char, c_void};

pub mod v1_0;
pub mod v1_1;
pub mod v1_2;
pub mod v1_3;

/// Major version of the ABI. A host refuses a plugin whose major differs: a new major
/// is a new entry symbol (`tmpnav_plugin_v2`) and may change anything.
pub const ABI_MAJOR: u32 = 1;
/// Minor version of the ABI. A later minor only appends fields at the end of
/// [`PluginTable`]; a host accepts plugins whose minor is at most its own.
pub const ABI_MINOR: u32 = 4;

/// Name of the one symbol every plugin exports: `const tmpnav_plugin_table
/// *tmpnav_plugin_v1(void)`, returning a pointer to a static table.
pub const ENTRY_SYMBOL: &str = "tmpnav_plugin_v1";
/// Name of the extra symbol a plugin built with the Rust SDK exports: a static
/// [`RustLayout`] that lets the host check the plugin's view of these types with
/// abi_stable. C plugins do not have it.
pub const RUST_LAYOUT_SYMBOL: &str = "tmpnav_plugin_v1_rust_layout";

/// Return code of a call that succeeded.
pub const STATUS_OK: i32 = 0;
/// Return code of a call that failed; `*error_out` may then hold a message.
pub const STATUS_ERROR: i32 = 1;

/// Bit of [`PluginTable::flags`]: calls on one context may run concurrently.
pub const FLAG_THREAD_SAFE: u32 = 1;

/// [`Waypoint::node`] value meaning "no roadmap node".
pub const NO_NODE: u64 = u64::MAX;

/// `dominates` verdict: `a` does not dominate `b`.
pub const VERDICT_NO: i32 = 0;
/// `dominates` verdict: `a` dominates `b`.
pub const VERDICT_YES: i32 = 1;
/// `dominates` verdict: the plugin cannot tell.
pub const VERDICT_UNKNOWN: i32 = -1;

/// The `capacity` a host passes to `dominance_bounds` (ABI 1.3): at least this many
/// numbers per array (the header promises plugins at least 16).
pub const BOUNDS_CAPACITY: usize = 16;

/// One `key=value` parameter given to `create`.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Param {
    /// Host-owned NUL-terminated UTF-8 key, valid during `create`.
    pub key: *const c_char,
    /// Host-owned NUL-terminated UTF-8 value, valid during `create`.
    pub value: *const c_char,
}

/// A byte buffer handed from the plugin to the host (an attachment state or a key).
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Buffer {
    /// Plugin-owned, freed by the host with `free_buffer(data, len)` unless null. Null is
    /// allowed only with `len == 0`.
    pub data: *mut u8,
    /// Length in bytes.
    pub len: usize,
}

/// The fluents a context writes and reads, filled by `fluents`.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Fluents {
    /// Plugin-owned array of `n_indirect` NUL-terminated names, context lifetime.
    pub indirect: *const *const c_char,
    /// Number of indirect fluents (at least 1).
    pub n_indirect: usize,
    /// Plugin-owned NUL-terminated name of the trigger fluent, context lifetime.
    pub trigger: *const c_char,
}

/// One request: a grounded action applied in a search node.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Call {
    /// Host-owned NUL-terminated action name, valid during the call.
    pub action: *const c_char,
    /// Host-owned array of `n_args` NUL-terminated argument names, valid during the call.
    pub args: *const *const c_char,
    /// Number of action arguments.
    pub n_args: usize,
    /// Host-owned array of the trigger fluent's arguments (`from`, `to`), valid during
    /// the call.
    pub trigger_args: *const *const c_char,
    /// Number of trigger arguments.
    pub n_trigger_args: usize,
    /// Host-owned attachment state of the node, valid during the call. Null with
    /// `state_len == 0` for `lower_bound` (which must hold for any state).
    pub state: *const u8,
    /// Length of `state` in bytes.
    pub state_len: usize,
    /// 1 when the planner asks only to guide its heuristic, 0 otherwise.
    pub is_heuristic: u8,
}

/// The answer to `evaluate`.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Answer {
    /// Host-owned array of `n_values` doubles, pre-filled with NaN; the plugin writes the
    /// value of each indirect fluent, in the order of [`Fluents::indirect`].
    pub values: *mut f64,
    /// Number of entries in `values` (equals [`Fluents::n_indirect`]).
    pub n_values: usize,
    /// The successor's attachment state, set by the plugin (plugin-owned, freed by the
    /// host). Must be set even when the answer is infeasible (it is then discarded).
    pub state: Buffer,
    /// Set by the plugin: 1 when the motion is feasible, 0 when not.
    pub feasible: u8,
}

/// One waypoint of a motion plan.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Mean pose `(x, y, θ)`, metres and radians.
    pub pose: [f64; 3],
    /// Row-major 3×3 covariance of the pose.
    pub covariance: [f64; 9],
    /// Roadmap node id, or [`NO_NODE`].
    pub node: u64,
}

/// The motion plan behind an answer, filled by `motion_plan`.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct MotionPlan {
    /// Plugin-owned NUL-terminated label of the chosen goal instantiation (e.g. `c4#2`).
    pub instantiation: *mut c_char,
    /// Plugin-owned array of `n_waypoints` waypoints, start and goal included.
    pub waypoints: *mut Waypoint,
    /// Number of waypoints.
    pub n_waypoints: usize,
}

/// What the host asks of `evaluate_alternatives` (ABI 1.1), besides the call.
///
/// The *weighted cost* of an alternative is `Σ_i cost_weights[i] · values[i]`: what
/// taking it adds to the plan's metric through the indirect fluents.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Request {
    /// Host-owned array of `n_weights` weights, one per indirect fluent in the order of
    /// [`Fluents::indirect`], valid during the call. Null with `n_weights == 0` when the
    /// host cannot weigh the values (the action's cost is not a non-negative linear
    /// combination of them); `floor` and `ceiling` are then 0 and infinity.
    pub cost_weights: *const f64,
    /// Number of weights: 0 or [`Fluents::n_indirect`].
    pub n_weights: usize,
    /// Alternatives of weighted cost below `floor` may be left out (the host has them
    /// from an earlier answer set of the same call, whose `omitted_bound` it passes here).
    /// 0 asks from the cheapest.
    pub floor: f64,
    /// Alternatives of weighted cost above `ceiling` may be left out (the host will not
    /// use them). `INFINITY` asks for all of them.
    pub ceiling: f64,
    /// 1: fill every alternative's motion plan (the host shows it); 0: motion plans may
    /// be left empty (during the search). It must not change which alternatives are
    /// returned, their order or their values: the host asks the search's call again with 1
    /// to show the alternative a plan took.
    pub want_motion_plans: u8,
}

/// One outcome of an action (ABI 1.1): an element of an [`AnswerSet`].
///
/// Everything it points to belongs to the answer set and is released with it by
/// `free_answer_set`; the host releases nothing of it one by one.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Alternative {
    /// Plugin-owned (released with the set) array of `n_values` doubles: the value of
    /// each indirect fluent, in the order of [`Fluents::indirect`]; finite and
    /// non-negative when feasible.
    pub values: *mut f64,
    /// Number of values; must equal [`Fluents::n_indirect`].
    pub n_values: usize,
    /// The successor's attachment state, plugin-owned and released with the set (not with
    /// `free_buffer`). Null only with `len == 0`.
    pub state: Buffer,
    /// The motion plan of this alternative, plugin-owned and released with the set (not
    /// with `free_motion_plan`). Empty (null instantiation, no waypoints) when the request
    /// did not ask for motion plans or the plugin has none.
    pub motion_plan: MotionPlan,
    /// 1 feasible, 0 not (the host skips an infeasible alternative).
    pub feasible: u8,
}

/// The answer to `evaluate_alternatives` (ABI 1.1). The struct is host-owned; what it
/// points to is plugin-owned and released by the host, exactly once, with
/// `free_answer_set(set)` (also after an error return, when the plugin filled it).
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct AnswerSet {
    /// Plugin-owned (released with `free_answer_set`) array of `n_alternatives`
    /// alternatives. None (or none feasible): the action is infeasible from this state.
    pub alternatives: *mut Alternative,
    /// Number of alternatives.
    pub n_alternatives: usize,
    /// A lower bound on the weighted cost of every alternative of this call that is not
    /// in the set (with weights: the request's `cost_weights`). `INFINITY` when nothing
    /// was left out. Must not be below the request's `floor`.
    pub omitted_bound: f64,
    /// 1 when the set holds every alternative of weighted cost at least `floor` (nothing
    /// was left out, not even above the ceiling); `omitted_bound` is then `INFINITY`.
    pub complete: u8,
    /// Plugin-owned, opaque: whatever `free_answer_set` needs (the host never reads it).
    pub plugin_data: *mut c_void,
}

/// One step of an action the plugin plans stepwise (ABI 1.2): an element of a
/// [`StepSet`].
///
/// Everything it points to belongs to the step set and is released with it by
/// `free_step_set`; the host releases nothing of it one by one.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct Step {
    /// Values, state, motion plan and feasibility, as an [`Alternative`]'s (released with
    /// the set). A finished step's values are what the action's end effects read; a step
    /// in progress has the values so far, whose weighted cost (the request's weights) is
    /// the cost so far and never decreases from one step to the next. The state is the
    /// successor's when finished, else the state the action continues from (the next
    /// call's state). With `want_motion_plans` the motion plan is this step's motion alone
    /// (the host concatenates them).
    pub outcome: Alternative,
    /// An admissible lower bound on the weighted cost (the request's weights) the action
    /// still adds after this step; 0 when finished. Finite and non-negative.
    pub remaining_bound: f64,
    /// 1: the action ends with this step; 0: it continues from `outcome.state`.
    pub finished: u8,
}

/// The answer to `evaluate_steps` (ABI 1.2). The struct is host-owned and zeroed by the
/// host; what it points to is plugin-owned and released by the host, exactly once, with
/// `free_step_set(set)` (also after an error return).
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct StepSet {
    /// Plugin-owned (released with `free_step_set`) array of `n_steps` steps.
    pub steps: *mut Step,
    /// Number of steps.
    pub n_steps: usize,
    /// 1: the call is answered stepwise (`steps` may be empty: no step is possible); 0:
    /// not stepwise (`n_steps` 0), the host asks `evaluate_alternatives` / `evaluate`.
    pub stepwise: u8,
    /// Plugin-owned, opaque: whatever `free_step_set` needs (the host never reads it).
    pub plugin_data: *mut c_void,
}

/// The answer to `evaluate_step_family` (ABI 1.4): the steps of `n_calls` calls of one
/// action from one state, which differ only in their arguments (the target). The struct
/// is host-owned and zeroed by the host; what it points to is plugin-owned and released
/// by the host, exactly once, with `free_step_family(family)` (also after an error
/// return).
///
/// It stands for `n_calls` answers of `evaluate_steps`: call `c`'s steps in progress are
/// `walks` in order, each with the remaining bound `bounds[c * n_walks + w]` instead of
/// its own `remaining_bound` (which the host does not read), and its finished steps are
/// the `finished_counts[c]` entries of `finished` after those of the calls before it, in
/// order. The positions of a call's steps of each kind (in progress, finished) are those
/// `evaluate_steps` gives them.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct StepFamily {
    /// Plugin-owned (released with `free_step_family`) array of `n_walks` steps in
    /// progress (`finished` 0), the same for every call.
    pub walks: *mut Step,
    /// Number of steps in progress.
    pub n_walks: usize,
    /// Plugin-owned (released with the family) array of `n_bounds` doubles, row-major by
    /// call: the remaining bound of walk `w` under call `c` at `c * n_walks + w`, by the
    /// rules of [`Step::remaining_bound`] (non-negative, `INFINITY` where that call's
    /// action cannot end from there).
    pub bounds: *mut f64,
    /// Number of bounds: `n_calls * n_walks`.
    pub n_bounds: usize,
    /// Plugin-owned (released with the family) array of `n_finished` finished steps
    /// (`finished` 1, remaining bound 0) of every call, those of call 0 first.
    pub finished: *mut Step,
    /// Number of finished steps: the sum of `finished_counts`.
    pub n_finished: usize,
    /// Plugin-owned (released with the family) array of `n_counts` counts: how many of
    /// `finished` belong to each call, in call order.
    pub finished_counts: *mut usize,
    /// Number of counts: `n_calls`.
    pub n_counts: usize,
    /// 1: answered as a family; 0: not (every count and pointer 0 or null): the host asks
    /// `evaluate_steps` of each call instead.
    pub stepwise: u8,
    /// Plugin-owned, opaque: whatever `free_step_family` needs (the host never reads it).
    pub plugin_data: *mut c_void,
}

/// `create`: build a context from parameters and the scenario text.
pub type CreateFn = unsafe extern "C" fn(
    params: *const Param,
    n_params: usize,
    scenario: *const c_char,
    scenario_len: usize,
    ctx_out: *mut *mut c_void,
    error_out: *mut *mut c_char,
) -> i32;
/// `destroy`: release a context.
pub type DestroyFn = unsafe extern "C" fn(ctx: *mut c_void);
/// `fluents`: the names of the indirect fluents and of the trigger fluent.
pub type FluentsFn =
    unsafe extern "C" fn(ctx: *mut c_void, out: *mut Fluents, error_out: *mut *mut c_char) -> i32;
/// `initial_state`: the attachment state of the initial search node.
pub type InitialStateFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    state_out: *mut Buffer,
    error_out: *mut *mut c_char,
) -> i32;
/// `evaluate`: answer one call.
pub type EvaluateFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    call: *const Call,
    answer: *mut Answer,
    error_out: *mut *mut c_char,
) -> i32;
/// `lower_bound`: a bound of each indirect fluent from any state.
pub type LowerBoundFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    call: *const Call,
    values_out: *mut f64,
    n_values: usize,
    known_out: *mut u8,
    error_out: *mut *mut c_char,
) -> i32;
/// `dominates`: whether state `a` dominates state `b`.
pub type DominatesFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    a: *const u8,
    a_len: usize,
    b: *const u8,
    b_len: usize,
    verdict_out: *mut i32,
    error_out: *mut *mut c_char,
) -> i32;
/// `state_key`: a key identifying equal states.
pub type StateKeyFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    state: *const u8,
    state_len: usize,
    key_out: *mut Buffer,
    error_out: *mut *mut c_char,
) -> i32;
/// `motion_plan`: the motion behind the answer to a call.
pub type MotionPlanFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    call: *const Call,
    plan_out: *mut MotionPlan,
    has_plan_out: *mut u8,
    error_out: *mut *mut c_char,
) -> i32;
/// `evaluate_alternatives` (ABI 1.1): answer one call with every outcome.
pub type EvaluateAlternativesFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    call: *const Call,
    request: *const Request,
    set_out: *mut AnswerSet,
    error_out: *mut *mut c_char,
) -> i32;
/// `free_answer_set` (ABI 1.1): release what an [`AnswerSet`] points to (not the struct
/// itself, which the host owns).
pub type FreeAnswerSetFn = unsafe extern "C" fn(set: *mut AnswerSet);
/// `dominance_key` (ABI 1.1): the class of states `dominates` compares a state with.
pub type DominanceKeyFn = StateKeyFn;
/// `evaluate_steps` (ABI 1.2): the next steps of a call's action.
pub type EvaluateStepsFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    call: *const Call,
    request: *const Request,
    set_out: *mut StepSet,
    error_out: *mut *mut c_char,
) -> i32;
/// `free_step_set` (ABI 1.2): release what a [`StepSet`] points to (not the struct
/// itself, which the host owns).
pub type FreeStepSetFn = unsafe extern "C" fn(set: *mut StepSet);
/// `dominance_bounds` (ABI 1.3): numbers that bound `dominates` from outside. Writes
/// `n <= capacity` doubles to `lo_out` and to `hi_out` (both host-owned arrays of
/// `capacity` doubles, valid during the call) and `n` to `*count_out`, such that
/// `dominates(a, b)` answers yes only if `lo_a[i] <= hi_b[i]` for every `i < n`, and
/// answers no (never "cannot tell") whenever `lo_a[i] > hi_b[i]` for some `i`; `n` may be
/// 0 (no bounds for this state). The host compares only bounds of equal `n`; NaN is
/// refused.
pub type DominanceBoundsFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    state: *const u8,
    state_len: usize,
    lo_out: *mut f64,
    hi_out: *mut f64,
    capacity: usize,
    count_out: *mut usize,
    error_out: *mut *mut c_char,
) -> i32;
/// `evaluate_step_family` (ABI 1.4): the steps of `n_calls` calls (host-owned array,
/// `n_calls >= 1`, valid during the call) of one action from one state, each with its
/// request (host-owned array of `n_calls`), into `*family_out` (host-owned, zeroed): see
/// [`StepFamily`]. The host asks it only for calls of the same `action` and the same
/// `state` bytes, each of which `evaluate_steps` has answered stepwise; the answer must be
/// what `evaluate_steps` would answer for each call with its request.
pub type EvaluateStepFamilyFn = unsafe extern "C" fn(
    ctx: *mut c_void,
    calls: *const Call,
    n_calls: usize,
    requests: *const Request,
    family_out: *mut StepFamily,
    error_out: *mut *mut c_char,
) -> i32;
/// `free_step_family` (ABI 1.4): release what a [`StepFamily`] points to (not the struct
/// itself, which the host owns).
pub type FreeStepFamilyFn = unsafe extern "C" fn(family: *mut StepFamily);
/// `free_buffer`: release a [`Buffer`]'s data.
pub type FreeBufferFn = unsafe extern "C" fn(data: *mut u8, len: usize);
/// `free_error`: release an error message.
pub type FreeErrorFn = unsafe extern "C" fn(message: *mut c_char);
/// `free_motion_plan`: release what a [`MotionPlan`] points to (not the struct itself,
/// which the host owns).
pub type FreeMotionPlanFn = unsafe extern "C" fn(plan: *mut MotionPlan);

/// The table the entry symbol returns: constants first, then the entry points.
///
/// The table itself is plugin-owned with static lifetime (valid until the library is
/// unloaded); the host never writes to it.
///
/// The function pointer types are spelled out in each field rather than through the
/// aliases above: abi_stable's derive records a function pointer's signature only when
/// it sees the `fn(..)` type itself.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct PluginTable {
    /// [`ABI_MAJOR`] the plugin was built for. Always the first field, in every version.
    pub abi_major: u32,
    /// [`ABI_MINOR`] the plugin was built for. Always the second field.
    pub abi_minor: u32,
    /// `sizeof(tmpnav_plugin_table)` as the plugin sees it.
    pub size_of_table: u32,
    /// `sizeof(tmpnav_param)`.
    pub size_of_param: u32,
    /// `sizeof(tmpnav_buffer)`.
    pub size_of_buffer: u32,
    /// `sizeof(tmpnav_fluents)`.
    pub size_of_fluents: u32,
    /// `sizeof(tmpnav_call)`.
    pub size_of_call: u32,
    /// `sizeof(tmpnav_answer)`.
    pub size_of_answer: u32,
    /// `sizeof(tmpnav_waypoint)`.
    pub size_of_waypoint: u32,
    /// `sizeof(tmpnav_motion_plan)`.
    pub size_of_motion_plan: u32,
    /// Bit set of `FLAG_*` constants ([`FLAG_THREAD_SAFE`]).
    pub flags: u32,
    /// Zero; keeps the pointers below 8-byte aligned without implicit padding.
    pub reserved: u32,
    /// Plugin-owned static NUL-terminated plugin name (what `--plugin` names).
    pub name: *const c_char,
    /// Plugin-owned static NUL-terminated plugin version (e.g. `0.1.0`).
    pub version: *const c_char,
    /// Plugin-owned static NUL-terminated one-line description.
    pub description: *const c_char,
    /// Required.
    pub create: Option<
        unsafe extern "C" fn(
            params: *const Param,
            n_params: usize,
            scenario: *const c_char,
            scenario_len: usize,
            ctx_out: *mut *mut c_void,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Required.
    pub destroy: Option<unsafe extern "C" fn(ctx: *mut c_void)>,
    /// Required.
    pub fluents: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            out: *mut Fluents,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Required.
    pub initial_state: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state_out: *mut Buffer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Required.
    pub evaluate: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            answer: *mut Answer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional (null: no bound known).
    pub lower_bound: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            values_out: *mut f64,
            n_values: usize,
            known_out: *mut u8,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional (null: cannot tell).
    pub dominates: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            a: *const u8,
            a_len: usize,
            b: *const u8,
            b_len: usize,
            verdict_out: *mut i32,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional (null: the state bytes are the key).
    pub state_key: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state: *const u8,
            state_len: usize,
            key_out: *mut Buffer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional (null: no motion plans to show).
    pub motion_plan: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            plan_out: *mut MotionPlan,
            has_plan_out: *mut u8,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Required.
    pub free_buffer: Option<unsafe extern "C" fn(data: *mut u8, len: usize)>,
    /// Required.
    pub free_error: Option<unsafe extern "C" fn(message: *mut c_char)>,
    /// Optional, required when `motion_plan` is set.
    pub free_motion_plan: Option<unsafe extern "C" fn(plan: *mut MotionPlan)>,

    // ABI 1.1: appended, absent (read as null) in a table of minor 0.
    /// `sizeof(tmpnav_request)` (1.1).
    pub size_of_request: u32,
    /// `sizeof(tmpnav_alternative)` (1.1).
    pub size_of_alternative: u32,
    /// `sizeof(tmpnav_answer_set)` (1.1).
    pub size_of_answer_set: u32,
    /// Zero (1.1); keeps the pointers below 8-byte aligned without implicit padding.
    pub reserved_1_1: u32,
    /// Optional (1.1; null: the host asks `evaluate` and takes its answer as the one
    /// alternative).
    pub evaluate_alternatives: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            request: *const Request,
            set_out: *mut AnswerSet,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional, required when `evaluate_alternatives` is set (1.1).
    pub free_answer_set: Option<unsafe extern "C" fn(set: *mut AnswerSet)>,
    /// Optional (1.1; null: every state in one class). A key such that `dominates(a, b)`
    /// can answer yes only when `a`'s key equals `b`'s: the host asks `dominates` only
    /// between states of equal keys (the belief plugins: roadmap node and arrival
    /// heading). Into `*key_out`, plugin-owned, freed by the host with `free_buffer`.
    pub dominance_key: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state: *const u8,
            state_len: usize,
            key_out: *mut Buffer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,

    // ABI 1.2: appended, absent (read as null) in a table of minor 0 or 1.
    /// `sizeof(tmpnav_step)` (1.2).
    pub size_of_step: u32,
    /// `sizeof(tmpnav_step_set)` (1.2).
    pub size_of_step_set: u32,
    /// Optional (1.2; null: no call is planned stepwise). The next steps of the call's
    /// action into `*set_out` (host-owned, zeroed): see [`Step`] and [`StepSet`].
    pub evaluate_steps: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            request: *const Request,
            set_out: *mut StepSet,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional, required when `evaluate_steps` is set (1.2).
    pub free_step_set: Option<unsafe extern "C" fn(set: *mut StepSet)>,

    // ABI 1.3: appended, absent (read as null) in a table of minor 0, 1 or 2.
    /// `sizeof(double)` (1.3): the element of `dominance_bounds`' arrays.
    pub size_of_bound: u32,
    /// Zero (1.3); keeps the pointer below 8-byte aligned without implicit padding.
    pub reserved_1_3: u32,
    /// Optional (1.3; null: no bounds, the host asks `dominates` for every pair). See
    /// [`DominanceBoundsFn`] for the promise.
    pub dominance_bounds: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state: *const u8,
            state_len: usize,
            lo_out: *mut f64,
            hi_out: *mut f64,
            capacity: usize,
            count_out: *mut usize,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,

    // ABI 1.4: appended, absent (read as null) in a table of minor 0 to 3.
    /// `sizeof(tmpnav_step_family)` (1.4).
    pub size_of_step_family: u32,
    /// Zero (1.4); keeps the pointers below 8-byte aligned without implicit padding.
    pub reserved_1_4: u32,
    /// Optional (1.4; null: the host asks `evaluate_steps` per call). The steps of several
    /// calls of one action from one state in one answer: see [`EvaluateStepFamilyFn`].
    pub evaluate_step_family: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            calls: *const Call,
            n_calls: usize,
            requests: *const Request,
            family_out: *mut StepFamily,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    /// Optional, required when `evaluate_step_family` is set (1.4).
    pub free_step_family: Option<unsafe extern "C" fn(family: *mut StepFamily)>,
}

// SAFETY: the table is immutable after construction and holds only function pointers and
// pointers to static NUL-terminated strings, which any thread may read.
unsafe impl Sync for PluginTable {}

impl PluginTable {
    /// The size fields as this build of the SDK sees them, in the order of the table.
    pub const fn expected_sizes() -> [(&'static str, u32); 15] {
        let v1_3 = v1_3::PluginTable::expected_sizes();
        [
            ("tmpnav_plugin_table", size_u32::<PluginTable>()),
            v1_3[1],
            v1_3[2],
            v1_3[3],
            v1_3[4],
            v1_3[5],
            v1_3[6],
            v1_3[7],
            v1_3[8],
            v1_3[9],
            v1_3[10],
            v1_3[11],
            v1_3[12],
            v1_3[13],
            ("tmpnav_step_family", size_u32::<StepFamily>()),
        ]
    }

    /// The size fields as this table declares them, aligned with [`Self::expected_sizes`].
    pub const fn declared_sizes(&self) -> [u32; 15] {
        [
            self.size_of_table,
            self.size_of_param,
            self.size_of_buffer,
            self.size_of_fluents,
            self.size_of_call,
            self.size_of_answer,
            self.size_of_waypoint,
            self.size_of_motion_plan,
            self.size_of_request,
            self.size_of_alternative,
            self.size_of_answer_set,
            self.size_of_step,
            self.size_of_step_set,
            self.size_of_bound,
            self.size_of_step_family,
        ]
    }

    /// A 1.0 table as this version's table: the 1.1 to 1.4 entries absent, their
    /// sizes 0.
    pub const fn from_v1_0(old: &v1_0::PluginTable) -> PluginTable {
        PluginTable {
            abi_major: old.abi_major,
            abi_minor: old.abi_minor,
            size_of_table: old.size_of_table,
            size_of_param: old.size_of_param,
            size_of_buffer: old.size_of_buffer,
            size_of_fluents: old.size_of_fluents,
            size_of_call: old.size_of_call,
            size_of_answer: old.size_of_answer,
            size_of_waypoint: old.size_of_waypoint,
            size_of_motion_plan: old.size_of_motion_plan,
            flags: old.flags,
            reserved: old.reserved,
            name: old.name,
            version: old.version,
            description: old.description,
            create: old.create,
            destroy: old.destroy,
            fluents: old.fluents,
            initial_state: old.initial_state,
            evaluate: old.evaluate,
            lower_bound: old.lower_bound,
            dominates: old.dominates,
            state_key: old.state_key,
            motion_plan: old.motion_plan,
            free_buffer: old.free_buffer,
            free_error: old.free_error,
            free_motion_plan: old.free_motion_plan,
            size_of_request: 0,
            size_of_alternative: 0,
            size_of_answer_set: 0,
            reserved_1_1: 0,
            evaluate_alternatives: None,
            free_answer_set: None,
            dominance_key: None,
            size_of_step: 0,
            size_of_step_set: 0,
            evaluate_steps: None,
            free_step_set: None,
            size_of_bound: 0,
            reserved_1_3: 0,
            dominance_bounds: None,
            size_of_step_family: 0,
            reserved_1_4: 0,
            evaluate_step_family: None,
            free_step_family: None,
        }
    }

    /// A 1.1 table as this version's table: the 1.2 to 1.4 entries absent, their sizes 0.
    pub const fn from_v1_1(old: &v1_1::PluginTable) -> PluginTable {
        PluginTable {
            abi_major: old.abi_major,
            abi_minor: old.abi_minor,
            size_of_table: old.size_of_table,
            size_of_param: old.size_of_param,
            size_of_buffer: old.size_of_buffer,
            size_of_fluents: old.size_of_fluents,
            size_of_call: old.size_of_call,
            size_of_answer: old.size_of_answer,
            size_of_waypoint: old.size_of_waypoint,
            size_of_motion_plan: old.size_of_motion_plan,
            flags: old.flags,
            reserved: old.reserved,
            name: old.name,
            version: old.version,
            description: old.description,
            create: old.create,
            destroy: old.destroy,
            fluents: old.fluents,
            initial_state: old.initial_state,
            evaluate: old.evaluate,
            lower_bound: old.lower_bound,
            dominates: old.dominates,
            state_key: old.state_key,
            motion_plan: old.motion_plan,
            free_buffer: old.free_buffer,
            free_error: old.free_error,
            free_motion_plan: old.free_motion_plan,
            size_of_request: old.size_of_request,
            size_of_alternative: old.size_of_alternative,
            size_of_answer_set: old.size_of_answer_set,
            reserved_1_1: old.reserved_1_1,
            evaluate_alternatives: old.evaluate_alternatives,
            free_answer_set: old.free_answer_set,
            dominance_key: old.dominance_key,
            size_of_step: 0,
            size_of_step_set: 0,
            evaluate_steps: None,
            free_step_set: None,
            size_of_bound: 0,
            reserved_1_3: 0,
            dominance_bounds: None,
            size_of_step_family: 0,
            reserved_1_4: 0,
            evaluate_step_family: None,
            free_step_family: None,
        }
    }

    /// A 1.2 table as this version's table: the 1.3 and 1.4 entries absent, their sizes 0.
    pub const fn from_v1_2(old: &v1_2::PluginTable) -> PluginTable {
        PluginTable {
            abi_major: old.abi_major,
            abi_minor: old.abi_minor,
            size_of_table: old.size_of_table,
            size_of_param: old.size_of_param,
            size_of_buffer: old.size_of_buffer,
            size_of_fluents: old.size_of_fluents,
            size_of_call: old.size_of_call,
            size_of_answer: old.size_of_answer,
            size_of_waypoint: old.size_of_waypoint,
            size_of_motion_plan: old.size_of_motion_plan,
            flags: old.flags,
            reserved: old.reserved,
            name: old.name,
            version: old.version,
            description: old.description,
            create: old.create,
            destroy: old.destroy,
            fluents: old.fluents,
            initial_state: old.initial_state,
            evaluate: old.evaluate,
            lower_bound: old.lower_bound,
            dominates: old.dominates,
            state_key: old.state_key,
            motion_plan: old.motion_plan,
            free_buffer: old.free_buffer,
            free_error: old.free_error,
            free_motion_plan: old.free_motion_plan,
            size_of_request: old.size_of_request,
            size_of_alternative: old.size_of_alternative,
            size_of_answer_set: old.size_of_answer_set,
            reserved_1_1: old.reserved_1_1,
            evaluate_alternatives: old.evaluate_alternatives,
            free_answer_set: old.free_answer_set,
            dominance_key: old.dominance_key,
            size_of_step: old.size_of_step,
            size_of_step_set: old.size_of_step_set,
            evaluate_steps: old.evaluate_steps,
            free_step_set: old.free_step_set,
            size_of_bound: 0,
            reserved_1_3: 0,
            dominance_bounds: None,
            size_of_step_family: 0,
            reserved_1_4: 0,
            evaluate_step_family: None,
            free_step_family: None,
        }
    }

    /// A 1.3 table as this version's table: the 1.4 entries absent, their size 0.
    pub const fn from_v1_3(old: &v1_3::PluginTable) -> PluginTable {
        PluginTable {
            abi_major: old.abi_major,
            abi_minor: old.abi_minor,
            size_of_table: old.size_of_table,
            size_of_param: old.size_of_param,
            size_of_buffer: old.size_of_buffer,
            size_of_fluents: old.size_of_fluents,
            size_of_call: old.size_of_call,
            size_of_answer: old.size_of_answer,
            size_of_waypoint: old.size_of_waypoint,
            size_of_motion_plan: old.size_of_motion_plan,
            flags: old.flags,
            reserved: old.reserved,
            name: old.name,
            version: old.version,
            description: old.description,
            create: old.create,
            destroy: old.destroy,
            fluents: old.fluents,
            initial_state: old.initial_state,
            evaluate: old.evaluate,
            lower_bound: old.lower_bound,
            dominates: old.dominates,
            state_key: old.state_key,
            motion_plan: old.motion_plan,
            free_buffer: old.free_buffer,
            free_error: old.free_error,
            free_motion_plan: old.free_motion_plan,
            size_of_request: old.size_of_request,
            size_of_alternative: old.size_of_alternative,
            size_of_answer_set: old.size_of_answer_set,
            reserved_1_1: old.reserved_1_1,
            evaluate_alternatives: old.evaluate_alternatives,
            free_answer_set: old.free_answer_set,
            dominance_key: old.dominance_key,
            size_of_step: old.size_of_step,
            size_of_step_set: old.size_of_step_set,
            evaluate_steps: old.evaluate_steps,
            free_step_set: old.free_step_set,
            size_of_bound: old.size_of_bound,
            reserved_1_3: old.reserved_1_3,
            dominance_bounds: old.dominance_bounds,
            size_of_step_family: 0,
            reserved_1_4: 0,
            evaluate_step_family: None,
            free_step_family: None,
        }
    }
}

pub(crate) const fn size_u32<T>() -> u32 {
    // Every ABI struct is a few hundred bytes at most.
    std::mem::size_of::<T>() as u32
}

/// What a Rust plugin exports under [`RUST_LAYOUT_SYMBOL`]: abi_stable's own version
/// header, then abi_stable's description of [`PluginTable`] (and, through it, of every
/// type it reaches) as the plugin was compiled.
///
/// The header comes first so that the host can check that the plugin's abi_stable
/// describes layouts the way the host's does before it reads `layout`.
#[repr(C)]
pub struct RustLayout {
    /// abi_stable's version header of the plugin.
    pub abi_stable_header: abi_stable::library::AbiHeader,
    /// abi_stable's layout of the plugin's [`PluginTable`].
    pub table_layout: &'static abi_stable::type_layout::TypeLayout,
}

impl RustLayout {
    /// The value for this build of the SDK.
    pub const CURRENT: RustLayout = RustLayout {
        abi_stable_header: abi_stable::library::AbiHeader::VALUE,
        table_layout: <PluginTable as StableAbi>::LAYOUT,
    };
}
