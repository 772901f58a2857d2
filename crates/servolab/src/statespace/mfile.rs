//! The lab file of a state-space design, `<initials>ss.m`, and reading it back.
//!
//! Names: `<initials>ss.m` for a placed design without integral action, `<initials>ssi.m` with
//! it; a `q` after `ss` marks a gain from `dlqr` (`<initials>ssq.m`), a trailing `t` the
//! trajectory feed-forward (`<initials>sst.m`, `<initials>ssit.m`, `<initials>ssqt.m`).
//! The file is a MATLAB/Octave script: comment lines naming the structure (estimator kind, which
//! gain form `L` holds, integral action and its anti-windup, the reference input), the
//! `disp('rms error = … counts');` line, then one assignment per quantity: `T`, `Phi`, `Gam`,
//! `H`, `K`, `Nbar`, `Nx`, `Nu`, `Nv`, and when used `L` (with `Tr`, the reduced-order
//! estimator's coordinates x' = Tr·x), `Ki`, `friction`, and the strings `estimator`
//! (`'none'`, `'prediction'`, `'current'`, `'reduced'`), `feedforward` (`'nbar'`,
//! `'trajectory'`) and `antiwindup` (`'conditional'`, `'none'`). Every number is written with
//! the shortest digits that read back as the same double, so the file reproduces the design.
//! `tools/oracles/ss_simulate.m` simulates such a file in Octave.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::export::{Overwrite, write_atomic};
use crate::statespace::design::{AntiWindup, Design, Feedforward};
use crate::statespace::estimator::{EstimatorDesign, EstimatorKind, GainForm, ReducedPartition};
use crate::statespace::reference::{nbar, ramp_states};
use crate::statespace::{StateSpace, eigenvalues};

/// The file name for a design: `<initials>ss[q][i][t].m` (module doc).
pub fn file_name(initials: &str, design: &Design) -> Result<String> {
    if initials.is_empty() || !initials.chars().all(|c| c.is_ascii_lowercase()) {
        return Err(Error::OutOfRange {
            name: format!("initials '{initials}'"),
            value: f64::NAN,
            expected: "one or more lower-case letters a-z, e.g. gps".into(),
        });
    }
    let lqr = if design.riccati_relative_residual.is_some() {
        "q"
    } else {
        ""
    };
    let integral = if design.integral.is_some() { "i" } else { "" };
    let trajectory = if design.feedforward == Feedforward::Trajectory {
        "t"
    } else {
        ""
    };
    Ok(format!("{initials}ss{lqr}{integral}{trajectory}.m"))
}

fn number(x: f64) -> String {
    format!("{x:?}")
}

fn row(v: &DVector<f64>) -> String {
    let items: Vec<String> = v.iter().map(|&x| number(x)).collect();
    format!("[{}]", items.join(" "))
}

fn column(v: &DVector<f64>) -> String {
    let items: Vec<String> = v.iter().map(|&x| number(x)).collect();
    format!("[{}]", items.join("; "))
}

fn matrix(m: &DMatrix<f64>) -> String {
    let rows: Vec<String> = m
        .row_iter()
        .map(|r| r.iter().map(|&x| number(x)).collect::<Vec<_>>().join(" "))
        .collect();
    format!("[{}]", rows.join("; "))
}

fn kind_name(kind: EstimatorKind) -> &'static str {
    match kind {
        EstimatorKind::None => "none",
        EstimatorKind::Prediction => "prediction",
        EstimatorKind::Current => "current",
        EstimatorKind::Reduced => "reduced",
    }
}

