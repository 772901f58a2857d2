//! The MAT Level-5 writer: little-endian, real double arrays, optionally zlib-compressed.

use std::io::Write;

use flate2::Compression;
use flate2::write::ZlibEncoder;

use super::{MatClass, MatCompression, MatDataType, MatVariable};
use crate::data::{ExperimentSet, SEED_SETS};
use crate::error::{Error, Result};

/// The order in which [`write_seed_mat`] writes the seed's variables (MATLAB's `whos` order).
pub const SEED_VARIABLE_ORDER: [&str; 13] = [
    "T", "kb", "kn", "ks", "tb", "tn", "ts", "ub", "un", "us", "yb", "yn", "ys",
];

const MX_DOUBLE: u32 = 6;

/// Writes `set` as the seed's variables: `T` a 1×1 scalar, then for each of its experiments
/// `binary`, `normal` and `step` (one to three of them) the index, time, input and output as
/// N×1 column vectors (`kb tb ub yb`, `kn tn un yn`, `ks ts us ys`), in MATLAB's `whos` order:
/// what [`super::MatFile::to_experiment_set`] reads back as the same set. An experiment with
/// another name has no variable names ([`Error::MatExperimentName`], nothing is written).
///
/// ```
/// use servolab::data::{Experiment, ExperimentSet};
/// use servolab::data::mat::{read_mat, write_seed_mat, MatCompression};
/// let k: Vec<f64> = (0..10).map(f64::from).collect();
/// let t: Vec<f64> = k.iter().map(|k| k * 0.04).collect();
/// let step = Experiment::new("step", k.clone(), t.clone(), vec![1.5; 10], vec![0.0; 10], 0.04).unwrap();
/// let set = ExperimentSet::new(0.04, vec![step]).unwrap();
/// let file = read_mat(&write_seed_mat(&set, MatCompression::None).unwrap()).unwrap();
/// assert_eq!(file.variables.len(), 5); // T ks ts us ys
/// assert_eq!(file.to_experiment_set().unwrap(), set);
/// let run1 = Experiment::new("run1", k, t, vec![1.5; 10], vec![0.0; 10], 0.04).unwrap();
/// let other = ExperimentSet::new(0.04, vec![run1]).unwrap();
/// assert!(write_seed_mat(&other, MatCompression::None).is_err()); // no MAT names for run1
/// ```
pub fn write_seed_mat(set: &ExperimentSet, compression: MatCompression) -> Result<Vec<u8>> {
    if let Some(e) = set
        .experiments()
        .iter()
        .find(|e| SEED_SETS.iter().all(|s| s.name != e.name()))
    {
        return Err(Error::MatExperimentName {
            name: e.name().to_string(),
            available: set
                .experiments()
                .iter()
                .map(|e| e.name())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let mut variables = Vec::with_capacity(SEED_VARIABLE_ORDER.len());
    variables.push(MatVariable::double(
        "T",
        vec![1, 1],
        vec![set.sample_time_s()],
    ));
    for s in &SEED_SETS {
        let Some(e) = set.get(s.name) else {
            continue;
        };
        let n = e.len();
        for (name, values) in [
            (s.index, e.sample_index()),
            (s.time, e.time_s()),
            (s.input, e.input_v()),
            (s.output, e.output_counts()),
        ] {
            variables.push(MatVariable::double(name, vec![n, 1], values.to_vec()));
        }
    }
    variables.sort_by_key(|v| {
        SEED_VARIABLE_ORDER
            .iter()
            .position(|&n| n == v.name)
            .unwrap_or(usize::MAX)
    });
    write_mat(&variables, compression)
}

/// Writes `variables` as real double arrays (class `double`, data `miDOUBLE`).
///
/// Each variable must have class [`MatClass::Double`], a MATLAB name (a letter, then letters,
/// digits or `_`, at most 63 in all), at least two dimensions whose product is the number of
/// values, each dimension at most 2^31 - 1 and at most 4 GiB of data
/// ([`Error::InvalidMatVariable`] otherwise). The `storage`, `compressed` and `rounded_values`
/// fields are ignored.
///
/// ```
/// use servolab::data::mat::{read_mat, write_mat, MatCompression, MatVariable};
/// let x = MatVariable::double("x", vec![1, 3], vec![1.0, 2.5, -3.0]);
/// let bytes = write_mat(&[x.clone()], MatCompression::None).unwrap();
/// assert_eq!(read_mat(&bytes).unwrap().variables, vec![x]);
/// ```
pub fn write_mat(variables: &[MatVariable], compression: MatCompression) -> Result<Vec<u8>> {
    let mut out = header();
    for v in variables {
        check_variable(v, variables)?;
        let element = matrix_element(v)?;
        match compression {
            MatCompression::None => out.extend_from_slice(&element),
            MatCompression::Zlib => {
                let compressed = zlib(&element).map_err(|e| invalid(v, e.to_string()))?;
                let len = u32::try_from(compressed.len())
                    .map_err(|_| invalid(v, "its compressed data exceeds 4 GiB".into()))?;
                push_tag(&mut out, MatDataType::Compressed, len);
                out.extend_from_slice(&compressed); // not padded, as MATLAB writes it
            }
        }
    }
    Ok(out)
}

fn header() -> Vec<u8> {
    let text = format!(
        "MATLAB 5.0 MAT-file, written by servolab {}",
        env!("CARGO_PKG_VERSION")
    );
    let mut out = Vec::with_capacity(128);
    out.extend_from_slice(text.as_bytes());
    out.resize(116, b' ');
    out.extend_from_slice(&[0; 8]); // no subsystem data
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    out
}

fn invalid(v: &MatVariable, reason: String) -> Error {
    Error::InvalidMatVariable {
        name: v.name.clone(),
        reason,
    }
}

fn check_variable(v: &MatVariable, all: &[MatVariable]) -> Result<()> {
    let mut chars = v.name.chars();
    let valid_name = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && v.name.len() <= 63;
    if !valid_name {
        return Err(invalid(
            v,
            "a MATLAB name is a letter followed by letters, digits or '_', at most 63 in all"
                .into(),
        ));
    }
    if all.iter().filter(|other| other.name == v.name).count() > 1 {
        return Err(invalid(v, "the name is used twice".into()));
    }
    if v.class != MatClass::Double {
        return Err(invalid(
            v,
            format!(
                "its class is {}; servolab writes double arrays only",
                v.class.matlab_name()
            ),
        ));
    }
    if v.shape.len() < 2 {
        return Err(invalid(
            v,
            "a MAT array needs at least two dimensions".into(),
        ));
    }
    let count = v
        .shape
        .iter()
        .try_fold(1usize, |acc, &d| acc.checked_mul(d));
    if count != Some(v.values.len()) {
        return Err(invalid(
            v,
            format!(
                "its shape {} does not match its {} values",
                v.shape_text(),
                v.values.len()
            ),
        ));
    }
    if v.shape.iter().any(|&d| i32::try_from(d).is_err()) {
        return Err(invalid(v, "a dimension exceeds 2^31 - 1".into()));
    }
    Ok(())
}

fn push_tag(out: &mut Vec<u8>, data_type: MatDataType, len: u32) {
    out.extend_from_slice(&data_type.code().to_le_bytes());
    out.extend_from_slice(&len.to_le_bytes());
}

/// Appends one data element (small format when its data fits in 4 bytes), padded to 8 bytes.
fn push_element(out: &mut Vec<u8>, data_type: MatDataType, data: &[u8]) -> Result<()> {
    if !data.is_empty() && data.len() <= 4 {
        let first = ((data.len() as u32) << 16) | data_type.code();
        out.extend_from_slice(&first.to_le_bytes());
        out.extend_from_slice(data);
        out.resize(out.len() + 4 - data.len(), 0);
        return Ok(());
    }
    let len = u32::try_from(data.len()).map_err(|_| Error::InvalidMatVariable {
        name: String::new(),
        reason: "an element exceeds 4 GiB".into(),
    })?;
    push_tag(out, data_type, len);
    out.extend_from_slice(data);
    out.resize(out.len() + (8 - data.len() % 8) % 8, 0);
    Ok(())
}

fn matrix_element(v: &MatVariable) -> Result<Vec<u8>> {
    let mut body = Vec::with_capacity(64 + v.values.len() * 8);
    let flags: Vec<u8> = [MX_DOUBLE, 0]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    push_element(&mut body, MatDataType::Uint32, &flags)?;
    let dims: Vec<u8> = v
        .shape
        .iter()
        .flat_map(|&d| (d as i32).to_le_bytes()) // checked to fit above
        .collect();
    push_element(&mut body, MatDataType::Int32, &dims)?;
    push_element(&mut body, MatDataType::Int8, v.name.as_bytes())?;
    let data: Vec<u8> = v.values.iter().flat_map(|x| x.to_le_bytes()).collect();
    push_element(&mut body, MatDataType::Double, &data)
        .map_err(|_| invalid(v, "its data exceeds 4 GiB".into()))?;
    let len =
        u32::try_from(body.len()).map_err(|_| invalid(v, "the variable exceeds 4 GiB".into()))?;
    let mut element = Vec::with_capacity(8 + body.len());
    push_tag(&mut element, MatDataType::Matrix, len);
    element.extend_from_slice(&body);
    Ok(element)
}

fn zlib(bytes: &[u8]) -> std::io::Result<Vec<u8>> {
    let mut encoder = ZlibEncoder::new(Vec::new(), Compression::default());
    encoder.write_all(bytes)?;
    encoder.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_says_servolab_and_is_128_bytes() {
        let h = header();
        assert_eq!(h.len(), 128);
        assert!(h.starts_with(b"MATLAB 5.0 MAT-file, written by servolab "));
        assert_eq!(&h[124..], &[0x00, 0x01, b'I', b'M']);
    }

    #[test]
    fn names_shapes_and_classes_are_checked() {
        let ok = MatVariable::double("x_1", vec![2, 1], vec![1.0, 2.0]);
        assert!(write_mat(std::slice::from_ref(&ok), MatCompression::None).is_ok());
        for bad in [
            MatVariable::double("1x", vec![2, 1], vec![1.0, 2.0]),
            MatVariable::double("", vec![2, 1], vec![1.0, 2.0]),
            MatVariable::double("x", vec![3, 1], vec![1.0, 2.0]),
            MatVariable::double("x", vec![2], vec![1.0, 2.0]),
            MatVariable {
                class: MatClass::Int8,
                ..ok.clone()
            },
        ] {
            assert!(matches!(
                write_mat(&[bad], MatCompression::None),
                Err(Error::InvalidMatVariable { .. })
            ));
        }
        assert!(write_mat(&[ok.clone(), ok], MatCompression::Zlib).is_err());
    }
}
