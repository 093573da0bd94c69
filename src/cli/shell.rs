//! `gyrolat completions SHELL` and `gyrolat man`: the command line's own
//! description (clap's), as a shell completion script or a roff man page.

use super::Result;
use clap::CommandFactory;

use super::Cli;

/// Prints the completion script of `shell` to stdout.
pub fn completions(shell: clap_complete::Shell) -> Result<()> {
    let mut cmd = Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut cmd, "gyrolat", &mut out);
    super::print(&String::from_utf8_lossy(&out))
}

/// Prints the man page (roff, section 1) to stdout.
pub fn man() -> Result<()> {
    let mut out = Vec::new();
    clap_mangen::Man::new(Cli::command())
        .render(&mut out)
        .map_err(|e| crate::error::Error::Failed(format!("cannot render the man page: {e}")))?;
    super::print(&String::from_utf8_lossy(&out))
}
