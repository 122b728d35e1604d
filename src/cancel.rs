//! Cancellation of abandoned work. A server request runs on a [`Worker`] under a [`Cancel`]
//! token, cancelled when the request passes its deadline or its client goes away; the long
//! loops of the engine (error maps, refinement, B-spline sampling, separation, comparison
//! maps) call [`check`], which fails with [`Error::Cancelled`] once the token is cancelled,
//! so abandoned work stops within a loop step and frees its worker. Outside a worker (the
//! command line, the Python package, the tests) [`check`] never fails and costs one
//! thread-local read.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use crate::error::{Error, Result};

/// A cancellation token, cheap to clone: cancelled by [`Cancel::cancel`] or by passing its
/// deadline.
#[derive(Clone, Debug)]
pub struct Cancel(Arc<Token>);

#[derive(Debug)]
struct Token {
    cancelled: AtomicBool,
    deadline: Option<Instant>,
}

impl Cancel {
    /// A token cancelled at `deadline` (never by itself with `None`) or when cancelled.
    pub fn new(deadline: Option<Instant>) -> Cancel {
        Cancel(Arc::new(Token {
            cancelled: AtomicBool::new(false),
            deadline,
        }))
    }

    /// Cancels the work running under this token (and any still to start).
    pub fn cancel(&self) {
        self.0.cancelled.store(true, Ordering::Relaxed);
    }

    /// Whether the token is cancelled or past its deadline.
    pub fn is_cancelled(&self) -> bool {
        self.0.cancelled.load(Ordering::Relaxed)
            || self.0.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// A guard that cancels this token when dropped: held by whatever waits for the work,
    /// so that work nobody waits for any more is stopped.
    pub fn on_drop(&self) -> CancelOnDrop {
        CancelOnDrop(self.clone())
    }
}

/// Cancels its token when dropped ([`Cancel::on_drop`]).
#[derive(Debug)]
pub struct CancelOnDrop(Cancel);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        self.0.cancel();
    }
}

/// The token of the work a worker's threads are running, if any.
#[derive(Debug, Default)]
struct Slot(Mutex<Option<Cancel>>);

impl Slot {
    fn set(&self, token: Option<Cancel>) {
        *self.0.lock().unwrap_or_else(PoisonError::into_inner) = token;
    }

    fn is_cancelled(&self) -> bool {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
            .is_some_and(Cancel::is_cancelled)
    }
}

thread_local! {
    /// The slot of the worker this thread belongs to (none outside a worker).
    static SLOT: RefCell<Option<Arc<Slot>>> = const { RefCell::new(None) };
}

/// [`Error::Cancelled`] when the work running on this thread has been cancelled; `Ok`
/// outside a [`Worker`]. Called at coarse steps of long loops (a grid row, a candidate, a
/// block of samples), never in the innermost arithmetic.
pub fn check() -> Result<()> {
    let cancelled = SLOT.with(|slot| slot.borrow().as_ref().is_some_and(|s| s.is_cancelled()));
    if cancelled {
        return Err(Error::Cancelled);
    }
    Ok(())
}

/// A thread pool whose threads see the token of the work they run: the engine's rayon
/// parallelism runs inside it, so [`check`] works on every thread of a computation.
pub struct Worker {
    pool: rayon::ThreadPool,
    slot: Arc<Slot>,
}

impl Worker {
    /// A worker of `threads` threads (at least one).
    pub fn new(threads: usize) -> Result<Worker> {
        let slot = Arc::new(Slot::default());
        let shared = slot.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("kinatlas-worker-{i}"))
            .start_handler(move |_| SLOT.with(|s| *s.borrow_mut() = Some(shared.clone())))
            .build()
            .map_err(|e| Error::Io(std::io::Error::other(format!("worker threads: {e}"))))?;
        Ok(Worker { pool, slot })
    }

    /// Runs `work` on this worker's threads under `token`: [`Error::Cancelled`] without
    /// running it when the token is already cancelled, and from the first [`check`] after
    /// it is cancelled.
    pub fn run<T: Send>(
        &self,
        token: &Cancel,
        work: impl FnOnce() -> Result<T> + Send,
    ) -> Result<T> {
        if token.is_cancelled() {
            return Err(Error::Cancelled);
        }
        self.slot.set(Some(token.clone()));
        let answer = self.pool.install(work);
        self.slot.set(None);
        answer
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;
    use std::time::Duration;

    #[test]
    fn check_is_a_no_op_outside_a_worker() {
        assert!(check().is_ok());
        let token = Cancel::new(None);
        token.cancel();
        assert!(check().is_ok());
    }

    #[test]
    fn cancelled_work_stops_on_every_thread() {
        let worker = Worker::new(3).unwrap();
        let token = Cancel::new(None);
        let canceller = token.clone();
        let start = Instant::now();
        let answer = worker.run(&token, || {
            (0..1_000_000u64).into_par_iter().try_for_each(|i| {
                if i == 100 {
                    canceller.cancel();
                }
                std::thread::sleep(Duration::from_micros(50));
                check()
            })
        });
        assert!(matches!(answer, Err(Error::Cancelled)), "{answer:?}");
        assert!(start.elapsed() < Duration::from_secs(5));
        // The worker serves the next token.
        let next = Cancel::new(None);
        assert_eq!(worker.run(&next, || Ok(7)).unwrap(), 7);
    }

    #[test]
    fn a_deadline_cancels_and_a_dropped_guard_cancels() {
        let worker = Worker::new(1).unwrap();
        let token = Cancel::new(Some(Instant::now() + Duration::from_millis(30)));
        let answer = worker.run(&token, || loop {
            check()?;
            std::thread::sleep(Duration::from_millis(1));
        });
        assert!(matches!(answer, Err::<(), _>(Error::Cancelled)));
        let token = Cancel::new(None);
        drop(token.on_drop());
        assert!(token.is_cancelled());
        assert!(matches!(
            worker.run(&token, || Ok(1)),
            Err(Error::Cancelled)
        ));
    }
}
