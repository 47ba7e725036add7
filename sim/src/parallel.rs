//! Ordered parallel work: tasks run on `threads` worker threads and their results are
//! consumed on the calling thread in task order, so what the consumer writes does not
//! depend on the number of threads or on which task finished first.
//!
//! A worker starts task k only while k is less than `window` tasks ahead of the last one
//! consumed, so at most `window` results wait in memory (an epoch with frames holds a few
//! MB of records).

use std::collections::BTreeMap;
use std::sync::mpsc;
use std::sync::{Condvar, Mutex};

struct Queue<T> {
    tasks: std::vec::IntoIter<T>,
    next: usize,
    consumed: usize,
    stop: bool,
}

/// Sets `stop` when a worker unwinds, so that the others stop waiting for a result that
/// will never come (the scope then re-raises the panic).
struct StopOnPanic<'a, T>(&'a Mutex<Queue<T>>, &'a Condvar);

impl<T> Drop for StopOnPanic<'_, T> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            if let Ok(mut q) = self.0.lock() {
                q.stop = true;
            }
            self.1.notify_all();
        }
    }
}

/// Runs `work` on every task, on up to `threads` threads, and hands each result to
/// `consume` in task order, on the calling thread. With one thread (or one task) it is a
/// plain loop. The first error of `consume` stops the workers from starting new tasks and
/// is returned once they have finished the ones they hold.
pub fn ordered<T, R, E>(
    threads: usize,
    tasks: Vec<T>,
    work: impl Fn(T) -> R + Sync,
    mut consume: impl FnMut(R) -> Result<(), E>,
) -> Result<(), E>
where
    T: Send,
    R: Send,
{
    let threads = threads.min(tasks.len());
    if threads <= 1 {
        for t in tasks {
            consume(work(t))?;
        }
        return Ok(());
    }
    let window = 2 * threads;
    let queue = Mutex::new(Queue {
        tasks: tasks.into_iter(),
        next: 0,
        consumed: 0,
        stop: false,
    });
    let ready = Condvar::new();
    let (send, receive) = mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let send = send.clone();
            let (queue, ready, work) = (&queue, &ready, &work);
            scope.spawn(move || {
                let _guard = StopOnPanic(queue, ready);
                loop {
                    let (k, task) = {
                        let mut q = queue.lock().expect("a worker panicked holding the queue");
                        while !q.stop
                            && q.next >= q.consumed + window
                            && !q.tasks.as_slice().is_empty()
                        {
                            q = ready.wait(q).expect("a worker panicked holding the queue");
                        }
                        if q.stop {
                            return;
                        }
                        let Some(task) = q.tasks.next() else {
                            return;
                        };
                        q.next += 1;
                        (q.next - 1, task)
                    };
                    if send.send((k, work(task))).is_err() {
                        return;
                    }
                }
            });
        }
        drop(send);
        let mut waiting = BTreeMap::new();
        let mut next = 0;
        let mut result = Ok(());
        // Ends when every worker has returned (all senders dropped).
        for (k, r) in &receive {
            waiting.insert(k, r);
            while let Some(r) = waiting.remove(&next) {
                next += 1;
                if result.is_ok() {
                    result = consume(r);
                }
                let mut q = queue.lock().expect("a worker panicked holding the queue");
                q.consumed = next;
                q.stop |= result.is_err();
                drop(q);
                ready.notify_all();
            }
        }
        result
    })
}

#[cfg(test)]
mod tests {
    use super::ordered;

    /// Tasks that finish in reverse order of their index (the later ones are cheaper) are
    /// still consumed in index order, at every thread count.
    #[test]
    fn results_arrive_in_task_order_whatever_finishes_first() {
        for threads in [1, 2, 3, 7] {
            let mut seen = Vec::new();
            ordered(
                threads,
                (0..40u64).collect(),
                |k| {
                    std::thread::sleep(std::time::Duration::from_micros((40 - k) * 50));
                    k * k
                },
                |r| {
                    seen.push(r);
                    Ok::<_, ()>(())
                },
            )
            .unwrap();
            assert_eq!(
                seen,
                (0..40u64).map(|k| k * k).collect::<Vec<_>>(),
                "{threads}"
            );
        }
    }

    /// The consumer's first error stops the run: no later result is consumed, and the
    /// error is returned.
    #[test]
    fn the_first_error_stops_consuming() {
        let mut seen = Vec::new();
        let r = ordered(
            3,
            (0..100u32).collect(),
            |k| k,
            |k| {
                seen.push(k);
                if k == 5 { Err(k) } else { Ok(()) }
            },
        );
        assert_eq!(r, Err(5));
        assert_eq!(seen, vec![0, 1, 2, 3, 4, 5]);
    }

    /// No more than `window` (2 x threads) results are ever held: a worker waits for the
    /// consumer rather than running ahead.
    #[test]
    fn workers_run_at_most_a_window_ahead_of_the_consumer() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let started = AtomicUsize::new(0);
        let mut max_ahead = 0;
        let mut consumed = 0;
        ordered(
            2,
            (0..50usize).collect(),
            |k| {
                started.fetch_max(k + 1, Ordering::SeqCst);
                k
            },
            |_| {
                std::thread::sleep(std::time::Duration::from_micros(200));
                max_ahead = max_ahead.max(started.load(Ordering::SeqCst) - consumed);
                consumed += 1;
                Ok::<_, ()>(())
            },
        )
        .unwrap();
        assert!(
            max_ahead <= 4,
            "{max_ahead} tasks started beyond the consumer"
        );
        assert!(
            max_ahead >= 2,
            "{max_ahead}: the workers never ran ahead at all"
        );
    }

    /// A panicking task does not leave the other workers waiting forever: the panic
    /// reaches the caller.
    #[test]
    fn a_panicking_task_reaches_the_caller() {
        let r = std::panic::catch_unwind(|| {
            ordered(
                2,
                (0..20u32).collect(),
                |k| {
                    assert!(k != 3, "task 3 fails");
                    k
                },
                |_| Ok::<_, ()>(()),
            )
        });
        assert!(r.is_err());
    }
}
