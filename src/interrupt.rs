//! SIGINT and SIGTERM (Ctrl+C, `kill`, a CI job's timeout): one handler for the whole process.
//!
//! The first signal asks the running job to stop at its next check (headless output: the next
//! frame or solver batch; the window: close as its close button does), so it writes its record
//! and removes its temporary files on the normal exit path. A second signal ends the process at
//! once, after the cleanups registered with [`on_forced_exit`].

use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// The exit code of an interrupted run (128 + SIGINT, as shells report it).
pub const EXIT_CODE: u8 = 130;

type Cleanup = Box<dyn Fn() + Send>;

#[derive(Default)]
struct Shared {
    signals: AtomicU32,
    next_id: AtomicU64,
    cleanups: Mutex<Vec<(u64, Cleanup)>>,
}

static SHARED: OnceLock<Arc<Shared>> = OnceLock::new();

fn shared() -> &'static Arc<Shared> {
    SHARED.get_or_init(|| {
        let shared = Arc::new(Shared::default());
        let handler = shared.clone();
        if let Err(e) = ctrlc::set_handler(move || on_signal(&handler)) {
            log::warn!(
                "cannot handle Ctrl+C and SIGTERM ({e}): an interrupted run leaves no record"
            );
        }
        shared
    })
}

fn on_signal(shared: &Shared) {
    if shared.signals.fetch_add(1, Ordering::SeqCst) == 0 {
        eprintln!(
            "\ninterrupted: stopping after the current step (interrupt again to stop at once)"
        );
        return;
    }
    eprintln!("\ninterrupted twice: stopping now");
    if let Ok(cleanups) = shared.cleanups.lock() {
        for (_, c) in cleanups.iter() {
            c();
        }
    }
    std::process::exit(EXIT_CODE as i32);
}

/// Installs the handler (once per process; later calls do nothing).
pub fn install() {
    shared();
}

/// Whether SIGINT or SIGTERM arrived since the handler was installed.
pub fn requested() -> bool {
    SHARED
        .get()
        .is_some_and(|s| s.signals.load(Ordering::SeqCst) > 0)
}

/// Runs `cleanup` if a second signal ends the process, until the returned guard is dropped.
pub fn on_forced_exit(cleanup: impl Fn() + Send + 'static) -> ForcedExitGuard {
    let s = shared();
    let id = s.next_id.fetch_add(1, Ordering::SeqCst);
    if let Ok(mut c) = s.cleanups.lock() {
        c.push((id, Box::new(cleanup)));
    }
    ForcedExitGuard { id }
}

/// Unregisters its cleanup when dropped.
pub struct ForcedExitGuard {
    id: u64,
}

impl Drop for ForcedExitGuard {
    fn drop(&mut self) {
        if let Ok(mut c) = shared().cleanups.lock() {
            c.retain(|(id, _)| *id != self.id);
        }
    }
}

/// Why a job stopped early on a signal.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("interrupted (SIGINT or SIGTERM)")]
pub struct Interrupted;
