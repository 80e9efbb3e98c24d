//! The `auv` command as a library: the subcommands, the readers of the user's files with
//! their diagnostics, and the output writers. The binary (`main.rs`) only parses the
//! arguments; the fuzz harness (`crates/auv-fuzz`) drives the readers directly.
//!
//! Exit codes: 0 success, 1 failure (I/O, a simulation that diverged), 2 bad input (the
//! message names file, line, column and field), 130 interrupted.

pub mod commands;
pub mod diag;
pub mod interrupt;
pub mod load;
pub mod output;
pub mod plot;
pub mod shipped;

use clap::Parser;

/// Fast batch simulation of underwater vehicles.
#[derive(Parser)]
#[command(name = "auv", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: commands::Command,
}

/// Runs the command line of this process and exits with its code on error.
pub fn main() {
    let cli = Cli::parse();
    if let Err(e) = cli.command.execute() {
        eprint!("{e}");
        std::process::exit(e.exit_code());
    }
}
