//! Data files of either format: detecting MAT or CSV and loading them into an [`ExperimentSet`].

use std::path::Path;

use serde::Serialize;

use super::{ExperimentSet, VariableMap};
use super::{csv, mat};
use crate::error::{Error, Result};

/// The formats an identification data file can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DataFormat {
    /// A MAT-file (Level 5; v7.3 is recognised and refused).
    Mat,
    /// servolab's long-format CSV ([`csv`]).
    Csv,
}

/// Decides the format from the content first, then the extension.
///
/// A MAT Level-5 header (endian indicator at bytes 126–127), an HDF5 signature (MATLAB v7.3) or
/// a `.mat` extension mean MAT; otherwise UTF-8 text means CSV. Anything else is
/// [`Error::UnknownDataFormat`].
///
/// ```
/// use servolab::data::{detect_data_format, DataFormat};
/// use std::path::Path;
/// assert_eq!(detect_data_format(Path::new("x.txt"), b"experiment,k,t,u,y\n").unwrap(), DataFormat::Csv);
/// assert_eq!(detect_data_format(Path::new("x.mat"), b"junk").unwrap(), DataFormat::Mat);
/// ```
pub fn detect_data_format(path: &Path, bytes: &[u8]) -> Result<DataFormat> {
    let mat_header = bytes.len() >= 128 && matches!(&bytes[126..128], b"IM" | b"MI");
    let hdf5 = bytes.starts_with(b"\x89HDF") || bytes.get(512..516) == Some(b"\x89HDF");
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    if mat_header || hdf5 || extension.as_deref() == Some("mat") {
        return Ok(DataFormat::Mat);
    }
    match std::str::from_utf8(bytes) {
        Ok(_) => Ok(DataFormat::Csv),
        Err(e) => Err(Error::UnknownDataFormat {
            path: path.to_path_buf(),
            reason: format!(
                "it has no MAT header and byte {} is not UTF-8 text",
                e.valid_up_to()
            ),
        }),
    }
}

/// Parses `bytes` of a known format into experiments: for MAT the seed's variables mapped to
/// `binary`, `normal`, `step` ([`mat::MatFile::to_experiment_set`]); for CSV every experiment in
/// the file ([`csv::read_csv`]).
pub fn read_experiments(bytes: &[u8], format: DataFormat) -> Result<ExperimentSet> {
    read_experiments_with(bytes, format, &VariableMap::default())
}

/// [`read_experiments`] with the MAT variables named by `map`
/// ([`mat::MatFile::to_experiment_set_with`]). A CSV names its experiments in its own
/// `experiment` column, so a non-empty map with a CSV is [`Error::InvalidVariableMap`].
pub fn read_experiments_with(
    bytes: &[u8],
    format: DataFormat,
    map: &VariableMap,
) -> Result<ExperimentSet> {
    match format {
        DataFormat::Mat => mat::read_mat(bytes)?.to_experiment_set_with(map),
        DataFormat::Csv if !map.is_empty() => Err(Error::InvalidVariableMap {
            reason: format!(
                "({}) applies to MAT-files; a CSV file names its experiments in its \
                 `experiment` column and its columns are k, t, u, y: remove the map",
                map.describe()
            ),
        }),
        DataFormat::Csv => csv::read_csv(bytes),
    }
}

/// Loads an identification data file, MAT or CSV (decided by [`detect_data_format`]), and
/// refuses implausible magnitudes ([`ExperimentSet::check_plausible_scale`]).
///
/// ```
/// # let dir = std::env::temp_dir().join(format!("servolab-load-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("old.mat");
/// std::fs::write(&path, b"\x89HDF\r\n\x1a\n").unwrap();
/// let err = servolab::data::load_experiment_file(&path).unwrap_err().to_string();
/// assert!(err.contains("v7.3") && err.contains("-v7"));
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn load_experiment_file(path: &Path) -> Result<ExperimentSet> {
    load_experiment_file_with(path, &VariableMap::default())
}

/// [`load_experiment_file`] with a MAT-file's variables named by `map` ([`VariableMap`]).
pub fn load_experiment_file_with(path: &Path, map: &VariableMap) -> Result<ExperimentSet> {
    let bytes = read_file(path)?;
    let set = read_experiments_with(&bytes, detect_data_format(path, &bytes)?, map)?;
    set.check_plausible_scale()?;
    Ok(set)
}

/// Reads a whole file, mapping failure to [`Error::Io`].
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Minimum, maximum and mean of the finite values of an array, and how many are not finite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ValueSummary {
    /// Smallest finite value.
    pub min: f64,
    /// Largest finite value.
    pub max: f64,
    /// Mean of the finite values.
    pub mean: f64,
    /// Count of NaN and infinite values (not in min, max or mean).
    pub non_finite: usize,
}

impl ValueSummary {
    /// Summarises `values`; `None` when none is finite.
    ///
    /// ```
    /// let s = servolab::data::ValueSummary::of(&[1.0, f64::NAN, 3.0]).unwrap();
    /// assert_eq!((s.min, s.max, s.mean, s.non_finite), (1.0, 3.0, 2.0, 1));
    /// ```
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.iter().filter(|v| v.is_finite()).count();
        let finite = || values.iter().copied().filter(|v| v.is_finite());
        (n > 0).then(|| ValueSummary {
            min: finite().fold(f64::INFINITY, f64::min),
            max: finite().fold(f64::NEG_INFINITY, f64::max),
            // Summing v/n cannot overflow where the sum of v could.
            mean: finite().map(|v| v / n as f64).sum(),
            non_finite: values.len() - n,
        })
    }
}
