use std::process::ExitCode;

use clap::Parser;
use gyrolat::cli::{Cli, exit_status, run};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if e.use_stderr() => {
            // One line: clap's first, without the usage block.
            let text = e.to_string();
            eprintln!(
                "gyrolat: {}",
                text.lines()
                    .next()
                    .unwrap_or("bad arguments")
                    .trim_start_matches("error: ")
            );
            return ExitCode::from(2);
        }
        Err(e) => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gyrolat: {e:#}");
            ExitCode::from(exit_status(&e))
        }
    }
}
