//! The `servolab data` binary: info on the committed fixtures, conversions, refusals (exit 2).

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../servolab/tests/fixtures")
        .join(name)
}

fn servolab() -> Command {
    Command::cargo_bin("servolab").expect("the binary builds")
}

fn stdout_of(args: &[&str]) -> String {
    let out = servolab().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn fails_with(args: &[&str], message: &str) {
    let out = servolab().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(message), "{args:?}: {stderr}");
}

#[test]
fn info_lists_the_13_variables_of_a_scipy_file_with_their_shapes() {
    let path = fixture("scipy_v5.mat");
    let text = stdout_of(&["data", "info", path.to_str().unwrap()]);
    assert!(text.contains("variables: 13"), "{text}");
    let shape_of = |name: &str| {
        text.lines()
            .map(|l| l.split_whitespace().collect::<Vec<_>>())
            .find(|w| w.first() == Some(&name))
            .map(|w| (w[1].to_string(), w[2].to_string()))
            .unwrap_or_else(|| panic!("no row for {name}:\n{text}"))
    };
    assert_eq!(shape_of("T"), ("double".into(), "1×1".into()));
    for name in [
        "kb", "kn", "ks", "tb", "tn", "ts", "ub", "un", "us", "yb", "yn", "ys",
    ] {
        assert_eq!(shape_of(name), ("double".into(), "501×1".into()), "{name}");
    }
    // ys runs from 0 to 422334 counts (seed_values.json).
    let ys = text
        .lines()
        .find(|l| l.trim_start().starts_with("ys "))
        .unwrap();
    assert!(ys.contains(" 0 ") && ys.contains(" 422334 "), "{ys}");
    assert!(
        text.contains("experiments: 3 (binary, normal, step) at T = 0.04 s"),
        "{text}"
    );
}

#[test]
fn info_notes_skipped_variables_and_storage_types() {
    let path = fixture("scipy_mixed.mat");
    let text = stdout_of(&["data", "info", path.to_str().unwrap()]);
    assert!(text.contains("skipped: 6"), "{text}");
    assert!(
        text.contains("description (char 1×26): not a numeric array"),
        "{text}"
    );
    assert!(text.contains("response_c (double 1×2): complex arrays are not read"));
    let path = fixture("matlab_style_v7.mat");
    let text = stdout_of(&["data", "info", path.to_str().unwrap()]);
    let kb = text
        .lines()
        .find(|l| l.trim_start().starts_with("kb "))
        .unwrap();
    assert!(kb.contains("miUINT16") && kb.contains("yes"), "{kb}");
}

#[test]
fn info_on_a_v73_file_says_how_to_resave_and_exits_2() {
    let path = fixture("matlab_v73.mat");
    fails_with(
        &["data", "info", path.to_str().unwrap()],
        "save('data.mat', '-v7')",
    );
}

#[test]
fn convert_to_csv_and_back_gives_the_same_mat_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("data.csv");
    let mat = dir.path().join("back.mat");
    let direct = dir.path().join("direct.mat");
    let input = fixture("octave_v7.mat");
    let input = input.to_str().unwrap();
    stdout_of(&[
        "data",
        "convert",
        input,
        "--to",
        "csv",
        "-o",
        csv.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("experiment,k,t_s,u_v,y_counts,sample_time_s\nbinary,0,0,"));
    assert_eq!(text.lines().count(), 1 + 3 * 501);
    stdout_of(&[
        "data",
        "convert",
        csv.to_str().unwrap(),
        "--to",
        "mat",
        "-o",
        mat.to_str().unwrap(),
    ]);
    stdout_of(&[
        "data",
        "convert",
        input,
        "--to",
        "mat",
        "-o",
        direct.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(&mat).unwrap(),
        std::fs::read(&direct).unwrap()
    );
    let info = stdout_of(&["data", "info", csv.to_str().unwrap()]);
    assert!(
        info.contains("format: CSV") && info.contains("step    501"),
        "{info}"
    );
}

#[test]
fn convert_never_overwrites_without_force_and_never_the_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("data.mat");
    std::fs::copy(fixture("scipy_v5.mat"), &input).unwrap();
    let input = input.to_str().unwrap();
    // Default output: data.csv beside the input.
    stdout_of(&["data", "convert", input, "--to", "csv"]);
    let csv = dir.path().join("data.csv");
    let before = std::fs::read(&csv).unwrap();
    std::fs::write(&csv, b"keep me").unwrap();
    fails_with(&["data", "convert", input, "--to", "csv"], "--force");
    assert_eq!(std::fs::read(&csv).unwrap(), b"keep me");
    stdout_of(&["data", "convert", input, "--to", "csv", "--force"]);
    assert_eq!(std::fs::read(&csv).unwrap(), before);
    // data.mat --to mat would land on the input itself: refused even with --force.
    fails_with(
        &["data", "convert", input, "--to", "mat", "--force"],
        "never overwrites its input",
    );
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn convert_with_compression_writes_compressed_variables() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("z.mat");
    let input = fixture("scipy_v5.mat");
    stdout_of(&[
        "data",
        "convert",
        input.to_str().unwrap(),
        "--to",
        "mat",
        "--compress",
        "-o",
        out.to_str().unwrap(),
    ]);
    let info = stdout_of(&["data", "info", out.to_str().unwrap()]);
    assert_eq!(info.matches(" yes").count(), 13, "{info}");
    assert!(info.contains("written by servolab"));
    fails_with(
        &[
            "data",
            "convert",
            input.to_str().unwrap(),
            "--to",
            "csv",
            "--compress",
        ],
        "--compress applies to MAT output only",
    );
}

