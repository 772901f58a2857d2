//! Controller files: the brief's MATLAB script (`<initials><type>.m`) and a JSON design file.
//!
//! **The `.m` file** (`docs/domain.md`, "Evaluation and the controller file") is what a student submits
//! and the instructor evaluates. [`MFile::to_text`] writes
//!
//! ```text
//! % lead compensator rms error
//! disp('rms error = 16.93 counts');
//! % lead compensator coefficients: D(z) = K (z + b)/(z + a), T = 0.04 s
//! a = -0.5;
//! b = -0.984;
//! K = 0.02;
//! ```
//!
//! with every number in Rust's shortest round-trip form, which MATLAB and Octave read back to the
//! same double, so re-simulating from the file reproduces the RMS exactly (a test re-runs it).
//! The reader [`MFile::parse`] is tolerant of layout and strict about content, and never executes
//! anything: MATLAB's layouts (`%` comments, `%{ … %}` block comments, `...` continuations,
//! single- or double-quoted `disp` strings, blank lines, spaces, several assignments on one line,
//! a missing final `;`) are fine; a `#` comment is refused (Octave only: MATLAB rejects it); an unknown or missing parameter, a repeated one, a value that is not a
//! plain number, or an unreadable `disp` line is an error naming the line. The form comes from
//! the first comment's first word (`% lead compensator …`) or, failing that, from the file name's
//! ending (`gpslead.m`, the longest matching form name); if both are present they must agree.
//!
//! **The JSON design file** ([`DesignFile`], format `servolab-design`) keeps what the `.m` file
//! cannot: the plant it was designed on, how it was designed and the predicted figures.
//!
//! ```
//! use servolab::export::controller_files::MFile;
//! let c = servolab::brief::default_lead();
//! let text = MFile::new(c, Some(16.5)).to_text(0.04);
//! let back = MFile::parse(&text, None).unwrap();
//! assert_eq!(back.controller, c);
//! assert_eq!(back.predicted_rms_error_counts, Some(16.5));
//! assert_eq!(MFile::file_name("gps", c.kind()).unwrap(), "gpslead.m");
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::m_script::{Piece, split_script};
use super::{Overwrite, write_atomic};
use crate::controller::{Controller, ControllerKind};
use crate::error::{Error, Result};
use crate::lti::{Discrete, TransferFunction};

/// A controller file's contents: the controller and the predicted RMS it states.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MFile {
    /// The controller.
    pub controller: Controller,
    /// The predicted RMS error from the `disp` line, counts (`None` if the file has none).
    pub predicted_rms_error_counts: Option<f64>,
}

impl MFile {
    /// A file for `controller` stating `predicted_rms_error_counts`.
    pub fn new(controller: Controller, predicted_rms_error_counts: Option<f64>) -> Self {
        MFile {
            controller,
            predicted_rms_error_counts,
        }
    }

    /// `<initials><type>.m`; initials are one or more lower-case ASCII letters (the brief asks
    /// for lower case, and MATLAB script names must start with a letter).
    pub fn file_name(initials: &str, kind: ControllerKind) -> Result<String> {
        if initials.is_empty() || !initials.chars().all(|c| c.is_ascii_lowercase()) {
            return Err(Error::InvalidText {
                name: "initials".into(),
                value: initials.into(),
                expected: "one or more lower-case letters a-z, e.g. gps".into(),
            });
        }
        Ok(format!("{initials}{}.m", kind.name()))
    }

    /// The script text (module doc); `sample_time_s` is only quoted in a comment.
    pub fn to_text(&self, sample_time_s: f64) -> String {
        let kind = self.controller.kind();
        let mut out = format!("% {kind} compensator rms error\n");
        match self.predicted_rms_error_counts {
            Some(rms) => out.push_str(&format!("disp('rms error = {rms} counts');\n")),
            None => out.push_str("% (no predicted rms error)\n"),
        }
        out.push_str(&format!(
            "% {kind} compensator coefficients: D(z) = {}, T = {sample_time_s} s\n",
            kind.formula()
        ));
        for (name, value) in self.controller.parameters() {
            out.push_str(&format!("{name} = {value};\n"));
        }
        out
    }

