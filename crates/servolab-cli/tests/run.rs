//! `servolab run` end to end: the files, their agreement with the library, determinism, the
//! report's structure, the user-data mode and bad input.
//!
//! The runs here use 16 384 tuner candidates instead of the default 2¹⁶ to keep the test quick;
//! everything else is the default configuration.

use std::path::{Path, PathBuf};

use servolab::export::controller_files::MFile;
use servolab::pipeline::{Quiet, RunConfig, run_pipeline};
use servolab::simulate::{LoopOptions, simulate_closed_loop};

mod common;
use common::servolab;

const CANDIDATES: &str = "16384";

fn run_into(dir: &Path, extra: &[&str]) -> std::process::Output {
    servolab()
        .args(["run", "--quiet", "--candidates", CANDIDATES, "-o"])
        .arg(dir)
        .args(extra)
        .output()
        .unwrap()
}

/// Every file below `dir`, relative to it, sorted.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                out.push(path.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn expected_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = [
        ".servolab-outputs",
        "data.mat",
        "data.rig.json",
        "model.json",
        "report.html",
        "summary.json",
    ]
    .iter()
    .map(PathBuf::from)
    .collect();
    for kind in ["p", "pi", "lead", "pd", "pid", "pidlead"] {
        // .m files only for the forms the lab implements; P and PI are counter-examples.
        if !matches!(kind, "p" | "pi") {
            v.push(PathBuf::from(format!("controllers/sl{kind}.m")));
        }
        v.push(PathBuf::from(format!("designs/{kind}-pole-placement.json")));
    }
    for kind in ["lead", "pd", "pid", "pidlead"] {
        v.push(PathBuf::from(format!("designs/{kind}-tuned.json")));
    }
    for name in ["ss", "sst", "ssit", "ssqt"] {
        v.push(PathBuf::from(format!("controllers/sl{name}.m")));
    }
    v.sort();
    v
}