#[test]
fn unreadable_inputs_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.mat");
    fails_with(&["data", "info", missing.to_str().unwrap()], "nope.mat");
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "experiment,k,t,u\n").unwrap();
    fails_with(&["data", "info", bad_csv.to_str().unwrap()], "'y_counts'");
    let truncated = dir.path().join("cut.mat");
    let bytes = std::fs::read(fixture("scipy_v5_compressed.mat")).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() - 100]).unwrap();
    fails_with(
        &[
            "data",
            "convert",
            truncated.to_str().unwrap(),
            "--to",
            "csv",
        ],
        "truncated",
    );
}

#[test]
fn data_help_documents_the_csv_format() {
    let help = stdout_of(&["data", "--help"]);
    assert!(
        help.contains("experiment,k,t_s,u_v,y_counts,sample_time_s"),
        "{help}"
    );
    assert!(help.contains("-v7"), "{help}");
}

/// A long-format CSV of `names`, 40 samples each at T = 0.04 s, with values that need every bit
/// (so a lossy write would show).
fn experiments_csv(names: &[&str]) -> String {
    let mut text = String::from("experiment,k,t_s,u_v,y_counts,sample_time_s\n");
    for (j, name) in names.iter().enumerate() {
        for k in 0..40 {
            let u = 1.5 + 0.1 * ((k * (j + 3)) as f64).sin();
            let y = (k * k) as f64 / 3.0 + j as f64;
            text.push_str(&format!("{name},{k},{},{u},{y},0.04\n", k as f64 * 0.04));
        }
    }
    text
}

/// `data convert --to mat` writes one or two experiments as the reader reads them: `T` and the
/// four variables of each experiment, no others, and the read-back set equals the CSV's (read
/// by the library's CSV reader, an independent path), bit for bit, compressed or not.
#[test]
fn convert_to_mat_writes_one_or_two_experiments_that_read_back() {
    use servolab::data::csv::read_csv;
    use servolab::data::mat::read_mat;
    let dir = tempfile::tempdir().unwrap();
    for (names, variables) in [
        (&["step"][..], &["T", "ks", "ts", "us", "ys"][..]),
        (
            &["binary", "step"][..],
            &["T", "kb", "ks", "tb", "ts", "ub", "us", "yb", "ys"][..],
        ),
    ] {
        let csv = dir.path().join(format!("{}.csv", names.join("-")));
        std::fs::write(&csv, experiments_csv(names)).unwrap();
        let expected = read_csv(&std::fs::read(&csv).unwrap()).unwrap();
        for compress in [false, true] {
            let mat = dir
                .path()
                .join(format!("{}-{compress}.mat", names.join("-")));
            let mut args = vec!["data", "convert", csv.to_str().unwrap(), "--to", "mat"];
            args.extend(["-o", mat.to_str().unwrap()]);
            if compress {
                args.push("--compress");
            }
            let said = stdout_of(&args);
            assert!(said.contains(&names.join(", ")), "{said}");
            let file = read_mat(&std::fs::read(&mat).unwrap()).unwrap();
            let written: Vec<&str> = file.variables.iter().map(|v| v.name.as_str()).collect();
            assert_eq!(written, variables);
            assert_eq!(file.to_experiment_set().unwrap(), expected, "{names:?}");
            // And through the command that reads data: `data info` loads the experiments.
            let info = stdout_of(&["data", "info", mat.to_str().unwrap()]);
            assert!(
                info.contains(&format!(
                    "experiments: {} ({})",
                    names.len(),
                    names.join(", ")
                )),
                "{info}"
            );
        }
    }
    // An experiment without MAT names is refused, naming the fix, and nothing is written.
    let other = dir.path().join("run1.csv");
    std::fs::write(&other, experiments_csv(&["run1"])).unwrap();
    let target = dir.path().join("run1.mat");
    fails_with(
        &[
            "data",
            "convert",
            other.to_str().unwrap(),
            "--to",
            "mat",
            "-o",
            target.to_str().unwrap(),
        ],
        "rename it in the CSV's experiment column",
    );
    assert!(!target.exists());
}