/// One line describing the structure, for the file's comment and for text output.
pub fn structure_text(design: &Design) -> String {
    let estimator = match &design.estimator {
        None => "full-state feedback (no estimator)".to_string(),
        Some(e) => {
            let form = match e.form {
                GainForm::Prediction => {
                    "L is the prediction-form gain Lp (python-control dlqe's L)"
                }
                GainForm::Current => "L is the current-form gain Lc (MATLAB dlqe's M)",
                GainForm::Reduced => "L is the reduced-order gain Lr in coordinates Tr*x",
            };
            format!("{} estimator; {form}", kind_name(e.kind))
        }
    };
    let integral = match design.integral {
        None => "no integral action".to_string(),
        Some((_, AntiWindup::ConditionalIntegration)) => {
            "integral action with anti-windup by conditional integration".to_string()
        }
        Some((_, AntiWindup::None)) => "integral action without anti-windup".to_string(),
    };
    let reference = match design.feedforward {
        Feedforward::Nbar if design.integral.is_some() => {
            "u = -K*xhat - Ki*xI (the reference enters through the integrator)"
        }
        Feedforward::Nbar => "u = Nbar*r - K*xhat",
        Feedforward::Trajectory => {
            "u = uff - K*(xhat - xr), xr = Nx*r + Nv*rdot, uff = Gam\\(xr(k+1) - Phi*xr(k))"
        }
    };
    format!("{estimator}; {integral}; {reference}")
}

/// The script text of `design` stating `predicted_rms_error_counts`.
pub fn to_text(design: &Design, predicted_rms_error_counts: f64) -> String {
    let p = &design.plant;
    let mut out = format!("% state-space controller: {}\n", structure_text(design));
    out.push_str(&format!(
        "disp('rms error = {predicted_rms_error_counts} counts');\n"
    ));
    out.push_str(&format!("% states: {}\n", p.state_names.join(", ")));
    let mut assign = |name: &str, value: String| out.push_str(&format!("{name} = {value};\n"));
    assign("T", number(p.sample_time_s));
    assign("Phi", matrix(&p.phi));
    assign("Gam", column(&p.gamma));
    assign("H", row(&p.h));
    assign("K", row(&design.gain));
    assign("Nbar", number(design.nbar));
    assign("Nx", column(&design.ramp.nx));
    assign("Nu", number(design.ramp.nu));
    assign("Nv", column(&design.ramp.nv));
    let estimator_kind = design
        .estimator
        .as_ref()
        .map_or(EstimatorKind::None, |e| e.kind);
    assign("estimator", format!("'{}'", kind_name(estimator_kind)));
    if let Some(e) = &design.estimator {
        assign("L", column(&e.gain));
        if let Some(r) = &e.reduced {
            assign("Tr", matrix(&r.t));
        }
    }
    let ff = match design.feedforward {
        Feedforward::Nbar => "nbar",
        Feedforward::Trajectory => "trajectory",
    };
    assign("feedforward", format!("'{ff}'"));
    if let Some((ki, aw)) = design.integral {
        assign("Ki", number(ki));
        let aw = match aw {
            AntiWindup::ConditionalIntegration => "conditional",
            AntiWindup::None => "none",
        };
        assign("antiwindup", format!("'{aw}'"));
    }
    if let Some(f) = design.friction_feedforward_v {
        assign("friction", number(f));
    }
    out
}

/// Writes the file atomically.
pub fn write(
    path: &Path,
    design: &Design,
    predicted_rms_error_counts: f64,
    overwrite: Overwrite,
) -> Result<()> {
    write_atomic(
        path,
        to_text(design, predicted_rms_error_counts).as_bytes(),
        overwrite,
    )
}

/// A value in the file.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Matrix(DMatrix<f64>),
    Text(String),
}

fn malformed(reason: String) -> Error {
    Error::MalformedFile {
        kind: "state-space controller file".into(),
        reason,
    }
}

fn parse_value(text: &str, line: usize) -> Result<Value> {
    let text = text.trim();
    if let Some(s) = text.strip_prefix('\'').and_then(|t| t.strip_suffix('\'')) {
        return Ok(Value::Text(s.to_string()));
    }
    let inner = text
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .unwrap_or(text);
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for r in inner.split(';') {
        let values: std::result::Result<Vec<f64>, _> = r
            .split([' ', ','])
            .filter(|s| !s.is_empty())
            .map(str::parse::<f64>)
            .collect();
        let values = values
            .map_err(|_| malformed(format!("line {line}: '{text}' is not a number or matrix")))?;
        rows.push(values);
    }
    let ncols = rows.first().map_or(0, Vec::len);
    if ncols == 0 || rows.iter().any(|r| r.len() != ncols) {
        return Err(malformed(format!(
            "line {line}: the matrix '{text}' has rows of different lengths"
        )));
    }
    let flat: Vec<f64> = rows.concat();
    Error::check_finite("a value in the controller file", &flat)?;
    Ok(Value::Matrix(DMatrix::from_row_slice(
        rows.len(),
        ncols,
        &flat,
    )))
}

