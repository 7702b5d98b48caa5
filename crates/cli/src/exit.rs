//! Exit codes shared by every subcommand (documented in the README).

use std::process::ExitCode;

/// How a subcommand ended; each variant is one documented exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(dead_code)] // variants are taken into use as subcommands arrive
pub enum Outcome {
    /// 0: the command did what it was asked.
    Success,
    /// 1: invalid input (PDDL, scenario, plan file, plugin), or a plugin that failed in a
    /// call. Also the code of a plugin that *crashed* (SIGSEGV, SIGBUS, SIGILL, SIGFPE in a
    /// call into it): `tmpnav-host`'s signal handler prints which plugin and call and exits
    /// with [`tmpnav_host::PLUGIN_CRASH_EXIT_CODE`] directly, which must equal this code.
    InvalidInput,
    /// 2: the command line itself was wrong.
    Usage,
    /// 3: the problem has no solution (proven).
    Unsolvable,
    /// 4: a search limit was reached before the search finished.
    LimitReached,
    /// 130: interrupted by Ctrl-C.
    Interrupted,
}

impl Outcome {
    /// The numeric exit code.
    pub const fn code(self) -> u8 {
        match self {
            Outcome::Success => 0,
            Outcome::InvalidInput => 1,
            Outcome::Usage => 2,
            Outcome::Unsolvable => 3,
            Outcome::LimitReached => 4,
            Outcome::Interrupted => 130,
        }
    }
}

// A plugin crash ends the process from a signal handler, outside this enum: keep its code
// the plugin-fault code.
const _: () = assert!(tmpnav_host::PLUGIN_CRASH_EXIT_CODE == Outcome::InvalidInput.code() as i32);

impl From<Outcome> for ExitCode {
    fn from(outcome: Outcome) -> Self {
        ExitCode::from(outcome.code())
    }
}
