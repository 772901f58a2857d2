//! Where the studio starts: the model (a model file, a model identified from data, a run
//! folder's chosen model, or the nominal ZOH(G1)), the rig the designs run on, the designs it
//! offers to start from (a run folder's `designs/*.json`) and the files read, which a save
//! never overwrites.
//!
//! The rig, as `servolab run` picks it: data made by the virtual rig carry the rig in their
//! sidecar (a run folder's `data.rig.json`, or `FILE.rig.json` beside `--data FILE`), and the
//! studio runs on that rig; other data came from other hardware, and the studio runs on the
//! default rig at the data's sample time, a generic rig whose figures are indicative only (as
//! `servolab run` with `[lab] evaluate = "always"`). Without data: the default rig.
//!
//! Part II's design model and designs: [`crate::state_space`].

use std::path::{Path, PathBuf};

use serde::Serialize;
use servolab::controller::Controller;
use servolab::export::controller_files::{DesignFile, DesignMethod};
use servolab::export::model_file::ModelFile;
use servolab::lab::experiment::{ExperimentSidecar, sidecar_path};
use servolab::lab::rig::RigParameters;
use servolab::lti::{Discrete, TransferFunction};

use crate::error::{Result, StudioError};
use crate::state_space::StateSpaceStart;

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

/// The rig the studio runs designs on (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct StudioRig {
    /// Its parameters.
    pub parameters: RigParameters,
    /// What it is, in words (the page says it).
    pub words: String,
    /// The file `servolab lab evaluate --rig` takes for the same rig (`None`: the default).
    pub file: Option<PathBuf>,
}

impl StudioRig {
    /// The default virtual rig.
    pub fn default_rig() -> StudioRig {
        StudioRig {
            parameters: RigParameters::default(),
            words: "the default virtual rig".into(),
            file: None,
        }
    }
}

