//! The MAT reader on files written by scipy, Octave and MATLAB-style assembly, checked value by
//! value against the numbers of the script that wrote them (`tools/fixtures/make_fixtures.py`;
//! tool versions in `tests/fixtures/README.md`). Comparisons are exact (bit for bit): every
//! fixture stores the script's doubles or whole numbers that convert exactly.

mod common;

use common::*;
use servolab::Error;
use servolab::data::mat::{
    ByteOrder, MatClass, MatCompression, MatDataType, MatVariable, SkipReason, read_mat, write_mat,
    write_seed_mat,
};
use servolab::data::{SEED_SETS, load_experiment_file};

#[test]
fn every_seed_fixture_loads_with_every_value_exact() {
    let expected = seed_values();
    assert_eq!(expected.len(), 13);
    for name in SEED_FIXTURES {
        let file = read_mat(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        for (var, want) in &expected {
            let got = file
                .variable(var)
                .unwrap_or_else(|| panic!("{name}: no {var}"));
            assert!(same_bits(&got.values, want), "{name}: {var} differs");
            assert_eq!(got.values.len(), if var == "T" { 1 } else { 501 });
        }
        let set = file
            .to_experiment_set()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(set.sample_time_s(), 0.04);
        assert_eq!(
            set.experiments()
                .iter()
                .map(|e| e.name())
                .collect::<Vec<_>>(),
            ["binary", "normal", "step"]
        );
        for s in &SEED_SETS {
            let e = set.require(s.name).unwrap();
            assert!(
                same_bits(e.sample_index(), &expected[s.index]),
                "{name} {}",
                s.name
            );
            assert!(same_bits(e.time_s(), &expected[s.time]));
            assert!(same_bits(e.input_v(), &expected[s.input]));
            assert!(same_bits(e.output_counts(), &expected[s.output]));
        }
        // The file-level entry point gives the same set.
        assert_eq!(load_experiment_file(&fixture_path(name)).unwrap(), set);
    }
}

#[test]
fn scipy_files_give_column_vectors_and_a_scalar_period() {
    for name in ["scipy_v5.mat", "scipy_v5_compressed.mat"] {
        let file = read_mat(&fixture(name)).unwrap();
        assert!(
            file.header
                .text
                .starts_with("MATLAB 5.0 MAT-file Platform: posix")
        );
        assert_eq!(file.header.byte_order, ByteOrder::LittleEndian);
        assert_eq!(file.header.subsystem_offset, None);
        assert_eq!(file.variables.len(), 13);
        assert!(file.skipped.is_empty());
        for v in &file.variables {
            let shape = if v.name == "T" {
                vec![1, 1]
            } else {
                vec![501, 1]
            };
            assert_eq!(
                (v.class, &v.shape),
                (MatClass::Double, &shape),
                "{}",
                v.name
            );
            assert_eq!(v.storage, MatDataType::Double);
            assert_eq!(v.compressed, name.contains("compressed"));
        }
    }
}

#[test]
fn int64_row_vectors_keep_their_class_and_shape() {
    let file = read_mat(&fixture("scipy_int64_rows.mat")).unwrap();
    for v in &file.variables {
        let (class, storage, shape) = match v.name.as_bytes()[0] {
            b'T' => (MatClass::Double, MatDataType::Double, vec![1, 1]),
            b'k' | b'y' => (MatClass::Int64, MatDataType::Int64, vec![1, 501]),
            _ => (MatClass::Double, MatDataType::Double, vec![1, 501]),
        };
        assert_eq!(
            (v.class, v.storage, &v.shape),
            (class, storage, &shape),
            "{}",
            v.name
        );
        assert_eq!(v.rounded_values, 0);
    }
}

#[test]
fn char_struct_cell_sparse_complex_and_logical_are_skipped_with_a_note() {
    let file = read_mat(&fixture("scipy_mixed.mat")).unwrap();
    let skipped: Vec<_> = file
        .skipped
        .iter()
        .map(|s| (s.name.as_str(), s.class, s.shape.clone(), s.reason))
        .collect();
    assert_eq!(
        skipped,
        [
            (
                "description",
                MatClass::Char,
                vec![1, 26],
                SkipReason::NotNumeric
            ),
            ("meta", MatClass::Struct, vec![1, 1], SkipReason::NotNumeric),
            ("notes", MatClass::Cell, vec![1, 3], SkipReason::NotNumeric),
            (
                "sparse_gain",
                MatClass::Sparse,
                vec![3, 3],
                SkipReason::Sparse
            ),
            (
                "response_c",
                MatClass::Double,
                vec![1, 2],
                SkipReason::Complex
            ),
            ("valid", MatClass::Uint8, vec![1, 3], SkipReason::Logical),
        ]
    );
    assert_eq!(file.variables.len(), 13);
}

#[test]
fn every_numeric_class_converts_with_the_stated_exactness() {
    let file = read_mat(&fixture("scipy_numeric_classes.mat")).unwrap();
    let expected = numeric_classes();
    assert_eq!(file.variables.len(), expected.len());
    for (name, class, values) in expected {
        let v = file.variable(&name).unwrap();
        assert_eq!(v.class.matlab_name(), class, "{name}");
        assert!(
            same_bits(&v.values, &values),
            "{name}: {:?} vs {values:?}",
            v.values
        );
        // Only 64-bit integers beyond 2^53 round: 2^53 + 1 and the maxima (i64::MIN = -2^63
        // and 0 are exact).
        let rounded = if class.ends_with("int64") { 2 } else { 0 };
        assert_eq!(v.rounded_values, rounded, "{name}");
    }
}

#[test]
fn matlab_style_files_store_whole_doubles_as_small_integers() {
    for name in ["matlab_style_v7.mat", "matlab_style_v6_big_endian.mat"] {
        let file = read_mat(&fixture(name)).unwrap();
        let storage = matlab_style_storage(name);
        for v in &file.variables {
            assert_eq!(v.class, MatClass::Double, "{name} {}", v.name);
            assert_eq!(
                v.storage.mi_name().to_ascii_lowercase(),
                format!("mi{}", storage[&v.name]),
                "{name} {}",
                v.name
            );
            assert_eq!(v.compressed, name.contains("v7"));
        }
        // N = 501 sits in a small data element (miUINT16 in 4 bytes).
        let n = file.variable("N").unwrap();
        assert_eq!(
            (n.values.as_slice(), n.storage),
            (&[501.0][..], MatDataType::Uint16)
        );
        let order = if name.contains("big") {
            ByteOrder::BigEndian
        } else {
            ByteOrder::LittleEndian
        };
        assert_eq!(file.header.byte_order, order);
        assert_eq!(file.header.subsystem_offset, None);
        assert!(
            file.header
                .text
                .starts_with("MATLAB 5.0 MAT-file, Platform: ")
        );
        assert_eq!(file.skipped.len(), 1);
        assert_eq!(
            (file.skipped[0].name.as_str(), file.skipped[0].class),
            ("desc", MatClass::Char)
        );
    }
}

#[test]
fn octave_headers_with_spaces_in_the_subsystem_offset_are_read() {
    for name in ["octave_v6.mat", "octave_v7.mat"] {
        let bytes = fixture(name);
        assert_eq!(&bytes[116..124], b"        ");
        let file = read_mat(&bytes).unwrap();
        assert!(
            file.header
                .text
                .starts_with("MATLAB 5.0 MAT-file, written by Octave")
        );
        assert_eq!(file.header.subsystem_offset, None);
        assert_eq!(file.variables.len(), 13);
    }
}

#[test]
fn a_v73_file_is_recognised_and_the_message_says_how_to_resave() {
    let bytes = fixture("matlab_v73.mat");
    assert_eq!(read_mat(&bytes), Err(Error::MatVersion73));
    let text = load_experiment_file(&fixture_path("matlab_v73.mat"))
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("v7.3") && text.contains("'-v7'") && text.contains("'-v6'"),
        "{text}"
    );
}

