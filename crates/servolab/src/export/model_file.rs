//! Model files: an identified G(z) on disk, written by `servolab identify` and read wherever a
//! command takes `--model FILE`.
//!
//! The format is JSON with a fixed envelope so that a file of another kind (a design file, a
//! data file) is recognised and refused with a clear message:
//!
//! ```json
//! {
//!   "format": "servolab-model",
//!   "version": 1,
//!   "description": "ARX order 2, integrator imposed, fitted on binary",
//!   "plant": {
//!     "numerator": {"descending": [5.13, 5.11]},
//!     "denominator": {"descending": [1.0, -1.9841, 0.9841]},
//!     "time_base": {"sample_time_s": 0.04}
//!   },
//!   "source": {"method": "arx", "order": 2, "integrator_imposed": true,
//!              "experiment": "binary", "data_file": "data.mat"}
//! }
//! ```
//!
//! `plant` is G(z) in counts/V with descending coefficients in z; the plant must be strictly
//! proper (a sampled plant always is). `source` is optional provenance.
//!
//! ```
//! use servolab::export::model_file::ModelFile;
//! let g = servolab::brief::g1_zoh(0.04).unwrap();
//! let text = ModelFile::new("nominal G1", g.clone(), None).unwrap().to_json();
//! assert_eq!(ModelFile::from_json(&text).unwrap().plant, g);
//! assert!(ModelFile::from_json(r#"{"format": "servolab-design", "version": 1}"#).is_err());
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::export::{Overwrite, write_atomic};
use crate::lti::{Discrete, TransferFunction};

/// The `format` value of a model file.
pub const MODEL_FORMAT: &str = "servolab-model";
/// The version this build writes and reads.
pub const MODEL_VERSION: u32 = 1;

/// Where a model came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSource {
    /// The identification table's label, e.g. `oe2io`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// The structure in words (order, integrator, input terms, friction term).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<String>,
    /// How it was obtained, e.g. `arx`, `oe`, `nominal`.
    pub method: String,
    /// Model order (denominator degree).
    pub order: usize,
    /// Whether the pole at z = 1 was imposed.
    pub integrator_imposed: bool,
    /// The experiment(s) it was fitted on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub experiment: Option<String>,
    /// The data file, as given on the command line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_file: Option<String>,
}

/// A model file's contents.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// Always [`MODEL_VERSION`].
    pub version: u32,
    /// One line saying what the model is.
    pub description: String,
    /// G(z), counts/V.
    pub plant: TransferFunction<Discrete>,
    /// Provenance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<ModelSource>,
}

impl ModelFile {
    /// A model file for a strictly proper `plant`.
    pub fn new(
        description: impl Into<String>,
        plant: TransferFunction<Discrete>,
        source: Option<ModelSource>,
    ) -> Result<Self> {
        if !plant.is_strictly_proper() {
            return Err(Error::NotStrictlyProper {
                what: "the model's plant G(z)".into(),
            });
        }
        Ok(ModelFile {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            description: description.into(),
            plant,
            source,
        })
    }

    /// Pretty-printed JSON (ends with a newline).
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).expect("a model file always serializes");
        text.push('\n');
        text
    }

    /// Parses and validates a model file's text.
    pub fn from_json(text: &str) -> Result<Self> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| Error::MalformedFile {
                kind: "model file".into(),
                reason: e.to_string(),
            })?;
        let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if format != MODEL_FORMAT {
            return Err(Error::WrongFileKind {
                expected: MODEL_FORMAT.into(),
                found: if format.is_empty() {
                    "no \"format\" field".into()
                } else {
                    format.into()
                },
            });
        }
        let version = value.get("version").and_then(|v| v.as_u64());
        if version != Some(u64::from(MODEL_VERSION)) {
            return Err(Error::MalformedFile {
                kind: "model file".into(),
                reason: format!(
                    "version {} is not supported; this servolab reads version {MODEL_VERSION}",
                    version.map_or("(missing)".to_string(), |v| v.to_string())
                ),
            });
        }
        let file: ModelFile = serde_json::from_value(value).map_err(|e| Error::MalformedFile {
            kind: "model file".into(),
            reason: e.to_string(),
        })?;
        if !file.plant.is_strictly_proper() {
            return Err(Error::NotStrictlyProper {
                what: "the model's plant G(z)".into(),
            });
        }
        Ok(file)
    }

    /// Reads a model file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let Ok(text) = String::from_utf8(bytes.clone()) else {
            let found = if bytes.starts_with(b"MATLAB") {
                "a MAT-file (data, not a model); make a model from it with servolab identify \
                 data.mat -o model.json"
            } else {
                "a binary file (a model file is JSON text)"
            };
            return Err(Error::InFile {
                path: path.to_path_buf(),
                source: Box::new(Error::WrongFileKind {
                    expected: MODEL_FORMAT.into(),
                    found: found.into(),
                }),
            });
        };
        Self::from_json(&text).map_err(|e| match e {
            Error::MalformedFile { kind, reason } => Error::MalformedFile {
                kind: format!("{kind} {}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// Writes the file atomically.
    pub fn write(&self, path: &Path, overwrite: Overwrite) -> Result<()> {
        write_atomic(path, self.to_json().as_bytes(), overwrite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrong_kinds_and_bad_content_are_explained() {
        let g = crate::brief::g1_zoh(0.04).unwrap();
        let good = ModelFile::new("g1", g, None).unwrap().to_json();
        assert!(matches!(
            ModelFile::from_json("{}"),
            Err(Error::WrongFileKind { .. })
        ));
        assert!(matches!(
            ModelFile::from_json("not json"),
            Err(Error::MalformedFile { .. })
        ));
        let v2 = good.replace("\"version\": 1", "\"version\": 2");
        assert!(matches!(
            ModelFile::from_json(&v2),
            Err(Error::MalformedFile { .. })
        ));
        let biproper = good.replace(
            "\"descending\": [\n        5.",
            "\"descending\": [\n        1.0, 5.",
        );
        assert!(ModelFile::from_json(&biproper).is_err());
        let extra = good.replace("\"version\": 1", "\"version\": 1, \"colour\": 3");
        assert!(ModelFile::from_json(&extra).is_err());
    }
}
