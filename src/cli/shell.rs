//! `gyrolat completions SHELL` and `gyrolat man`: the command line's own
//! description (clap's), as a shell completion script or roff man pages,
//! one for the program and one per command (`gyrolat-sweep(1)`, …, which
//! the main page cites).

use std::path::PathBuf;

use super::Result;
use clap::CommandFactory;

use super::Cli;

/// Arguments of `man`.
#[derive(Debug, clap::Args)]
pub struct ManArgs {
    /// The command whose page to print (`sweep` prints gyrolat-sweep(1));
    /// without it, the main page gyrolat(1).
    pub command: Option<String>,
    /// Write every page (gyrolat.1 and gyrolat-COMMAND.1 for each command)
    /// into this folder instead of printing one.
    #[arg(long, conflicts_with = "command")]
    pub out: Option<PathBuf>,
}

/// Prints the completion script of `shell` to stdout.
pub fn completions(shell: clap_complete::Shell) -> Result<()> {
    let mut cmd = Cli::command();
    let mut out = Vec::new();
    clap_complete::generate(shell, &mut cmd, "gyrolat", &mut out);
    super::print(&String::from_utf8_lossy(&out))
}

/// The main page and one page per command, as `(file name, roff)`:
/// `gyrolat.1`, `gyrolat-reproduce.1`, … in the order of `gyrolat --help`.
pub fn pages() -> Result<Vec<(String, Vec<u8>)>> {
    let mut root = Cli::command().disable_help_subcommand(true);
    // Building names each command `gyrolat-NAME` for its page's title.
    root.build();
    let mut pages = vec![render(root.clone())?];
    for sub in root.get_subcommands().filter(|s| !s.is_hide_set()) {
        pages.push(render(sub.clone())?);
    }
    Ok(pages)
}

/// One page: its file name and roff.
fn render(cmd: clap::Command) -> Result<(String, Vec<u8>)> {
    let man = clap_mangen::Man::new(cmd).source(format!("gyrolat {}", env!("CARGO_PKG_VERSION")));
    let mut out = Vec::new();
    man.render(&mut out)
        .map_err(|e| crate::error::Error::Failed(format!("cannot render the man page: {e}")))?;
    Ok((man.get_filename(), out))
}

/// Prints the main page or a command's, or writes them all into `--out`
/// (all or none, as every command's files).
pub fn man(a: ManArgs) -> Result<()> {
    let pages = pages()?;
    if let Some(dir) = a.out {
        let _lock = super::lock_output(&dir)?;
        crate::io::write_all(&dir, &pages, |_| false)?;
        let names: Vec<&str> = pages.iter().map(|p| p.0.as_str()).collect();
        eprintln!("man: {} -> {}", names.join(", "), dir.display());
        return Ok(());
    }
    let want = a
        .command
        .as_ref()
        .map_or_else(|| "gyrolat.1".to_string(), |c| format!("gyrolat-{c}.1"));
    match pages.iter().find(|p| p.0 == want) {
        Some((_, roff)) => super::print(&String::from_utf8_lossy(roff)),
        None => {
            let commands: Vec<&str> = pages[1..]
                .iter()
                .filter_map(|p| p.0.strip_prefix("gyrolat-")?.strip_suffix(".1"))
                .collect();
            Err(super::bad(
                "man COMMAND",
                a.command.unwrap_or_default(),
                format!("not a command; one of {}", commands.join(", ")),
            ))
        }
    }
}
