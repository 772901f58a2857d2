//! Corrupt MAT-files give errors, never panics and never unbounded allocations: every fixture
//! truncated at every byte, random bit flips with a fixed seed, oversized declared sizes and the
//! decompression cap. Crashes found by fuzzing (`fuzz/`) are added here as regression inputs.

mod common;

use common::*;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use servolab::Error;
use servolab::data::mat::{
    MatClass, MatCompression, MatVariable, ReadLimits, SkipReason, read_mat, read_mat_with_limits,
    write_mat,
};
use servolab::data::{DataFormat, read_experiments};

/// Number of variables plus skipped entries: what a prefix can have fewer of.
fn entries(bytes: &[u8]) -> Option<usize> {
    read_mat(bytes)
        .ok()
        .map(|f| f.variables.len() + f.skipped.len())
}

#[test]
fn every_truncation_of_every_fixture_is_an_error_or_a_shorter_file() {
    for name in all_level5_fixtures() {
        let bytes = fixture(name);
        let full = entries(&bytes).expect("the fixture reads");
        let seed_shaped = SEED_FIXTURES.contains(&name);
        let mut shorter_files = 0;
        for n in 0..bytes.len() {
            let prefix = &bytes[..n];
            // A prefix that ends exactly between two variables is a valid, shorter file.
            if let Some(count) = entries(prefix) {
                assert!(
                    count < full,
                    "{name} cut at {n} reads {count} of {full} entries"
                );
                shorter_files += 1;
            }
            // Every fixture's last variable is a seed variable, so no prefix loads.
            if seed_shaped {
                assert!(
                    read_experiments(prefix, DataFormat::Mat).is_err(),
                    "{name} at {n}"
                );
            }
        }
        // Exactly the cuts at element boundaries read: one per entry (the header alone being
        // the first), each of these fixtures storing one entry per top-level element.
        assert_eq!(shorter_files, full, "{name}: readable prefixes");
    }
}

#[test]
fn random_bit_flips_never_panic_and_compressed_data_is_checked() {
    let mut rng = ChaCha8Rng::seed_from_u64(20_240_613);
    for name in all_level5_fixtures() {
        let bytes = fixture(name);
        for _ in 0..400 {
            let mut corrupt = bytes.clone();
            for _ in 0..1 + rng.next_u32() % 4 {
                let bit = (rng.next_u64() % (8 * bytes.len() as u64)) as usize;
                corrupt[bit / 8] ^= 1 << (bit % 8);
            }
            let _ = read_mat(&corrupt).map(|f| f.to_experiment_set());
        }
    }
    // A single flipped bit inside a zlib stream is caught (corrupt deflate data or Adler-32
    // mismatch) unless it hits the unused padding bits of the stream's last deflate byte.
    let bytes = fixture("scipy_v5_compressed.mat");
    let streams = compressed_payloads(&bytes);
    let (mut caught, mut tried) = (0, 0);
    for _ in 0..2000 {
        let (start, end) = streams[(rng.next_u32() as usize) % streams.len()];
        let byte = start + (rng.next_u64() as usize) % (end - start);
        let mut corrupt = bytes.clone();
        corrupt[byte] ^= 1 << (rng.next_u32() % 8);
        tried += 1;
        caught += usize::from(read_mat(&corrupt).is_err());
    }
    assert!(
        caught * 100 >= tried * 99,
        "{caught} of {tried} flips caught"
    );
}

/// The (start, end) byte ranges of each miCOMPRESSED element's zlib data in a little-endian file.
fn compressed_payloads(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut ranges = Vec::new();
    let mut pos = 128;
    while pos + 8 <= bytes.len() {
        let ty = u32::from_le_bytes(bytes[pos..pos + 4].try_into().unwrap());
        let len = u32::from_le_bytes(bytes[pos + 4..pos + 8].try_into().unwrap()) as usize;
        assert_eq!(ty, 15, "every element of the fixture is compressed");
        ranges.push((pos + 8, pos + 8 + len));
        pos += 8 + len;
    }
    ranges
}

fn header() -> Vec<u8> {
    let mut h = b"MATLAB 5.0 MAT-file, test".to_vec();
    h.resize(124, b' ');
    h.extend_from_slice(&[0x00, 0x01, b'I', b'M']);
    h
}

