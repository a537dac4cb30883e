//! The physics threads: `--threads` OS threads ("lanes"), each running the jobs of the worlds
//! placed on it, in the order they arrive.
//!
//! A world is placed on one lane when it is created (the lane with the fewest worlds) and every
//! simulation of it runs there, so its rapier state stays in that core's caches from one step
//! to the next, as an in-process env's does; with a shared work-stealing pool consecutive steps
//! of one world land on different cores (docs/experiments.md, 2026-12-22, fourth session). Each
//! lane blocks on its own queue and sleeps in the kernel while it has no job.

use std::sync::mpsc;
use std::thread::JoinHandle;

type Job = Box<dyn FnOnce() + Send + 'static>;

/// The physics lanes, threads named `hexcpg-physics-<i>`; dropping the pool lets the queued
/// jobs finish and joins the threads.
pub struct PhysicsPool {
    queues: Vec<mpsc::Sender<Job>>,
    threads: Vec<JoinHandle<()>>,
}

impl PhysicsPool {
    /// A pool of `threads` lanes (0 = one per core the OS reports).
    pub fn new(threads: usize) -> std::io::Result<PhysicsPool> {
        let n = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let mut queues = Vec::with_capacity(n);
        let mut handles = Vec::with_capacity(n);
        for i in 0..n {
            let (tx, rx) = mpsc::channel::<Job>();
            handles.push(
                std::thread::Builder::new()
                    .name(format!("hexcpg-physics-{i}"))
                    // Ends when the pool (the only sender) is dropped.
                    .spawn(move || rx.iter().for_each(|job| job()))?,
            );
            queues.push(tx);
        }
        Ok(PhysicsPool {
            queues,
            threads: handles,
        })
    }

    /// The number of lanes.
    pub fn lanes(&self) -> usize {
        self.queues.len()
    }

    /// Queues `job` on lane `lane` (modulo the number of lanes). A panic in it must be caught
    /// by the job itself (the caller's `catch_unwind`), or it ends that lane's thread and the
    /// lane's later jobs are dropped unrun (their result channels see the drop).
    pub fn spawn(&self, lane: usize, job: impl FnOnce() + Send + 'static) {
        let _ = self.queues[lane % self.queues.len()].send(Box::new(job));
    }
}

impl Drop for PhysicsPool {
    fn drop(&mut self) {
        self.queues.clear();
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_runs_its_jobs_in_order_on_one_thread_and_drop_waits_for_them() {
        let pool = PhysicsPool::new(2).unwrap();
        assert_eq!(pool.lanes(), 2);
        let (tx, rx) = mpsc::channel();
        for i in 0..16usize {
            let tx = tx.clone();
            pool.spawn(i, move || {
                let name = std::thread::current().name().unwrap_or("").to_string();
                tx.send((i, name)).unwrap();
            });
        }
        drop(pool);
        drop(tx);
        let got: Vec<(usize, String)> = rx.iter().collect();
        assert_eq!(got.len(), 16, "every queued job ran before drop returned");
        for lane in 0..2 {
            let on: Vec<&(usize, String)> = got.iter().filter(|(i, _)| i % 2 == lane).collect();
            assert!(on
                .iter()
                .all(|(_, n)| *n == format!("hexcpg-physics-{lane}")));
            assert!(
                on.windows(2).all(|w| w[0].0 < w[1].0),
                "in order within a lane"
            );
        }
    }
}
