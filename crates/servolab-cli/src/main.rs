//! The `servolab` binary: clap → library calls → anyhow.
//!
//! `main` runs [`run`], prints the error chain on failure and exits with code 2 (clap's own usage
//! errors also exit with 2); output cut short by its reader (`| head`) is not a failure.

mod args;
mod commands;
mod figures;
mod parse;
mod progress;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of the output went away (`servolab bode | head`): nothing is wrong, and
        // every file was written before the printing.
        Err(error) if closed_output(&error) => ExitCode::SUCCESS,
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
            if let Some(hint) = hint(&error) {
                eprintln!("  hint: {hint}");
            }
            ExitCode::from(2)
        }
    }
}

/// Whether `error` is a write to a pipe whose reader has closed it.
fn closed_output(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// What to type to get past a library error whose remedy is a command-line option.
fn hint(error: &anyhow::Error) -> Option<&'static str> {
    error.chain().find_map(|cause| {
        match cause.downcast_ref::<servolab::Error>()? {
            servolab::Error::OutputExists { .. } => Some("pass --force to replace it"),
            servolab::Error::NoFeasibleDesign { .. } => {
                Some("widen the box with --bound, relax a constraint (--max-peak-v, --min-gain-margin-db, --min-phase-margin-deg, --max-chatter-v) or raise --candidates")
            }
            _ => None,
        }
    })
}
