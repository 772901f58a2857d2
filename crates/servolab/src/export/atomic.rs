//! Writing output files atomically, never over an input by accident.
//!
//! [`write_atomic`] writes to a temporary file beside the target (`.name.tmp-<pid>`), flushes it
//! to disk and renames it over the target, so a reader never sees a half-written file and a
//! failure leaves the old file (or none) in place. [`Overwrite::Refuse`] makes an existing target
//! an error, which is how commands protect files the user did not ask to replace.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// What to do when the target exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overwrite {
    /// Replace it.
    Replace,
    /// Fail with [`Error::OutputExists`].
    Refuse,
}

/// Writes `bytes` to `path` atomically (temporary file + rename).
///
/// ```
/// # let dir = std::env::temp_dir().join(format!("servolab-doc-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// use servolab::export::{write_atomic, Overwrite};
/// let path = dir.join("x.txt");
/// write_atomic(&path, b"one", Overwrite::Replace).unwrap();
/// assert!(write_atomic(&path, b"two", Overwrite::Refuse).is_err());
/// assert_eq!(std::fs::read(&path).unwrap(), b"one");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8], overwrite: Overwrite) -> Result<()> {
    if overwrite == Overwrite::Refuse && path.exists() {
        return Err(Error::OutputExists {
            path: path.to_path_buf(),
        });
    }
    let tmp = temporary_path(path);
    let io = |e: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let result = (|| {
        let mut file = fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failure_leaves_no_temporary_file() {
        let dir = std::env::temp_dir().join(format!("servolab-out-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("no-such-dir").join("x.txt");
        assert!(matches!(
            write_atomic(&missing, b"x", Overwrite::Replace),
            Err(Error::Io { .. })
        ));
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        fs::remove_dir_all(&dir).unwrap();
    }
}
