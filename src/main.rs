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
