//! A MAT-file with its own variable names, and with one to three experiments: the variable map
//! (`--var` / `[data.variables]`) and what is optional (k, t, T).

use servolab::data::mat::{MatCompression, MatVariable, write_mat};
use servolab::data::{DataFormat, VariableMap, read_experiments, read_experiments_with};
use servolab::identify::{IdentifyOptions, identify};
use servolab::lab::experiment::{ExperimentDesign, run_experiments};
use servolab::lab::rig::RigParameters;
use servolab::pipeline::config::RunConfig;

fn column(name: &str, values: &[f64]) -> MatVariable {
    MatVariable::double(name, vec![values.len(), 1], values.to_vec())
}

/// The rig's three experiments (seed 0), as the seed's data.
fn rig_set() -> servolab::data::ExperimentSet {
    run_experiments(&RigParameters::default(), &ExperimentDesign::default(), 0).unwrap()
}

#[test]
fn own_names_for_one_experiment_without_k_or_t_read_as_binary() {
    let set = rig_set();
    let binary = set.require("binary").unwrap();
    // A file as a user might save it: u1, y1 and time only (no T, no k).
    let bytes = write_mat(
        &[
            column("time", binary.time_s()),
            column("u1", binary.input_v()),
            column("y1", binary.output_counts()),
        ],
        MatCompression::Zlib,
    )
    .unwrap();
    let plain = read_experiments(&bytes, DataFormat::Mat)
        .unwrap_err()
        .to_string();
    assert!(
        plain.contains("ub") && plain.contains("u1 y1") && plain.contains("variable map"),
        "{plain}"
    );
    let map = VariableMap::parse("ub=u1,yb=y1,tb=time").unwrap();
    let read = read_experiments_with(&bytes, DataFormat::Mat, &map).unwrap();
    assert_eq!(read.experiments().len(), 1);
    let e = read.require("binary").unwrap();
    // The same values: T from the time vector (exactly 0.04 − 0 as stored), k = 0, 1, …
    assert_eq!(
        read.sample_time_s(),
        binary.time_s()[1] - binary.time_s()[0]
    );
    assert_eq!(e.sample_index(), binary.sample_index());
    assert_eq!(e.input_v(), binary.input_v());
    assert_eq!(e.output_counts(), binary.output_counts());
    // One experiment identifies (scored on its own data, which the result says).
    let id = identify(&read, &IdentifyOptions::default()).unwrap();
    assert!(id.validation_experiments.is_empty());
    assert!(id.recommended().physical.sensible);
}

#[test]
fn two_of_the_three_experiments_with_the_seed_names() {
    let set = rig_set();
    let (b, s) = (set.require("binary").unwrap(), set.require("step").unwrap());
    let bytes = write_mat(
        &[
            MatVariable::double("T", vec![1, 1], vec![set.sample_time_s()]),
            column("ub", b.input_v()),
            column("yb", b.output_counts()),
            column("kb", b.sample_index()),
            column("us", s.input_v()),
            column("ys", s.output_counts()),
        ],
        MatCompression::None,
    )
    .unwrap();
    let read = read_experiments(&bytes, DataFormat::Mat).unwrap();
    let names: Vec<&str> = read.experiments().iter().map(|e| e.name()).collect();
    assert_eq!(names, ["binary", "step"]);
    // t = k·T where the time is absent: the rig's own times are k·T too.
    assert_eq!(read.require("step").unwrap().time_s(), s.time_s());
}

#[test]
fn an_input_without_its_output_and_no_period_are_named() {
    let set = rig_set();
    let b = set.require("binary").unwrap();
    let bytes = write_mat(
        &[
            MatVariable::double("T", vec![1, 1], vec![0.04]),
            column("ub", b.input_v()),
            column("yb", b.output_counts()),
            column("un", b.input_v()),
        ],
        MatCompression::None,
    )
    .unwrap();
    let err = read_experiments(&bytes, DataFormat::Mat).unwrap_err();
    assert!(
        matches!(&err, servolab::Error::MissingVariable { names, .. } if names == &["yn"]),
        "{err}"
    );
    // No T and no time vector: the period cannot be known.
    let bytes = write_mat(
        &[column("ub", b.input_v()), column("yb", b.output_counts())],
        MatCompression::None,
    )
    .unwrap();
    let err = read_experiments(&bytes, DataFormat::Mat).unwrap_err();
    assert!(
        matches!(&err, servolab::Error::MissingVariable { names, .. } if names == &["T"]),
        "{err}"
    );
}

#[test]
fn bad_maps_are_refused_with_what_to_do() {
    for (spec, needle) in [
        ("u=u1", "not one of the seed's names"),
        ("ub=u1,ub=u2", "mapped twice"),
        ("ub=x,yb=x", "two roles"),
        ("ub=", "empty name"),
        ("ub", "form seed=file"),
    ] {
        let err = VariableMap::parse(spec).unwrap_err().to_string();
        assert!(err.contains(needle), "{spec}: {err}");
    }
    let csv = b"experiment,k,t,u,y\nrun,0,0,1,0\n";
    let map = VariableMap::parse("ub=u1").unwrap();
    let err = read_experiments_with(csv, DataFormat::Csv, &map)
        .unwrap_err()
        .to_string();
    assert!(err.contains("applies to MAT-files"), "{err}");
}

#[test]
fn the_config_table_maps_and_is_validated() {
    let config = RunConfig::from_toml_str("[data.variables]\nub = \"u1\"\nyb = \"y1\"\n").unwrap();
    assert_eq!(config.data.variables.file_name("ub"), "u1");
    assert_eq!(config.data.variables.file_name("T"), "T");
    let err = RunConfig::from_toml_str("[data.variables]\nu = \"u1\"\n").unwrap_err();
    assert!(err.to_string().contains("data.variables"), "{err}");
}
