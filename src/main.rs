//! The `pathreel` command: parse arguments, call the library, print.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::main() {
        Ok(code) => code,
        Err(error) => {
            eprintln!("error: {error:#}");
            // The library says whose fault it was; anything else failed while working.
            let kind = error
                .downcast_ref::<pathreel::Error>()
                .map_or(pathreel::FailureKind::Working, pathreel::Error::kind);
            ExitCode::from(kind.exit_code())
        }
    }
}

/// For the commands that render (`cli::main` calls it, before any thread, for those only). A
/// clip's frames are buffers of a few megabytes, made and dropped dozens of times a second on
/// several threads. glibc's defaults hand such memory back to the kernel on each free, so every
/// frame faulted its pages in again (260,000-300,000 page faults for the default render on
/// Linux; about 30,000 with this). Memory freed is kept for reuse instead: buffers up to 32 MB
/// come from the heap, and the heap is not trimmed. Other commands keep glibc's defaults: a sweep of
/// thousands of runs would otherwise grow with the row count.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's tunables; called first, before any thread.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}

/// For `sweep` (`cli::main` calls it before any thread): its workers share one heap, so what
/// one run frees the next reuses on any thread. With an arena per thread, freed memory scatters
/// across them and the resident size creeps up with the row count (15.9 MB for 3,000 ideal-robot
/// rows against 14.8 MB in one arena, at the same speed).
pub fn share_one_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's tunables; called before any thread.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 1);
    }
}
