//! SIGINT and SIGTERM while outputs are being written: the temporary
//! directory of a run is removed, never left behind (a 10^6-frame run left
//! 264 MB of streamed log after 3 s).
//!
//! The handler (installed by the CLI, [`install`]) does one of two things:
//! while a [`crate::report::atomic::Staging`] directory exists it only raises
//! a flag, which the run's frame sink and the commit read ([`check`]); the
//! run then fails with [`SimError::Interrupted`], the staging directory is
//! dropped and removed, and the command exits. With none (reading inputs,
//! running a campaign's episodes, which write nothing until they end) it
//! exits at once with status 130, as a shell does on SIGINT. While a single
//! file is being written beside its target (`FileWrite`) the exit waits
//! until its temporary file is renamed or removed: exiting at once left
//! `OUT/.index.html.tmp-<pid>-<n>` behind, which no later command removes.

use crate::error::SimError;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static LIVE_STAGINGS: AtomicUsize = AtomicUsize::new(0);
static LIVE_FILES: AtomicUsize = AtomicUsize::new(0);

/// The exit status of a command ended by a signal before anything was
/// written: 128 + SIGINT's number, as shells report it.
pub const EXIT_INTERRUPTED: i32 = 130;

/// Installs the handler of SIGINT, SIGTERM and SIGHUP (once per process; a
/// second call, or a handler the program installed before, is left alone).
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        INTERRUPTED.store(true, Ordering::SeqCst);
        if LIVE_STAGINGS.load(Ordering::SeqCst) == 0 && LIVE_FILES.load(Ordering::SeqCst) == 0 {
            std::process::exit(EXIT_INTERRUPTED);
        }
    });
}

/// Whether a signal asked the program to stop.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// [`SimError::Interrupted`] once a signal asked the program to stop.
///
/// # Errors
///
/// [`SimError::Interrupted`].
pub fn check() -> Result<(), SimError> {
    if interrupted() {
        Err(SimError::Interrupted)
    } else {
        Ok(())
    }
}

/// A staging directory came into being (the handler no longer exits at once).
pub(crate) fn staging_created() {
    LIVE_STAGINGS.fetch_add(1, Ordering::SeqCst);
}

/// A staging directory was committed or removed (after an interruption, the
/// command's error path then ends the process).
pub(crate) fn staging_gone() {
    LIVE_STAGINGS.fetch_sub(1, Ordering::SeqCst);
}

/// A single file being written through a temporary file beside it
/// (`report::atomic::write_file_atomic_with`): while one exists the handler
/// only raises the flag; the last one to end, outside any staging directory,
/// exits with [`EXIT_INTERRUPTED`] once its temporary file is gone (renamed
/// into place or removed), as the handler would have.
///
/// The orders make every interleaving safe: the count is raised before the
/// flag is read ([`FileWrite::begin`]), the handler raises the flag before it
/// reads the count, so either the handler sees the write and leaves the exit
/// to it, or the write sees the flag and does not start.
#[derive(Debug)]
pub(crate) struct FileWrite(());

impl FileWrite {
    /// Starts a write; [`SimError::Interrupted`] when a signal came first
    /// (outside a staging directory the process then exits instead).
    pub(crate) fn begin() -> Result<Self, SimError> {
        LIVE_FILES.fetch_add(1, Ordering::SeqCst);
        let write = FileWrite(());
        if INTERRUPTED.load(Ordering::SeqCst) {
            // dropping it exits when no staging directory is live
            drop(write);
            return Err(SimError::Interrupted);
        }
        Ok(write)
    }
}

impl Drop for FileWrite {
    fn drop(&mut self) {
        let before = LIVE_FILES.fetch_sub(1, Ordering::SeqCst);
        if before == 1
            && INTERRUPTED.load(Ordering::SeqCst)
            && LIVE_STAGINGS.load(Ordering::SeqCst) == 0
        {
            std::process::exit(EXIT_INTERRUPTED);
        }
    }
}
