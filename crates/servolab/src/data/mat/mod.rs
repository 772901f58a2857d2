//! MAT Level-5 files: a reader for what MATLAB, Octave and scipy write, and a writer they read.
//!
//! Users bring their own `data.mat` (`docs/domain.md`, "Identification data"). [`read_mat`] turns its
//! bytes into a [`MatFile`]: the numeric variables as f64 arrays with name, class and shape, and
//! a [`SkippedVariable`] note for every variable it does not convert. [`MatFile::to_experiment_set`]
//! maps the seed's 13 variables into the validated [`super::ExperimentSet`].
//! [`write_seed_mat`] writes such a set back as those variables (all 13 for the three
//! experiments; `T` and the four of each experiment for one or two).
//!
//! ```
//! use servolab::data::mat::{read_mat, write_seed_mat, MatCompression};
//! use servolab::data::{Experiment, ExperimentSet};
//! let t = 0.04;
//! let k: Vec<f64> = (0..50).map(f64::from).collect();
//! let time: Vec<f64> = k.iter().map(|k| k * t).collect();
//! let experiments = ["binary", "normal", "step"].map(|name| {
//!     Experiment::new(name, k.clone(), time.clone(), vec![1.5; 50], vec![3.0; 50], t).unwrap()
//! });
//! let set = ExperimentSet::new(t, experiments.to_vec()).unwrap();
//! let bytes = write_seed_mat(&set, MatCompression::Zlib).unwrap();
//! let file = read_mat(&bytes).unwrap();
//! assert_eq!(file.variables.len(), 13);
//! assert_eq!(file.variable("ub").unwrap().shape, vec![50, 1]);
//! assert_eq!(file.to_experiment_set().unwrap(), set);
//! ```
//!
//! # Why servolab has its own reader and writer
//! The crates surveyed for this all fail the project's bar: `matfile` 0.5 is read-only and has an
//! arithmetic overflow found by fuzzing; `mat5` 0.1.0 always compresses on write and overflows on
//! fuzzed input; `matrw` 0.1.4 rejects scipy's header and panics on corrupt files. The format is
//! small and well documented (MathWorks, "MAT-File Format", Level 5), so a careful reader with
//! checked arithmetic and a fuzz target (`fuzz/`) is the smaller risk. zlib is `flate2`'s.
//!
//! # What the reader covers
//! - The 128-byte header: 116 bytes of text, an 8-byte subsystem-data offset, version 0x0100 and
//!   the endian indicator. MATLAB's text ("MATLAB 5.0 MAT-file, Platform: ..."), Octave's
//!   (spaces in the subsystem offset) and scipy's (no comma after "MAT-file") all pass: the
//!   reader checks the endian indicator and version, not the wording. Both byte orders ("IM"
//!   little-endian, "MI" big-endian). A v7.3 file (HDF5, version 0x0200) is recognised and refused
//!   with [`Error::MatVersion73`], whose message tells the user to re-save with `-v7` or `-v6`.
//! - `miMATRIX` elements of every numeric class (double, single, int8 … uint64), whatever
//!   integer or float data type stores them: MATLAB's default `save` writes a double array whose
//!   values are whole numbers as miUINT8, miINT16, …, which read back as the same doubles.
//! - The small-data-element format (tag and up to 4 bytes of data in 8 bytes), in any element.
//! - `miCOMPRESSED` elements (one zlib stream per variable, not padded to 8 bytes). The zlib
//!   checksum is verified and the stream must fill its element exactly.
//! - Row and column vectors, 1×1 scalars, matrices and N-d arrays (values in column-major order).
//! - Char, struct, cell, object, sparse, function-handle and opaque arrays, complex and logical
//!   arrays (MATLAB's `string`, `table`, `datetime` objects are opaque, class 17), and MATLAB's
//!   unnamed subsystem-data variable are skipped with a [`SkipReason`], never a whole-file
//!   failure.
//! - A name that appears twice: the last variable is used and the earlier one is listed as
//!   skipped ([`SkipReason::Superseded`]), as scipy does (it warns).
//!
//! # Exactness of the conversion to f64
//! double is kept bit for bit; single, int8, uint8, int16, uint16, int32 and uint32 convert
//! exactly. int64 and uint64 values convert exactly up to 2^53 in magnitude; larger ones round to
//! the nearest double (ties to even) and [`MatVariable::rounded_values`] counts them.
//!
//! # Robustness
//! Every size, offset and element count is computed with checked arithmetic. A size declared
//! larger than the bytes that remain is [`Error::MalformedMat`] before anything is allocated;
//! decompression stops at [`ReadLimits::max_decompressed_bytes`] (256 MiB by default, for the
//! whole file) and the converted values at [`ReadLimits::max_values`] (32 Mi values, 256 MiB),
//! both [`Error::MatLimitExceeded`]. The seed's file is about 50 kB. Corrupt input is an error,
//! never a panic: the tests truncate every fixture at every byte and flip bits with a fixed
//! seed, and `fuzz/` fuzzes [`read_mat`].
//!
//! # What the writer writes
//! Little-endian Level-5 files with a header text saying servolab wrote them and no date (same
//! input, same bytes); each variable a real double array. [`MatCompression::None`] (the default)
//! is readable back to MATLAB v6; [`MatCompression::Zlib`] puts each variable in its own
//! `miCOMPRESSED` element as MATLAB v7 does. MATLAB, Octave and scipy read both
//! (`tools/fixtures/check_scipy_reads.py` checks scipy and Octave).