fn tag(ty: u32, len: u32) -> Vec<u8> {
    [ty.to_le_bytes(), len.to_le_bytes()].concat()
}

/// A file with one double matrix "x" of the given dimensions whose real part holds `data`.
fn file_with_matrix(dims: &[i32], data: &[u8]) -> Vec<u8> {
    let mut body = tag(6, 8);
    body.extend_from_slice(&[6, 0, 0, 0, 0, 0, 0, 0]);
    body.extend(tag(5, 4 * dims.len() as u32));
    for d in dims {
        body.extend_from_slice(&d.to_le_bytes());
    }
    body.resize(body.len().next_multiple_of(8), 0);
    body.extend_from_slice(&[1, 0, 1, 0, b'x', 0, 0, 0]); // small element: name "x"
    body.extend(tag(9, data.len() as u32));
    body.extend_from_slice(data);
    let mut file = header();
    file.extend(tag(14, body.len() as u32));
    file.extend(body);
    file
}

fn malformed(result: Result<impl std::fmt::Debug, Error>) -> String {
    match result {
        Err(e @ Error::MalformedMat { .. }) => e.to_string(),
        other => panic!("expected MalformedMat, got {other:?}"),
    }
}

#[test]
fn oversized_declared_sizes_are_errors_not_allocations() {
    // A variable claiming 4 GiB in a 150-byte file.
    let mut file = header();
    file.extend(tag(14, 0xffff_fff8));
    file.extend_from_slice(&[0; 16]);
    let text = malformed(read_mat(&file));
    assert!(text.contains("declares 4294967288 bytes"), "{text}");

    // The same for a compressed element.
    let mut file = header();
    file.extend(tag(15, 0xffff_ffff));
    file.extend_from_slice(&[0x78, 0x9c]);
    assert!(malformed(read_mat(&file)).contains("declares 4294967295 bytes"));

    // Dimensions of 2^31-1 × 2^31-1 (4.6e18 values) with a real part of 8 bytes: the count is
    // checked against the data before any allocation.
    let file = file_with_matrix(&[i32::MAX, i32::MAX], &[0; 8]);
    assert!(malformed(read_mat(&file)).contains("dimensions need 4611686014132420609"));

    // Three such dimensions overflow usize.
    let file = file_with_matrix(&[i32::MAX, i32::MAX, i32::MAX], &[0; 8]);
    assert!(malformed(read_mat(&file)).contains("overflows"));

    // A negative dimension.
    let file = file_with_matrix(&[-1, 1], &[]);
    assert!(malformed(read_mat(&file)).contains("negative"));
}

#[test]
fn decompression_and_value_caps_are_errors() {
    // 300 000 zeros: 2.4 MB of doubles that compress to a few kB.
    let big = MatVariable::double("x", vec![300_000, 1], vec![0.0; 300_000]);
    let bytes = write_mat(&[big], MatCompression::Zlib).unwrap();
    assert!(bytes.len() < 10_000);
    let limits = ReadLimits {
        max_decompressed_bytes: 1 << 20,
        ..ReadLimits::default()
    };
    let err = read_mat_with_limits(&bytes, &limits).unwrap_err();
    assert!(
        matches!(err, Error::MatLimitExceeded { limit, .. } if limit == 1 << 20),
        "{err:?}"
    );
    assert!(
        read_mat(&bytes).is_ok(),
        "the default cap (256 MiB) admits it"
    );

    let limits = ReadLimits {
        max_values: 299_999,
        ..ReadLimits::default()
    };
    assert!(matches!(
        read_mat_with_limits(&bytes, &limits),
        Err(Error::MatLimitExceeded { .. })
    ));
    // The cap is for the whole file: two variables of 200 000 exceed 300 000 together.
    let two = [
        MatVariable::double("a", vec![200_000, 1], vec![0.0; 200_000]),
        MatVariable::double("b", vec![200_000, 1], vec![0.0; 200_000]),
    ];
    let bytes = write_mat(&two, MatCompression::None).unwrap();
    let limits = ReadLimits {
        max_values: 300_000,
        ..ReadLimits::default()
    };
    assert!(read_mat_with_limits(&bytes, &limits).is_err());
}

