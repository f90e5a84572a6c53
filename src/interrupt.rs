//! Ctrl-C and SIGTERM for the long commands (`campaign`, `verify search`): the
//! first signal sets [`STOP`], so no new work starts and what finished is kept;
//! a second exits at once with 130.

use std::sync::atomic::{AtomicBool, Ordering};

/// Set by the first Ctrl-C or SIGTERM.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// Installs the handler; `finishing` names what the command still completes
/// (`the runs in progress`).
pub fn install(finishing: &'static str) {
    let _ = ctrlc::set_handler(move || {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: finishing {finishing} (again to quit now)");
    });
}
