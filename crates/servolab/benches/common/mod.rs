//! Thread and process CPU time, for benchmarks timed apart from the other work on the machine.
//!
//! On a shared machine a wall-clock sample also holds the time other processes had the core;
//! the CPU time of the benchmarking thread leaves that out (not the caches they cooled), so
//! these figures move much less from run to run under load. They answer "how long does this
//! take on one core", not "how long did the caller wait". The process's CPU time, for work
//! spread over a thread pool, is the core-seconds it cost. Off Linux they are wall-clock time.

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

/// The CPU time all threads of this process have used (a rayon pool's workers included).
#[cfg(target_os = "linux")]
#[allow(dead_code)] // each bench binary compiles `common` alone; not all use every helper
pub fn process_cpu_time() -> Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ProcessCPUTime);
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// The wall-clock time since the first call (no process clock here).
#[cfg(not(target_os = "linux"))]
#[allow(dead_code)] // each bench binary compiles `common` alone; not all use every helper
pub fn process_cpu_time() -> Duration {
    thread_cpu_time()
}

/// Times `routine` as `Bencher::iter` does, by the CPU time of the whole process: for work
/// spread over a pool, the core-seconds it cost (on an idle machine, `n` threads that scale
/// perfectly take this divided by `n` of wall time).
#[allow(dead_code)] // each bench binary compiles `common` alone; not all use every helper
pub fn iter_process_cpu_time<O>(b: &mut Bencher<'_>, routine: impl FnMut() -> O) {
    iter_by_clock(b, process_cpu_time, routine);
}

/// Times `routine` as `Bencher::iter` does, by this thread's CPU time.
pub fn iter_cpu_time<O>(b: &mut Bencher<'_>, routine: impl FnMut() -> O) {
    iter_by_clock(b, thread_cpu_time, routine);
}

/// Times `routine` as `Bencher::iter` does, by the time `clock` reads.
fn iter_by_clock<O>(b: &mut Bencher<'_>, clock: fn() -> Duration, mut routine: impl FnMut() -> O) {
    b.iter_custom(|iterations| {
        let start = clock();
        for _ in 0..iterations {
            black_box(routine());
        }
        clock() - start
    });
}
