//! The `auv` command: simulate scenarios, run Monte Carlo sweeps, linearise vehicles, list
//! the shipped vehicles (and identify and diagnose models, see `auv help`).
//!
//! Exit codes: 0 success, 1 failure (I/O, a simulation that diverged), 2 bad input (the
//! message names file, line, column and field), 130 interrupted.

mod commands;
mod diag;
mod interrupt;
mod load;
mod output;
mod plot;
mod shipped;

use clap::Parser;

/// Fast batch simulation of underwater vehicles.
#[derive(Parser)]
#[command(name = "auv", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: commands::Command,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = cli.command.execute() {
        eprint!("{e}");
        std::process::exit(e.exit_code());
    }
}
