//! Reporting a plugin that crashes: a fault signal raised inside a call into a plugin
//! ends the process with a message naming the plugin and the call, instead of a bare
//! "Segmentation fault".
//!
//! This is reporting, not containment. After a native plugin faults, its memory (and the
//! host's, which it shares) may be corrupt, so the only safe thing left to do is to say
//! what happened and exit; surviving a crash would need a process per plugin.
//!
//! How: every call into a plugin runs inside [`CallReport::during`], which points a
//! thread-local at a message preformatted for that call. A process-wide handler for
//! `SIGSEGV`, `SIGBUS`, `SIGILL`, `SIGFPE` and `SIGABRT`, installed once with `sigaction` and
//! `SA_ONSTACK` (so that a stack overflow inside the plugin can still be reported; each
//! thread that calls a plugin gets an alternate signal stack if it has none), checks that
//! thread-local: inside a call it writes the message with `write(2)` and leaves with
//! `_exit(`[`PLUGIN_CRASH_EXIT_CODE`]`)`, both async-signal-safe, nothing else. Outside a
//! call, or for a signal sent by another process (`kill -SEGV`), it puts back the
//! disposition that was there before (the default, or Rust's stack-overflow reporter)
//! and lets the signal take its usual course, so faults of the host itself behave
//! exactly as without this module.

use std::cell::{Cell, RefCell};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Once, OnceLock};

/// The exit code after a plugin crashed: `tmpnav`'s code for a plugin fault (1).
pub const PLUGIN_CRASH_EXIT_CODE: i32 = 1;

/// The signals reported, with their names as the message gives them.
const SIGNALS: [(libc::c_int, &str); 5] = [
    (libc::SIGSEGV, "SIGSEGV"),
    (libc::SIGBUS, "SIGBUS"),
    (libc::SIGILL, "SIGILL"),
    (libc::SIGFPE, "SIGFPE"),
    // A C plugin's `abort()` (a failed `assert`, a corrupt heap found by `free`).
    (libc::SIGABRT, "SIGABRT"),
];

/// Size of the alternate signal stack given to threads that have none: far more than the
/// handler needs, and above `MINSIGSTKSZ` everywhere.
const ALT_STACK_BYTES: usize = 64 * 1024;

/// What to say if the call in progress on this thread crashes: `head`, the signal's
/// name, [`DURING`], `call`, [`TAIL`]. The handler cannot format, so the pieces are ready
/// before the call; the plugin's part is built once per plugin and thread, not per call
/// (a task search calls `dominates` and `evaluate` millions of times).
#[derive(Debug)]
pub(crate) struct CallReport {
    /// ``tmpnav: plugin `NAME` crashed (``.
    head: Arc<[u8]>,
    /// The entry point called.
    call: &'static str,
}

const DURING: &str = ") during `";
const TAIL: &str = "`; the process cannot continue safely\n";

thread_local! {
    /// The report of the plugin call in progress on this thread, or null. Const-initialised
    /// and without a destructor, so reading it in the signal handler touches no lazy
    /// initialisation.
    static CURRENT: Cell<*const CallReport> = const { Cell::new(std::ptr::null()) };

    /// Whether this thread's alternate signal stack was seen to, and the one this module
    /// provided, if it had to.
    static ALT_STACK: RefCell<AltStackState> = const { RefCell::new(AltStackState::Unchecked) };
}

/// The dispositions found before ours, in the order of [`SIGNALS`], for handing a signal
/// back. Set once, before the handler is installed.
static PREVIOUS: OnceLock<[libc::sigaction; SIGNALS.len()]> = OnceLock::new();

static INSTALL: Once = Once::new();

/// Set by the first thread that reports a crash: plugin calls on several threads may fault
/// together, and one whole message is wanted, not interleaved pieces.
static REPORTING: AtomicBool = AtomicBool::new(false);

impl CallReport {
    /// The report for `call` (an entry point name such as `evaluate`) into `plugin`.
    pub(crate) fn new(plugin: &str, call: &'static str) -> CallReport {
        CallReport {
            head: head_for(plugin),
            call,
        }
    }

