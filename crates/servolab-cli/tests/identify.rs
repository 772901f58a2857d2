//! `servolab identify` end to end: the table, the model file, JSON, and bad input (exit 2).
//!
//! Data are written here as MAT-files (servolab's writer) and, for the damaged variants, as the
//! long-format CSV edited line by line: the nominal G1 by ZOH with seeded binary and normal inputs
//! and a 1.5 V step, rounded to whole counts.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use servolab::data::{Experiment, ExperimentSet};
use servolab::export::model_file::ModelFile;
use servolab::lti::time_response::forced_response;

const T: f64 = 0.04;

fn experiment(name: &str, u: Vec<f64>) -> Experiment {
    let g = servolab::brief::g1_zoh(T).unwrap();
    let y: Vec<f64> = forced_response(&g, &u)
        .unwrap()
        .output
        .iter()
        .map(|y| y.round())
        .collect();
    let k: Vec<f64> = (0..u.len()).map(|k| k as f64).collect();
    let t = k.iter().map(|k| k * T).collect();
    Experiment::new(name, k, t, u, y, T).unwrap()
}

fn data_set() -> ExperimentSet {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let binary = (0..501)
        .map(|_| if rng.random::<bool>() { 1.0 } else { -1.0 })
        .collect();
    let normal = (0..501).map(|_| rng.random::<f64>() * 2.0 - 1.0).collect();
    ExperimentSet::new(
        T,
        vec![
            experiment("binary", binary),
            experiment("normal", normal),
            experiment("step", vec![1.5; 501]),
        ],
    )
    .unwrap()
}

fn write_data(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The set as servolab's long-format CSV text.
fn csv_text(set: &ExperimentSet) -> String {
    String::from_utf8(servolab::data::csv::write_csv(set).unwrap()).unwrap()
}

/// The CSV with `edit(experiment, k, columns)` applied to every data row (columns: experiment,
/// k, t_s, u_v, y_counts, sample_time_s).
fn edit_csv(text: &str, edit: impl Fn(&str, usize, &mut Vec<String>)) -> Vec<u8> {
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut cols: Vec<String> = line.split(',').map(str::to_string).collect();
        if i > 0 {
            let k: usize = cols[1].parse().unwrap();
            let name = cols[0].clone();
            edit(&name, k, &mut cols);
        }
        out.push_str(&cols.join(","));
        out.push('\n');
    }
    out.into_bytes()
}

/// A temporary directory holding `data.mat` with [`data_set`].
fn data_in_temporary_dir() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let bytes =
        servolab::data::mat::write_seed_mat(&data_set(), servolab::data::mat::MatCompression::None)
            .unwrap();
    let data = write_data(dir.path(), "data.mat", &bytes);
    (dir, data)
}

fn servolab() -> Command {
    Command::cargo_bin("servolab").unwrap()
}

#[test]
fn prints_the_table_and_writes_a_model_that_simulate_accepts() {
    let (dir, data) = data_in_temporary_dir();
    let model = dir.path().join("model.json");
    let out = servolab()
        .args(["identify", data.to_str().unwrap(), "--orders", "1..4", "-o"])
        .arg(&model)
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    for needle in [
        "model",
        "val vel%",
        "arx2i",
        "oe4i",
        "recommended",
        "reading",
        "model written",
    ] {
        assert!(text.contains(needle), "missing '{needle}' in:\n{text}");
    }
    let file = ModelFile::read(&model).unwrap();
    assert_eq!(file.plant.order(), 2, "{text}");
    let source = file.source.unwrap();
    assert!(source.method == "arx" || source.method == "oe");
    assert_eq!(source.data_file.as_deref(), data.to_str());
    // The design and simulation commands accept it.
    servolab()
        .args(["simulate", "--model"])
        .arg(&model)
        .assert()
        .success();
    // A second run refuses to replace it without --force, and never writes over the data.
    servolab()
        .args(["identify", data.to_str().unwrap(), "--orders", "1..2", "-o"])
        .arg(&model)
        .assert()
        .code(2);
    servolab()
        .args(["identify", data.to_str().unwrap(), "--force", "-o"])
        .arg(&data)
        .assert()
        .code(2);
    servolab()
        .args([
            "identify",
            data.to_str().unwrap(),
            "--orders",
            "1..2",
            "--force",
            "-o",
        ])
        .arg(&model)
        .assert()
        .success();
}

