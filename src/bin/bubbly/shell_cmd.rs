//! `bubbly shell`: discrete VM/BVM shells. (Placeholder until the discrete-shell issue lands.)

/// Arguments of `bubbly shell`.
#[derive(Debug, clap::Args)]
pub struct ShellArgs {}

/// Run `bubbly shell`; errors become a one-line message and exit code 2 in main.
pub fn run(_args: &ShellArgs) -> Result<(), String> {
    Err("bubbly shell is not built yet".into())
}
