//! One module per subcommand; [`run`] dispatches.

mod bode;
mod data;
mod design;
mod design_vs_run;
mod grade;
mod identify;
mod lab;
mod margins;
mod rlocus;
mod run;
mod show;
mod simulate;
pub(crate) mod statespace;
pub(crate) mod studio;
mod trajectory;

pub(crate) use lab::same_file;

use anyhow::Result;

use crate::args::{Cli, Command};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Config(command) => run::config(&command),
        Command::Grade(args) => grade::run(&args),
        Command::Trajectory(args) => trajectory::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Lab(command) => lab::run(&command),
        Command::Identify(args) => identify::run(&args),
        Command::Data(args) => data::run(&args),
        Command::Design(args) => design::run(&args),
        Command::Rlocus(args) => rlocus::run(&args),
        Command::Bode(args) => bode::run(&args),
        Command::Margins(args) => margins::run(&args),
        Command::Statespace(args) => statespace::run(&args),
        Command::Studio(args) => studio::run(&args),
    }
}