/// The model, the designs and the input files.
#[derive(Debug, Clone, PartialEq)]
pub struct Session {
    /// The plant model every panel's prediction uses.
    pub plant: TransferFunction<Discrete>,
    /// Where it came from, in words.
    pub plant_source: String,
    /// The rig the designs run on, before the page's `vary`.
    pub rig: StudioRig,
    /// Designs to start from, the first one loaded at start.
    pub designs: Vec<StartDesign>,
    /// Every file read, which saving never overwrites.
    pub inputs: Vec<PathBuf>,
    /// The ζ and ωn a placement starts from: the brief's ζ 0.7 and the reference's suggested
    /// ωn, as `servolab design` defaults.
    pub target: (f64, f64),
    /// Part II's design model and designs ([`crate::state_space`]).
    pub state_space: StateSpaceStart,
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
        let rig = choose_rig(config, plant.sample_time_s(), &mut inputs)?;
        if designs.is_empty() {
            designs.push(StartDesign {
                name: "default lead".into(),
                controller: servolab::brief::default_lead(),
                method: DesignMethod::PolePlacement,
            });
        }
        let target = (0.7, suggested_natural_frequency(&plant));
        let state_space =
            crate::state_space::start(config.from.as_deref(), &plant, target, &mut inputs);
        Ok(Session {
            plant,
            plant_source,
            rig,
            designs,
            inputs,
            target,
            state_space,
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

/// The reference's suggested ωn on `plant`'s time base (10 rad/s if it cannot be had).
fn suggested_natural_frequency(plant: &TransferFunction<Discrete>) -> f64 {
    servolab::trajectory::build_trajectory(
        &servolab::trajectory::TrajectorySpec::brief(),
        plant.time_base(),
    )
    .and_then(|r| {
        servolab::design::bandwidth::trajectory_bandwidth(
            &r.position_counts,
            plant.sample_time_s(),
            Default::default(),
        )
    })
    .map_or(10.0, |b| b.suggested_natural_frequency_rad_s)
}

/// The rig of the studio's data (module doc): a sidecar's rig, or a generic one.
fn choose_rig(
    config: &StudioConfig,
    sample_time_s: f64,
    inputs: &mut Vec<PathBuf>,
) -> Result<StudioRig> {
    let data = match (&config.data, &config.from) {
        (Some(file), _) => file.clone(),
        (None, Some(dir)) => dir.join("data.mat"),
        (None, None) => return Ok(StudioRig::default_rig()),
    };
    let sidecar = sidecar_path(&data);
    if sidecar.exists() {
        let what = || format!("cannot use {} as the rig", sidecar.display());
        let text = std::fs::read_to_string(&sidecar).map_err(|e| StudioError::Start {
            what: what(),
            source: Box::new(servolab::Error::Io {
                path: sidecar.clone(),
                message: e.to_string(),
            }),
        })?;
        let rig = ExperimentSidecar::from_json(&text)
            .map_err(|source| StudioError::Start {
                what: what(),
                source: Box::new(source),
            })?
            .rig;
        inputs.push(sidecar.clone());
        return Ok(StudioRig {
            parameters: rig,
            words: format!("the rig that made the data ({})", sidecar.display()),
            file: Some(sidecar),
        });
    }
    let mut rig = RigParameters::default();
    rig.timing.sample_time_s = sample_time_s;
    rig.timing.integration_step_s = rig.timing.integration_step_s.min(sample_time_s);
    rig.validate().map_err(|source| StudioError::Start {
        what: format!("no rig runs at the data's sample time {sample_time_s} s"),
        source: Box::new(source),
    })?;
    let default_rate = sample_time_s == RigParameters::default().timing.sample_time_s;
    Ok(StudioRig {
        parameters: rig,
        words: format!(
            "a generic rig: the default virtual rig{}, since the data did not come from it \
             (no {}): its figures are indicative only",
            if default_rate {
                ""
            } else {
                " at the data's sample time"
            },
            sidecar.display()
        ),
        file: None,
    })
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

#[cfg(test)]
mod tests {
    use super::*;
    use servolab::lab::experiment::{
        ExperimentDesign, ExperimentKind, SIDECAR_FORMAT, SIDECAR_VERSION,
    };

    fn config(data: Option<PathBuf>, from: Option<PathBuf>) -> StudioConfig {
        StudioConfig {
            data,
            from,
            ..StudioConfig::default()
        }
    }

    /// Data with a sidecar run on the sidecar's rig (a varied one, so it differs from the
    /// default in every varied parameter), found beside `--data FILE` and in a run folder; data
    /// without one run on the generic default rig, said so; no data: the default rig.
    #[test]
    fn the_rig_is_the_one_that_made_the_data_or_a_generic_one_said_so() {
        let dir = tempfile::tempdir().unwrap();
        let varied = RigParameters::default().vary(0.3, 7).unwrap();
        assert_ne!(varied, RigParameters::default());
        let sidecar = ExperimentSidecar {
            format: SIDECAR_FORMAT.into(),
            version: SIDECAR_VERSION,
            generator: "test".into(),
            seed: 7,
            variation_fraction: 0.3,
            design: ExperimentDesign::default(),
            rig: varied.clone(),
            kind: ExperimentKind::default(),
            travel: Vec::new(),
        };
        std::fs::write(dir.path().join("data.rig.json"), sidecar.to_json()).unwrap();
        let t = servolab::brief::SAMPLE_TIME_S;
        for c in [
            config(Some(dir.path().join("data.mat")), None),
            config(None, Some(dir.path().to_path_buf())),
        ] {
            let mut inputs = Vec::new();
            let rig = choose_rig(&c, t, &mut inputs).unwrap();
            assert_eq!(rig.parameters, varied);
            assert_eq!(
                rig.file.as_deref(),
                Some(&*dir.path().join("data.rig.json"))
            );
            assert!(
                rig.words.contains("the rig that made the data"),
                "{}",
                rig.words
            );
            // A save never writes over the sidecar.
            assert_eq!(inputs, [dir.path().join("data.rig.json")]);
        }
        let other = config(Some(dir.path().join("own.csv")), None);
        let rig = choose_rig(&other, t, &mut Vec::new()).unwrap();
        assert_eq!(rig.parameters, RigParameters::default());
        assert!(
            rig.words.contains("generic") && rig.file.is_none(),
            "{}",
            rig.words
        );
        let none = choose_rig(&StudioConfig::default(), t, &mut Vec::new()).unwrap();
        assert_eq!(none, StudioRig::default_rig());
    }
}
