//! How much a subcommand says on stderr (`-q`, `-v`), and progress bars.
//!
//! Progress is drawn only for a person watching: when stderr is a terminal and `-q` is not
//! given; redirected or piped output never carries bar redraws.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// The `-q` / `-v` level of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Verbosity {
    /// `-q`: errors and the result only: no progress, no reports of intermediate plans,
    /// no plugin logging.
    Quiet,
    /// The default: the summary on stderr, progress on a terminal.
    #[default]
    Normal,
    /// `-v`: also the plugins' own log lines (our plugins: `log=1`, the roadmap they built).
    Verbose,
}

impl Verbosity {
    /// From the counts of `-q` and `-v` (clap makes them exclusive).
    pub fn from_flags(quiet: bool, verbose: u8) -> Verbosity {
        if quiet {
            Verbosity::Quiet
        } else if verbose > 0 {
            Verbosity::Verbose
        } else {
            Verbosity::Normal
        }
    }

    /// Whether informational lines go to stderr.
    pub fn informs(self) -> bool {
        self != Verbosity::Quiet
    }

    /// Whether plugins are asked to log.
    pub fn plugin_log(self) -> bool {
        self == Verbosity::Verbose
    }

    /// A spinner with `message` on stderr, when someone is watching (see the module docs).
    pub fn spinner(self, message: impl Into<String>) -> Option<ProgressBar> {
        if !self.informs() || !std::io::stderr().is_terminal() {
            return None;
        }
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
            .with_finish(ProgressFinish::AndClear);
        bar.set_style(
            ProgressStyle::with_template("{spinner} {msg} ({elapsed})")
                .unwrap_or_else(|_| ProgressStyle::default_spinner()),
        );
        bar.set_message(message.into());
        bar.enable_steady_tick(Duration::from_millis(120));
        Some(bar)
    }
}

/// Prints a line on stderr without tearing a progress bar that is being drawn.
pub fn eprint_line(bar: Option<&ProgressBar>, line: &str) {
    match bar {
        Some(bar) => bar.suspend(|| eprintln!("{line}")),
        None => eprintln!("{line}"),
    }
}
