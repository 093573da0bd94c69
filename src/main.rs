use std::process::ExitCode;

use clap::Parser;
use clap::error::ErrorKind;
use gyrolat::cli::{Cli, exit_status, run};

/// Clap's message with its first paragraph on one line (so the first line
/// names what is missing or wrong), then its tips and usage as they are.
fn one_line_first(text: &str) -> String {
    let text = text.trim_end();
    let (head, rest) = text.split_once("\n\n").unwrap_or((text, ""));
    let head = head
        .lines()
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ")
        .trim_start_matches("error: ")
        .to_string();
    if rest.is_empty() {
        head
    } else {
        format!("{head}\n{rest}")
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprint!("{e}");
            return ExitCode::from(2);
        }
        Err(e) if e.use_stderr() => {
            eprintln!("gyrolat: {}", one_line_first(&e.to_string()));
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
            eprintln!("gyrolat: {e}");
            ExitCode::from(exit_status(&e))
        }
    }
}
