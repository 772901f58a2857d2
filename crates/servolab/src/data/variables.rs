//! Which of a MAT-file's variables hold the seed's roles: a map from the seed's names (`T`,
//! `ub`, `yb`, `kb`, `tb`, … `ys`) to the names the file uses, so a file with `u1`, `y1` and
//! `time` reads as the binary experiment with `ub = "u1", yb = "y1", tb = "time"`.
//!
//! Every role the map does not name keeps its seed name. An experiment (binary, normal, step)
//! is read when the file holds both its input and its output; its index and time variables are
//! optional (k = 0, 1, … and t = k·T when absent), and so is `T` when a time variable is there
//! (T = t(1) − t(0)). One to three experiments may be present.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::SEED_SETS;
use crate::error::{Error, Result};

/// The seed's variable names a map may rename: `T` and the 12 of the three experiments.
pub const SEED_NAMES: [&str; 13] = [
    "T", "kb", "kn", "ks", "tb", "tn", "ts", "ub", "un", "us", "yb", "yn", "ys",
];

/// Seed name → the file's name (module doc). Empty: the seed's own names.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct VariableMap(BTreeMap<String, String>);

impl VariableMap {
    /// Builds a map from `(seed name, file name)` pairs, refusing unknown seed names, a seed
    /// name given twice, a file name used for two roles and names that are empty.
    ///
    /// ```
    /// use servolab::data::VariableMap;
    /// let map = VariableMap::new([("ub", "u1"), ("yb", "y1")]).unwrap();
    /// assert_eq!((map.file_name("ub"), map.file_name("ys")), ("u1", "ys"));
    /// assert!(VariableMap::new([("u", "u1")]).unwrap_err().to_string().contains("ub"));
    /// ```
    pub fn new<'a>(pairs: impl IntoIterator<Item = (&'a str, &'a str)>) -> Result<Self> {
        let mut map = BTreeMap::new();
        for (seed, file) in pairs {
            let (seed, file) = (seed.trim(), file.trim());
            if !SEED_NAMES.contains(&seed) {
                return Err(bad(format!(
                    "'{seed}' is not one of the seed's names; map one of {} to your file's \
                     variable, e.g. ub = \"u1\"",
                    SEED_NAMES.join(" ")
                )));
            }
            if file.is_empty() {
                return Err(bad(format!("'{seed}' is mapped to an empty name")));
            }
            if map.insert(seed.to_string(), file.to_string()).is_some() {
                return Err(bad(format!("'{seed}' is mapped twice")));
            }
        }
        let mut used: Vec<&String> = map.values().collect();
        used.sort();
        if let Some(w) = used.windows(2).find(|w| w[0] == w[1]) {
            return Err(bad(format!(
                "the file's variable '{}' is mapped to two roles; each role needs its own",
                w[0]
            )));
        }
        Ok(VariableMap(map))
    }

    /// Parses `seed=file` pairs separated by commas, e.g. `ub=u1,yb=y1,tb=time`.
    ///
    /// ```
    /// use servolab::data::VariableMap;
    /// let map = VariableMap::parse("ub=u1, yb=y1").unwrap();
    /// assert_eq!(map.file_name("yb"), "y1");
    /// assert!(VariableMap::parse("ub").is_err());
    /// ```
    pub fn parse(spec: &str) -> Result<Self> {
        let pairs = spec
            .split(',')
            .filter(|p| !p.trim().is_empty())
            .map(|p| {
                p.split_once('=').ok_or_else(|| {
                    bad(format!(
                        "'{}' is not of the form seed=file (e.g. ub=u1)",
                        p.trim()
                    ))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Self::new(pairs)
    }

    /// Checks a map read from a configuration (the same rules as [`VariableMap::new`]).
    pub fn validated(self) -> Result<Self> {
        Self::new(self.0.iter().map(|(s, f)| (s.as_str(), f.as_str())))
    }

    /// The file's name for the seed role `seed` (the seed name itself when not mapped).
    pub fn file_name<'a>(&'a self, seed: &'a str) -> &'a str {
        self.0.get(seed).map_or(seed, String::as_str)
    }

    /// No role is renamed.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The pairs in words, `ub = u1, yb = y1` (for messages).
    pub fn describe(&self) -> String {
        self.0
            .iter()
            .map(|(s, f)| format!("{s} = {f}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The file names of each experiment's input and output, in the seed's order.
    pub(crate) fn experiment_names(&self) -> impl Iterator<Item = (&str, &str)> + '_ {
        SEED_SETS
            .iter()
            .map(|s| (self.file_name(s.input), self.file_name(s.output)))
    }
}

fn bad(reason: String) -> Error {
    Error::InvalidVariableMap { reason }
}
