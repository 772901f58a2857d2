//! `servolab studio`: the interactive designer on 127.0.0.1 (crate `servolab-studio`).

use std::io::Write;

use anyhow::{Context, Result};
use clap::Args;
use servolab_studio::session::StudioConfig;
use servolab_studio::{DEFAULT_PORT, Studio};

/// Arguments of `servolab studio`.
#[derive(Debug, Args)]
pub struct StudioArgs {
    /// The plant model: a model file (`servolab identify -o`, a run's model.json).
    #[arg(long, conflicts_with = "data")]
    pub model: Option<std::path::PathBuf>,
    /// Identify the plant from this data file (.mat or .csv) and use the recommended model.
    #[arg(long)]
    pub data: Option<std::path::PathBuf>,
    /// A run folder (`servolab run -o DIR`): start from its designs, on its chosen model unless
    /// --model or --data says otherwise; its Part II designs on the design model of its
    /// controllers/<initials>ss….m files.
    #[arg(long)]
    pub from: Option<std::path::PathBuf>,
    /// The port on 127.0.0.1 (0: any free port).
    #[arg(long, default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// Open the page in the desktop's browser (xdg-open).
    #[arg(long)]
    pub open: bool,
}

pub fn run(args: &StudioArgs) -> Result<()> {
    let studio = Studio::bind(&StudioConfig {
        model: args.model.clone(),
        data: args.data.clone(),
        from: args.from.clone(),
        port: args.port,
    })
    .context("cannot start the studio")?;
    let url = studio.url();
    let mut out = std::io::stdout().lock();
    writeln!(out, "servolab studio on {url} (Ctrl-C to stop)")?;
    writeln!(out, "model: {}", studio.plant_source())?;
    writeln!(out, "rig: {}", studio.rig_words())?;
    out.flush()?;
    drop(out);
    if args.open
        && let Err(e) = std::process::Command::new("xdg-open").arg(&url).spawn()
    {
        eprintln!("cannot open a browser ({e}): open {url} yourself");
    }
    studio.run().context("the studio stopped")?;
    Ok(())
}
