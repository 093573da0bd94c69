//! `gyrolat completions SHELL` and `gyrolat man`: the command line's own
//! description (clap's), as a shell completion script or a roff man page.

use anyhow::Result;
use clap::CommandFactory;

use super::Cli;

/// Prints the completion script of `shell` to stdout.
pub fn completions(shell: clap_complete::Shell) -> Result<()> {
    let mut cmd = Cli::command();
    clap_complete::generate(shell, &mut cmd, "gyrolat", &mut std::io::stdout());
    Ok(())
}

/// Prints the man page (roff, section 1) to stdout.
pub fn man() -> Result<()> {
    let mut out = Vec::new();
    clap_mangen::Man::new(Cli::command()).render(&mut out)?;
    use std::io::Write;
    std::io::stdout().write_all(&out)?;
    Ok(())
}
