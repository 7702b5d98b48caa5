//! The stable C ABI of tmpnav motion-cost plugins (DESIGN.md §3), and the Rust SDK on top.
//!
//! This crate owns the contract between the planner and a plugin `.so`: the `#[repr(C)]`
//! types in [`ffi`], their C view in `include/tmpnav_plugin.h` (the same types, checked
//! field by field by a test that compiles the header), and [`sdk`], the safe trait
//! [`MotionCostPlugin`] plus [`export_plugin!`] for plugins written in Rust. The loader
//! that consumes the contract is `tmpnav-host`.
//!
//! # The contract
//!
//! A plugin exports one symbol, `const tmpnav_plugin_table *tmpnav_plugin_v1(void)`,
//! returning a pointer to a static [`ffi::PluginTable`]: the ABI version (major, minor),
//! the size of the table and of every struct as the plugin was compiled, the plugin's
//! name, version and description, a flag word (thread safety), and the entry points.
//!
//! | entry point | required | when the planner calls it |
//! |---|---|---|
//! | `create(params, scenario) -> ctx \| error` | yes | once per `--plugin` use, before planning |
//! | `fluents(ctx)` | yes | once, right after `create` |
//! | `initial_state(ctx)` | yes | once per search, for the root node |
//! | `evaluate(ctx, call, answer)` | yes | when the search applies an action that raises the trigger fluent |
//! | `lower_bound(ctx, call)` | no | once per action, when the heuristic's action costs are set up |
//! | `dominates(ctx, a, b)` | no | when a successor has the facts of a stored node of no greater cost ("unknown" switches pruning off) |
//! | `state_key(ctx, state)` | no | for every state the search stores, for duplicate detection and its answer cache |
//! | `dominance_key(ctx, state)` (1.1) | no | for every new state, when dominance pruning is on: `dominates` is asked only between states of equal keys |
//! | `motion_plan(ctx, call)` | no | after the search, once per navigation step of the returned plan (`tmpnav plan`), for 1.0 plugins and 1.1 plugins without `evaluate_alternatives` |
//! | `evaluate_alternatives(ctx, call, request, set)` (1.1) | no | instead of `evaluate`, when set: every outcome of the action, each a successor; again with motion plans asked for, once per navigation step of the returned plan |
//! | `evaluate_steps(ctx, call, request, set)` (1.2) | no | before `evaluate_alternatives`, when set: the next steps of the action, each a search node (in progress or finished), or "not stepwise" for this call |
//! | `dominance_bounds(ctx, state, lo, hi, capacity)` (1.3) | no | once per new state, when dominance pruning is on: numbers that let the host rule out most pairs of stored states without calling `dominates` |
//! | `evaluate_step_family(ctx, calls, n, requests, family)` (1.4) | no | instead of `evaluate_steps` per call, when set: the steps of several calls of one action from one state (a walk shared by every target) in one answer, the steps in progress once |
//! | `destroy(ctx)` | yes | once, when the planner is done with the context |
//! | `free_buffer`, `free_error`, `free_motion_plan`, `free_answer_set` (1.1), `free_step_set` (1.2), `free_step_family` (1.4) | yes (`free_motion_plan` if `motion_plan`, `free_answer_set` if `evaluate_alternatives`, `free_step_set` if `evaluate_steps`, `free_step_family` if `evaluate_step_family`) | for every buffer the plugin handed out, exactly once |
//!
//! Every fallible entry point returns [`ffi::STATUS_OK`] or [`ffi::STATUS_ERROR`]; on
//! error it may store a message (freed by the host with `free_error`) in `*error_out`.
//! An error is a fault and stops the planner with a report naming the plugin and the
//! call; an *infeasible* answer (`feasible = 0`) is not an error: the planner prunes only
//! that successor, and the same action may be feasible later from another state.
//!
//! What the planner guarantees a plugin:
//! - **Purity in the state handed over.** The planner keeps no plugin state except the
//!   attachment state bytes it stores in each search node. It may call `evaluate` for
//!   the same state many times, in any order, or cache the answer by
//!   `(action, args, state_key(state))`; a plugin must answer the same call the same way.
//! - **Concurrency.** When the table's flags hold [`ffi::FLAG_THREAD_SAFE`], any entry
//!   point except `create`/`destroy` may run on several threads at once for one context,
//!   and the free functions may run on any thread; otherwise the host serialises all calls
//!   on a context with a lock, the free functions included.
//! - **Pointers.** Everything the host passes is valid for the duration of the call
//!   only (copy what you keep). Everything the plugin returns through an out-pointer is
//!   the plugin's allocation, released by the host exactly once through the matching free
//!   function. Strings are NUL-terminated UTF-8. The per-field rules are on each type in
//!   [`ffi`].
//!
//! What the host checks, so that a broken plugin is refused or contained, never called
//! into undefined behaviour: at load, the entry symbol, the major/minor version and every
//! size, and (Rust plugins) the layout; at call time, status codes, null pointers where
//! data is promised, buffer sizes (capped), values that are NaN, infinite or negative;
//! and, when the user sets a per-call time limit, calls that do not return in time. Such
//! a call cannot be interrupted, only abandoned: the host stops calling the plugin and
//! never destroys that context or unloads the library, so a plugin need not (and cannot)
//! react to a time-out.
//!
//! # Versioning
//!
//! The entry symbol carries the major version (`tmpnav_plugin_v1`), and the table starts,
//! in every version, with `abi_major`, `abi_minor` and `size_of_table`. The host reads
//! those three words first and accepts the plugin only with its own major and a minor no
//! greater than its own (this is 1.4: 1.0 to 1.4 plugins load); the table must
//! then have exactly the size of its minor's table, and every struct size it declares
//! must be ours. A later minor may only append fields to the end of the table (and add
//! structs); the entries a shorter, older table lacks are absent. Anything else is a new
//! major version and a new entry symbol. [`ffi::v1_0`], [`ffi::v1_1`], [`ffi::v1_2`] and
//! [`ffi::v1_3`] keep the 1.0, 1.1, 1.2 and 1.3 tables, and a test keeps the 1.0, 1.1, 1.2
//! and 1.3 headers beside them as fixtures.
//!
//! 1.1 adds *alternatives*: [`MotionCostPlugin::evaluate_alternatives`] (C:
//! `evaluate_alternatives` and `free_answer_set`) answers a call with several outcomes
//! ([`Alternatives`]), each with its own indirect values, feasibility, successor state
//! and motion plan; the task planner makes each feasible one a successor. Its default is
//! [`Alternatives::single`] of [`MotionCostPlugin::evaluate`], so a Rust plugin that
//! does not override it answers exactly as under 1.0.
//!
//! 1.2 adds *stepwise actions*: [`MotionCostPlugin::evaluate_steps`] (C: `evaluate_steps`
//! and `free_step_set`) answers a call with the next [`Step`]s of its action instead of
//! its outcomes: each step in progress (the values so far, the state the action continues
//! from, a lower bound on the cost still to come) or finished (the action's values and
//! successor state); the task planner makes each feasible one a search node and asks
//! again from an in-progress step's state. Its default, `None`, is "not stepwise": the
//! host then asks `evaluate_alternatives`, so a plugin that does not override it answers
//! exactly as under 1.1.
//!
//! 1.3 adds *dominance bounds*: [`MotionCostPlugin::dominance_bounds`] (C:
//! `dominance_bounds`) answers a state with numbers `lo` and `hi` ([`DominanceBounds`])
//! such that `dominates(a, b)` can say yes only if `lo_a[i] <= hi_b[i]` for every `i`;
//! the host keeps them beside its stored states and asks `dominates` only for the pairs
//! they do not rule out. Its default, `None`, is "no bounds": every pair is asked, as
//! under 1.2.
//!
//! 1.4 adds *step families*: [`MotionCostPlugin::evaluate_step_family`] (C:
//! `evaluate_step_family` and `free_step_family`, offered when
//! [`MotionCostPlugin::STEP_FAMILY`] is true) answers several calls of one action from
//! one state, which differ only in their target, at once ([`StepFamily`]): the steps in
//! progress once, with one remaining bound per call for each, and per call its finished
//! steps. Without it (the default) the host asks `evaluate_steps` per call, as under 1.3.