#[test]
fn files_that_are_not_level5_are_refused_clearly() {
    // All zeros (scipy once read such a file as an empty variable).
    let err = read_mat(&[0; 4096]).unwrap_err();
    assert!(matches!(err, Error::NotMatLevel5 { .. }), "{err:?}");
    assert!(err.to_string().contains("endian indicator"));
    assert!(matches!(
        read_mat(b"short"),
        Err(Error::NotMatLevel5 { .. })
    ));
    let mut wrong_version = header();
    wrong_version[124] = 7;
    assert!(matches!(
        read_mat(&wrong_version),
        Err(Error::NotMatLevel5 { .. })
    ));
    // An empty Level-5 file (header only) is valid and has no variables.
    let empty = read_mat(&header()).unwrap();
    assert!(empty.variables.is_empty() && empty.skipped.is_empty());
}

#[test]
fn structural_damage_is_named() {
    // Trailing bytes after a zlib stream inside its element.
    let x = MatVariable::double("x", vec![1, 1], vec![1.0]);
    let mut bytes = write_mat(&[x], MatCompression::Zlib).unwrap();
    let len = u32::from_le_bytes(bytes[132..136].try_into().unwrap());
    bytes[132..136].copy_from_slice(&(len + 2).to_le_bytes());
    bytes.extend_from_slice(&[0, 0]);
    assert!(malformed(read_mat(&bytes)).contains("follow the end of the zlib stream"));

    // A top-level element that is not a variable.
    let mut file = header();
    file.extend(tag(9, 8));
    file.extend_from_slice(&[0; 8]);
    assert!(malformed(read_mat(&file)).contains("expected a variable"));
}

/// The same name twice: scipy's loadmat keeps the last and warns ("Duplicate variable name … -
/// replacing previous with new", scipy/io/matlab/_mio5.py); servolab keeps the last and lists
/// the first as superseded.
#[test]
fn a_repeated_name_keeps_the_last_variable_with_a_note() {
    let first = MatVariable::double("x", vec![1, 1], vec![1.0]);
    let last = MatVariable::double("x", vec![1, 2], vec![2.0, 3.0]);
    let mut bytes = write_mat(&[first], MatCompression::None).unwrap();
    bytes.extend_from_slice(&write_mat(&[last], MatCompression::Zlib).unwrap()[128..]);
    let file = read_mat(&bytes).unwrap();
    assert_eq!(file.variables.len(), 1);
    assert_eq!(file.variables[0].values, [2.0, 3.0]);
    assert_eq!(file.skipped.len(), 1);
    assert_eq!(file.skipped[0].reason, SkipReason::Superseded);
    assert!(
        file.skipped[0]
            .reason
            .to_string()
            .contains("the last one is used")
    );
}

/// A MATLAB object (class 17, mxOPAQUE: name, type system, class name, then the object's data,
/// no dimensions; the layout scipy's reader follows) next to numeric data is skipped like char.
#[test]
fn an_opaque_object_is_skipped_and_the_rest_reads() {
    let mut inner = tag(6, 8);
    inner.extend_from_slice(&[13, 0, 0, 0, 0, 0, 0, 0]); // uint32 metadata array
    inner.extend(tag(5, 8));
    inner.extend_from_slice(&[6, 0, 0, 0, 1, 0, 0, 0]);
    inner.extend(tag(1, 0));
    inner.extend(tag(13, 24));
    inner.extend_from_slice(&[
        0xdd, 0, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0,
    ]);
    let mut body = tag(6, 8);
    body.extend_from_slice(&[17, 0, 0, 0, 0, 0, 0, 0]);
    body.extend_from_slice(&[1, 0, 1, 0, b's', 0, 0, 0]); // name "s"
    body.extend_from_slice(&[1, 0, 4, 0, b'M', b'C', b'O', b'S']); // type system
    body.extend(tag(1, 6));
    body.extend_from_slice(b"string\0\0");
    body.extend(tag(14, inner.len() as u32));
    body.extend(inner);
    let y = MatVariable::double("y", vec![1, 2], vec![4.0, 5.0]);
    let mut bytes = write_mat(&[y], MatCompression::None).unwrap();
    bytes.extend(tag(14, body.len() as u32));
    bytes.extend(body);
    let file = read_mat(&bytes).unwrap();
    assert_eq!(file.variables[0].values, [4.0, 5.0]);
    assert_eq!(file.skipped.len(), 1);
    assert_eq!(
        (file.skipped[0].name.as_str(), file.skipped[0].class),
        ("s", MatClass::Opaque)
    );
}
