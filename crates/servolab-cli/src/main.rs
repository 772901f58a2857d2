//! The `servolab` binary: clap → library calls → anyhow.
//!
//! `main` runs [`run`], prints the error chain on failure and exits with code 2 (clap's own usage
//! errors also exit with 2).

mod args;
mod commands;
mod parse;
mod progress;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            for cause in error.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}