    /// Reads a controller file's text; `file_name` (e.g. `gpslead.m`) helps find the form.
    pub fn parse(text: &str, file_name: Option<&str>) -> Result<Self> {
        let mut header_kind = None;
        let mut rms = None;
        let mut params: Vec<(String, f64)> = Vec::new();
        let pieces =
            split_script(text).map_err(|e| malformed(format!("line {}: {}", e.line, e.reason)))?;
        for piece in pieces {
            match piece {
                Piece::Comment { text, .. } => {
                    if header_kind.is_none()
                        && params.is_empty()
                        && let Some(word) = text.split_whitespace().next()
                        && let Ok(kind) = word.parse::<ControllerKind>()
                    {
                        header_kind = Some(kind);
                    }
                }
                Piece::Statement { line, text } if text.starts_with("disp") => {
                    rms = Some(parse_disp(&text, line)?);
                }
                Piece::Statement { line, text } => params.push(parse_assignment(&text, line)?),
            }
        }
        let name_kind = file_name.and_then(kind_from_file_name);
        let kind = match (header_kind, name_kind) {
            (Some(h), Some(n)) if h != n => {
                return Err(malformed(format!(
                    "the first comment says {h} but the file name says {n}; make them agree"
                )));
            }
            (Some(k), _) | (None, Some(k)) => k,
            (None, None) => {
                return Err(malformed(
                    "cannot tell the controller form: start the file with a comment such as \
                     '% lead compensator' or name it <initials><type>.m"
                        .into(),
                ));
            }
        };
        let controller = Controller::from_parameters(kind, &params)?;
        Ok(MFile {
            controller,
            predicted_rms_error_counts: rms,
        })
    }

    /// Reads a `.m` file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = read_text(path)?;
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
        Self::parse(&text, name.as_deref()).map_err(|e| match e {
            Error::MalformedFile { kind, reason } => Error::MalformedFile {
                kind: format!("{kind} {}", path.display()),
                reason,
            },
            other => other,
        })
    }

    /// Writes the file atomically.
    pub fn write(&self, path: &Path, sample_time_s: f64, overwrite: Overwrite) -> Result<()> {
        write_atomic(path, self.to_text(sample_time_s).as_bytes(), overwrite)
    }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

fn malformed(reason: String) -> Error {
    Error::MalformedFile {
        kind: "controller file".into(),
        reason,
    }
}

/// `disp('rms error = 12.3 counts')` → 12.3.
fn parse_disp(statement: &str, line: usize) -> Result<f64> {
    let bad = || {
        malformed(format!(
            "line {line}: expected disp('rms error = <number> counts'), found {statement}"
        ))
    };
    let inner = statement
        .strip_prefix("disp")
        .map(str::trim)
        .and_then(|s| s.strip_prefix('('))
        .and_then(|s| s.strip_suffix(')'))
        .map(str::trim)
        .and_then(|s| {
            ['\'', '"']
                .into_iter()
                .find_map(|q| s.strip_prefix(q).and_then(|s| s.strip_suffix(q)))
        })
        .ok_or_else(bad)?;
    let words: Vec<&str> = inner.split_whitespace().collect();
    match words.as_slice() {
        ["rms", "error", "=", value, "counts"] => {
            let v: f64 = value.parse().map_err(|_| bad())?;
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(bad())
            }
        }
        _ => Err(bad()),
    }
}

/// `name = value` with a plain number.
fn parse_assignment(statement: &str, line: usize) -> Result<(String, f64)> {
    let Some((name, value)) = statement.split_once('=') else {
        return Err(malformed(format!(
            "line {line}: expected an assignment such as 'K = 0.02', found '{statement}'"
        )));
    };
    let name = name.trim();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(malformed(format!(
            "line {line}: '{name}' is not a parameter name"
        )));
    }
    let value = value.trim();
    let v: f64 = value.parse().map_err(|_| {
        malformed(format!(
            "line {line}: {name} = '{value}' is not a plain number; write the value out, e.g. {name} = 0.02"
        ))
    })?;
    Ok((name.to_string(), v))
}

/// The form named by the end of `<initials><type>.m` (longest form name first).
fn kind_from_file_name(name: &str) -> Option<ControllerKind> {
    let stem = name.strip_suffix(".m")?.to_ascii_lowercase();
    let mut kinds = ControllerKind::ALL;
    kinds.sort_by_key(|k| std::cmp::Reverse(k.name().len()));
    kinds
        .into_iter()
        .find(|k| stem.len() > k.name().len() && stem.ends_with(k.name()))
}

/// The `format` value of a design file.
pub const DESIGN_FORMAT: &str = "servolab-design";
/// The version this build writes and reads.
pub const DESIGN_VERSION: u32 = 1;