mod read;
mod write;

use serde::Serialize;

pub use read::{read_mat, read_mat_with_limits};
pub use write::{write_mat, write_seed_mat};

use super::{Experiment, ExperimentSet, SEED_SETS, SeedSet, VariableMap};
use crate::error::{Error, Result};

/// Byte order of a MAT-file, from its endian indicator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ByteOrder {
    /// "IM" in the file: little-endian (every PC).
    LittleEndian,
    /// "MI" in the file: big-endian (old SPARC, PowerPC machines).
    BigEndian,
}

/// The 128-byte header of a MAT Level-5 file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatHeader {
    /// The descriptive text, trailing spaces and NULs removed.
    pub text: String,
    /// The subsystem-data offset, `None` when the field is all zeros or all spaces.
    pub subsystem_offset: Option<u64>,
    /// The file's byte order.
    pub byte_order: ByteOrder,
}

/// Array class of a MAT variable (`mxCLASS` in the format's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum MatClass {
    /// Cell array.
    Cell,
    /// Structure.
    Struct,
    /// Object.
    Object,
    /// Character array.
    Char,
    /// Sparse matrix.
    Sparse,
    /// Double precision.
    Double,
    /// Single precision.
    Single,
    /// 8-bit signed integer.
    Int8,
    /// 8-bit unsigned integer.
    Uint8,
    /// 16-bit signed integer.
    Int16,
    /// 16-bit unsigned integer.
    Uint16,
    /// 32-bit signed integer.
    Int32,
    /// 32-bit unsigned integer.
    Uint32,
    /// 64-bit signed integer.
    Int64,
    /// 64-bit unsigned integer.
    Uint64,
    /// Function handle.
    Function,
    /// Opaque (MATLAB's class objects, stored with subsystem data).
    Opaque,
}

impl MatClass {
    /// The class for an `mxCLASS` code, if it is one.
    pub fn from_code(code: u8) -> Option<Self> {
        use MatClass::*;
        Some(match code {
            1 => Cell,
            2 => Struct,
            3 => Object,
            4 => Char,
            5 => Sparse,
            6 => Double,
            7 => Single,
            8 => Int8,
            9 => Uint8,
            10 => Int16,
            11 => Uint16,
            12 => Int32,
            13 => Uint32,
            14 => Int64,
            15 => Uint64,
            16 => Function,
            17 => Opaque,
            _ => return None,
        })
    }

    /// The class name as MATLAB's `class()` prints it (`double`, `int64`, `cell`, …).
    pub fn matlab_name(self) -> &'static str {
        use MatClass::*;
        match self {
            Cell => "cell",
            Struct => "struct",
            Object => "object",
            Char => "char",
            Sparse => "sparse",
            Double => "double",
            Single => "single",
            Int8 => "int8",
            Uint8 => "uint8",
            Int16 => "int16",
            Uint16 => "uint16",
            Int32 => "int32",
            Uint32 => "uint32",
            Int64 => "int64",
            Uint64 => "uint64",
            Function => "function_handle",
            Opaque => "opaque",
        }
    }

    /// Whether the class holds a full numeric array (double, single or an integer class).
    pub fn is_numeric(self) -> bool {
        !matches!(
            self,
            MatClass::Cell
                | MatClass::Struct
                | MatClass::Object
                | MatClass::Char
                | MatClass::Sparse
                | MatClass::Function
                | MatClass::Opaque
        )
    }
}

