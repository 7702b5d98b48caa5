//! A started plugin as the task planner's [`Attachment`]: every call converts the
//! planner's types to the C ABI, calls the plugin, and checks what comes back.

use crate::crash::CallReport;
use crate::guarded;
use crate::limits;
use crate::plugin::Plugin;
use crate::watchdog::{Late, run_limited};
use std::ffi::{CString, c_char, c_void};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;
use tmpnav_abi::ffi;
use tmpnav_task::attachment::{
    Alternative, Alternatives, Answer, Attachment, AttachmentError, AttachmentState, Call,
    DominanceBounds, FamilySteps, MotionPlan, Request, Step, StepFamily, Waypoint,
};

/// A plugin context: what `create` returned, with the fluent names it declared.
/// Dropping it calls the plugin's `destroy`.
pub struct PluginAttachment {
    plugin: Plugin,
    ctx: *mut c_void,
    indirect: Vec<String>,
    trigger: String,
    /// Held around every call when the plugin is not thread-safe.
    serial: Mutex<()>,
    /// Longest a call may take ([`crate::PluginOptions::call_timeout`]).
    call_timeout: Option<Duration>,
    /// Set when a call ran past `call_timeout` and was abandoned while still running:
    /// from then on nothing is called, the context is never destroyed and the library
    /// never unloaded (the abandoned call may still be using both).
    abandoned: AtomicBool,
}

// SAFETY: the context is only touched through the plugin's entry points, which are
// called under `serial` unless the plugin declared itself thread-safe (the ABI's promise
// that concurrent calls on one context are allowed).
unsafe impl Send for PluginAttachment {}
// SAFETY: as above.
unsafe impl Sync for PluginAttachment {}

impl std::fmt::Debug for PluginAttachment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PluginAttachment")
            .field("plugin", &self.plugin.info().name)
            .field("indirect", &self.indirect)
            .field("trigger", &self.trigger)
            .finish()
    }
}

/// The C view of a [`Call`], owning the strings it points to.
struct RawCall {
    _action: CString,
    _args: Vec<CString>,
    _trigger_args: Vec<CString>,
    _arg_ptrs: Vec<*const c_char>,
    _trigger_ptrs: Vec<*const c_char>,
    call: ffi::Call,
}

/// The C view of the calls of a step family (ABI 1.4), every string of every call in one
/// buffer and every argument pointer in one array: a family is asked once per expansion
/// of a walk, with one call per target, so one allocation per call and string would be
/// most of its cost.
struct RawFamily {
    _bytes: Vec<u8>,
    _pointers: Vec<*const c_char>,
    calls: Vec<ffi::Call>,
}

impl RawFamily {
    /// `None` when a name contains a NUL byte.
    fn new(calls: &[Call<'_>], state: &[u8]) -> Option<RawFamily> {
        let mut bytes = Vec::new();
        let mut offsets = Vec::new();
        for call in calls {
            let texts = std::iter::once(call.action)
                .chain(call.args.iter().copied())
                .chain(call.trigger_args.iter().copied());
            for text in texts {
                if text.as_bytes().contains(&0) {
                    return None;
                }
                offsets.push(bytes.len());
                bytes.extend_from_slice(text.as_bytes());
                bytes.push(0);
            }
        }
        // The buffers are complete: their heap memory no longer moves, so the pointers
        // into them stay valid for the struct's lifetime.
        let base = bytes.as_ptr().cast::<c_char>();
        // SAFETY: every offset is within `bytes`.
        let pointers: Vec<*const c_char> =
            offsets.iter().map(|&o| unsafe { base.add(o) }).collect();
        let mut at = 0;
        let mut raw = Vec::with_capacity(calls.len());
        for call in calls {
            let (n_args, n_trigger) = (call.args.len(), call.trigger_args.len());
            // SAFETY: `at + 1 + n_args + n_trigger <= pointers.len()` by construction.
            let (action, args, trigger_args) = unsafe {
                let first = pointers.as_ptr().add(at);
                (*first, first.add(1), first.add(1 + n_args))
            };
            raw.push(ffi::Call {
                action,
                args,
                n_args,
                trigger_args,
                n_trigger_args: n_trigger,
                state: if state.is_empty() {
                    std::ptr::null()
                } else {
                    state.as_ptr()
                },
                state_len: state.len(),
                is_heuristic: u8::from(call.is_heuristic),
            });
            at += 1 + n_args + n_trigger;
        }
        Some(RawFamily {
            _bytes: bytes,
            _pointers: pointers,
            calls: raw,
        })
    }
}

fn c_strings(items: &[&str]) -> Option<Vec<CString>> {
    items.iter().map(|s| CString::new(*s).ok()).collect()
}

impl RawCall {
    fn new(
        action: &str,
        args: &[&str],
        trigger_args: &[&str],
        state: &[u8],
        heuristic: bool,
    ) -> Option<RawCall> {
        let action = CString::new(action).ok()?;
        let args = c_strings(args)?;
        let trigger_args = c_strings(trigger_args)?;
        let arg_ptrs: Vec<*const c_char> = args.iter().map(|a| a.as_ptr()).collect();
        let trigger_ptrs: Vec<*const c_char> = trigger_args.iter().map(|a| a.as_ptr()).collect();
        let call = ffi::Call {
            action: action.as_ptr(),
            args: arg_ptrs.as_ptr(),
            n_args: arg_ptrs.len(),
            trigger_args: trigger_ptrs.as_ptr(),
            n_trigger_args: trigger_ptrs.len(),
            state: if state.is_empty() {
                std::ptr::null()
            } else {
                state.as_ptr()
            },
            state_len: state.len(),
            is_heuristic: u8::from(heuristic),
        };
        // The CStrings' heap buffers and the Vecs' buffers do not move when moved into
        // the struct, so the pointers above stay valid for its lifetime.
        Some(RawCall {
            _action: action,
            _args: args,
            _trigger_args: trigger_args,
            _arg_ptrs: arg_ptrs,
            _trigger_ptrs: trigger_ptrs,
            call,
        })
    }
}

/// A call as errors name it, formatted only when displayed.
struct Described<'a>(&'a Call<'a>);

impl std::fmt::Display for Described<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&describe(self.0))
    }
}

fn describe(call: &Call<'_>) -> String {
    if call.args.is_empty() {
        format!("({})", call.action)
    } else {
        format!("({} {})", call.action, call.args.join(" "))
    }
}

impl PluginAttachment {
    pub(crate) fn new(
        plugin: Plugin,
        ctx: *mut c_void,
        call_timeout: Option<Duration>,
    ) -> Result<PluginAttachment, String> {
        let mut attachment = PluginAttachment {
            plugin,
            ctx,
            indirect: Vec::new(),
            trigger: String::new(),
            serial: Mutex::new(()),
            call_timeout,
            abandoned: AtomicBool::new(false),
        };
        // From here on a failure drops `attachment`, which destroys the context.
        let (indirect, trigger) = attachment.read_fluents()?;
        attachment.indirect = indirect;
        attachment.trigger = trigger;
        Ok(attachment)
    }