/// How a design was obtained. One name for each in tables, file names and JSON:
/// [`DesignMethod::name`], [`DesignMethod::file_name_part`], and `"pole_placement"` /
/// `"tuned"` / `"lqr"` / `"by_hand"` in JSON (`"analytic"`, the name before, still reads as pole
/// placement).
///
/// ```
/// use servolab::export::controller_files::DesignMethod;
/// let m = DesignMethod::PolePlacement;
/// assert_eq!((m.name(), m.file_name_part()), ("pole placement", "pole-placement"));
/// assert_eq!(serde_json::to_string(&m).unwrap(), "\"pole_placement\"");
/// assert_eq!(serde_json::from_str::<DesignMethod>("\"analytic\"").unwrap(), m);
/// let lqr = DesignMethod::Lqr;
/// assert_eq!((lqr.name(), lqr.file_name_part()), ("LQR", "lqr"));
/// assert_eq!(serde_json::to_string(&lqr).unwrap(), "\"lqr\"");
/// let hand = DesignMethod::ByHand;
/// assert_eq!((hand.name(), hand.file_name_part()), ("by hand", "by-hand"));
/// assert_eq!(serde_json::to_string(&hand).unwrap(), "\"by_hand\"");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignMethod {
    /// Pole placement by the angle and magnitude conditions ([`crate::design::analytic`]).
    #[serde(alias = "analytic")]
    PolePlacement,
    /// Automatic tuning ([`crate::design::tune`]).
    Tuned,
    /// The linear-quadratic regulator (`dlqr`, a Part II state-space design:
    /// [`crate::statespace::riccati`]).
    Lqr,
    /// Zeros, poles and gain set by hand (dragged on the root locus or typed, in
    /// `servolab studio`).
    ByHand,
}

impl DesignMethod {
    /// The name in tables and captions: "pole placement", "tuned", "LQR", "by hand".
    pub fn name(self) -> &'static str {
        match self {
            DesignMethod::PolePlacement => "pole placement",
            DesignMethod::Tuned => "tuned",
            DesignMethod::Lqr => "LQR",
            DesignMethod::ByHand => "by hand",
        }
    }

    /// The name in file names (`designs/lead-pole-placement.json`): "pole-placement", "tuned",
    /// "lqr", "by-hand".
    pub fn file_name_part(self) -> &'static str {
        match self {
            DesignMethod::PolePlacement => "pole-placement",
            DesignMethod::Tuned => "tuned",
            DesignMethod::Lqr => "lqr",
            DesignMethod::ByHand => "by-hand",
        }
    }
}

/// A JSON design file: the controller, the plant it was designed on and its predicted figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// Always [`DESIGN_FORMAT`].
    pub format: String,
    /// Always [`DESIGN_VERSION`].
    pub version: u32,
    /// The controller.
    pub controller: Controller,
    /// How it was designed.
    pub method: DesignMethod,
    /// The plant model used.
    pub plant: TransferFunction<Discrete>,
    /// Predicted RMS error on the reference, counts.
    pub predicted_rms_error_counts: f64,
    /// Predicted peak unclipped command, volts.
    pub predicted_peak_command_v: f64,
    /// Predicted chatter, volts.
    pub predicted_chatter_v: f64,
    /// What the design aimed at, in words.
    pub note: String,
}

impl DesignFile {
    /// A design file.
    pub fn new(
        controller: Controller,
        method: DesignMethod,
        plant: TransferFunction<Discrete>,
        (rms, peak, chatter): (f64, f64, f64),
        note: impl Into<String>,
    ) -> Self {
        DesignFile {
            format: DESIGN_FORMAT.into(),
            version: DESIGN_VERSION,
            controller,
            method,
            plant,
            predicted_rms_error_counts: rms,
            predicted_peak_command_v: peak,
            predicted_chatter_v: chatter,
            note: note.into(),
        }
    }