/// A state-space controller file read back: the design and the predicted RMS.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadBack {
    /// The design the file holds.
    pub design: Design,
    /// The RMS stated by the `disp` line, counts.
    pub predicted_rms_error_counts: Option<f64>,
}

/// Whether `text` is a state-space controller file (it assigns `Phi`), not a Part I file.
pub fn is_state_space_text(text: &str) -> bool {
    text.lines().any(|line| {
        let code = line.split('%').next().unwrap_or("");
        code.split_once('=')
            .is_some_and(|(name, _)| name.trim() == "Phi")
    })
}

/// Reads a file's text.
pub fn parse(text: &str) -> Result<ReadBack> {
    let mut values = BTreeMap::new();
    let mut rms = None;
    for (i, raw) in text.lines().enumerate() {
        let code = raw.split('%').next().unwrap_or("").trim();
        if code.is_empty() {
            continue;
        }
        if let Some(rest) = code.strip_prefix("disp('rms error = ") {
            let figure = rest.split_whitespace().next().unwrap_or("");
            rms = Some(figure.parse::<f64>().map_err(|_| {
                malformed(format!("line {}: unreadable rms figure '{figure}'", i + 1))
            })?);
            continue;
        }
        let statement = code.strip_suffix(';').unwrap_or(code);
        let (name, value) = statement
            .split_once('=')
            .ok_or_else(|| malformed(format!("line {}: expected 'name = value;'", i + 1)))?;
        values.insert(name.trim().to_string(), parse_value(value, i + 1)?);
    }
    Ok(ReadBack {
        design: design_from_values(&values)?,
        predicted_rms_error_counts: rms,
    })
}

/// Reads a file.
pub fn read(path: &Path) -> Result<ReadBack> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::MalformedFile {
        kind: format!("state-space controller file {}", path.display()),
        reason: format!("cannot read it: {e}"),
    })?;
    parse(&text)
}

fn get<'a>(values: &'a BTreeMap<String, Value>, name: &str) -> Result<&'a Value> {
    values.get(name).ok_or_else(|| {
        malformed(format!(
            "'{name}' is missing; the file needs T, Phi, Gam, H, K, Nbar"
        ))
    })
}

fn get_matrix(values: &BTreeMap<String, Value>, name: &str) -> Result<DMatrix<f64>> {
    match get(values, name)? {
        Value::Matrix(m) => Ok(m.clone()),
        Value::Text(_) => Err(malformed(format!("'{name}' must be a number or matrix"))),
    }
}

fn get_vector(values: &BTreeMap<String, Value>, name: &str) -> Result<DVector<f64>> {
    let m = get_matrix(values, name)?;
    Ok(DVector::from_iterator(
        m.len(),
        m.transpose().iter().copied(),
    ))
}

fn get_scalar(values: &BTreeMap<String, Value>, name: &str) -> Result<f64> {
    let m = get_matrix(values, name)?;
    if m.len() != 1 {
        return Err(malformed(format!("'{name}' must be one number")));
    }
    Ok(m[(0, 0)])
}

fn get_text<'a>(
    values: &'a BTreeMap<String, Value>,
    name: &str,
    default: &'a str,
) -> Result<&'a str> {
    match values.get(name) {
        None => Ok(default),
        Some(Value::Text(t)) => Ok(t),
        Some(Value::Matrix(_)) => Err(malformed(format!("'{name}' must be a quoted word"))),
    }
}

