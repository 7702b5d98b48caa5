//! One module per `tmpnav` subcommand.

pub mod check;
pub mod completions;
pub mod export;
pub mod plan;
pub mod plugins;
pub mod roadmap;
pub mod simulate;
pub mod solve;
pub mod validate;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The stop flag of a search, raised by Ctrl-C.
///
/// The first Ctrl-C only raises the flag: the search stops at its next expansion and
/// reports the best plan found so far (exit 130). A second Ctrl-C exits at once, since the
/// search may be stuck in a plugin call that never returns. Failing to install the handler
/// only loses this.
pub fn ctrl_c_stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            eprintln!("interrupted again: exiting without waiting for the search");
            std::process::exit(i32::from(crate::exit::Outcome::Interrupted.code()));
        }
    });
    stop
}