fn seed_variables_without(drop: &[&str]) -> Vec<MatVariable> {
    let file = read_mat(&fixture("scipy_v5.mat")).unwrap();
    file.variables
        .into_iter()
        .filter(|v| !drop.contains(&v.name.as_str()))
        .collect()
}

#[test]
fn missing_variables_are_named() {
    let bytes = write_mat(&seed_variables_without(&["yn"]), MatCompression::None).unwrap();
    let err = read_mat(&bytes).unwrap().to_experiment_set().unwrap_err();
    assert!(
        matches!(&err, Error::MissingVariable { names, .. } if names == &["yn"]),
        "{err:?}"
    );
    assert!(err.to_string().contains("no variable yn"), "{err}");
    // k and T are optional (k = 0, 1, …; T from the first time vector): the same set.
    let full = read_mat(&fixture("scipy_v5.mat"))
        .unwrap()
        .to_experiment_set()
        .unwrap();
    let bytes = write_mat(&seed_variables_without(&["T", "ks"]), MatCompression::None).unwrap();
    let set = read_mat(&bytes).unwrap().to_experiment_set().unwrap();
    assert_eq!(set, full);
    // Without T and without any time vector the period is unknown.
    let bytes = write_mat(
        &seed_variables_without(&["T", "tb", "tn", "ts"]),
        MatCompression::None,
    )
    .unwrap();
    let err = read_mat(&bytes).unwrap().to_experiment_set().unwrap_err();
    assert!(err.to_string().contains("no variable T;"), "{err}");
}

