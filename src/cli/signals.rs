//! SIGINT and SIGTERM: a flag the workers poll, the exit status they ask
//! for, and [`interruptible`], which stops a command at once whatever it
//! is computing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use crate::engine::RunError;
use crate::error::Error;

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

/// Runs `work` on a thread of its own and waits for its result, or for
/// SIGINT or SIGTERM: once the stop flag is raised this returns
/// [`Error::Interrupted`] within 20 ms, whatever `work` is doing (the
/// workers poll the flag between batches, but building one cell of
/// thousands of positions, its covariance and its least squares, does
/// not), and the abandoned thread ends with the process. `work` only
/// computes; the caller writes, after it has returned, so an interrupted
/// run writes nothing. A panic in `work` is resumed here.
pub fn interruptible<T, F>(work: F) -> Result<T, Error>
where
    T: Send + 'static,
    F: FnOnce() -> Result<T, Error> + Send + 'static,
{
    use std::sync::mpsc::{RecvTimeoutError, channel};
    let stop = stop_flag();
    let (tx, rx) = channel();
    let handle = std::thread::Builder::new()
        .name("gyrolat-run".into())
        // The main thread's usual stack: the run used to be on it.
        .stack_size(8 << 20)
        .spawn(move || {
            let _ = tx.send(work());
        })
        .map_err(|e| Error::Failed(format!("cannot start the run's thread: {e}")))?;
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(r) => return r,
            Err(RecvTimeoutError::Timeout) if stop.load(Ordering::Relaxed) => {
                return Err(Error::Interrupted);
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                return match handle.join() {
                    Err(panic) => std::panic::resume_unwind(panic),
                    Ok(()) => Err(Error::Failed("the run ended without a result".into())),
                };
            }
        }
    }
}