    /// The plugin this context belongs to.
    pub fn plugin(&self) -> &Plugin {
        &self.plugin
    }

    fn table(&self) -> &ffi::PluginTable {
        &self.plugin.loaded.table
    }

    fn lock(&self) -> Option<MutexGuard<'_, ()>> {
        if self.plugin.info().thread_safe {
            None
        } else {
            // A poisoned lock only means another call panicked on the host side; the
            // context itself is still as the plugin left it.
            Some(self.serial.lock().unwrap_or_else(|e| e.into_inner()))
        }
    }

    fn error(&self, call: &str, message: impl Into<String>) -> AttachmentError {
        AttachmentError {
            attachment: self.plugin.info().name.clone(),
            call: call.to_owned(),
            message: message.into(),
        }
    }

    /// The per-call time limit this context was started with.
    pub fn call_timeout(&self) -> Option<Duration> {
        self.call_timeout
    }

    /// Refuse to call into a plugin one of whose calls was abandoned.
    fn usable(&self, call: &str) -> Result<(), AttachmentError> {
        if self.abandoned.load(Ordering::SeqCst) {
            return Err(self.error(
                call,
                "not called: an earlier call exceeded the time limit and may still be running",
            ));
        }
        Ok(())
    }

    /// Run one call into the plugin under the per-call time limit (inline without one).
    /// `context` prefixes the time-out message (the action, for calls that have one).
    ///
    /// # Safety
    /// `body` captures only the context pointer, entry points of this plugin, and host
    /// data it owns (moved in), so that it stays valid if the call is abandoned: an
    /// abandoned call sets `abandoned`, after which the context is never destroyed and the
    /// library never unloaded (see `Drop`).
    unsafe fn limited<T: 'static>(
        &self,
        call: &'static str,
        context: &str,
        body: impl FnOnce() -> T + 'static,
    ) -> Result<T, AttachmentError> {
        // Formatted only for an error: this runs for every call.
        let prefix = || {
            if context.is_empty() {
                String::new()
            } else {
                format!("{context}: ")
            }
        };
        // SAFETY: by this function's contract.
        let report = CallReport::new(&self.plugin.info().name, call);
        match unsafe { run_limited(self.call_timeout, report, body) } {
            Ok(value) => Ok(value),
            Err(Late::TimedOut) => {
                self.abandoned.store(true, Ordering::SeqCst);
                Err(self.error(
                    call,
                    format!(
                        "{}did not return within the time limit of {} s; the call was \
                         abandoned (it may still be running) and the plugin is not called again",
                        prefix(),
                        seconds(self.call_timeout.unwrap_or_default())
                    ),
                ))
            }
            Err(Late::Lost) => Err(self.error(
                call,
                format!(
                    "{}the thread running the call could not be started or died",
                    prefix()
                ),
            )),
        }
    }

    /// Turn a status and error message into a result.
    fn status(&self, call: &str, status: i32, error: *mut c_char) -> Result<(), AttachmentError> {
        if status == ffi::STATUS_OK {
            if !error.is_null() {
                // A message with success: release it, it means nothing.
                let _ = self.plugin.take_error(error, status);
            }
            return Ok(());
        }
        Err(self.error(call, self.plugin.take_error(error, status)))
    }

    fn read_fluents(&self) -> Result<(Vec<String>, String), String> {
        // Held for the call and for freeing what it returned: the free functions belong
        // to the plugin too, and are serialised with it when it is not thread-safe.
        let _guard = self.lock();
        let Some(fluents) = self.table().fluents else {
            return Err("no fluents entry point".to_owned());
        };
        let mut out = ffi::Fluents {
            indirect: std::ptr::null(),
            n_indirect: 0,
            trigger: std::ptr::null(),
        };
        let mut error: *mut c_char = std::ptr::null_mut();
        let status = {
            // SAFETY: a live context and host-owned out-pointers.
            CallReport::new(self.name(), "fluents")
                .during(|| unsafe { fluents(self.ctx, &mut out, &mut error) })
        };
        if status != ffi::STATUS_OK {
            return Err(self.plugin.take_error(error, status));
        }
        if out.n_indirect == 0 {
            return Err("declared no indirect fluents".to_owned());
        }
        if out.n_indirect > limits::MAX_FLUENTS {
            return Err(format!(
                "declared {} indirect fluents, more than the cap of {}",
                out.n_indirect,
                limits::MAX_FLUENTS
            ));
        }
        if out.indirect.is_null() || out.trigger.is_null() {
            return Err("returned a null fluent name array or trigger name".to_owned());
        }
        // `n_indirect` pointers, context lifetime, by the ABI contract; read guarded.
        let report = CallReport::new(self.name(), "fluents");
        let names = guarded::read_slice(
            &report,
            out.indirect,
            out.n_indirect,
            limits::MAX_FLUENTS,
            "fluent name array",
        )?;
        let mut indirect = Vec::with_capacity(names.len());
        for name in names {
            indirect.push(fluent_name(&report, name)?);
        }
        Ok((indirect, fluent_name(&report, out.trigger)?))
    }

    /// Take ownership of a buffer the plugin handed out: copy it (within the cap) and
    /// release it with the plugin's `free_buffer`.
    fn take_buffer(
        &self,
        call: &str,
        what: &str,
        buffer: ffi::Buffer,
    ) -> Result<Vec<u8>, AttachmentError> {
        if buffer.data.is_null() {
            return if buffer.len == 0 {
                Ok(Vec::new())
            } else {
                Err(self.error(
                    call,
                    format!(
                        "returned a null {what} pointer with a length of {} bytes",
                        buffer.len
                    ),
                ))
            };
        }
        let free = |buffer: ffi::Buffer| {
            if let Some(free_buffer) = self.table().free_buffer {
                // SAFETY: handed out by this plugin, released exactly once.
                CallReport::new(self.name(), "free_buffer")
                    .during(|| unsafe { free_buffer(buffer.data, buffer.len) });
            }
        };
        if buffer.len > limits::MAX_STATE_BYTES {
            free(buffer);
            return Err(self.error(
                call,
                format!(
                    "returned a {what} of {} bytes, more than the cap of {} bytes",
                    buffer.len,
                    limits::MAX_STATE_BYTES
                ),
            ));
        }
        // `len` readable bytes handed out by the plugin; read guarded.
        let read = guarded::read_slice(
            &CallReport::new(self.name(), "reading a returned buffer"),
            buffer.data.cast_const(),
            buffer.len,
            limits::MAX_STATE_BYTES,
            what,
        );
        free(buffer);
        read.map_err(|message| self.error(call, message))
    }

    fn check_values(
        &self,
        call: &str,
        context: &dyn std::fmt::Display,
        values: &[f64],
    ) -> Result<(), AttachmentError> {
        for (name, &value) in self.indirect.iter().zip(values) {
            if !value.is_finite() || value < 0.0 {
                return Err(self.error(
                    call,
                    format!(
                        "{context}: returned {name} = {value}; values of indirect fluents must be finite and non-negative"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The request's weights are none or one per indirect fluent.
    fn check_weights(&self, call: &str, request: &Request) -> Result<(), AttachmentError> {
        if !request.cost_weights.is_empty() && request.cost_weights.len() != self.indirect.len() {
            return Err(self.error(
                call,
                format!(
                    "the planner passed {} cost weights for {} indirect fluents",
                    request.cost_weights.len(),
                    self.indirect.len()
                ),
            ));
        }
        Ok(())
    }

    fn raw_call(
        &self,
        call_name: &str,
        call: &Call<'_>,
        state: &[u8],
    ) -> Result<RawCall, AttachmentError> {
        RawCall::new(
            call.action,
            call.args,
            call.trigger_args,
            state,
            call.is_heuristic,
        )
        .ok_or_else(|| {
            self.error(
                call_name,
                format!("{}: a name contains a NUL byte", describe(call)),
            )
        })
    }

    fn waypoints(
        &self,
        call: &str,
        plan: &ffi::MotionPlan,
        context: &dyn std::fmt::Display,
    ) -> Result<MotionPlan, AttachmentError> {
        let fail = |message: String| self.error(call, format!("{context}: {message}"));
        if plan.instantiation.is_null() {
            return Err(fail("returned a null instantiation label".to_owned()));
        }
        let report = CallReport::new(self.name(), "reading a motion plan");
        let instantiation = guarded::read_cstr(&report, plan.instantiation, limits::MAX_NAME_BYTES)
            .ok_or_else(|| {
                fail(format!(
                    "instantiation label longer than {} bytes",
                    limits::MAX_NAME_BYTES
                ))
            })?;
        if plan.n_waypoints > limits::MAX_WAYPOINTS {
            return Err(fail(format!(
                "returned {} waypoints, more than the cap of {}",
                plan.n_waypoints,
                limits::MAX_WAYPOINTS
            )));
        }
        if plan.n_waypoints > 0 && plan.waypoints.is_null() {
            return Err(fail(format!(
                "returned a null waypoint array of {} entries",
                plan.n_waypoints
            )));
        }
        // `n_waypoints` entries handed out by the plugin; read guarded.
        let raw = guarded::read_slice(
            &report,
            plan.waypoints,
            plan.n_waypoints,
            limits::MAX_WAYPOINTS,
            "waypoint array",
        )
        .map_err(fail)?;
        let mut waypoints = Vec::with_capacity(raw.len());
        for (i, w) in raw.iter().enumerate() {
            if w.pose.iter().chain(&w.covariance).any(|v| !v.is_finite()) {
                return Err(fail(format!(
                    "waypoint {i} has a non-finite pose or covariance"
                )));
            }
            waypoints.push(Waypoint {
                pose: w.pose,
                covariance: w.covariance,
                node: (w.node != ffi::NO_NODE).then_some(w.node),
            });
        }
        Ok(MotionPlan {
            instantiation,
            waypoints,
        })
    }
}

impl PluginAttachment {
    /// Copy an answer set the plugin filled (every read guarded, every length capped) and
    /// check it; the caller releases it with `free_answer_set` whatever this returns.
    fn read_answer_set(
        &self,
        set: &ffi::AnswerSet,
        request: &Request,
        context: &str,
    ) -> Result<Alternatives, AttachmentError> {
        const CALL: &str = "evaluate_alternatives";
        let fail = |message: String| self.error(CALL, format!("{context}: {message}"));
        let report = CallReport::new(self.name(), "reading an answer set");
        let raw = guarded::read_slice(
            &report,
            set.alternatives.cast_const(),
            set.n_alternatives,
            limits::MAX_ALTERNATIVES,
            "list of alternatives",
        )
        .map_err(fail)?;
        let mut items = Vec::with_capacity(raw.len());
        for (i, alt) in raw.iter().enumerate() {
            let here = Element {
                set: &context,
                kind: "alternative",
                index: i,
            };
            items.push(self.read_outcome(CALL, &report, alt, &here)?);
        }
        let complete = match set.complete {
            0 => false,
            1 => true,
            other => return Err(fail(format!("has the complete flag {other} (0 or 1)"))),
        };
        let omitted_bound = if complete {
            f64::INFINITY
        } else {
            set.omitted_bound
        };
        if omitted_bound.is_nan() || omitted_bound < request.floor {
            return Err(fail(format!(
                "returned an incomplete set with omitted_bound {omitted_bound}, which must be a \
                 number no smaller than the request's floor {}",
                request.floor
            )));
        }
        Ok(Alternatives {
            items,
            omitted_bound,
            complete,
        })
    }

    /// Copy and check one outcome the plugin handed out inside a set (an alternative, or
    /// a step's outcome); `context` names it in errors (`(goto_region s a): alternative 0`).
    fn read_outcome(
        &self,
        call: &str,
        report: &CallReport,
        alt: &ffi::Alternative,
        context: &dyn std::fmt::Display,
    ) -> Result<Alternative, AttachmentError> {
        let at = |message: String| self.error(call, format!("{context}: {message}"));
        let n_indirect = self.indirect.len();
        if alt.n_values != n_indirect {
            return Err(at(format!(
                "has {} values for {n_indirect} indirect fluents",
                alt.n_values
            )));
        }
        let values = guarded::read_slice(
            report,
            alt.values.cast_const(),
            alt.n_values,
            limits::MAX_FLUENTS,
            "value array",
        )
        .map_err(at)?;
        if alt.state.data.is_null() && alt.state.len != 0 {
            return Err(at(format!(
                "returned a null state pointer with a length of {} bytes",
                alt.state.len
            )));
        }
        let state = guarded::read_shared(
            report,
            alt.state.data.cast_const(),
            alt.state.len,
            limits::MAX_STATE_BYTES,
            "state",
        )
        .map_err(at)?;
        let plan = &alt.motion_plan;
        let motion_plan = if plan.instantiation.is_null() && plan.n_waypoints == 0 {
            None
        } else {
            Some(self.waypoints(call, plan, context)?)
        };
        let feasible = match alt.feasible {
            0 => false,
            1 => true,
            other => return Err(at(format!("has the feasible flag {other} (0 or 1)"))),
        };
        if feasible {
            self.check_values(call, context, &values)?;
        }
        Ok(Alternative {
            feasible,
            values,
            state,
            motion_plan,
        })
    }

    /// One step of a set or family, checked: its outcome, its finished flag (which must be
    /// `finished`, when given), and, when feasible, `remaining_bound` non-negative (0 when
    /// finished). `bound_read` false: the bound is not read (a family's walks have theirs
    /// apart) and is returned as 0.
    fn read_step(
        &self,
        call: &str,
        report: &CallReport,
        step: &ffi::Step,
        here: &dyn std::fmt::Display,
        finished_as: Option<bool>,
        bound_read: bool,
    ) -> Result<Step, AttachmentError> {
        let at = |message: String| self.error(call, format!("{here}: {message}"));
        let outcome = self.read_outcome(call, report, &step.outcome, here)?;
        let finished = match step.finished {
            0 => false,
            1 => true,
            other => return Err(at(format!("has the finished flag {other} (0 or 1)"))),
        };
        if let Some(expected) = finished_as
            && finished != expected
        {
            return Err(at(format!(
                "has finished = {}, which must be {} here",
                u8::from(finished),
                u8::from(expected)
            )));
        }
        let bound = if bound_read {
            step.remaining_bound
        } else {
            0.0
        };
        if outcome.feasible && bound_read {
            if bound.is_nan() || bound < 0.0 {
                return Err(at(format!(
                    "returned remaining_bound = {bound}, which must be non-negative \
                     (or infinite where the action cannot end)"
                )));
            }
            if finished && bound != 0.0 {
                return Err(at(format!(
                    "is finished but returned remaining_bound = {bound}, which must then be 0"
                )));
            }
        }
        Ok(Step {
            feasible: outcome.feasible,
            values: outcome.values,
            state: outcome.state,
            motion_plan: outcome.motion_plan,
            remaining_bound: bound,
            finished,
        })
    }

    /// Copy a step family the plugin filled for `n_calls` calls (every read guarded,
    /// every length capped) and check it as `evaluate_steps`' answers are checked, per
    /// call, and its lengths; the caller releases it with `free_step_family` whatever this
    /// returns. Errors name the call (formatted only then).
    fn read_step_family(
        &self,
        family: &ffi::StepFamily,
        calls: &[Call<'_>],
        first: &str,
    ) -> Result<Option<StepFamily>, AttachmentError> {
        const CALL: &str = "evaluate_step_family";
        let n_calls = calls.len();
        let fail = |message: String| self.error(CALL, format!("{first}: {message}"));
        match family.stepwise {
            0 if family.n_walks == 0
                && family.n_finished == 0
                && family.n_bounds == 0
                && family.n_counts == 0 =>
            {
                return Ok(None);
            }
            0 => {
                return Err(fail(format!(
                    "answered not as a family (stepwise = 0) with {} steps in progress, {} \
                     finished steps, {} bounds and {} counts, which must all be 0",
                    family.n_walks, family.n_finished, family.n_bounds, family.n_counts
                )));
            }
            1 => {}
            other => return Err(fail(format!("has the stepwise flag {other} (0 or 1)"))),
        }
        if family.n_counts != n_calls {
            return Err(fail(format!(
                "returned n_counts = {} finished counts for {n_calls} calls (one per call)",
                family.n_counts
            )));
        }
        if Some(family.n_bounds) != n_calls.checked_mul(family.n_walks) {
            return Err(fail(format!(
                "returned n_bounds = {} for {n_calls} calls and n_walks = {} (one per call and \
                 step in progress)",
                family.n_bounds, family.n_walks
            )));
        }
        let report = CallReport::new(self.name(), "reading a step family");
        let cap = limits::MAX_STEPS;
        let counts = guarded::read_slice(
            &report,
            family.finished_counts.cast_const(),
            family.n_counts,
            limits::MAX_FAMILY,
            "list of finished counts",
        )
        .map_err(fail)?;
        let total = counts.iter().try_fold(0usize, |a, &n| a.checked_add(n));
        if total != Some(family.n_finished) {
            return Err(fail(format!(
                "returned finished counts summing to {} for n_finished = {}",
                total.map_or("more than usize::MAX".to_owned(), |t| t.to_string()),
                family.n_finished
            )));
        }
        let raw_walks = guarded::read_slice(
            &report,
            family.walks.cast_const(),
            family.n_walks,
            cap,
            "list of steps in progress",
        )
        .map_err(fail)?;
        let bounds = guarded::read_slice(
            &report,
            family.bounds.cast_const(),
            family.n_bounds,
            cap.saturating_mul(limits::MAX_FAMILY),
            "list of remaining bounds",
        )
        .map_err(fail)?;
        // Each member may finish as many steps as one call may return, as asked call by
        // call; the family as a whole, that many per member.
        if let Some(c) = counts.iter().position(|&n| n > cap) {
            return Err(fail(format!(
                "returned {} finished steps for call {c} (at most {cap} per call)",
                counts[c]
            )));
        }
        let raw_finished = guarded::read_slice(
            &report,
            family.finished.cast_const(),
            family.n_finished,
            cap.saturating_mul(n_calls),
            "list of finished steps",
        )
        .map_err(fail)?;
        let mut walks = Vec::with_capacity(raw_walks.len());
        for (w, step) in raw_walks.iter().enumerate() {
            let here = Element {
                set: &first,
                kind: "step in progress",
                index: w,
            };
            let step = self.read_step(CALL, &report, step, &here, Some(false), false)?;
            if step.feasible {
                for (c, call) in calls.iter().enumerate() {
                    let bound = bounds[c * raw_walks.len() + w];
                    if bound.is_nan() || bound < 0.0 {
                        return Err(self.error(
                            CALL,
                            format!(
                                "{}: step in progress {w}: returned remaining bound {bound} \
                                 (bounds[{}]), which must be non-negative (or infinite where the \
                                 action cannot end)",
                                describe(call),
                                c * raw_walks.len() + w
                            ),
                        ));
                    }
                }
            }
            walks.push(step);
        }
        let mut finished = Vec::with_capacity(raw_finished.len());
        let mut next = 0;
        for (c, &count) in counts.iter().enumerate() {
            for i in 0..count {
                let here = Element {
                    set: &Described(&calls[c]),
                    kind: "finished step",
                    index: i,
                };
                let step =
                    self.read_step(CALL, &report, &raw_finished[next], &here, Some(true), true)?;
                finished.push(step);
                next += 1;
            }
        }
        Ok(Some(StepFamily {
            walks,
            bounds,
            finished,
            finished_counts: counts,
        }))
    }

    /// Copy a step set the plugin filled (every read guarded, every length capped) and
    /// check it; the caller releases it with `free_step_set` whatever this returns.
    fn read_step_set(
        &self,
        set: &ffi::StepSet,
        context: &str,
    ) -> Result<Option<Vec<Step>>, AttachmentError> {
        const CALL: &str = "evaluate_steps";
        let fail = |message: String| self.error(CALL, format!("{context}: {message}"));
        match set.stepwise {
            0 if set.n_steps == 0 => return Ok(None),
            0 => {
                return Err(fail(format!(
                    "answered not stepwise (stepwise = 0) with {} steps, which must be none",
                    set.n_steps
                )));
            }
            1 => {}
            other => return Err(fail(format!("has the stepwise flag {other} (0 or 1)"))),
        }
        let report = CallReport::new(self.name(), "reading a step set");
        let raw = guarded::read_slice(
            &report,
            set.steps.cast_const(),
            set.n_steps,
            limits::MAX_STEPS,
            "list of steps",
        )
        .map_err(fail)?;
        let mut steps = Vec::with_capacity(raw.len());
        for (i, step) in raw.iter().enumerate() {
            let here = Element {
                set: &context,
                kind: "step",
                index: i,
            };
            steps.push(self.read_step(CALL, &report, step, &here, None, true)?);
        }
        Ok(Some(steps))
    }
}

/// A zeroed step family, as the host hands it to `evaluate_step_family`.
fn empty_family() -> ffi::StepFamily {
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
    }
}

/// One element of a set a plugin returned, as errors name it (`(goto_region r s a): step
/// 3`); formatted only when an error is reported (a step set is read per expansion).
struct Element<'a> {
    set: &'a dyn std::fmt::Display,
    kind: &'static str,
    index: usize,
}

impl std::fmt::Display for Element<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} {}", self.set, self.kind, self.index)
    }
}

/// A [`Request`] copied into what a call body owns, and its C view (ABI 1.1 and 1.2).
struct OwnedRequest {
    weights: Vec<f64>,
    floor: f64,
    ceiling: f64,
    want_motion_plans: u8,
}

impl OwnedRequest {
    fn new(request: &Request) -> OwnedRequest {
        OwnedRequest {
            weights: request.cost_weights.clone(),
            floor: request.floor,
            ceiling: request.ceiling,
            want_motion_plans: u8::from(request.want_motion_plans),
        }
    }

    /// The C request, pointing into `self`'s weights.
    fn raw(&self) -> ffi::Request {
        ffi::Request {
            cost_weights: if self.weights.is_empty() {
                std::ptr::null()
            } else {
                self.weights.as_ptr()
            },
            n_weights: self.weights.len(),
            floor: self.floor,
            ceiling: self.ceiling,
            want_motion_plans: self.want_motion_plans,
        }
    }
}

impl PluginAttachment {
    /// `state_key` or `dominance_key`: the key of `state`, a buffer the plugin hands out.
    fn key(
        &self,
        call: &'static str,
        entry: ffi::StateKeyFn,
        state: &[u8],
    ) -> Result<Vec<u8>, AttachmentError> {
        // Held for the call and for freeing what it returned: the free functions belong
        // to the plugin too, and are serialised with it when it is not thread-safe.
        let _guard = self.lock();
        self.usable(call)?;
        let ctx = Ctx(self.ctx);
        let body = move |state: &[u8]| {
            let mut key = ffi::Buffer {
                data: std::ptr::null_mut(),
                len: 0,
            };
            let mut error: *mut c_char = std::ptr::null_mut();
            // SAFETY: a live context; the state and out-pointers outlive the call.
            let status =
                unsafe { entry(ctx.get(), state.as_ptr(), state.len(), &mut key, &mut error) };
            (status, key, Message(error))
        };
        // Asked once or twice per search node: without a time limit the call reads the
        // planner's state in place; with one, the body owns a copy, since an abandoned
        // call may outlive it.
        let (status, key, error) = if self.call_timeout.is_none() {
            CallReport::new(self.name(), call).during(|| body(state))
        } else {
            let state = state.to_vec();
            // SAFETY: the body owns a copy of the state and its out-pointers.
            unsafe { self.limited(call, "", move || body(&state)) }?
        };
        let error = error.0;
        self.status(call, status, error)?;
        self.take_buffer(call, "key", key)
    }
}

fn fluent_name(report: &CallReport, ptr: *const c_char) -> Result<String, String> {
    if ptr.is_null() {
        return Err("returned a null fluent name".to_owned());
    }
    // A NUL-terminated string of context lifetime; read guarded, at most the cap.
    let name = guarded::read_cstr(report, ptr, limits::MAX_NAME_BYTES).ok_or_else(|| {
        format!(
            "a fluent name is longer than {} bytes",
            limits::MAX_NAME_BYTES
        )
    })?;
    if name.is_empty() || name.chars().any(char::is_whitespace) {
        return Err(format!("`{name}` is not a fluent name"));
    }
    Ok(name.to_lowercase())
}

/// The plugin's context pointer, carried into a limited call. A method reads it so that
/// closures capture the wrapper, not the bare pointer.
#[derive(Clone, Copy)]
struct Ctx(*mut c_void);

impl Ctx {
    fn get(self) -> *mut c_void {
        self.0
    }
}

/// An error message pointer handed out by the plugin, carried back from a limited call.
struct Message(*mut c_char);

/// `1.5` for 1.5 s, as the command line takes it.
fn seconds(duration: Duration) -> String {
    format!("{}", duration.as_secs_f64())
}

impl Drop for PluginAttachment {
    fn drop(&mut self) {
        if self.abandoned.load(Ordering::SeqCst) {
            // An abandoned call may still be running in the context and the library's
            // code: destroying or unloading either under it would be undefined
            // behaviour, so both are leaked until the process exits.
            std::mem::forget(self.plugin.clone());
            return;
        }
        if let Some(destroy) = self.table().destroy {
            let _guard = self.lock();
            // SAFETY: the context came from `create` and is destroyed exactly once,
            // after every other call on it.
            CallReport::new(self.name(), "destroy").during(|| unsafe { destroy(self.ctx) });
        }
    }
}

impl Attachment for PluginAttachment {
    fn name(&self) -> &str {
        &self.plugin.info().name
    }

    fn indirect_fluents(&self) -> &[String] {
        &self.indirect
    }

    fn trigger_fluent(&self) -> &str {
        &self.trigger
    }

    fn initial_state(&self) -> Result<AttachmentState, AttachmentError> {
        // Held for the call and for freeing what it returned: the free functions belong
        // to the plugin too, and are serialised with it when it is not thread-safe.
        let _guard = self.lock();
        self.usable("initial_state")?;
        let Some(initial_state) = self.table().initial_state else {
            return Err(self.error("initial_state", "no initial_state entry point"));
        };
        let ctx = Ctx(self.ctx);
        // SAFETY: the body owns its out-pointers and captures only the context.
        let (status, state, error) = {
            let body = move || {
                let mut state = ffi::Buffer {
                    data: std::ptr::null_mut(),
                    len: 0,
                };
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context and out-pointers owned by this closure.
                let status = unsafe { initial_state(ctx.get(), &mut state, &mut error) };
                (status, state, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited("initial_state", "", body) }?
        };
        let error = error.0;
        self.status("initial_state", status, error)?;
        Ok(Arc::from(self.take_buffer(
            "initial_state",
            "state",
            state,
        )?))
    }

    fn evaluate(&self, call: &Call<'_>) -> Result<Answer, AttachmentError> {
        // Held for the call and for freeing what it returned: the free functions belong
        // to the plugin too, and are serialised with it when it is not thread-safe.
        let _guard = self.lock();
        self.usable("evaluate")?;
        let Some(evaluate) = self.table().evaluate else {
            return Err(self.error("evaluate", "no evaluate entry point"));
        };
        // The call points into a copy of the state that the body owns: the planner's
        // buffer may be freed while an abandoned call still reads it.
        let state = call.state.to_vec();
        let raw = self.raw_call("evaluate", call, &state)?;
        let n_values = self.indirect.len();
        let ctx = Ctx(self.ctx);
        let context = describe(call);
        // SAFETY: the body owns the call, the values and the out-pointers, and captures
        // only the context besides.
        let (status, values, answer, error) = {
            let body = move || {
                let _state = state;
                let mut values = vec![f64::NAN; n_values];
                let mut answer = ffi::Answer {
                    values: values.as_mut_ptr(),
                    n_values: values.len(),
                    state: ffi::Buffer {
                        data: std::ptr::null_mut(),
                        len: 0,
                    },
                    feasible: 0,
                };
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context; the call and the answer are owned by this
                // closure and valid for the duration of the call.
                let status = unsafe { evaluate(ctx.get(), &raw.call, &mut answer, &mut error) };
                (status, values, answer, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited("evaluate", &context, body) }?
        };
        let error = error.0;
        self.status("evaluate", status, error)
            .map_err(|e| AttachmentError {
                message: format!("{context}: {}", e.message),
                ..e
            })?;
        let state = self
            .take_buffer("evaluate", "state", answer.state)
            .map_err(|e| AttachmentError {
                message: format!("{context}: {}", e.message),
                ..e
            })?;
        let feasible = answer.feasible != 0;
        if feasible {
            self.check_values("evaluate", &context, &values)?;
        }
        Ok(Answer {
            feasible,
            values,
            state: Arc::from(state),
        })
    }

    fn lower_bound(
        &self,
        action: &str,
        args: &[&str],
        trigger_args: &[&str],
    ) -> Result<Option<Vec<f64>>, AttachmentError> {
        // Held for the call and for freeing what it returned.
        let _guard = self.lock();
        let Some(lower_bound) = self.table().lower_bound else {
            return Ok(None);
        };
        let call = Call {
            action,
            args,
            trigger_args,
            state: &[],
            is_heuristic: true,
        };
        self.usable("lower_bound")?;
        let raw = self.raw_call("lower_bound", &call, &[])?;
        let n_values = self.indirect.len();
        let ctx = Ctx(self.ctx);
        let context = describe(&call);
        // SAFETY: the body owns the call, the values and the out-pointers.
        let (status, values, known, error) = {
            let body = move || {
                let mut values = vec![f64::NAN; n_values];
                let mut known = 0u8;
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context; every pointer is owned by this closure.
                let status = unsafe {
                    lower_bound(
                        ctx.get(),
                        &raw.call,
                        values.as_mut_ptr(),
                        values.len(),
                        &mut known,
                        &mut error,
                    )
                };
                (status, values, known, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited("lower_bound", &context, body) }?
        };
        let error = error.0;
        self.status("lower_bound", status, error)
            .map_err(|e| AttachmentError {
                message: format!("{context}: {}", e.message),
                ..e
            })?;
        if known == 0 {
            return Ok(None);
        }
        self.check_values("lower_bound", &context, &values)?;
        Ok(Some(values))
    }

    fn dominates(&self, a: &[u8], b: &[u8]) -> Result<Option<bool>, AttachmentError> {
        // Held for the call and for freeing what it returned: the free functions belong
        // to the plugin too, and are serialised with it when it is not thread-safe.
        let _guard = self.lock();
        let Some(dominates) = self.table().dominates else {
            return Ok(None);
        };
        self.usable("dominates")?;
        let ctx = Ctx(self.ctx);
        let call = move |a: &[u8], b: &[u8]| {
            let mut verdict = ffi::VERDICT_UNKNOWN;
            let mut error: *mut c_char = std::ptr::null_mut();
            // SAFETY: a live context; both states and the out-pointers outlive the call.
            let status = unsafe {
                dominates(
                    ctx.get(),
                    a.as_ptr(),
                    a.len(),
                    b.as_ptr(),
                    b.len(),
                    &mut verdict,
                    &mut error,
                )
            };
            (status, verdict, Message(error))
        };
        // A task search asks this for most nodes it generates, against many stored nodes:
        // without a time limit the call reads the planner's buffers in place; with one,
        // the body owns copies, since an abandoned call may outlive them.
        let (status, verdict, error) = if self.call_timeout.is_none() {
            CallReport::new(self.name(), "dominates").during(|| call(a, b))
        } else {
            let (a, b) = (a.to_vec(), b.to_vec());
            // SAFETY: the body owns copies of both states and its out-pointers.
            unsafe { self.limited("dominates", "", move || call(&a, &b)) }?
        };
        let error = error.0;
        self.status("dominates", status, error)?;
        match verdict {
            ffi::VERDICT_YES => Ok(Some(true)),
            ffi::VERDICT_NO => Ok(Some(false)),
            ffi::VERDICT_UNKNOWN => Ok(None),
            other => Err(self.error("dominates", format!("returned the unknown verdict {other}"))),
        }
    }

    fn state_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        let Some(state_key) = self.table().state_key else {
            return Ok(state.to_vec());
        };
        self.key("state_key", state_key, state)
    }

    fn dominance_key(&self, state: &[u8]) -> Result<Vec<u8>, AttachmentError> {
        let Some(dominance_key) = self.table().dominance_key else {
            return Ok(Vec::new());
        };
        self.key("dominance_key", dominance_key, state)
    }

    fn dominance_bounds(&self, state: &[u8]) -> Result<Option<DominanceBounds>, AttachmentError> {
        const CALL: &str = "dominance_bounds";
        // Held for the call, as every entry point: the plugin may not be thread-safe.
        let _guard = self.lock();
        let Some(entry) = self.table().dominance_bounds else {
            return Ok(None);
        };
        self.usable(CALL)?;
        let ctx = Ctx(self.ctx);
        let body = move |state: &[u8]| {
            // On the stack: this is asked once per new search node.
            let mut lo = [f64::NAN; ffi::BOUNDS_CAPACITY];
            let mut hi = [f64::NAN; ffi::BOUNDS_CAPACITY];
            let mut count = usize::MAX;
            let mut error: *mut c_char = std::ptr::null_mut();
            // SAFETY: a live context; the state, the two arrays of BOUNDS_CAPACITY
            // doubles and the out-pointers outlive the call.
            let status = unsafe {
                entry(
                    ctx.get(),
                    if state.is_empty() {
                        std::ptr::null()
                    } else {
                        state.as_ptr()
                    },
                    state.len(),
                    lo.as_mut_ptr(),
                    hi.as_mut_ptr(),
                    ffi::BOUNDS_CAPACITY,
                    &mut count,
                    &mut error,
                )
            };
            (status, lo, hi, count, Message(error))
        };
        // As `key`: in place without a time limit, on a copy with one.
        let (status, lo, hi, count, error) = if self.call_timeout.is_none() {
            CallReport::new(self.name(), CALL).during(|| body(state))
        } else {
            let state = state.to_vec();
            // SAFETY: the body owns a copy of the state, both arrays and its out-pointers.
            unsafe { self.limited(CALL, "", move || body(&state)) }?
        };
        let error = error.0;
        self.status(CALL, status, error)?;
        if count == usize::MAX {
            return Err(self.error(CALL, "returned without setting the count".to_owned()));
        }
        if count > ffi::BOUNDS_CAPACITY {
            return Err(self.error(
                CALL,
                format!(
                    "returned count = {count}, more than the capacity {} it was given",
                    ffi::BOUNDS_CAPACITY
                ),
            ));
        }
        if count == 0 {
            return Ok(None);
        }
        for (side, numbers) in [("lo", &lo), ("hi", &hi)] {
            if let Some(i) = numbers[..count].iter().position(|x| x.is_nan()) {
                return Err(self.error(
                    CALL,
                    format!(
                        "returned {side}[{i}] = NaN (of {count} numbers); bounds must not be NaN"
                    ),
                ));
            }
        }
        Ok(Some(DominanceBounds {
            lo: lo[..count].to_vec(),
            hi: hi[..count].to_vec(),
        }))
    }

    fn motion_plan(&self, call: &Call<'_>) -> Result<Option<MotionPlan>, AttachmentError> {
        // Held for the call and for freeing what it returned: the free functions belong
        // to the plugin too, and are serialised with it when it is not thread-safe.
        let _guard = self.lock();
        let Some(motion_plan) = self.table().motion_plan else {
            return Ok(None);
        };
        self.usable("motion_plan")?;
        // The call points into a copy of the state that the body owns: the planner's
        // buffer may be freed while an abandoned call still reads it.
        let state = call.state.to_vec();
        let raw = self.raw_call("motion_plan", call, &state)?;
        let ctx = Ctx(self.ctx);
        let context = describe(call);
        // SAFETY: the body owns the call and its out-pointers.
        let (status, mut plan, has_plan, error) = {
            let body = move || {
                let _state = state;
                let mut plan = ffi::MotionPlan {
                    instantiation: std::ptr::null_mut(),
                    waypoints: std::ptr::null_mut(),
                    n_waypoints: 0,
                };
                let mut has_plan = 0u8;
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context; the call and out-pointers are owned by this
                // closure.
                let status = unsafe {
                    motion_plan(ctx.get(), &raw.call, &mut plan, &mut has_plan, &mut error)
                };
                (status, plan, has_plan, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited("motion_plan", &context, body) }?
        };
        let error = error.0;
        self.status("motion_plan", status, error)
            .map_err(|e| AttachmentError {
                message: format!("{context}: {}", e.message),
                ..e
            })?;
        if has_plan == 0 {
            return Ok(None);
        }
        let converted = self.waypoints("motion_plan", &plan, &context);
        if let Some(free_motion_plan) = self.table().free_motion_plan {
            // SAFETY: filled by this plugin's `motion_plan`, released exactly once.
            CallReport::new(self.name(), "free_motion_plan")
                .during(|| unsafe { free_motion_plan(&mut plan) });
        }
        converted.map(Some)
    }

    fn evaluate_alternatives(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Alternatives, AttachmentError> {
        let (Some(evaluate_alternatives), Some(free_answer_set)) = (
            self.table().evaluate_alternatives,
            self.table().free_answer_set,
        ) else {
            // A 1.0 plugin, or a later one without alternatives: its one answer.
            let answer = self.evaluate(call)?;
            let plan = if request.want_motion_plans && answer.feasible {
                self.motion_plan(call)?
            } else {
                None
            };
            return Ok(Alternatives::single(answer, plan));
        };
        // Held for the call and for freeing what it returned.
        let _guard = self.lock();
        self.usable("evaluate_alternatives")?;
        self.check_weights("evaluate_alternatives", request)?;
        // The call and the request point into copies the body owns: the planner's buffers
        // may be freed while an abandoned call still reads them.
        let state = call.state.to_vec();
        let raw = self.raw_call("evaluate_alternatives", call, &state)?;
        let owned_request = OwnedRequest::new(request);
        let ctx = Ctx(self.ctx);
        let context = describe(call);
        // SAFETY: the body owns the call, the request and the out-pointers, and captures
        // only the context besides.
        let (status, mut set, error) = {
            let body = move || {
                let _state = state;
                let request = owned_request.raw();
                let mut set = ffi::AnswerSet {
                    alternatives: std::ptr::null_mut(),
                    n_alternatives: 0,
                    omitted_bound: 0.0,
                    complete: 0,
                    plugin_data: std::ptr::null_mut(),
                };
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context; the call, the request and the set are owned by
                // this closure and valid for the duration of the call.
                let status = unsafe {
                    evaluate_alternatives(ctx.get(), &raw.call, &request, &mut set, &mut error)
                };
                (status, set, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited("evaluate_alternatives", &context, body) }?
        };
        let error = error.0;
        let read = if status == ffi::STATUS_OK {
            Some(self.read_answer_set(&set, request, &context))
        } else {
            None
        };
        // SAFETY: filled (or left zeroed) by this plugin's `evaluate_alternatives`,
        // released exactly once, also after an error return.
        CallReport::new(self.name(), "free_answer_set")
            .during(|| unsafe { free_answer_set(&mut set) });
        self.status("evaluate_alternatives", status, error)
            .map_err(|e| AttachmentError {
                message: format!("{context}: {}", e.message),
                ..e
            })?;
        match read {
            Some(result) => result,
            None => Err(self.error(
                "evaluate_alternatives",
                format!("{context}: returned the unknown status {status}"),
            )),
        }
    }

    fn evaluate_steps(
        &self,
        call: &Call<'_>,
        request: &Request,
    ) -> Result<Option<Vec<Step>>, AttachmentError> {
        // A table of minor 0 or 1 has no 1.2 entries (read as null); a 1.2 table may
        // leave them null too: no call is stepwise.
        if self.table().abi_minor < 2 {
            return Ok(None);
        }
        let (Some(evaluate_steps), Some(free_step_set)) =
            (self.table().evaluate_steps, self.table().free_step_set)
        else {
            return Ok(None);
        };
        // Held for the call and for freeing what it returned.
        let _guard = self.lock();
        self.usable("evaluate_steps")?;
        self.check_weights("evaluate_steps", request)?;
        // The call and the request point into copies the body owns: the planner's buffers
        // may be freed while an abandoned call still reads them.
        let state = call.state.to_vec();
        let raw = self.raw_call("evaluate_steps", call, &state)?;
        let owned_request = OwnedRequest::new(request);
        let ctx = Ctx(self.ctx);
        let context = describe(call);
        // SAFETY: the body owns the call, the request and the out-pointers, and captures
        // only the context besides.
        let (status, mut set, error) = {
            let body = move || {
                let _state = state;
                let request = owned_request.raw();
                let mut set = ffi::StepSet {
                    steps: std::ptr::null_mut(),
                    n_steps: 0,
                    stepwise: 0,
                    plugin_data: std::ptr::null_mut(),
                };
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context; the call, the request and the set are owned by
                // this closure and valid for the duration of the call.
                let status =
                    unsafe { evaluate_steps(ctx.get(), &raw.call, &request, &mut set, &mut error) };
                (status, set, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited("evaluate_steps", &context, body) }?
        };
        let error = error.0;
        let read = if status == ffi::STATUS_OK {
            Some(self.read_step_set(&set, &context))
        } else {
            None
        };
        // SAFETY: filled (or left zeroed) by this plugin's `evaluate_steps`, released
        // exactly once, also after an error return.
        CallReport::new(self.name(), "free_step_set").during(|| unsafe { free_step_set(&mut set) });
        self.status("evaluate_steps", status, error)
            .map_err(|e| AttachmentError {
                message: format!("{context}: {}", e.message),
                ..e
            })?;
        match read {
            Some(result) => result,
            None => Err(self.error(
                "evaluate_steps",
                format!("{context}: returned the unknown status {status}"),
            )),
        }
    }

    fn evaluate_step_family(
        &self,
        calls: &[Call<'_>],
        requests: &[Request],
    ) -> Result<FamilySteps, AttachmentError> {
        const CALL: &str = "evaluate_step_family";
        // A table of minor 3 or less has no 1.4 entries (read as null), and a 1.4 table
        // may leave them null: each call is asked on its own.
        let entries = (
            self.table().evaluate_step_family,
            self.table().free_step_family,
        );
        let (Some(evaluate_step_family), Some(free_step_family)) = entries else {
            return tmpnav_task::attachment::steps_per_call(self, calls, requests);
        };
        if calls.len() != requests.len() {
            return Err(self.error(
                CALL,
                format!(
                    "the planner passed {} calls and {} requests (as many of each expected)",
                    calls.len(),
                    requests.len(),
                ),
            ));
        }
        // A family larger than the host reads back in one answer is asked call by call:
        // slower, the same steps.
        if self.table().abi_minor < 4 || calls.is_empty() || calls.len() > limits::MAX_FAMILY {
            return tmpnav_task::attachment::steps_per_call(self, calls, requests);
        }
        // Held for the call and for freeing what it returned.
        let _guard = self.lock();
        self.usable(CALL)?;
        for request in requests {
            self.check_weights(CALL, request)?;
        }
        // The calls and requests point into copies the body owns: the planner's buffers
        // may be freed while an abandoned call still reads them. The state is the same
        // for every call (the planner asks families of one state), copied once.
        let state = calls[0].state.to_vec();
        if let Some(other) = calls.iter().find(|c| c.state != calls[0].state) {
            return Err(self.error(
                CALL,
                format!(
                    "{}: the planner passed calls of different states in one family",
                    describe(other)
                ),
            ));
        }
        let raws = RawFamily::new(calls, &state).ok_or_else(|| {
            self.error(
                CALL,
                format!("{}: a name contains a NUL byte", describe(&calls[0])),
            )
        })?;
        let owned: Vec<OwnedRequest> = requests.iter().map(OwnedRequest::new).collect();
        // The first call names the family in errors and time-outs; each call is named
        // where its own answer is wrong (formatted only then).
        let first = describe(&calls[0]);
        let ctx = Ctx(self.ctx);
        // SAFETY: the body owns the calls, the requests and the out-pointers, and captures
        // only the context besides.
        let (status, mut family, error) = {
            let body = move || {
                let _state = state;
                let raw_calls = &raws.calls;
                let raw_requests: Vec<ffi::Request> = owned.iter().map(OwnedRequest::raw).collect();
                let mut family = empty_family();
                let mut error: *mut c_char = std::ptr::null_mut();
                // SAFETY: a live context; the calls, the requests and the family are owned
                // by this closure and valid for the duration of the call.
                let status = unsafe {
                    evaluate_step_family(
                        ctx.get(),
                        raw_calls.as_ptr(),
                        raw_calls.len(),
                        raw_requests.as_ptr(),
                        &mut family,
                        &mut error,
                    )
                };
                (status, family, Message(error))
            };
            // SAFETY: see the comment above.
            unsafe { self.limited(CALL, &first, body) }?
        };
        let error = error.0;
        let read = if status == ffi::STATUS_OK {
            Some(self.read_step_family(&family, calls, &first))
        } else {
            None
        };
        // SAFETY: filled (or left zeroed) by this plugin's `evaluate_step_family`, released
        // exactly once, also after an error return.
        CallReport::new(self.name(), "free_step_family")
            .during(|| unsafe { free_step_family(&mut family) });
        self.status(CALL, status, error)
            .map_err(|e| AttachmentError {
                message: format!("{first}: {}", e.message),
                ..e
            })?;
        match read {
            Some(Ok(Some(shared))) => Ok(FamilySteps::Shared(shared)),
            // Not answered as a family: each call on its own.
            Some(Ok(None)) => {
                drop(_guard);
                tmpnav_task::attachment::steps_per_call(self, calls, requests)
            }
            Some(Err(e)) => Err(e),
            None => Err(self.error(
                CALL,
                format!("{first}: returned the unknown status {status}"),
            )),
        }
    }

    fn thread_safe(&self) -> bool {
        self.plugin.info().thread_safe
    }
}
