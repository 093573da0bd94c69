use std::process::ExitCode;

use clap::Parser;
use gyrolat::cli::{BadInput, Cli, interrupted_status, run};
use gyrolat::config::ConfigError;
use gyrolat::mc::RunError;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gyrolat: {e:#}");
            if e.is::<BadInput>() || e.is::<ConfigError>() {
                ExitCode::from(2)
            } else if matches!(e.downcast_ref::<RunError>(), Some(RunError::Interrupted)) {
                ExitCode::from(interrupted_status())
            } else {
                ExitCode::from(1)
            }
        }
    }
}
