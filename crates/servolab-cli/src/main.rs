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
            // A cause that its parent's message already quotes (e.g. "data.mat: <cause>") is
            // not repeated.
            let mut previous = error.to_string();
            for cause in error.chain().skip(1) {
                let text = cause.to_string();
                if !previous.ends_with(&text) {
                    eprintln!("  caused by: {text}");
                }
                previous = text;
            }
            ExitCode::from(2)
        }
    }
}
