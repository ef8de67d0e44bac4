//! The `pathreel` command: parse arguments, call the library, print.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::main() {
        Ok(code) => code,
        Err(error) => {
            eprintln!("error: {error:#}");
            let input_error = error.downcast_ref::<pathreel::Error>().is_some();
            ExitCode::from(if input_error { 2 } else { 1 })
        }
    }
}
