//! The `raps` binary: parses arguments and hands over to [`raps::cli`].
use std::process::ExitCode;

fn main() -> ExitCode {
    match raps::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