/// Data type of a data element (`miTYPE` in the format's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum MatDataType {
    /// miINT8.
    Int8,
    /// miUINT8.
    Uint8,
    /// miINT16.
    Int16,
    /// miUINT16.
    Uint16,
    /// miINT32.
    Int32,
    /// miUINT32.
    Uint32,
    /// miSINGLE.
    Single,
    /// miDOUBLE.
    Double,
    /// miINT64.
    Int64,
    /// miUINT64.
    Uint64,
    /// miMATRIX.
    Matrix,
    /// miCOMPRESSED.
    Compressed,
    /// miUTF8.
    Utf8,
    /// miUTF16.
    Utf16,
    /// miUTF32.
    Utf32,
}

impl MatDataType {
    /// The data type for an `miTYPE` code, if it is one.
    pub fn from_code(code: u32) -> Option<Self> {
        use MatDataType::*;
        Some(match code {
            1 => Int8,
            2 => Uint8,
            3 => Int16,
            4 => Uint16,
            5 => Int32,
            6 => Uint32,
            7 => Single,
            9 => Double,
            12 => Int64,
            13 => Uint64,
            14 => Matrix,
            15 => Compressed,
            16 => Utf8,
            17 => Utf16,
            18 => Utf32,
            _ => return None,
        })
    }

    /// The `miTYPE` code.
    pub fn code(self) -> u32 {
        use MatDataType::*;
        match self {
            Int8 => 1,
            Uint8 => 2,
            Int16 => 3,
            Uint16 => 4,
            Int32 => 5,
            Uint32 => 6,
            Single => 7,
            Double => 9,
            Int64 => 12,
            Uint64 => 13,
            Matrix => 14,
            Compressed => 15,
            Utf8 => 16,
            Utf16 => 17,
            Utf32 => 18,
        }
    }

    /// The documented name (`miDOUBLE`, `miUINT8`, …).
    pub fn mi_name(self) -> &'static str {
        use MatDataType::*;
        match self {
            Int8 => "miINT8",
            Uint8 => "miUINT8",
            Int16 => "miINT16",
            Uint16 => "miUINT16",
            Int32 => "miINT32",
            Uint32 => "miUINT32",
            Single => "miSINGLE",
            Double => "miDOUBLE",
            Int64 => "miINT64",
            Uint64 => "miUINT64",
            Matrix => "miMATRIX",
            Compressed => "miCOMPRESSED",
            Utf8 => "miUTF8",
            Utf16 => "miUTF16",
            Utf32 => "miUTF32",
        }
    }

    /// Bytes per value of a numeric data type; `None` for the others.
    pub fn numeric_size(self) -> Option<usize> {
        use MatDataType::*;
        match self {
            Int8 | Uint8 => Some(1),
            Int16 | Uint16 => Some(2),
            Int32 | Uint32 | Single => Some(4),
            Double | Int64 | Uint64 => Some(8),
            _ => None,
        }
    }
}

/// A numeric variable read from a MAT-file, converted to f64.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatVariable {
    /// The variable's name.
    pub name: String,
    /// Its array class (always numeric here).
    pub class: MatClass,
    /// Its dimensions (at least two; `[501, 1]` for a column vector).
    pub shape: Vec<usize>,
    /// The values in column-major order, `shape` multiplied out of them.
    pub values: Vec<f64>,
    /// The data type the values were stored in (MATLAB stores whole-number doubles in smaller
    /// integer types).
    pub storage: MatDataType,
    /// Whether the variable was in an `miCOMPRESSED` element.
    pub compressed: bool,
    /// How many 64-bit integer values exceeded 2^53 and were rounded to the nearest double.
    pub rounded_values: usize,
}

impl MatVariable {
    /// A real double array (what [`write_mat`] writes), checked for shape and name on writing.
    ///
    /// ```
    /// let x = servolab::data::mat::MatVariable::double("x", vec![2, 1], vec![1.0, 2.0]);
    /// assert!(x.is_vector());
    /// ```
    pub fn double(name: impl Into<String>, shape: Vec<usize>, values: Vec<f64>) -> Self {
        MatVariable {
            name: name.into(),
            class: MatClass::Double,
            shape,
            values,
            storage: MatDataType::Double,
            compressed: false,
            rounded_values: 0,
        }
    }

    /// True for a 1×1 array.
    pub fn is_scalar(&self) -> bool {
        self.shape.iter().all(|&d| d == 1)
    }

