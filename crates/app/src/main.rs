//! `atmo`: the command-line tool of the atmo workspace.
//!
//! Every command prints its result on stdout (JSON, or TOML for atmospheres) and its errors
//! on stderr as one line, exiting with status 1 on an error and 2 on a usage error.

mod cli;
mod gpu_cmd;
mod render;
mod sky;
mod terrain_cmd;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    if let Err(e) = cli::run(args) {
        // One line: the error and its causes, joined by ": ".
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
