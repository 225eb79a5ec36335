//! A request to end the run: a handle the caller owns and gives to the run
//! ([`crate::run::RunOptions::interrupt`]). The execution loop asks
//! [`Interrupt::signal`] before every macro step and ends the run at that
//! communication point, so results and summary are written as for any other
//! end. Who raises it is the caller's business: the command line's SIGINT /
//! SIGTERM handlers (`cli::install_signal_handlers`, where a second
//! signal ends the process at once with exit code 128 + signal, the
//! contract's 130 / 143), or the Python binding on a KeyboardInterrupt.
//!
//! Must never: install a signal handler or keep process-wide state (two runs
//! in one process each have their own handle), or act inside a unit call (an
//! FMU is not re-entrant).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// SIGINT, the terminal's Ctrl-C.
pub const SIGINT: i32 = signal_hook::consts::SIGINT;
/// SIGTERM, what `kill` and a cluster scheduler at its time limit send.
pub const SIGTERM: i32 = signal_hook::consts::SIGTERM;

/// A shared request to end the run: the number of the first signal received (0: none).
#[derive(Clone, Debug, Default)]
pub struct Interrupt {
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// The flag a signal handler sets to the signal's number (signal-hook's
    /// `flag::register_usize`); only the command line's handlers use it.
    #[cfg(feature = "cli")]
    pub(crate) fn flag(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.signal)
    }

    /// The signal that asked to end the run, if any.
    pub fn signal(&self) -> Option<i32> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }

    /// Ask to end the run as if `signal` had arrived (the first request is kept).
    pub fn raise(&self, signal: i32) {
        let _ = self.signal.compare_exchange(0, signal as usize, Ordering::SeqCst, Ordering::SeqCst);
    }
}

/// The exit code of a process ended by `signal`: 128 + signal (130 for SIGINT, 143 for SIGTERM).
pub fn exit_code(signal: i32) -> i32 {
    128 + signal
}

/// `SIGINT`, `SIGTERM`, or `signal N`.
pub fn name(signal: i32) -> String {
    match signal {
        SIGINT => "SIGINT".into(),
        SIGTERM => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_request_is_kept_and_codes_follow_the_shell_convention() {
        let i = Interrupt::default();
        assert_eq!(i.signal(), None);
        i.raise(SIGTERM);
        i.clone().raise(SIGINT);
        assert_eq!(i.signal(), Some(SIGTERM));
        // POSIX: SIGINT = 2, SIGTERM = 15 on Linux; a shell reports 128 + n.
        assert_eq!((exit_code(SIGINT), exit_code(SIGTERM)), (130, 143));
        assert_eq!(name(SIGTERM), "SIGTERM");
    }
}