/// The error of loading the seed variables after `change` is applied to the one called `name`.
fn load_error_after(name: &str, change: impl FnOnce(&mut MatVariable)) -> String {
    let mut vars = seed_variables_without(&[]);
    change(vars.iter_mut().find(|v| v.name == name).unwrap());
    read_mat(&write_mat(&vars, MatCompression::None).unwrap())
        .unwrap()
        .to_experiment_set()
        .unwrap_err()
        .to_string()
}

#[test]
fn variables_of_the_wrong_shape_or_kind_are_named() {
    let err = load_error_after("T", |t| {
        *t = MatVariable::double("T", vec![2, 1], vec![0.04, 0.04])
    });
    assert!(err.contains("'T'") && err.contains("2×1"), "{err}");
    let err = load_error_after("kb", |kb| kb.shape = vec![3, 167]);
    assert!(err.contains("'kb'") && err.contains("3×167"), "{err}");

    // A skipped variable with a needed name is reported as unusable, not missing.
    let mut file = read_mat(&fixture("scipy_mixed.mat")).unwrap();
    file.skipped[0].name = "ub".into();
    file.variables.retain(|v| v.name != "ub");
    let err = file.to_experiment_set().unwrap_err().to_string();
    assert!(err.contains("'ub'") && err.contains("char"), "{err}");
}

#[test]
fn bad_values_in_a_file_are_reported_by_validation() {
    let err = load_error_after("ys", |y| y.values[42] = f64::NAN);
    assert!(
        err.contains("step") && err.contains("output") && err.contains("sample 42"),
        "{err}"
    );
}

#[test]
fn the_writer_writes_the_seed_layout_deterministically() {
    let set = load_experiment_file(&fixture_path("scipy_v5.mat")).unwrap();
    for compression in [MatCompression::None, MatCompression::Zlib] {
        let bytes = write_seed_mat(&set, compression).unwrap();
        assert_eq!(bytes, write_seed_mat(&set, compression).unwrap());
        let file = read_mat(&bytes).unwrap();
        assert!(file.header.text.contains("written by servolab"));
        let names: Vec<_> = file.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "T", "kb", "kn", "ks", "tb", "tn", "ts", "ub", "un", "us", "yb", "yn", "ys"
            ]
        );
        for v in &file.variables {
            let shape = if v.name == "T" {
                vec![1, 1]
            } else {
                vec![501, 1]
            };
            assert_eq!(v.shape, shape);
            assert_eq!(v.compressed, compression == MatCompression::Zlib);
        }
    }
    // The uncompressed file is exactly as long as scipy's: same elements, same padding.
    assert_eq!(
        write_seed_mat(&set, MatCompression::None).unwrap().len(),
        fixture("scipy_v5.mat").len()
    );
}

#[test]
fn a_small_compressed_file_of_mixed_classes_reads() {
    let file = read_mat(&fixture("scipy_small_compressed.mat")).unwrap();
    let x = file.variable("x").unwrap();
    assert_eq!(
        (x.shape.as_slice(), x.values.as_slice()),
        (&[1, 3][..], &[1.0, -2.5, 3.25][..])
    );
    let n = file.variable("n").unwrap();
    assert_eq!(
        (n.class, n.values.as_slice()),
        (MatClass::Int16, &[7.0, -8.0][..])
    );
    assert!(n.compressed);
    let skipped: Vec<_> = file
        .skipped
        .iter()
        .map(|s| (s.name.as_str(), s.class))
        .collect();
    assert_eq!(
        skipped,
        [
            ("s", MatClass::Char),
            ("c", MatClass::Cell),
            ("st", MatClass::Struct)
        ]
    );
}

#[test]
fn a_csv_written_by_python_loads_to_the_same_set_as_the_mat_files() {
    let from_csv = load_experiment_file(&fixture_path("python_long.csv")).unwrap();
    let from_mat = load_experiment_file(&fixture_path("scipy_v5.mat")).unwrap();
    assert_eq!(from_csv, from_mat);
    for (a, b) in from_csv.experiments().iter().zip(from_mat.experiments()) {
        assert!(same_bits(a.input_v(), b.input_v()) && same_bits(a.time_s(), b.time_s()));
    }
}
