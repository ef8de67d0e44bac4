//! The `pathreel` command: parse arguments, call the library, print.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    keep_freed_memory();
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

/// A clip's frames are buffers of a few megabytes, made and dropped dozens of times a second on
/// several threads. glibc's defaults hand such memory back to the kernel on each free, so every
/// frame faulted its pages in again (260,000-300,000 page faults for the default render on
/// Linux; about 30,000 with this). Memory freed is kept for reuse instead: buffers up to 32 MB
/// come from the heap, and the heap is not trimmed.
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets the allocator's tunables; called first, before any thread.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}
