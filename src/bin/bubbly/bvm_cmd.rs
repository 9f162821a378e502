//! `bubbly bvm`: bubbly vertex-model shells. (Placeholder until the BVM issue lands.)

/// Arguments of `bubbly bvm`.
#[derive(Debug, clap::Args)]
pub struct BvmArgs {}

/// Run `bubbly bvm`; errors become a one-line message and exit code 2 in main.
pub fn run(_args: &BvmArgs) -> Result<(), String> {
    Err("bubbly bvm is not built yet".into())
}
