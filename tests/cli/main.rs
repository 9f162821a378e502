//! The binaries' tests, one crate: `bubbly`'s continuum subcommands, `bubbly shell` (VM and BVM),
//! the pipeline seen through the CLI and the library, `fig`'s quick products, the renderer.

mod attributes_cli;
mod bvm_cli;
mod continuum_cli;
mod fig_quick;
mod fig_sweep;
mod first_hour;
mod import_cli;
mod pipeline;
mod readme;
mod render;
mod shell_cli;
mod sweep_cli;