//! # What abi_stable does here, and what it does not
//!
//! Every type in [`ffi`] derives [`abi_stable::StableAbi`], so abi_stable computes, at
//! compile time, a full description of [`ffi::PluginTable`]: every field's name, type,
//! offset and order, recursively through each struct it reaches and each function
//! pointer's signature. [`export_plugin!`] exports that description (with abi_stable's
//! own version header) as the static `tmpnav_plugin_v1_rust_layout`. The host compares it
//! with its own using abi_stable's layout checker and refuses the plugin on any
//! difference, quoting abi_stable's explanation. That catches what the size check cannot:
//! fields reordered or retyped at equal size, a changed function signature.
//!
//! What abi_stable does *not* do here:
//! - It cannot check a C plugin: there is no layout description in a C library. The C
//!   path is guarded by the version and the sizes alone; the C header is kept identical to
//!   [`ffi`] by a test that compares every `sizeof` and `offsetof`.
//! - It does not load libraries for us. abi_stable's `RootModule::load_from_file` keeps
//!   one module per interface per process; `lib_header_from_path` serves several
//!   libraries but leaks each one (`mem::forget` of the handle), so it is never unloaded;
//!   and the root-module check records the prefix-type layouts of every loaded library in
//!   process-wide tables, which would point into a library after it is unloaded. The
//!   planner loads several plugins at once and unloads them again (a test proves both
//!   through `/proc/self/maps`), so the host loads with `libloading` and calls abi_stable's
//!   layout checker (`check_layout_compatibility`) directly on the exported description,
//!   after checking abi_stable's own version header. No prefix types are involved, so the
//!   check leaves nothing behind that points into a library.
//! - It does not make a call safe: it only proves that both sides agree on the types.
//!   Values (null pointers, NaN costs, oversized buffers) are still checked by the host.
//!
//! # Writing a plugin in Rust
//!
//! Implement [`MotionCostPlugin`] and call [`export_plugin!`] once, in a `cdylib` crate
//! (see `plugins/examples/rust-template`). The SDK turns every `Err(message)` and every
//! panic into an error return, so a panic never unwinds across the boundary; the author
//! writes no `unsafe`. The SDK replaces the plugin's panic hook (its own copy of std; the
//! host's is untouched) with one that prints a single line: the default hook's backtrace
//! would leave a symbolisation cache behind that pins the library in memory. Set
//! `TMPNAV_PLUGIN_BACKTRACE=1` to keep Rust's default hook while debugging a plugin.
//!
//! ```
//! use tmpnav_abi::{Answer, Call, MotionCostPlugin};
//!
//! /// Costs every motion 1.
//! struct UnitCost;
//!
//! impl MotionCostPlugin for UnitCost {
//!     const NAME: &'static std::ffi::CStr = c"unit";
//!     const VERSION: &'static std::ffi::CStr = c"0.1.0";
//!     const DESCRIPTION: &'static std::ffi::CStr = c"every motion costs 1";
//!
//!     fn create(_params: &[(&str, &str)], _scenario: &str) -> Result<Self, String> {
//!         Ok(UnitCost)
//!     }
//!     fn indirect_fluents(&self) -> Vec<String> {
//!         vec!["external".to_owned()]
//!     }
//!     fn trigger_fluent(&self) -> String {
//!         "triggered".to_owned()
//!     }
//!     fn initial_state(&self) -> Result<Vec<u8>, String> {
//!         Ok(Vec::new())
//!     }
//!     fn evaluate(&self, call: &Call<'_>) -> Result<Answer, String> {
//!         Ok(Answer { feasible: true, values: vec![1.0], state: call.state.to_vec() })
//!     }
//! }
//!
//! tmpnav_abi::export_plugin!(UnitCost);
//! ```

pub mod ffi;
#[doc(hidden)]
pub mod layout_fixture;
pub mod sdk;

pub use sdk::{
    Alternative, Alternatives, Answer, Call, DominanceBounds, MotionCostPlugin, MotionPlan,
    Request, Step, StepFamily, Waypoint,
};

/// Path of the C header, for tools that compile C plugins against this build.
pub const HEADER_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/include/tmpnav_plugin.h");