    /// Pretty JSON, ending with a newline.
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).expect("a design file always serializes");
        text.push('\n');
        text
    }

    /// Parses a design file; a file of another kind (e.g. a model file) is [`Error::WrongFileKind`].
    pub fn from_json(text: &str) -> Result<Self> {
        let bad = |e: serde_json::Error| Error::MalformedFile {
            kind: "design file".into(),
            reason: e.to_string(),
        };
        let value: serde_json::Value = serde_json::from_str(text).map_err(bad)?;
        let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
        if format != DESIGN_FORMAT {
            return Err(Error::WrongFileKind {
                expected: DESIGN_FORMAT.into(),
                found: if format.is_empty() {
                    "no \"format\" field".into()
                } else {
                    format.into()
                },
            });
        }
        if value.get("version").and_then(|v| v.as_u64()) != Some(u64::from(DESIGN_VERSION)) {
            return Err(Error::MalformedFile {
                kind: "design file".into(),
                reason: format!("only version {DESIGN_VERSION} is supported"),
            });
        }
        serde_json::from_value(value).map_err(bad)
    }

    /// Reads a design file.
    pub fn read(path: &Path) -> Result<Self> {
        Self::from_json(&read_text(path)?)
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
    fn reader_is_tolerant_of_layout() {
        let text = "  %   PIDlead compensator, tuned\n\n disp( 'rms error = 3.25 counts' ) \n\
                    a=-0.3 ; b1 = -1.8;b2=0.81 % trailing comment\nK = ...\n 2e-2\n";
        let f = MFile::parse(text, None).unwrap();
        assert_eq!(
            f.controller,
            Controller::PidLead {
                a: -0.3,
                b1: -1.8,
                b2: 0.81,
                k: 0.02
            }
        );
        assert_eq!(f.predicted_rms_error_counts, Some(3.25));
        // MATLAB's block comments and double-quoted strings.
        let text = "% lead compensator\n%{\nK = 99; designed by hand\n%}\n\
                    disp(\"rms error = 7 counts\");\na = -0.6; b = -0.92; K = 0.004;\n";
        let f = MFile::parse(text, None).unwrap();
        assert_eq!(
            f.controller,
            Controller::Lead {
                a: -0.6,
                b: -0.92,
                k: 0.004
            }
        );
        assert_eq!(f.predicted_rms_error_counts, Some(7.0));
        // The file name alone names the form.
        let f = MFile::parse("a = -0.6; b = -0.92; K = 0.004;", Some("gpslead.m")).unwrap();
        assert_eq!(f.controller.kind(), ControllerKind::Lead);
        assert_eq!(
            kind_from_file_name("abpidlead.m"),
            Some(ControllerKind::PidLead)
        );
        assert_eq!(kind_from_file_name("abpi.m"), Some(ControllerKind::Pi));
    }

    #[test]
    fn reader_is_strict_about_content() {
        let lead = "% lead compensator\n";
        for (body, needle) in [
            ("a = -0.6; b = -0.92;", "needs parameter 'K'"),
            ("a = -0.6; b = -0.92; K = 0.004; c = 1;", "no parameter 'c'"),
            ("a = -0.6; b = -0.92; K = 2*0.002;", "not a plain number"),
            ("a = -0.6; a = -0.5; b = -0.92; K = 0.004;", "given twice"),
            (
                "disp('rms = 3'); a = -0.6; b = -0.92; K = 0.004;",
                "expected disp",
            ),
            ("a -0.6; b = -0.92; K = 0.004;", "expected an assignment"),
            ("a = -0.6; b = -0.92; K = 0.004; # Octave", "only in Octave"),
            (
                "a = -0.6; b = -0.92; K = 0.004; system('ls')",
                "expected an assignment",
            ),
            ("a = -0.6; b = -0.92; K = eval('1')", "not a plain number"),
        ] {
            let err = MFile::parse(&format!("{lead}{body}"), None)
                .unwrap_err()
                .to_string();
            assert!(err.contains(needle), "{body}: {err}");
        }
        assert!(MFile::parse("a = 1;", None).is_err());
        assert!(MFile::parse("% pd compensator\nb = 1; K = 1;", Some("gpslead.m")).is_err());
        assert!(MFile::file_name("GPS", ControllerKind::Lead).is_err());
    }

    #[test]
    fn design_file_round_trip_and_kind_check() {
        let plant = crate::brief::g1_zoh(0.04).unwrap();
        let file = DesignFile::new(
            crate::brief::default_lead(),
            DesignMethod::PolePlacement,
            plant.clone(),
            (16.0, 3.0, 0.01),
            "test",
        );
        assert_eq!(DesignFile::from_json(&file.to_json()).unwrap(), file);
        let model = crate::export::model_file::ModelFile::new("m", plant, None)
            .unwrap()
            .to_json();
        assert!(matches!(
            DesignFile::from_json(&model),
            Err(Error::WrongFileKind { .. })
        ));
        assert!(matches!(
            crate::export::model_file::ModelFile::from_json(&file.to_json()),
            Err(Error::WrongFileKind { .. })
        ));
    }
}
