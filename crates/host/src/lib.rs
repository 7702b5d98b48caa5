//! Loads tmpnav motion-cost plugins and adapts them to the task planner.
//!
//! This crate owns the host side of the contract in `tmpnav-abi`: finding a plugin
//! ([`find_plugin`], [`list_plugins`]), loading and checking it ([`Plugin::load`]),
//! starting it ([`Plugin::create`]), and presenting the started plugin to the planner as
//! a [`tmpnav_task::attachment::Attachment`] ([`PluginAttachment`]).
//!
//! # What is refused at load
//!
//! Each with a [`LoadError`] naming the file and the reason: a file that is not a shared
//! object; a library without the entry symbol `tmpnav_plugin_v1`; an ABI version too old
//! or too new (major must be ours, minor at most ours: this host reads ABI 1.0 to
//! 1.4); a table whose size is not that of its minor's table (a 1.0 table is read as 1.0,
//! its 1.1 and 1.2 entries absent, and answered through `evaluate` alone; a 1.1 table as
//! 1.1, its 1.2 entries absent, so no call of it is stepwise); any struct whose size
//! differs from ours, including a table that leaves the sizes of its minor at 0 (1.1's or
//! 1.2's); for Rust SDK plugins, any difference in the layout of the SDK's types
//! (abi_stable's checker, quoted, against the table of the plugin's minor); a malformed
//! table (a required entry point or name is null, `free_answer_set` missing beside
//! `evaluate_alternatives`, `free_step_set` beside `evaluate_steps`, `free_step_family`
//! beside `evaluate_step_family`); and `create()`
//! failing, with the plugin's own message.
//!
//! # What is contained at call time
//!
//! Each becomes a [`tmpnav_task::attachment::AttachmentError`] naming the plugin and the
//! call, never undefined behaviour on the host side: error returns (with the plugin's
//! message), NaN, infinite or negative values of indirect fluents, null pointers where
//! data is promised, buffers beyond the caps in [`limits`], answer sets (ABI 1.1) with
//! too many alternatives, a wrong number of values, flags other than 0 and 1, or an
//! `omitted_bound` below the request's floor (every answer set is read inside the fault
//! guard and then released with the plugin's `free_answer_set`, also after an error); step
//! sets (ABI 1.2) with too many steps, steps while saying "not stepwise", a wrong number
//! of values, flags other than 0 and 1, or a feasible step's `remaining_bound` that is not
//! finite and non-negative (or not 0 on a finished step), read and released with
//! `free_step_set` the same way; step families (ABI 1.4) whose lengths do not fit the
//! calls (a finished count per call, counts summing to the finished steps, a bound per
//! call and step in progress), with a walk marked finished or a finished step not, or
//! with what a step set is refused for (checked per call: each call's bounds, each call's
//! finished steps), read and released with `free_step_family` the same way; a 1.3 or older
//! table is never asked for a family (each call's `evaluate_steps` instead); unknown status or verdict codes, and panics inside Rust plugins (the SDK catches them at the boundary and
//! returns them as errors). With [`PluginOptions::call_timeout`], a call that runs
//! past the limit fails too; it cannot be stopped, only abandoned (it keeps running on
//! its worker thread, and that plugin's context and library are leaked), so the planner
//! reports the fault instead of hanging.
//!
//! # What is reported, not contained
//!
//! A native plugin that crashes (`SIGSEGV`, `SIGBUS`, `SIGILL`, `SIGFPE`, `SIGABRT` inside
//! any call into it, or while the host reads memory the plugin handed it: every such read,
//! from the table to returned buffers, goes through the guarded reads of `guarded`) ends
//! the process with ``tmpnav: plugin `NAME` crashed (SIGSEGV) during
//! `evaluate`; the process cannot continue safely`` on stderr and exit code
//! [`PLUGIN_CRASH_EXIT_CODE`] ([`crash`]). It cannot be survived: the plugin shares the
//! host's memory and may have corrupted it. Containing crashes (and memory corruption that
//! does not crash) would need a separate process per plugin, which tmpnav does not do.
//!
//! # Lifetimes
//!
//! A [`Plugin`] keeps its library loaded; each [`PluginAttachment`] keeps its `Plugin`.
//! The library is unloaded when the last of them is dropped. Any number of plugins,
//! including several copies of the same file's contexts, may be loaded at once: each
//! library gets its own handle and nothing is cached per process.

pub mod crash;
mod error;
mod guarded;
mod instance;
pub mod limits;
mod plugin;
pub mod reserved;
mod search;
mod watchdog;

pub use crash::PLUGIN_CRASH_EXIT_CODE;
pub use error::LoadError;
pub use instance::PluginAttachment;
pub use plugin::{Plugin, PluginInfo, PluginOptions};
pub use search::{
    Listing, PLUGIN_PATH_VAR, file_names, find_plugin, find_plugin_in, is_path, list_plugins,
    list_plugins_in, resolve, search_dirs, selector,
};

/// Load a plugin by name or path and start it: the one call the CLI needs.
pub fn start(
    name_or_path: &str,
    params: &[(String, String)],
    scenario_text: &str,
) -> Result<PluginAttachment, LoadError> {
    Plugin::load(name_or_path)?.create(params, scenario_text)
}

/// [`start`] with options (a per-call time limit).
pub fn start_with(
    name_or_path: &str,
    params: &[(String, String)],
    scenario_text: &str,
    options: &PluginOptions,
) -> Result<PluginAttachment, LoadError> {
    Plugin::load(name_or_path)?.create_with(params, scenario_text, options)
}

/// Parse a `key=value` command-line parameter.
pub fn parse_param(text: &str) -> Result<(String, String), String> {
    match text.split_once('=') {
        Some((key, value)) if !key.trim().is_empty() => {
            Ok((key.trim().to_owned(), value.to_owned()))
        }
        _ => Err(format!("`{text}` is not of the form key=value")),
    }
}
