//! ABI 1.0's plugin table, frozen: never edit it. A plugin compiled against the 1.0
//! header (kept as the test fixture `tests/fixtures/tmpnav_plugin_1_0.h`, whose sizes and
//! offsets a test compares with these) hands the host this table; the host reads it when
//! the table says minor 0 and turns it into the current table with
//! [`super::PluginTable::from_v1_0`], the 1.1 entries absent.
//!
//! The structs it points to (`tmpnav_call`, `tmpnav_answer`, …) did not change in 1.1, so
//! they are the current ones.

use super::{Answer, Buffer, Call, Fluents, MotionPlan, Param, Waypoint};
use abi_stable::StableAbi;
use std::ffi::{c_char, c_void};

/// Minor version of this table.
pub const ABI_MINOR: u32 = 0;

/// The table of ABI 1.0, as plugins built against the 1.0 header lay it out: the first
/// fields of every later 1.x table.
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
    /// [`super::ABI_MAJOR`] the plugin was built for. Always the first field, in every version.
    pub abi_major: u32,
    /// [`ABI_MINOR`] (0) the plugin was built for. Always the second field.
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
}

// SAFETY: the table is immutable after construction and holds only function pointers and
// pointers to static NUL-terminated strings, which any thread may read.
unsafe impl Sync for PluginTable {}

impl PluginTable {
    /// The size fields as this build of the SDK sees them, in the order of the table.
    pub const fn expected_sizes() -> [(&'static str, u32); 8] {
        [
            ("tmpnav_plugin_table", super::size_u32::<PluginTable>()),
            ("tmpnav_param", super::size_u32::<Param>()),
            ("tmpnav_buffer", super::size_u32::<Buffer>()),
            ("tmpnav_fluents", super::size_u32::<Fluents>()),
            ("tmpnav_call", super::size_u32::<Call>()),
            ("tmpnav_answer", super::size_u32::<Answer>()),
            ("tmpnav_waypoint", super::size_u32::<Waypoint>()),
            ("tmpnav_motion_plan", super::size_u32::<MotionPlan>()),
        ]
    }

    /// The size fields as this table declares them, aligned with [`Self::expected_sizes`].
    pub const fn declared_sizes(&self) -> [u32; 8] {
        [
            self.size_of_table,
            self.size_of_param,
            self.size_of_buffer,
            self.size_of_fluents,
            self.size_of_call,
            self.size_of_answer,
            self.size_of_waypoint,
            self.size_of_motion_plan,
        ]
    }
}