    /// True when at most one dimension differs from 1 (row, column, scalar, or N-d equivalent).
    pub fn is_vector(&self) -> bool {
        self.shape.iter().filter(|&&d| d != 1).count() <= 1
    }

    /// The shape as MATLAB's `size` shows it, `501×1`.
    pub fn shape_text(&self) -> String {
        shape_text(&self.shape)
    }
}

/// Formats dimensions as `501×1`.
pub fn shape_text(shape: &[usize]) -> String {
    shape
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("×")
}

/// Why a variable was not converted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SkipReason {
    /// Its class holds no numeric array (char, cell, struct, object, function handle, opaque).
    NotNumeric,
    /// A sparse matrix.
    Sparse,
    /// A complex array.
    Complex,
    /// A logical array.
    Logical,
    /// A variable with no name: MATLAB's subsystem data (objects, function handles).
    Unnamed,
    /// A later variable of the same name replaces it (as scipy does, which warns).
    Superseded,
}

impl std::fmt::Display for SkipReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SkipReason::NotNumeric => "not a numeric array",
            SkipReason::Sparse => "sparse matrices are not read",
            SkipReason::Complex => "complex arrays are not read",
            SkipReason::Logical => "logical arrays are not read",
            SkipReason::Unnamed => "no name (MATLAB's subsystem data)",
            SkipReason::Superseded => {
                "appears again later in the file; the last one is used (as scipy does)"
            }
        })
    }
}

/// A variable the reader did not convert, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedVariable {
    /// The variable's name (empty for subsystem data).
    pub name: String,
    /// Its array class.
    pub class: MatClass,
    /// Its dimensions.
    pub shape: Vec<usize>,
    /// Why it was skipped.
    pub reason: SkipReason,
}

/// The contents of a MAT Level-5 file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatFile {
    /// The header.
    pub header: MatHeader,
    /// The numeric variables, in file order.
    pub variables: Vec<MatVariable>,
    /// The variables that were skipped, in file order.
    pub skipped: Vec<SkippedVariable>,
}

impl MatFile {
    /// The numeric variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&MatVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Whether the file has a variable `name`, usable or skipped.
    fn has(&self, name: &str) -> bool {
        self.variable(name).is_some() || self.skipped.iter().any(|s| s.name == name)
    }

    /// Maps the seed's variables (`T` and, per [`SEED_SETS`], `kb tb ub yb`, `kn tn un yn`,
    /// `ks ts us ys`) into experiments named `binary`, `normal` and `step`
    /// ([`MatFile::to_experiment_set_with`] with no renaming).
    pub fn to_experiment_set(&self) -> Result<ExperimentSet> {
        self.to_experiment_set_with(&VariableMap::default())
    }

    /// Maps the file's variables, named by `map` ([`crate::data::variables`]), into the
    /// experiments `binary`, `normal` and `step`: each one whose input and output are both in
    /// the file (one to three), with k = 0, 1, … when its index is absent, t = k·T when its time
    /// is absent, and T = t(1) − t(0) of the first time vector when `T` is absent.
    ///
    /// No experiment, an input without its output (or the reverse), or no way to know T is
    /// [`Error::MissingVariable`]; a variable that is skipped (a char array, say) or is not a
    /// vector (T not a scalar) is [`Error::UnusableVariable`]; the values are then validated by
    /// [`Experiment::new`]. Other variables are ignored.
    pub fn to_experiment_set_with(&self, map: &VariableMap) -> Result<ExperimentSet> {
        let mut chosen = Vec::new();
        let mut missing = Vec::new();
        for (set, (input, output)) in SEED_SETS.iter().zip(map.experiment_names()) {
            match (self.has(input), self.has(output)) {
                (true, true) => chosen.push(set),
                (true, false) => missing.push(output.to_string()),
                (false, true) => missing.push(input.to_string()),
                (false, false) => {}
            }
        }
        if chosen.is_empty() {
            missing.extend(
                map.experiment_names()
                    .flat_map(|(u, y)| [u.to_string(), y.to_string()]),
            );
        }
        if !missing.is_empty() {
            return Err(self.missing(missing, map));
        }
        let sample_time_s = self.sample_time(map, &chosen)?;
        let experiments = chosen
            .iter()
            .map(|s| self.experiment(s, map, sample_time_s))
            .collect::<Result<Vec<_>>>()?;
        ExperimentSet::new(sample_time_s, experiments)
    }