    /// The pieces of the message for `signal`, in order.
    fn pieces<'a>(&'a self, signal: &'a str) -> [&'a [u8]; 5] {
        [
            &self.head,
            signal.as_bytes(),
            DURING.as_bytes(),
            self.call.as_bytes(),
            TAIL.as_bytes(),
        ]
    }

    /// Run `body` (a call into the plugin) with this report armed on the current thread.
    pub(crate) fn during<T>(&self, body: impl FnOnce() -> T) -> T {
        install_handler();
        ensure_alt_stack();
        /// Puts the previous report back, also when `body` unwinds.
        struct Restore(*const CallReport);
        impl Drop for Restore {
            fn drop(&mut self) {
                std::sync::atomic::compiler_fence(std::sync::atomic::Ordering::SeqCst);
                CURRENT.set(self.0);
            }
        }
        let _restore = Restore(CURRENT.replace(self));
        // The handler reads CURRENT on this thread: keep the store before the call.
        std::sync::atomic::compiler_fence(std::sync::atomic::Ordering::SeqCst);
        body()
    }
}

thread_local! {
    /// The head of the last plugin this thread called, for reuse. Never read by the
    /// signal handler.
    static LAST_HEAD: RefCell<Option<NamedHead>> = const { RefCell::new(None) };
}

/// A plugin's name and the head of its crash message.
type NamedHead = (Box<str>, Arc<[u8]>);

/// ``tmpnav: plugin `NAME` crashed (`` for `plugin`, shared with earlier calls into it.
fn head_for(plugin: &str) -> Arc<[u8]> {
    let build = || -> Arc<[u8]> {
        format!("tmpnav: plugin `{plugin}` crashed (")
            .into_bytes()
            .into()
    };
    LAST_HEAD
        .try_with(|slot| {
            let mut slot = slot.borrow_mut();
            if let Some((name, head)) = slot.as_ref()
                && **name == *plugin
            {
                return Arc::clone(head);
            }
            let head = build();
            *slot = Some((plugin.into(), Arc::clone(&head)));
            head
        })
        .unwrap_or_else(|_| build())
}

/// Install the handler for every signal in [`SIGNALS`], once per process.
fn install_handler() {
    INSTALL.call_once(|| {
        let previous = SIGNALS.map(|(signal, _)| {
            // SAFETY: an all-zero sigaction is a valid out-parameter; the query changes
            // nothing.
            let mut old: libc::sigaction = unsafe { std::mem::zeroed() };
            // SAFETY: a valid signal number and out-pointer.
            unsafe { libc::sigaction(signal, std::ptr::null(), &mut old) };
            old
        });
        if PREVIOUS.set(previous).is_err() {
            return;
        }
        for (signal, _) in SIGNALS {
            // SAFETY: zeroed is a valid starting point; every field used is set below.
            let mut action: libc::sigaction = unsafe { std::mem::zeroed() };
            action.sa_sigaction = on_fault as *const () as libc::sighandler_t;
            action.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
            // SAFETY: a valid mask out-pointer.
            unsafe { libc::sigemptyset(&mut action.sa_mask) };
            // SAFETY: a valid signal number and a handler of the SA_SIGINFO signature.
            unsafe { libc::sigaction(signal, &action, std::ptr::null_mut()) };
        }
    });
}

