//! `servolab data`: describe an identification data file (`info`) or convert it (`convert`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use servolab::data::mat::{MatCompression, MatFile, read_mat, write_seed_mat};
use servolab::data::{
    DataFormat, ExperimentSet, ValueSummary, csv, detect_data_format, load_experiment_file,
    read_file,
};
use servolab::export::{Overwrite, write_atomic};

use crate::args::{DataArgs, DataCommand, DataConvertArgs, DataFileFormat, DataInfoArgs};

pub fn run(args: &DataArgs) -> Result<()> {
    match &args.command {
        DataCommand::Info(a) => info(a),
        DataCommand::Convert(a) => convert(a),
    }
}

fn info(args: &DataInfoArgs) -> Result<()> {
    let path = &args.file;
    let bytes = read_file(path)?;
    let mut text = Vec::new();
    writeln!(text, "file: {}", path.display())?;
    match detect_data_format(path, &bytes)? {
        DataFormat::Mat => {
            let file = read_mat(&bytes)
                .with_context(|| format!("cannot read {} as a MAT-file", path.display()))?;
            write_mat_info(&mut text, &file)?;
            match file.to_experiment_set() {
                Ok(set) => write_experiments(&mut text, &set)?,
                Err(e) => writeln!(text, "experiments: none loaded: {e}")?,
            }
        }
        DataFormat::Csv => {
            let set = csv::read_csv(&bytes)
                .with_context(|| format!("cannot read {} as CSV", path.display()))?;
            writeln!(text, "format: CSV (servolab long format)")?;
            write_experiments(&mut text, &set)?;
        }
    }
    std::io::stdout().lock().write_all(&text)?;
    Ok(())
}

fn write_mat_info(out: &mut impl Write, file: &MatFile) -> Result<()> {
    let order = match file.header.byte_order {
        servolab::data::mat::ByteOrder::LittleEndian => "little-endian",
        servolab::data::mat::ByteOrder::BigEndian => "big-endian",
    };
    writeln!(out, "format: MAT Level-5, {order}")?;
    writeln!(out, "header: {}", file.header.text)?;
    writeln!(out, "variables: {}", file.variables.len())?;
    let mut rows = vec![row(&[
        "name",
        "class",
        "shape",
        "stored as",
        "compressed",
        "min",
        "max",
        "mean",
    ])];
    let mut notes = Vec::new();
    for v in &file.variables {
        let (min, max, mean) = summary_columns(&v.values);
        rows.push(vec![
            v.name.clone(),
            v.class.matlab_name().to_string(),
            v.shape_text(),
            v.storage.mi_name().to_string(),
            if v.compressed { "yes" } else { "no" }.to_string(),
            min,
            max,
            mean,
        ]);
        if let Some(n) = ValueSummary::of(&v.values).map_or(Some(v.values.len()), |s| {
            (s.non_finite > 0).then_some(s.non_finite)
        }) && n > 0
        {
            notes.push(format!("{}: {n} NaN or infinite values", v.name));
        }
        if v.rounded_values > 0 {
            notes.push(format!(
                "{}: {} 64-bit integers beyond 2^53 rounded to the nearest double",
                v.name, v.rounded_values
            ));
        }
    }
    write_table(out, &rows)?;
    for note in notes {
        writeln!(out, "  note: {note}")?;
    }
    writeln!(out, "skipped: {}", file.skipped.len())?;
    for s in &file.skipped {
        let name = if s.name.is_empty() {
            "(no name)"
        } else {
            &s.name
        };
        writeln!(
            out,
            "  {name} ({} {}): {}",
            s.class.matlab_name(),
            s.shape_text(),
            s.reason
        )?;
    }
    Ok(())
}

fn write_experiments(out: &mut impl Write, set: &ExperimentSet) -> Result<()> {
    let names: Vec<&str> = set.experiments().iter().map(|e| e.name()).collect();
    writeln!(
        out,
        "experiments: {} ({}) at T = {} s",
        names.len(),
        names.join(", "),
        set.sample_time_s()
    )?;
    let mut rows = vec![row(&[
        "name", "samples", "u min", "u max", "u mean", "y min", "y max", "y mean",
    ])];
    for e in set.experiments() {
        let (u_min, u_max, u_mean) = summary_columns(e.input_v());
        let (y_min, y_max, y_mean) = summary_columns(e.output_counts());
        rows.push(vec![
            e.name().to_string(),
            e.len().to_string(),
            u_min,
            u_max,
            u_mean,
            y_min,
            y_max,
            y_mean,
        ]);
    }
    write_table(out, &rows)?;
    writeln!(out, "  (u in V, y in counts)")?;
    Ok(())
}

fn row(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|c| c.to_string()).collect()
}

fn write_table(out: &mut impl Write, rows: &[Vec<String>]) -> Result<()> {
    let columns = rows.first().map_or(0, Vec::len);
    let widths: Vec<usize> = (0..columns)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    for r in rows {
        let cells: Vec<String> = r
            .iter()
            .zip(&widths)
            .map(|(cell, &w)| format!("{cell:<w$}"))
            .collect();
        writeln!(out, "  {}", cells.join("  ").trim_end())?;
    }
    Ok(())
}

/// min, max and mean as text; "-" when there is no finite value (never "NaN").
fn summary_columns(values: &[f64]) -> (String, String, String) {
    match ValueSummary::of(values) {
        Some(s) => (number(s.min), number(s.max), number(s.mean)),
        None => ("-".into(), "-".into(), "-".into()),
    }
}

/// Up to 6 decimals, trailing zeros removed; scientific notation for very large or small values.
fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e9).contains(&a) {
        return format!("{x:.6e}");
    }
    let text = format!("{x:.6}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" { "0" } else { text }.to_string()
}

fn convert(args: &DataConvertArgs) -> Result<()> {
    if args.compress && args.to != DataFileFormat::Mat {
        bail!("--compress applies to MAT output only; use it with --to mat");
    }
    let set = load_experiment_file(&args.file)
        .with_context(|| format!("cannot load {}", args.file.display()))?;
    let bytes = match args.to {
        DataFileFormat::Csv => csv::write_csv(&set)?,
        DataFileFormat::Mat => {
            let compression = if args.compress {
                MatCompression::Zlib
            } else {
                MatCompression::None
            };
            write_seed_mat(&set, compression).context(
                "a MAT-file holds one to three of the brief's experiments binary, normal and step",
            )?
        }
    };
    let output = output_path(args)?;
    let overwrite = if args.force {
        Overwrite::Replace
    } else {
        Overwrite::Refuse
    };
    write_atomic(&output, &bytes, overwrite)?;
    let names: Vec<&str> = set.experiments().iter().map(|e| e.name()).collect();
    println!(
        "wrote {} ({}; T = {} s)",
        output.display(),
        names.join(", "),
        set.sample_time_s()
    );
    Ok(())
}

fn output_path(args: &DataConvertArgs) -> Result<PathBuf> {
    let extension = match args.to {
        DataFileFormat::Csv => "csv",
        DataFileFormat::Mat => "mat",
    };
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| args.file.with_extension(extension));
    if same_file(&output, &args.file) {
        bail!(
            "the output {} is the input file; servolab never overwrites its input: pass -o OUT",
            output.display()
        );
    }
    Ok(output)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}