fn design_from_values(values: &BTreeMap<String, Value>) -> Result<Design> {
    let phi = get_matrix(values, "Phi")?;
    let n = phi.nrows();
    let names = (0..n).map(|i| format!("state {}", i + 1)).collect();
    let plant = StateSpace::new(
        phi,
        get_vector(values, "Gam")?,
        get_vector(values, "H")?,
        get_scalar(values, "T")?,
        names,
    )?;
    let gain = get_vector(values, "K")?;
    if gain.len() != n {
        return Err(malformed(format!(
            "K has {} entries for {n} states",
            gain.len()
        )));
    }
    let ramp = ramp_states(&plant)?;
    let integral = integral_from_values(values)?;
    let feedforward = match get_text(values, "feedforward", "nbar")? {
        "nbar" => Feedforward::Nbar,
        "trajectory" => Feedforward::Trajectory,
        other => {
            return Err(malformed(format!(
                "feedforward '{other}' is unknown; use 'nbar' or 'trajectory'"
            )));
        }
    };
    let estimator = estimator_from_values(values, &plant)?;
    let stated_nbar = get_scalar(values, "Nbar")?;
    let computed = nbar(&ramp, &gain);
    if (stated_nbar - computed).abs() > 1e-9 * computed.abs().max(1e-12) {
        return Err(malformed(format!(
            "Nbar = {stated_nbar} disagrees with Nu + K*Nx = {computed}; the file was edited inconsistently"
        )));
    }
    let controllability = crate::statespace::analysis::rank_report(
        &crate::statespace::analysis::controllability_matrix(&plant.phi, &plant.gamma),
    );
    let observability = crate::statespace::analysis::rank_report(
        &crate::statespace::analysis::observability_matrix(&plant.phi, &plant.h),
    );
    Ok(Design {
        closed_loop_poles: closed_loop_poles(&plant, &gain, integral.map(|(ki, _)| ki))?,
        friction_feedforward_v: values
            .get("friction")
            .map(|_| get_scalar(values, "friction"))
            .transpose()?,
        plant,
        gain,
        integral,
        ramp,
        nbar: stated_nbar,
        feedforward,
        estimator,
        riccati_relative_residual: None,
        controllability,
        observability,
    })
}

fn integral_from_values(values: &BTreeMap<String, Value>) -> Result<Option<(f64, AntiWindup)>> {
    if !values.contains_key("Ki") {
        return Ok(None);
    }
    let anti_windup = match get_text(values, "antiwindup", "conditional")? {
        "conditional" => AntiWindup::ConditionalIntegration,
        "none" => AntiWindup::None,
        other => {
            return Err(malformed(format!(
                "antiwindup '{other}' is unknown; use 'conditional' or 'none'"
            )));
        }
    };
    Ok(Some((get_scalar(values, "Ki")?, anti_windup)))
}

/// The eigenvalues of Φ − ΓK, or of the augmented system's with [K, Ki].
fn closed_loop_poles(
    plant: &StateSpace,
    gain: &DVector<f64>,
    integral_gain: Option<f64>,
) -> Result<Vec<crate::statespace::ComplexValue>> {
    let closed = match integral_gain {
        None => &plant.phi - &plant.gamma * gain.transpose(),
        Some(ki) => {
            let n = plant.order();
            let augmented = crate::statespace::design::augmented_with_integrator(plant)?;
            let mut full = DVector::zeros(n + 1);
            full.rows_mut(0, n).copy_from(gain);
            full[n] = ki;
            &augmented.phi - &augmented.gamma * full.transpose()
        }
    };
    Ok(eigenvalues(&closed)?.into_iter().map(Into::into).collect())
}

fn estimator_from_values(
    values: &BTreeMap<String, Value>,
    plant: &StateSpace,
) -> Result<Option<EstimatorDesign>> {
    let kind = match get_text(values, "estimator", "none")? {
        "none" => return Ok(None),
        "prediction" => EstimatorKind::Prediction,
        "current" => EstimatorKind::Current,
        "reduced" => EstimatorKind::Reduced,
        other => {
            return Err(malformed(format!(
                "estimator '{other}' is unknown; use none, prediction, current or reduced"
            )));
        }
    };
    let gain = get_vector(values, "L")?;
    let n = plant.order();
    let reduced = if kind == EstimatorKind::Reduced {
        let t = get_matrix(values, "Tr")?;
        if t.nrows() != n || t.ncols() != n {
            return Err(malformed(format!("Tr must be {n}×{n}")));
        }
        let t_inverse = t
            .clone()
            .try_inverse()
            .ok_or_else(|| malformed("Tr is singular".into()))?;
        Some(ReducedPartition {
            phi: &t * &plant.phi * &t_inverse,
            gamma: &t * &plant.gamma,
            t,
            t_inverse,
        })
    } else {
        None
    };
    EstimatorDesign::from_gain(plant, kind, gain, reduced, None)
        .map(Some)
        .map_err(|e| malformed(format!("L: {e}")))
}