/// Every output exists; summary.json is what the library computes for the same configuration,
/// byte for byte; a second run with the same seed writes the same summary and .m files; the .m
/// files read back to the summary's controllers and reproduce their predicted RMS.
#[test]
fn run_writes_every_output_and_agrees_with_the_library() {
    let a = tempfile::tempdir().unwrap();
    // Not quiet: the printed table is checked against the library below.
    let out = servolab()
        .args(["run", "--candidates", CANDIDATES, "-o"])
        .arg(a.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (figures, others): (Vec<PathBuf>, Vec<PathBuf>) = files_under(a.path())
        .into_iter()
        .partition(|p| p.starts_with("figures"));
    assert_eq!(others, expected_files());

    let mut config = RunConfig {
        output_dir: a.path().to_path_buf(),
        ..RunConfig::default()
    };
    config.design.candidates = CANDIDATES.parse().unwrap();
    let library = run_pipeline(&config, &Quiet).unwrap();
    let summary = std::fs::read_to_string(a.path().join("summary.json")).unwrap();
    assert_eq!(summary, library.summary_json().unwrap());

    let b = tempfile::tempdir().unwrap();
    let json = servolab()
        .args(["run", "--json", "--candidates", CANDIDATES, "-o"])
        .arg(b.path())
        .output()
        .unwrap();
    assert!(json.status.success());
    assert_eq!(
        String::from_utf8(json.stdout).unwrap(),
        summary,
        "--json prints summary.json"
    );
    assert_eq!(
        std::fs::read_to_string(b.path().join("summary.json")).unwrap(),
        summary
    );
    for d in library.designs.iter().filter(|d| d.submitted) {
        let name = MFile::file_name("sl", d.kind).unwrap();
        let text_a = std::fs::read(a.path().join("controllers").join(&name)).unwrap();
        let text_b = std::fs::read(b.path().join("controllers").join(&name)).unwrap();
        assert_eq!(text_a, text_b, "{name} differs between runs");
        let file = MFile::read(&a.path().join("controllers").join(&name)).unwrap();
        assert_eq!(file.controller, d.predicted.controller, "{name}");
        assert_eq!(
            file.predicted_rms_error_counts, d.predicted.rms_error_counts,
            "{name}"
        );
        let options = LoopOptions {
            command_limit_v: config.design.command_limit_v,
            ..LoopOptions::default()
        };
        let rerun = simulate_closed_loop(
            &library.model.plant,
            &servolab::controller::SampledController::on(
                file.controller,
                library.model.plant.time_base(),
            ),
            &library.trajectory.position_counts,
            &options,
        )
        .unwrap();
        let (rms, stated) = (
            rerun.metrics.unwrap().rms_error_counts,
            file.predicted_rms_error_counts.unwrap(),
        );
        assert!(
            (rms - stated).abs() <= 1e-9 * stated,
            "{name}: {rms} vs {stated}"
        );
    }
    check_table(&String::from_utf8(out.stdout).unwrap(), &library);
    let html = std::fs::read_to_string(a.path().join("report.html")).unwrap();
    check_report(&html, &library);
    common::check_feedforward_sentence(
        &html,
        &common::json(&std::fs::read_to_string(a.path().join("summary.json")).unwrap()),
    );
    // The figure files are the report crate's, byte for byte, for the library's result.
    let report = servolab_report::render_run(&library).unwrap();
    let mut expected: Vec<PathBuf> = report
        .figures
        .iter()
        .map(|f| f.relative_path.clone())
        .collect();
    expected.sort();
    assert_eq!(figures, expected);
    assert!(figures.len() > 2 * library.designs.len(), "{figures:?}");
    for f in &report.figures {
        assert_eq!(
            std::fs::read(a.path().join(&f.relative_path)).unwrap(),
            f.bytes,
            "{}",
            f.relative_path.display()
        );
    }
}

/// The printed table: one row per design of `summary.json`, parameters and figures in the
/// report's engineering format (read back to the library's values within the digits printed),
/// each missed specification under its row, and each Part II row named as the report names it,
/// with its structure in the words of `summary.json`'s `structure`.
fn check_table(text: &str, library: &servolab::pipeline::RunResult) {
    use servolab_report::format::parse;
    let summary = library.summary();
    let header = text
        .lines()
        .position(|l| l.starts_with("form "))
        .unwrap_or_else(|| panic!("no table:\n{text}"));
    let rows: Vec<&str> = text
        .lines()
        .skip(header + 1)
        .take_while(|l| !l.starts_with('('))
        .collect();
    let mut part_two = library.state_space.designs.iter();
    let mut counter = library.counter_examples.iter();
    let mut i = 0;
    for row in &summary.designs {
        let line = rows[i];
        i += 1;
        assert!(line.starts_with(&row.kind.to_string()), "{line}");
        for (name, value) in &row.parameters {
            let cell = line
                .split_whitespace()
                .find_map(|w| w.strip_prefix(&format!("{name}=")))
                .unwrap_or_else(|| panic!("{name} not in {line}"));
            let back = parse(cell).unwrap_or_else(|| panic!("{cell} in {line}"));
            assert!(
                (back - value).abs() <= 1e-4 * value.abs(),
                "{name}: {cell} vs {value}"
            );
        }
        assert!(!line.contains("0.00001") && !line.contains("e-"), "{line}");
        if row.counter_example {
            // Named by the damping it was placed at, read back from its own closed-loop poles:
            // ζ = −ln|z| / √(ln²|z| + arg²z) of the pair with the lowest damping.
            let d = counter
                .next()
                .expect("a counter-example row the library lacks");
            assert_eq!(d.kind.to_string(), row.kind.to_string(), "{line}");
            let zeta = d
                .predicted
                .closed_loop_poles
                .iter()
                .filter(|z| z.im.abs() > 1e-9)
                .map(|z| {
                    let (r, a) = (z.norm().ln(), z.arg());
                    -r / (r * r + a * a).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            let label = format!("counter-example, ζ = {zeta:.2}");
            assert!(line.contains(&label), "{line} should read {label}");
            assert!(!line.contains("pole placement"), "{line}");
            assert!(
                !row.submitted,
                "{line}: a counter-example is never submitted"
            );
        }
        if row.kind == servolab::pipeline::DesignKind::StateSpace {
            let d = part_two.next().unwrap();
            assert!(line.contains(&d.name), "{line} should name {}", d.name);
            let legend = text
                .lines()
                .find(|l| l.trim_start().starts_with(&d.name) && l.contains(&d.file_name))
                .unwrap_or_else(|| panic!("no legend for {}:\n{text}", d.name));
            let s = &d.structure;
            assert!(legend.contains(s.method().name()), "{legend}");
            assert_eq!(
                legend.contains("integral action"),
                s.integral.is_some(),
                "{legend}"
            );
            assert_eq!(
                legend.contains("trajectory"),
                s.feedforward == servolab::statespace::design::Feedforward::Trajectory,
                "{legend}"
            );
            assert!(legend.contains("current estimator (Kalman)"), "{legend}");
        }
        if row.missed_specs.is_empty() {
            assert!(
                !rows.get(i).is_some_and(|l| l.contains("✗ MISSED")),
                "{line}"
            );
        } else {
            let flags = rows[i];
            i += 1;
            assert!(
                flags.trim_start().starts_with("✗ MISSED:"),
                "{line} / {flags}"
            );
            assert_eq!(
                flags.matches("; ").count() + 1,
                row.missed_specs.len(),
                "{flags}"
            );
        }
    }
    assert_eq!(i, rows.len(), "{text}");
    assert!(
        counter.next().is_none(),
        "a counter-example without its row"
    );
    assert!(
        !library.counter_examples.is_empty(),
        "the default run shows the P counter-example"
    );
    assert!(
        summary.designs.iter().any(|r| !r.missed_specs.is_empty()),
        "the default run has designs that miss a specification (the placed PD and PID)"
    );
}

/// The report parses, has every section, and every plot is one SVG panel with a caption.
fn check_report(html: &str, library: &servolab::pipeline::RunResult) {
    let doc = scraper::Html::parse_document(html);
    assert!(doc.errors.is_empty(), "HTML parse errors: {:?}", doc.errors);
    let select = |s: &str| scraper::Selector::parse(s).unwrap();
    let ids: Vec<String> = doc
        .select(&select("section"))
        .map(|s| s.value().attr("id").unwrap_or("").to_string())
        .collect();
    for id in [
        "summary",
        "data",
        "selection",
        "validation",
        "model",
        "trajectory",
        "designs",
        "compare",
    ] {
        assert!(ids.iter().any(|i| i == id), "missing section {id}: {ids:?}");
    }
    assert_eq!(ids[0], "summary", "the results come first");
    // The summary lists every file to hand in, Part II's too, and Part II's best lab RMS.
    let summary: String = doc
        .select(&select("section#summary"))
        .flat_map(|s| s.text())
        .collect();
    let ss = &library.state_space;
    for d in &ss.designs {
        let file = format!("controllers/{}", d.file_name);
        assert!(summary.contains(&file), "{file} is not in the summary");
    }
    let best = &ss.designs[ss.best().unwrap()];
    let rms =
        servolab_report::format::number(best.lab.as_ref().unwrap().metrics.rms_error_counts, 4);
    let sentence = format!(
        "best design: {} (controllers/{}), lab RMS {rms} counts",
        best.name, best.file_name
    );
    assert!(
        summary.contains(&sentence),
        "'{sentence}' not in: {summary}"
    );
    // The summary table flags, for each submitted design, exactly the misses summary.json's
    // `missed_specs` holds (one check for both), each in the report's words.
    let rows: Vec<Vec<String>> = doc
        .select(&select("section#summary table tr"))
        .skip(1)
        .map(|tr| {
            tr.select(&select("td"))
                .map(|td| td.text().collect::<String>())
                .collect()
        })
        .collect();
    let submitted: Vec<_> = library
        .summary()
        .designs
        .into_iter()
        .filter(|d| d.submitted && d.kind != servolab::pipeline::DesignKind::StateSpace)
        .collect();
    assert_eq!(rows.len(), submitted.len(), "{rows:?}");
    for (cells, row) in rows.iter().zip(&submitted) {
        let cell = cells.last().unwrap();
        if row.missed_specs.is_empty() {
            assert_eq!(cell, "none", "{:?}: {cell}", row.kind);
            continue;
        }
        let items: Vec<&str> = cell.trim_start_matches("✗ ").split("; ").collect();
        assert_eq!(items.len(), row.missed_specs.len(), "{cell}");
        for (item, m) in items.iter().zip(&row.missed_specs) {
            let words = servolab_report::specs::words(m);
            assert!(item.starts_with(&words), "'{item}' is not '{words}'");
        }
    }
    // Every model's "physically sensible" and "residuals in words" sentences (computed by the
    // core) are printed in the selection section.
    let selection: String = doc
        .select(&select("section#selection td"))
        .map(|td| td.text().collect::<String>())
        .collect::<Vec<_>>()
        .join("\n");
    for row in &library.identification.table {
        for words in [&row.sensible_in_words, &row.residuals_in_words] {
            assert!(
                selection.lines().any(|cell| cell == words.as_str()),
                "{}: '{words}' is not a cell of the selection section",
                row.label
            );
        }
    }
    let design_parts = doc
        .select(&select("section#designs details"))
        .filter(|d| {
            d.value()
                .attr("id")
                .is_some_and(|i| i.starts_with("design-"))
        })
        .count();
    assert_eq!(
        design_parts,
        library.designs.len() + library.counter_examples.len()
    );
    let panels: Vec<_> = doc.select(&select("figure.plot div.panel")).collect();
    assert!(
        panels.len() > 6 * library.designs.len(),
        "only {} panels",
        panels.len()
    );
    for p in &panels {
        assert_eq!(
            p.select(&select("svg")).count(),
            1,
            "a panel must hold one SVG"
        );
    }
    assert_eq!(
        doc.select(&select("svg")).count(),
        panels.len(),
        "every SVG is a panel"
    );
    for f in doc.select(&select("figure.plot")) {
        let caption: String = f
            .select(&select("figcaption"))
            .flat_map(|c| c.text())
            .collect();
        assert!(!caption.trim().is_empty(), "a figure without a caption");
    }
    // Every chart panel (the loop diagram aside) has axis labels with units in parentheses.
    let with_units = panels
        .iter()
        .filter(|p| p.text().any(|t| t.contains('(') && t.contains(')')))
        .count();
    assert!(
        with_units >= panels.len() - 1,
        "{with_units} of {} panels show units",
        panels.len()
    );
    for forbidden in ["http://", "https://", "<script src", "<link"] {
        assert!(
            !html
                .replace("http://www.w3.org/2000/svg", "")
                .contains(forbidden),
            "external resource: {forbidden}"
        );
    }
}

/// With the user's own data the rig is not used: no data.mat is written, the summary has no
/// lab figures; `[lab] evaluate = "always"` evaluates on a generic rig and says so.
#[test]
fn own_data_mode_skips_or_labels_the_rig() {
    let first = tempfile::tempdir().unwrap();
    assert!(run_into(first.path(), &[]).status.success());
    let data_dir = tempfile::tempdir().unwrap();
    let data = data_dir.path().join("mydata.mat");
    std::fs::copy(first.path().join("data.mat"), &data).unwrap();
    let before = std::fs::read(&data).unwrap();

    let out = tempfile::tempdir().unwrap();
    let run = run_into(out.path(), &["--data", data.to_str().unwrap()]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(!out.path().join("data.mat").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.path().join("summary.json")).unwrap())
            .unwrap();
    assert!(summary["lab_rig"].is_null());
    assert!(
        summary["designs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|d| d["lab_rms_error_counts"].is_null())
    );
    let html = std::fs::read_to_string(out.path().join("report.html")).unwrap();
    assert!(html.contains("not run on a rig"));

    let config = data_dir.path().join("servolab.toml");
    std::fs::write(&config, "[lab]\nevaluate = \"always\"\n").unwrap();
    let generic = tempfile::tempdir().unwrap();
    let run = run_into(
        generic.path(),
        &[
            "--data",
            data.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
        ],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(generic.path().join("summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["lab_rig"]["kind"], "generic");
    assert!(
        std::fs::read_to_string(generic.path().join("report.html"))
            .unwrap()
            .contains("GENERIC")
    );
    assert_eq!(
        std::fs::read(&data).unwrap(),
        before,
        "the input was modified"
    );
}

fn assert_fails_cleanly(args: &[&str], out_dir: &Path, needle: &str) {
    let existed = out_dir.exists();
    let out = servolab().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(needle),
        "{args:?}: expected '{needle}' in {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // A folder the run created is gone again; one that was there holds no new files.
    assert!(
        existed || !out_dir.exists(),
        "{args:?} left the folder {} behind",
        out_dir.display()
    );
    if out_dir.exists() {
        assert!(
            files_under(out_dir).is_empty(),
            "{args:?} left files: {:?}",
            files_under(out_dir)
        );
    }
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out_s = out.to_str().unwrap();
    assert_fails_cleanly(
        &["run", "-o", out_s, "--data", "/no/such/data.mat"],
        &out,
        "data.mat",
    );
    // Nested folders that did not exist are all removed again.
    let nested = dir.path().join("new").join("deeper");
    assert_fails_cleanly(
        &[
            "run",
            "-o",
            nested.to_str().unwrap(),
            "--data",
            "/no/such/data.mat",
        ],
        &dir.path().join("new"),
        "data.mat",
    );
    let junk = dir.path().join("junk.mat");
    std::fs::write(&junk, b"MATLAB 5.0 MAT-file, but not really").unwrap();
    assert_fails_cleanly(
        &["run", "-o", out_s, "--data", junk.to_str().unwrap()],
        &out,
        "junk.mat",
    );
    let config = dir.path().join("bad.toml");
    std::fs::write(&config, "[design]\nzeta = 0.7\n").unwrap();
    assert_fails_cleanly(
        &["run", "-o", out_s, "--config", config.to_str().unwrap()],
        &out,
        "zeta",
    );
    // An output folder that cannot be created: a path through a regular file.
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"").unwrap();
    let unwritable = file.join("out");
    assert_fails_cleanly(
        &["run", "-o", unwritable.to_str().unwrap()],
        &unwritable,
        "output folder",
    );
    assert_fails_cleanly(
        &["run", "-o", out_s, "--initials", "G.P.S."],
        &out,
        "initials",
    );
}

/// Every file below `dir` (hidden ones too) with its bytes.
fn contents_under(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    files_under(dir)
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(dir.join(&p)).unwrap();
            (p, bytes)
        })
        .collect()
}

/// The reproduction: a folder where `summary.json` should go, under a folder of an
/// earlier run. The new run fails with a clear message, and every file is as it was.
#[test]
fn a_failed_rerun_leaves_the_folder_exactly_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("P");
    // An earlier run with other initials: its .m files are the run's, and go on a re-run.
    assert!(run_into(&out, &["--initials", "gps"]).status.success());
    assert!(out.join("controllers/gpslead.m").is_file());
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir_all(out.join("summary.json/x")).unwrap();
    std::fs::write(out.join("summary.json/x/mine.txt"), b"mine").unwrap();
    std::fs::write(out.join(".report.html.tmp-77"), b"a killed run's").unwrap();
    let before = contents_under(&out);
    let failed = run_into(&out, &["--seed", "1"]);
    assert_eq!(failed.status.code(), Some(2));
    let err = String::from_utf8_lossy(&failed.stderr);
    assert!(
        err.contains("summary.json is a folder where servolab writes a file"),
        "{err}"
    );
    assert_eq!(contents_under(&out), before);
    // Once it is moved away the run works, keeps other files and drops the stale temporary,
    // and the files of the earlier run that this one does not write. A file of the user's in
    // the run's folders stays, and the run names it.
    std::fs::rename(out.join("summary.json"), dir.path().join("moved")).unwrap();
    std::fs::write(out.join("notes.txt"), b"keep").unwrap();
    std::fs::write(
        out.join("controllers/mine.m"),
        b"% a student's own\nK = 1;\n",
    )
    .unwrap();
    let rerun = run_into(&out, &["--seed", "1"]);
    assert!(rerun.status.success());
    let err = String::from_utf8_lossy(&rerun.stderr);
    assert!(
        err.contains("kept 1 file(s)") && err.contains("controllers/mine.m"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(out.join("controllers/mine.m")).unwrap(),
        b"% a student's own\nK = 1;\n"
    );
    let mut expected = expected_files();
    expected.push("notes.txt".into());
    expected.push("controllers/mine.m".into());
    expected.sort();
    // The figures are the report's (checked byte for byte elsewhere); here only that they exist.
    let (figures, others): (Vec<PathBuf>, Vec<PathBuf>) = files_under(&out)
        .into_iter()
        .partition(|p| p.starts_with("figures"));
    assert_eq!(others, expected);
    assert!(!figures.is_empty(), "the re-run wrote no figures");
    assert!(
        !out.join("controllers/gpslead.m").exists(),
        "the earlier run's .m files go"
    );
}

#[test]
fn config_init_writes_the_defaults_and_never_overwrites() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("servolab.toml");
    servolab()
        .args(["config", "init", "-o"])
        .arg(&path)
        .assert()
        .success();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        RunConfig::from_toml_str(&text).unwrap(),
        RunConfig::default()
    );
    servolab()
        .args(["config", "init", "-o"])
        .arg(&path)
        .assert()
        .code(2);
    servolab()
        .args(["config", "init", "--force", "-o"])
        .arg(&path)
        .assert()
        .success();
}

/// A tuner that finds nothing feasible (one global candidate, and a pole-placement start with
/// too little phase margin) is a finding of the run, not its end: the run succeeds, says so in
/// its table, and lists the failure in summary.json; the other designs are all there.
#[test]
fn an_infeasible_tune_is_reported_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let out = servolab()
        .args(["run", "--candidates", "1", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("summary.json")).unwrap()).unwrap();
    let failures = summary["failures"].as_array().unwrap();
    assert!(!failures.is_empty(), "{summary}");
    for f in failures {
        let kind = f["kind"].as_str().unwrap();
        assert!(
            stdout.contains(&format!("no {kind} design (tuned)")),
            "{stdout}"
        );
        assert!(f["reason"].as_str().unwrap().contains("constraints"));
    }
    // Every form still has its pole-placement design (Part II's ss rows aside).
    let designs = summary["designs"].as_array().unwrap();
    let placed: std::collections::BTreeSet<&str> = designs
        .iter()
        .filter(|d| d["kind"] != "ss" && d["method"] == "pole_placement")
        .filter_map(|d| d["kind"].as_str())
        .collect();
    assert_eq!(placed.len(), 6, "{placed:?}");
}