/// A thread's alternate signal stack, as far as this module knows.
enum AltStackState {
    /// Not looked at yet.
    Unchecked,
    /// The thread had one already (Rust's runtime gives one to the threads it starts).
    Present,
    /// Provided here; held only so that it is freed (after being disabled) with the thread.
    Ours(#[allow(dead_code)] AltStack),
    /// None could be set up (`sigaltstack` failed): a crash is still reported, except one
    /// that exhausted the thread's stack.
    Unavailable,
}

/// An alternate signal stack this module allocated for one thread; disabled and freed
/// when the thread ends.
struct AltStack {
    memory: Box<[u8]>,
}

impl Drop for AltStack {
    fn drop(&mut self) {
        // SAFETY: zeroed stack_t is a valid out-parameter.
        let mut current: libc::stack_t = unsafe { std::mem::zeroed() };
        // SAFETY: query only.
        unsafe { libc::sigaltstack(std::ptr::null(), &mut current) };
        // Only take down the stack if it is still ours (and not in use: a thread does not
        // end from inside its signal handler).
        if current.ss_sp == self.memory.as_ptr() as *mut libc::c_void {
            let disable = libc::stack_t {
                ss_sp: std::ptr::null_mut(),
                ss_flags: libc::SS_DISABLE,
                ss_size: 0,
            };
            // SAFETY: disabling the current thread's alternate stack.
            unsafe { libc::sigaltstack(&disable, std::ptr::null_mut()) };
        }
    }
}

/// Give this thread an alternate signal stack unless it has one (Rust's runtime gives
/// one to the threads it starts; threads started by C code may have none).
fn ensure_alt_stack() {
    let _ = ALT_STACK.try_with(|slot| {
        let mut slot = slot.borrow_mut();
        if !matches!(*slot, AltStackState::Unchecked) {
            return;
        }
        // SAFETY: zeroed stack_t is a valid out-parameter.
        let mut current: libc::stack_t = unsafe { std::mem::zeroed() };
        // SAFETY: query only.
        unsafe { libc::sigaltstack(std::ptr::null(), &mut current) };
        if current.ss_flags & libc::SS_DISABLE == 0 {
            *slot = AltStackState::Present;
            return;
        }
        let mut memory = vec![0u8; ALT_STACK_BYTES].into_boxed_slice();
        let stack = libc::stack_t {
            ss_sp: memory.as_mut_ptr().cast(),
            ss_flags: 0,
            ss_size: memory.len(),
        };
        // SAFETY: the memory lives in the thread-local until the thread ends, where
        // `AltStack::drop` disables the stack before freeing it.
        *slot = if unsafe { libc::sigaltstack(&stack, std::ptr::null_mut()) } == 0 {
            AltStackState::Ours(AltStack { memory })
        } else {
            AltStackState::Unavailable
        };
    });
}

/// The signal handler. Async-signal-safe: a thread-local read, an atomic swap, `write`,
/// `_exit`, `pause`, `sigaction` and `raise` only.
extern "C" fn on_fault(signal: libc::c_int, info: *mut libc::siginfo_t, _: *mut libc::c_void) {
    let report = CURRENT.try_with(Cell::get).unwrap_or(std::ptr::null());
    // SAFETY: the kernel passes a valid siginfo with SA_SIGINFO. A signal sent by this
    // very process (a plugin's `abort()` raises SIGABRT with tgkill) is the plugin's;
    // one sent by another process (`kill -SEGV`) is not a fault of the call.
    let sent_by_a_process =
        info.is_null() || unsafe { (*info).si_code <= 0 && (*info).si_pid() != libc::getpid() };
    if report.is_null() || sent_by_a_process {
        hand_back(signal, sent_by_a_process);
        return;
    }
    let name = SIGNALS
        .iter()
        .find(|(s, _)| *s == signal)
        .map_or("a fault signal", |(_, n)| n);
    if REPORTING.swap(true, std::sync::atomic::Ordering::SeqCst) {
        // Another thread is reporting and about to exit: wait for that, silently.
        loop {
            // SAFETY: pause is async-signal-safe; the process ends under us.
            unsafe { libc::pause() };
        }
    }
    // SAFETY: `report` points at the CallReport of the call in progress on this thread,
    // which lives until the call returns (and the call does not return: we exit).
    let report = unsafe { &*report };
    for piece in report.pieces(name) {
        write_all(piece);
    }
    // SAFETY: _exit is async-signal-safe and ends the process at once (no destructors,
    // no atexit handlers: nothing may run on memory the plugin may have corrupted).
    unsafe { libc::_exit(PLUGIN_CRASH_EXIT_CODE) }
}

/// Put back the disposition found before ours for `signal`; a fault re-executes the
/// faulting instruction on return and meets it, a signal sent by a process is raised again.
fn hand_back(signal: libc::c_int, raise_again: bool) {
    let index = SIGNALS.iter().position(|(s, _)| *s == signal);
    match (PREVIOUS.get(), index) {
        (Some(previous), Some(i)) => {
            // SAFETY: a disposition the kernel gave us for this signal.
            unsafe { libc::sigaction(signal, &previous[i], std::ptr::null_mut()) };
        }
        _ => {
            // SAFETY: SIG_DFL is always a valid disposition.
            unsafe { libc::signal(signal, libc::SIG_DFL) };
        }
    }
    if raise_again {
        // SAFETY: raise is async-signal-safe; the signal is blocked until we return.
        unsafe { libc::raise(signal) };
    }
}

/// `write(2)` all of `bytes` to stderr, retrying on partial writes and EINTR.
fn write_all(mut bytes: &[u8]) {
    while !bytes.is_empty() {
        // SAFETY: a valid buffer of `bytes.len()` bytes.
        let written =
            unsafe { libc::write(libc::STDERR_FILENO, bytes.as_ptr().cast(), bytes.len()) };
        if written > 0 {
            bytes = &bytes[written.unsigned_abs().min(bytes.len())..];
        } else if written < 0 && std::io::Error::last_os_error().raw_os_error() == Some(libc::EINTR)
        {
            continue;
        } else {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_reads_as_one_sentence_around_the_signal_name() {
        let report = CallReport::new("faults", "evaluate");
        let text: String = report
            .pieces("SIGSEGV")
            .iter()
            .map(|p| String::from_utf8_lossy(p))
            .collect();
        assert_eq!(
            text,
            "tmpnav: plugin `faults` crashed (SIGSEGV) during `evaluate`; the process cannot \
             continue safely\n"
        );
    }

    #[test]
    fn reports_nest_and_are_disarmed_after_the_call() {
        let outer = CallReport::new("a", "evaluate");
        let inner = CallReport::new("b", "state_key");
        assert!(CURRENT.get().is_null());
        outer.during(|| {
            assert_eq!(CURRENT.get(), &outer as *const CallReport);
            inner.during(|| assert_eq!(CURRENT.get(), &inner as *const CallReport));
            assert_eq!(CURRENT.get(), &outer as *const CallReport);
        });
        assert!(CURRENT.get().is_null());
    }

    fn current_alt_stack() -> libc::stack_t {
        // SAFETY: zeroed stack_t is a valid out-parameter; query only.
        let mut current: libc::stack_t = unsafe { std::mem::zeroed() };
        unsafe { libc::sigaltstack(std::ptr::null(), &mut current) };
        current
    }

    #[test]
    fn a_thread_without_an_alternate_stack_gets_one_for_its_calls() {
        std::thread::spawn(|| {
            // Take away the stack Rust's runtime gave this thread, as if C had started it.
            let disable = libc::stack_t {
                ss_sp: std::ptr::null_mut(),
                ss_flags: libc::SS_DISABLE,
                ss_size: 0,
            };
            // SAFETY: disabling this thread's alternate stack, which is not in use.
            unsafe { libc::sigaltstack(&disable, std::ptr::null_mut()) };
            assert_ne!(current_alt_stack().ss_flags & libc::SS_DISABLE, 0);
            CallReport::new("a", "evaluate").during(|| {
                let current = current_alt_stack();
                assert_eq!(current.ss_flags & libc::SS_DISABLE, 0);
                assert_eq!(current.ss_size, ALT_STACK_BYTES);
            });
            // Provided once per thread, not once per call.
            let first = current_alt_stack().ss_sp;
            CallReport::new("a", "evaluate").during(|| ());
            assert_eq!(current_alt_stack().ss_sp, first);
        })
        .join()
        .unwrap();
    }

    #[test]
    fn a_calling_thread_has_an_alternate_signal_stack() {
        std::thread::spawn(|| {
            CallReport::new("a", "evaluate").during(|| {
                // SAFETY: zeroed stack_t is a valid out-parameter; query only.
                let mut current: libc::stack_t = unsafe { std::mem::zeroed() };
                unsafe { libc::sigaltstack(std::ptr::null(), &mut current) };
                assert_eq!(current.ss_flags & libc::SS_DISABLE, 0);
                assert!(current.ss_size >= libc::MINSIGSTKSZ);
            });
        })
        .join()
        .unwrap();
    }
}
