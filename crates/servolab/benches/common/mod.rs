//! Thread CPU time, for the benchmarks of work that runs on the calling thread only.
//!
//! On a shared machine a wall-clock sample also holds the time other processes had the core;
//! the CPU time of the benchmarking thread leaves that out (not the caches they cooled), so
//! these figures move much less from run to run under load. They answer "how long does this
//! take on one core", not "how long did the caller wait". Off Linux they are wall-clock time.

use std::hint::black_box;
use std::time::Duration;

use criterion::Bencher;

/// The CPU time this thread has used.
#[cfg(target_os = "linux")]
pub fn thread_cpu_time() -> Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// The wall-clock time since the first call (no thread clock here).
#[cfg(not(target_os = "linux"))]
pub fn thread_cpu_time() -> Duration {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed()
}

/// Times `routine` as `Bencher::iter` does, by this thread's CPU time.
pub fn iter_cpu_time<O>(b: &mut Bencher<'_>, mut routine: impl FnMut() -> O) {
    b.iter_custom(|iterations| {
        let start = thread_cpu_time();
        for _ in 0..iterations {
            black_box(routine());
        }
        thread_cpu_time() - start
    });
}
