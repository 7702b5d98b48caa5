//! ABI 1.3's plugin table, frozen: never edit it. A plugin compiled against the 1.3
//! header (kept as the test fixture `tests/fixtures/tmpnav_plugin_1_3.h`, whose sizes and
//! offsets a test compares with these) hands the host this table; the host reads it when
//! the table says minor 3 and turns it into the current table with
//! [`super::PluginTable::from_v1_3`], the 1.4 entries (`evaluate_step_family`,
//! `free_step_family`) absent.
//!
//! The structs it points to (`tmpnav_call`, `tmpnav_request`, `tmpnav_step_set`, …) did
//! not change in 1.4, so they are the current ones.

use super::{Answer, AnswerSet, Buffer, Call, Fluents, MotionPlan, Param, Request, StepSet};
use abi_stable::StableAbi;
use std::ffi::{c_char, c_void};

/// Minor version of this table.
pub const ABI_MINOR: u32 = 3;

/// The table of ABI 1.3, as plugins built against the 1.3 header lay it out: the 1.2
/// table, then the 1.3 sizes and entry point; the first fields of every later 1.x table.
///
/// The table itself is plugin-owned with static lifetime (valid until the library is
/// unloaded); the host never writes to it.
///
/// The function pointer types are spelled out in each field rather than through type
/// aliases: abi_stable's derive records a function pointer's signature only when it sees
/// the `fn(..)` type itself.
#[repr(C)]
#[derive(StableAbi, Debug, Clone, Copy)]
pub struct PluginTable {
    /// [`super::ABI_MAJOR`] the plugin was built for. Always the first field, in every version.
    pub abi_major: u32,
    /// [`ABI_MINOR`] (3) the plugin was built for. Always the second field.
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
    /// Bit set of `FLAG_*` constants ([`super::FLAG_THREAD_SAFE`]).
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
    /// action into `*set_out` (host-owned, zeroed): see [`super::Step`] and [`StepSet`].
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
    /// [`super::DominanceBoundsFn`] for the promise.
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
}

// SAFETY: the table is immutable after construction and holds only function pointers and
// pointers to static NUL-terminated strings, which any thread may read.
unsafe impl Sync for PluginTable {}

impl PluginTable {
    /// The size fields as this build of the SDK sees them, in the order of the table.
    pub const fn expected_sizes() -> [(&'static str, u32); 14] {
        let v1_2 = super::v1_2::PluginTable::expected_sizes();
        [
            ("tmpnav_plugin_table", super::size_u32::<PluginTable>()),
            v1_2[1],
            v1_2[2],
            v1_2[3],
            v1_2[4],
            v1_2[5],
            v1_2[6],
            v1_2[7],
            v1_2[8],
            v1_2[9],
            v1_2[10],
            v1_2[11],
            v1_2[12],
            ("double", super::size_u32::<f64>()),
        ]
    }

    /// The size fields as this table declares them, aligned with [`Self::expected_sizes`].
    pub const fn declared_sizes(&self) -> [u32; 14] {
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
        ]
    }
}