    fn missing(&self, names: Vec<String>, map: &VariableMap) -> Error {
        Error::MissingVariable {
            names,
            available: self.available_names(),
            mapped: (!map.is_empty()).then(|| map.describe()),
        }
    }

    /// `T` as a 1×1 scalar, or the step of the first chosen experiment's time vector.
    fn sample_time(&self, map: &VariableMap, chosen: &[&SeedSet]) -> Result<f64> {
        let name = map.file_name("T");
        if self.has(name) {
            let t = self.usable(name)?;
            if !t.is_scalar() {
                return Err(Error::UnusableVariable {
                    name: name.into(),
                    reason: format!(
                        "has shape {}; the sample period must be a 1×1 scalar",
                        t.shape_text()
                    ),
                });
            }
            return Ok(t.values[0]);
        }
        let time = chosen
            .iter()
            .map(|s| map.file_name(s.time))
            .find(|n| self.variable(n).is_some());
        match time.map(|n| self.vector(n)).transpose()? {
            Some(t) if t.len() >= 2 => Ok(t[1] - t[0]),
            _ => Err(self.missing(vec![name.to_string()], map)),
        }
    }

    /// One experiment: its input and output, and its index and time or their defaults.
    fn experiment(&self, s: &SeedSet, map: &VariableMap, sample_time_s: f64) -> Result<Experiment> {
        let input = self.vector(map.file_name(s.input))?;
        let output = self.vector(map.file_name(s.output))?;
        let optional = |seed: &str| {
            let name = map.file_name(seed);
            self.has(name).then(|| self.vector(name)).transpose()
        };
        let index = match optional(s.index)? {
            Some(k) => k,
            None => (0..input.len()).map(|k| k as f64).collect(),
        };
        let time = match optional(s.time)? {
            Some(t) => t,
            None => index.iter().map(|k| k * sample_time_s).collect(),
        };
        Experiment::new(s.name, index, time, input, output, sample_time_s)
    }

    fn available_names(&self) -> String {
        if self.variables.is_empty() {
            return "no numeric variables".into();
        }
        self.variables
            .iter()
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn usable(&self, name: &str) -> Result<&MatVariable> {
        if let Some(v) = self.variable(name) {
            return Ok(v);
        }
        let reason = match self.skipped.iter().rev().find(|s| s.name == name) {
            Some(s) => format!(
                "is a {} {} array ({}); servolab needs it as a real numeric array",
                s.shape_text(),
                s.class.matlab_name(),
                s.reason
            ),
            None => "is not in the file".into(),
        };
        Err(Error::UnusableVariable {
            name: name.into(),
            reason,
        })
    }

    fn vector(&self, name: &str) -> Result<Vec<f64>> {
        let v = self.usable(name)?;
        if !v.is_vector() {
            return Err(Error::UnusableVariable {
                name: name.into(),
                reason: format!(
                    "has shape {}; it must be a row or column vector",
                    v.shape_text()
                ),
            });
        }
        Ok(v.values.clone())
    }
}

impl SkippedVariable {
    /// The shape as `2×3`.
    pub fn shape_text(&self) -> String {
        shape_text(&self.shape)
    }
}

/// How [`write_mat`] and [`write_seed_mat`] store variables.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub enum MatCompression {
    /// Plain `miMATRIX` elements, readable back to MATLAB v6 (MATLAB's `save -v6`).
    #[default]
    None,
    /// Each variable zlib-compressed in an `miCOMPRESSED` element (MATLAB's `save -v7`).
    Zlib,
}

/// Caps the reader enforces so that a corrupt or hostile file cannot make it allocate without
/// bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Bytes all `miCOMPRESSED` elements of one file may decompress to, together.
    pub max_decompressed_bytes: usize,
    /// Values all numeric variables of one file may hold, together (8 bytes each as f64).
    pub max_values: usize,
}

/// Default [`ReadLimits::max_decompressed_bytes`]: 256 MiB.
pub const DEFAULT_MAX_DECOMPRESSED_BYTES: usize = 256 << 20;
/// Default [`ReadLimits::max_values`]: 32 Mi values (256 MiB of f64).
pub const DEFAULT_MAX_VALUES: usize = 32 << 20;

impl Default for ReadLimits {
    fn default() -> Self {
        ReadLimits {
            max_decompressed_bytes: DEFAULT_MAX_DECOMPRESSED_BYTES,
            max_values: DEFAULT_MAX_VALUES,
        }
    }
}
