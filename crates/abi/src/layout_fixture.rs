//! Not part of the API: a deliberately different layout of [`crate::ffi::PluginTable`],
//! for the host's refusal tests.
//!
//! It is the table as an SDK would have it if `lower_bound` and `dominates` had been
//! swapped: every size is the same, so the version and size checks pass, and only
//! abi_stable's layout check can tell. A host that called such a plugin would call
//! `dominates` with `lower_bound`'s arguments.

use crate::ffi::{
    Answer, AnswerSet, Buffer, Call, Fluents, MotionPlan, Param, Request, StepFamily, StepSet,
};
use abi_stable::StableAbi;
use std::ffi::{c_char, c_void};

/// The skewed table (same name as the real one, as abi_stable compares names first).
#[repr(C)]
#[derive(StableAbi)]
#[allow(missing_docs)]
pub struct PluginTable {
    pub abi_major: u32,
    pub abi_minor: u32,
    pub size_of_table: u32,
    pub size_of_param: u32,
    pub size_of_buffer: u32,
    pub size_of_fluents: u32,
    pub size_of_call: u32,
    pub size_of_answer: u32,
    pub size_of_waypoint: u32,
    pub size_of_motion_plan: u32,
    pub flags: u32,
    pub reserved: u32,
    pub name: *const c_char,
    pub version: *const c_char,
    pub description: *const c_char,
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
    pub destroy: Option<unsafe extern "C" fn(ctx: *mut c_void)>,
    pub fluents: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            out: *mut Fluents,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub initial_state: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state_out: *mut Buffer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub evaluate: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            answer: *mut Answer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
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
    pub state_key: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state: *const u8,
            state_len: usize,
            key_out: *mut Buffer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub motion_plan: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            plan_out: *mut MotionPlan,
            has_plan_out: *mut u8,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub free_buffer: Option<unsafe extern "C" fn(data: *mut u8, len: usize)>,
    pub free_error: Option<unsafe extern "C" fn(message: *mut c_char)>,
    pub free_motion_plan: Option<unsafe extern "C" fn(plan: *mut MotionPlan)>,
    pub size_of_request: u32,
    pub size_of_alternative: u32,
    pub size_of_answer_set: u32,
    pub reserved_1_1: u32,
    pub evaluate_alternatives: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            request: *const Request,
            set_out: *mut AnswerSet,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub free_answer_set: Option<unsafe extern "C" fn(set: *mut AnswerSet)>,
    pub dominance_key: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            state: *const u8,
            state_len: usize,
            key_out: *mut Buffer,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub size_of_step: u32,
    pub size_of_step_set: u32,
    pub evaluate_steps: Option<
        unsafe extern "C" fn(
            ctx: *mut c_void,
            call: *const Call,
            request: *const Request,
            set_out: *mut StepSet,
            error_out: *mut *mut c_char,
        ) -> i32,
    >,
    pub free_step_set: Option<unsafe extern "C" fn(set: *mut StepSet)>,
    pub size_of_bound: u32,
    pub reserved_1_3: u32,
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
    pub size_of_step_family: u32,
    pub reserved_1_4: u32,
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
    pub free_step_family: Option<unsafe extern "C" fn(family: *mut StepFamily)>,
}

/// The [`crate::ffi::RustLayout`] describing the skewed table.
pub const SKEWED_LAYOUT: crate::ffi::RustLayout = crate::ffi::RustLayout {
    abi_stable_header: abi_stable::library::AbiHeader::VALUE,
    table_layout: <PluginTable as StableAbi>::LAYOUT,
};
