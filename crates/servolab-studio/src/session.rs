//! Where the studio starts: the model (a model file, a model identified from data, a run
//! folder's chosen model, or the nominal ZOH(G1)), the designs it offers to start from (a run
//! folder's `designs/*.json`) and the files read, which a save never overwrites.

use std::path::{Path, PathBuf};

use serde::Serialize;
use servolab::controller::Controller;
use servolab::export::controller_files::{DesignFile, DesignMethod};
use servolab::export::model_file::ModelFile;
use servolab::lti::{Discrete, TransferFunction};

use crate::error::{Result, StudioError};

/// What `servolab studio` was started with.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StudioConfig {
    /// A model file (`servolab identify -o`, a run's `model.json`).
    pub model: Option<PathBuf>,
    /// A data file to identify the model from (the recommended model).
    pub data: Option<PathBuf>,
    /// A run folder (`servolab run -o DIR`): its model and its designs.
    pub from: Option<PathBuf>,
    /// The port on 127.0.0.1 (0: any free port).
    pub port: u16,
}

/// A design to start from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartDesign {
    /// Its name: the file's stem, e.g. `lead-pole-placement`.
    pub name: String,
    /// The controller.
    pub controller: Controller,
    /// How it was designed.
    pub method: DesignMethod,
}

/// The model, the designs and the input files.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// The plant model every panel's prediction uses.
    pub plant: TransferFunction<Discrete>,
    /// Where it came from, in words.
    pub plant_source: String,
    /// Designs to start from, the first one loaded at start.
    pub designs: Vec<StartDesign>,
    /// Every file read, which saving never overwrites.
    pub inputs: Vec<PathBuf>,
}

impl Session {
    /// Reads the starting point (module doc).
    ///
    /// # Errors
    /// An unreadable model, data or design file, or a run folder without a model.
    pub fn start(config: &StudioConfig) -> Result<Session> {
        let mut inputs = Vec::new();
        let mut designs = Vec::new();
        if let Some(dir) = &config.from {
            designs = read_designs(dir, &mut inputs)?;
            // The run's controller files are inputs too: a save never replaces them.
            if let Ok(entries) = std::fs::read_dir(dir.join("controllers")) {
                inputs.extend(entries.filter_map(|e| e.ok().map(|e| e.path())));
            }
        }
        let (plant, plant_source) = if let Some(path) = &config.model {
            (
                read_model(path, &mut inputs)?,
                format!("the model file {}", path.display()),
            )
        } else if let Some(path) = &config.data {
            (
                identify(path, &mut inputs)?,
                format!("the recommended model of {}", path.display()),
            )
        } else if let Some(dir) = &config.from {
            let path = dir.join("model.json");
            if !path.exists() {
                return Err(StudioError::BadRunFolder(format!(
                    "{} has no model.json: give the output folder of `servolab run`, or a model \
                     with --model",
                    dir.display()
                )));
            }
            (
                read_model(&path, &mut inputs)?,
                format!("the chosen model of {}", dir.display()),
            )
        } else {
            let t = servolab::brief::SAMPLE_TIME_S;
            let plant = servolab::brief::g1_zoh(t).map_err(|source| StudioError::Start {
                what: "the nominal model".into(),
                source: Box::new(source),
            })?;
            (
                plant,
                "the nominal model ZOH(6450/(s(s + 0.4))) at 25 Hz".into(),
            )
        };
        if designs.is_empty() {
            designs.push(StartDesign {
                name: "default lead".into(),
                controller: servolab::brief::default_lead(),
                method: DesignMethod::PolePlacement,
            });
        }
        Ok(Session {
            plant,
            plant_source,
            designs,
            inputs,
        })
    }

    /// Whether `path` is one of the files read.
    pub fn is_input(&self, path: &Path) -> bool {
        let canonical = |p: &Path| p.canonicalize().ok();
        self.inputs
            .iter()
            .any(|i| i == path || (canonical(i).is_some() && canonical(i) == canonical(path)))
    }
}

fn read_model(path: &Path, inputs: &mut Vec<PathBuf>) -> Result<TransferFunction<Discrete>> {
    inputs.push(path.to_path_buf());
    ModelFile::read(path)
        .map(|f| f.plant)
        .map_err(|source| StudioError::Start {
            what: format!("cannot use {} as the plant model", path.display()),
            source: Box::new(source),
        })
}

fn identify(path: &Path, inputs: &mut Vec<PathBuf>) -> Result<TransferFunction<Discrete>> {
    inputs.push(path.to_path_buf());
    let what = || format!("cannot identify a model from {}", path.display());
    let set = servolab::load_experiment_file(path).map_err(|source| StudioError::Start {
        what: what(),
        source: Box::new(source),
    })?;
    let id =
        servolab::identify(&set, &Default::default()).map_err(|source| StudioError::Start {
            what: what(),
            source: Box::new(source),
        })?;
    Ok(id.recommended().fit.plant.clone())
}

/// The run folder's `designs/*.json`, sorted by name with the submitted forms' lead first.
fn read_designs(dir: &Path, inputs: &mut Vec<PathBuf>) -> Result<Vec<StartDesign>> {
    let folder = dir.join("designs");
    let entries = std::fs::read_dir(&folder).map_err(|e| {
        StudioError::BadRunFolder(format!(
            "cannot read {} ({e}): give the output folder of `servolab run`",
            folder.display()
        ))
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    paths.sort();
    let mut designs = Vec::new();
    for path in paths {
        let file = DesignFile::read(&path).map_err(|source| StudioError::Start {
            what: format!("cannot read the design {}", path.display()),
            source: Box::new(source),
        })?;
        inputs.push(path.clone());
        let name = path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        designs.push(StartDesign {
            name,
            controller: file.controller,
            method: file.method,
        });
    }
    // The lead first: the brief's own form, the one a student starts with.
    designs.sort_by_key(|d| d.controller.kind() != servolab::controller::ControllerKind::Lead);
    Ok(designs)
}