#[test]
fn json_output_holds_the_table_and_the_choice() {
    let (_dir, data) = data_in_temporary_dir();
    let out = servolab()
        .args([
            "identify",
            data.to_str().unwrap(),
            "--orders",
            "2..3",
            "--json",
        ])
        .args(["--choose", "arx3", "--integrator"])
        .assert()
        .failure()
        .code(2);
    // arx3 is not in an integrator-only table: the error lists the labels.
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("arx2i") && err.contains("oe3i"), "{err}");
    let out = servolab()
        .args([
            "identify",
            data.to_str().unwrap(),
            "--orders",
            "2..3",
            "--json",
        ])
        .args(["--choose", "oe3i", "--integrator", "--experiment", "normal"])
        .args(["--friction", "none"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let id = &v["identification"];
    assert_eq!(id["recommendation"]["label"], "oe3i");
    assert_eq!(id["friction"]["term"], "none");
    assert!(id["friction"]["coulomb_v"].is_null());
    assert_eq!(id["recommendation"]["basis"], "user_choice");
    assert_eq!(id["table"].as_array().unwrap().len(), 4);
    assert_eq!(id["estimation_experiments"][0], "normal");
    assert!(v["model_file"].is_null());
    // Traces of the recommended model only (the default).
    let models = id["models"].as_array().unwrap();
    let with_traces = models
        .iter()
        .filter(|m| !m["validation"][0]["traces"].is_null())
        .count();
    assert_eq!(with_traces, 1);
}

fn assert_fails_with(args: &[&str], data: Option<&Path>, needles: &[&str]) {
    let mut cmd = servolab();
    cmd.arg("identify");
    if let Some(d) = data {
        cmd.arg(d);
    }
    let out = cmd.args(args).assert().code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    for n in needles {
        assert!(err.contains(n), "missing '{n}' in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let set = data_set();
    let good = csv_text(&set);
    // NaN names the experiment and the sample.
    let nan = edit_csv(&good, |e, k, c| {
        if e == "normal" && k == 42 {
            c[4] = "NaN".into();
        }
    });
    let nan = write_data(dir.path(), "nan.csv", &nan);
    assert_fails_with(&[], Some(&nan), &["'normal'", "output", "sample 42"]);
    // Mismatched lengths: a MAT-file whose ub is one sample short.
    let mat = servolab::data::mat::write_seed_mat(&set, servolab::data::mat::MatCompression::None)
        .unwrap();
    let mut variables = servolab::data::mat::read_mat(&mat).unwrap().variables;
    let ub = variables.iter_mut().find(|v| v.name == "ub").unwrap();
    ub.values.pop();
    ub.shape = vec![500, 1];
    let short =
        servolab::data::mat::write_mat(&variables, servolab::data::mat::MatCompression::None)
            .unwrap();
    let short = write_data(dir.path(), "short.mat", &short);
    assert_fails_with(
        &[],
        Some(&short),
        &["'binary'", "samples but the input has 500"],
    );
    // A constant input: a rank-deficient regression naming the input columns.
    let constant = edit_csv(&good, |e, _, c| {
        if e == "binary" {
            c[3] = "1.5".into();
        }
    });
    let constant = write_data(dir.path(), "constant.csv", &constant);
    assert_fails_with(
        &[],
        Some(&constant),
        &["rank-deficient", "u(k-1)", "constant"],
    );
    // All-zero input.
    let zero = edit_csv(&good, |e, _, c| {
        if e == "binary" {
            c[3] = "0".into();
        }
    });
    let zero = write_data(dir.path(), "zero.csv", &zero);
    assert_fails_with(&[], Some(&zero), &["rank-deficient", "u(k-1)"]);
    let data = write_data(dir.path(), "data.csv", good.as_bytes());
    // Orders 0 and absurd, too few samples, an unknown experiment.
    assert_fails_with(&["--orders", "0..3"], Some(&data), &["order 0"]);
    assert_fails_with(&["--orders", "1..40"], Some(&data), &["absurdly large"]);
    assert_fails_with(&["--samples", "0..15"], Some(&data), &["lower order"]);
    assert_fails_with(
        &["--experiment", "sine"],
        Some(&data),
        &["no experiment 'sine'"],
    );
    // A missing file, a file that is not data.
    let missing = dir.path().join("missing.mat");
    assert_fails_with(&[], Some(&missing), &["missing.mat"]);
    let junk = write_data(dir.path(), "junk.json", b"{\"format\": \"servolab-model\"}");
    assert_fails_with(&[], Some(&junk), &["junk.json"]);
}

/// A MAT-file with the user's own names (`u1`, `y1`, `time`; no T, no k) and one experiment:
/// refused with the names it has, read with `--var`, the same model as from the seed's names.
#[test]
fn own_variable_names_are_mapped_with_var() {
    use servolab::data::mat::{MatCompression, MatVariable, write_mat};
    let dir = tempfile::tempdir().unwrap();
    let set = data_set();
    let b = set.require("binary").unwrap();
    let col = |name: &str, v: &[f64]| MatVariable::double(name, vec![v.len(), 1], v.to_vec());
    let own = write_mat(
        &[
            col("time", b.time_s()),
            col("u1", b.input_v()),
            col("y1", b.output_counts()),
        ],
        MatCompression::None,
    )
    .unwrap();
    let own = write_data(dir.path(), "own.mat", &own);
    assert_fails_with(&[], Some(&own), &["ub", "time u1 y1", "variable map"]);
    assert_fails_with(
        &["--var", "u=u1"],
        Some(&own),
        &["not one of the seed's names"],
    );
    let json = |args: &[&str], data: &Path| -> serde_json::Value {
        let out = servolab()
            .arg("identify")
            .arg(data)
            .args(args)
            .args(["--json", "--traces", "none"])
            .assert()
            .success();
        serde_json::from_slice(&out.get_output().stdout).unwrap()
    };
    let mapped = json(&["--var", "ub=u1,yb=y1,tb=time"], &own);
    // The same experiment under the seed's names, alone in its file.
    let seed_names = write_mat(
        &[
            MatVariable::double("T", vec![1, 1], vec![T]),
            col("ub", b.input_v()),
            col("yb", b.output_counts()),
        ],
        MatCompression::None,
    )
    .unwrap();
    let seed_names = write_data(dir.path(), "seed.mat", &seed_names);
    let plain = json(&[], &seed_names);
    let pick = |v: &serde_json::Value| v["identification"]["table"].clone();
    assert_eq!(pick(&mapped), pick(&plain));
    assert_eq!(
        mapped["identification"]["validation_experiments"],
        serde_json::json!([])
    );
}

/// `run --data` with a CSV whose experiments have other names names the key to set.
#[test]
fn run_with_other_experiment_names_names_the_config_fix() {
    let dir = tempfile::tempdir().unwrap();
    let renamed = csv_text(&data_set())
        .replace("\nbinary,", "\nprbs,")
        .replace("\nnormal,", "\ngauss,")
        .replace("\nstep,", "\nstep15,");
    let data = write_data(dir.path(), "own.csv", renamed.as_bytes());
    let out_dir = dir.path().join("out");
    let out = servolab()
        .args(["run", "-q", "--data"])
        .arg(&data)
        .arg("-o")
        .arg(&out_dir)
        .assert()
        .code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    for needle in [
        "identify.estimation",
        "prbs, gauss, step15",
        "estimation = \"prbs\"",
    ] {
        assert!(err.contains(needle), "missing '{needle}' in: {err}");
    }
    assert!(
        !out_dir.exists(),
        "a refused run left {}",
        out_dir.display()
    );
}

/// The text prints, per model, the same sentences as the JSON's table rows (and the report's
/// words table): why the model is or is not physically sensible, what its residual tests mean.
#[test]
fn text_prints_every_models_sentences_as_in_the_json() {
    let (_dir, data) = data_in_temporary_dir();
    let args = ["identify", data.to_str().unwrap(), "--orders", "1..3"];
    let text = servolab().args(args).assert().success();
    let text = String::from_utf8(text.get_output().stdout.clone()).unwrap();
    let json = servolab().args(args).arg("--json").assert().success();
    let v: serde_json::Value = serde_json::from_slice(&json.get_output().stdout).unwrap();
    let table = v["identification"]["table"].as_array().unwrap();
    // Every structure is in the table or among the failures, with its reason. An output-error
    // structure may fail when its Coulomb term (at the input, signed by the measured velocity
    // over one mode period) has no effect on the simulated output at its optimum; the
    // refinement then says so.
    let failures = v["identification"]["failures"].as_array().unwrap();
    assert_eq!(
        table.len() + failures.len(),
        12,
        "orders 1..3, free and imposed, ARX and OE"
    );
    for f in failures {
        assert_eq!(f["method"], "output_error", "{f}");
        assert!(f["reason"].as_str().unwrap().contains("no effect"), "{f}");
    }
    assert!(text.contains("in words, per model:"), "{text}");
    for row in table {
        let label = row["label"].as_str().unwrap();
        let sensible = row["sensible_in_words"].as_str().unwrap();
        let residuals = row["residuals_in_words"].as_str().unwrap();
        assert!(sensible.starts_with("sensible") || sensible.starts_with("not sensible"));
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{label} ")) && l.contains(sensible))
            .unwrap_or_else(|| panic!("no sentence line for {label} in:\n{text}"));
        assert!(line.contains(residuals), "{label}: {line}");
    }
}

/// Closed-loop rig data: `lab experiment --input closed-loop` prints the `--feedback` to give,
/// and `identify` with it says it used the indirect method (text and JSON); a clipped command or
/// a malformed controller is a clear error.
#[test]
fn closed_loop_data_are_identified_by_the_indirect_method() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.mat");
    let out = servolab()
        .args(["lab", "experiment", "--input", "closed-loop", "-o"])
        .arg(&data)
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let feedback = text
        .split("--feedback ")
        .nth(1)
        .and_then(|rest| rest.split('`').next())
        .unwrap_or_else(|| panic!("no --feedback hint in:\n{text}"))
        .to_string();
    assert!(feedback.starts_with("pd:b="), "{feedback}");
    let args = ["identify", data.to_str().unwrap(), "--orders", "2..2"];
    let out = servolab()
        .args(args)
        .args(["--feedback", &feedback])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("closed loop, indirect method"), "{text}");
    let out = servolab()
        .args(args)
        .args(["--feedback", &feedback, "--json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let id = &v["identification"];
    assert_eq!(id["feedback"]["kind"], "known_controller");
    assert!(id["method"].as_str().unwrap().contains("indirect"));
    let open = servolab().args(args).arg("--json").assert().success();
    let v: serde_json::Value = serde_json::from_slice(&open.get_output().stdout).unwrap();
    assert_eq!(v["identification"]["feedback"]["kind"], "open_loop");
    // The step experiment's command starts at 1.5 V: a 1 V limit means clipped commands.
    assert_fails_with(
        &["--feedback", &feedback, "--feedback-limit-v", "1"],
        Some(&data),
        &["sits at the limit", "smaller test signal"],
    );
    assert_fails_with(&["--feedback", "pd"], Some(&data), &["FORM:NAME=VALUE"]);
    assert_fails_with(&["--feedback", "pq:K=1"], Some(&data), &["--feedback"]);
}
