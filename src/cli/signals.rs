//! SIGINT and SIGTERM: a flag the workers poll, and the exit status they ask for.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

use crate::engine::RunError;

/// The stop flag, and which signal raised it: SIGINT or SIGTERM.
static SIGNALS: OnceLock<(Arc<AtomicBool>, Arc<AtomicBool>, Arc<AtomicBool>)> = OnceLock::new();

/// The stop flag raised by SIGINT or SIGTERM: workers finish their batch
/// and the run returns [`RunError::Interrupted`], writing nothing.
pub fn stop_flag() -> Arc<AtomicBool> {
    let (stop, _, _) = SIGNALS.get_or_init(|| {
        let stop = Arc::new(AtomicBool::new(false));
        let int = Arc::new(AtomicBool::new(false));
        let term = Arc::new(AtomicBool::new(false));
        use signal_hook::consts::{SIGINT, SIGTERM};
        for (sig, which) in [(SIGINT, &int), (SIGTERM, &term)] {
            // Registration fails only for forbidden signals, which these are not;
            // without it the run still works, it just cannot be stopped cleanly.
            // A second signal while the first is being honoured ends the process.
            let _ =
                signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&stop));
            let _ = signal_hook::flag::register(sig, Arc::clone(&stop));
            let _ = signal_hook::flag::register(sig, Arc::clone(which));
        }
        (stop, int, term)
    });
    Arc::clone(stop)
}

/// Fails with [`RunError::Interrupted`] if a signal arrived, so that a run
/// stopped after its Monte Carlo still writes nothing.
pub fn stop_check() -> Result<(), RunError> {
    if stop_flag().load(Ordering::Relaxed) {
        return Err(RunError::Interrupted);
    }
    Ok(())
}

/// The exit status for an interrupted run: 143 after SIGTERM, else 130.
pub fn interrupted_status() -> u8 {
    match SIGNALS.get() {
        Some((_, _, term)) if term.load(Ordering::Relaxed) => 143,
        _ => 130,
    }
}

/// Whether a signal arrived (for readers that poll a plain function).
pub fn stopped() -> bool {
    stop_flag().load(Ordering::Relaxed)
}
