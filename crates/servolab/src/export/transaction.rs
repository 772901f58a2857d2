//! Writing a whole output folder as one transaction: a reader sees all the old files or all the
//! new ones, and a failed run leaves the folder exactly as it was.
//!
//! [`OutputTransaction::begin`] takes the folder's lock (`.<name>.servolab-lock` beside the
//! folder, an advisory `flock`, so a second run into the same folder fails at once with a clear
//! message and a killed run never leaves a stale lock), removes staging folders left by killed
//! runs, and creates this run's staging folder `.<name>.servolab-staging-<pid>` beside the target,
//! which proves the place writable before any work. [`OutputTransaction::commit`] then
//!
//! 1. refuses an output whose place holds a folder (or whose folder is a file), before writing;
//! 2. fills the staging folder with hard links to (or, where linking fails, copies of) every file
//!    of the current folder that is not an output, so nothing else in the folder changes; stale
//!    temporaries of older versions (`.<file>.tmp-<pid>`) are left out, which cleans them, and
//!    so are the files an earlier commit wrote in the folders the outputs own
//!    ([`OutputTransaction::replacing_folder`]: a run that writes fewer figures leaves none of
//!    the old ones). The folder's [`MANIFEST`], kept by a transaction that owns folders, lists
//!    what servolab wrote there; a file it does not list (a student's own `.m` saved into
//!    `controllers/`) is kept, and named in [`Committed::kept`]. A folder without a manifest
//!    (written before servolab kept one) keeps every file that is not an output;
//! 3. writes every output (and the new manifest) into the staging folder, then flushes them all
//!    to disk together (from several threads: the file system commits concurrent flushes in one
//!    journal transaction, so
//!    a hundred files cost about one flush, not a hundred);
//! 4. swaps the staging folder and the target in one step (Linux `renameat2` with
//!    `RENAME_EXCHANGE`), and removes the old folder, now in the staging place.
//!
//! Any failure before step 4 removes the staging folder, and the folders `begin` created (with
//! the lock file when it is in one of them), and leaves the target untouched. The lock file
//! otherwise stays beside the folder: removing it could let two runs lock two different files. Limits: the guarantee holds against failures of servolab (a full
//! disk, an unwritable place, a kill); a reader that holds an open handle on an old file keeps
//! reading the old file; where the exchange is not supported (not Linux, or a file system without
//! it) the swap is two renames, and for that moment the folder is absent; a folder that is a
//! mount point cannot be swapped (the staging folder would be on another file system) and is
//! refused; hard links mean a file outside servolab's outputs keeps its identity, but a program
//! that writes into the old folder *during* the commit loses that write.
//!
//! ```
//! # let dir = std::env::temp_dir().join(format!("servolab-doc-tx-{}", std::process::id()));
//! # let _ = std::fs::remove_dir_all(&dir);
//! use servolab::export::transaction::OutputTransaction;
//! let target = dir.join("out");
//! let tx = OutputTransaction::begin(&target).unwrap();
//! tx.commit([("a/x.txt".as_ref(), b"new".as_slice())]).unwrap();
//! assert_eq!(std::fs::read(target.join("a/x.txt")).unwrap(), b"new");
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::collections::HashSet;
use std::fs;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// The list of the files servolab wrote in an output folder, kept in the folder: a comment
/// line, then one relative path per line.
pub const MANIFEST: &str = ".servolab-outputs";

/// What a commit did besides writing the outputs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Committed {
    /// The files in the folders the outputs own that servolab did not write, kept as they were
    /// (relative to the target, sorted).
    pub kept: Vec<PathBuf>,
}

/// A transaction on one output folder (module doc). Dropping it without committing removes the
/// staging folder and the folders it created.
#[derive(Debug)]
pub struct OutputTransaction {
    target: PathBuf,
    staging: PathBuf,
    created: Vec<PathBuf>,
    /// Folders (relative to the target) whose old files are not kept.
    replaced: HashSet<PathBuf>,
    lock_path: PathBuf,
    _lock: fs::File,
}

/// A point in [`OutputTransaction::commit`] where a test can make it fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Step {
    /// Before the i-th output is written into the staging folder.
    Write(usize),
    /// After every output is written, before they are flushed to disk.
    Flush,
    /// Before the swap.
    Swap,
}

impl OutputTransaction {
    /// Locks `target`'s place, cleans what killed runs left and creates the staging folder.
    ///
    /// # Errors
    /// [`Error::OutputLocked`] if another run holds the lock; [`Error::Io`] if the place is not
    /// writable or `target` is not a folder name.
    pub fn begin(target: &Path) -> Result<Self> {
        let target = absolute_target(target)?;
        let parent = target
            .parent()
            .map(Path::to_path_buf)
            .ok_or_else(|| Error::Io {
                path: target.clone(),
                message: "cannot write into the root folder; choose a folder below it".into(),
            })?;
        let name = file_name(&target)?;
        let created = create_ancestors(&parent)?;
        let fail = |path: &Path, e: std::io::Error| {
            remove_created(&created);
            io_error(path, e)
        };
        let lock_path = parent.join(format!(".{name}.servolab-lock"));
        let lock = match fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
        {
            Ok(file) => file,
            Err(e) => return Err(fail(&lock_path, e)),
        };
        match lock.try_lock() {
            Ok(()) => {}
            Err(fs::TryLockError::WouldBlock) => {
                return Err(Error::OutputLocked {
                    target,
                    lock: lock_path,
                });
            }
            Err(fs::TryLockError::Error(e)) => return Err(fail(&lock_path, e)),
        }
        remove_stale_staging(&parent, &name);
        let staging = parent.join(format!(".{name}.servolab-staging-{}", std::process::id()));
        if let Err(e) = fs::create_dir(&staging) {
            return Err(fail(&staging, e));
        }
        Ok(OutputTransaction {
            target,
            staging,
            created,
            replaced: HashSet::new(),
            lock_path,
            _lock: lock,
        })
    }

    /// The folder the transaction writes.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The same transaction with `folder` (relative to the target) owned by the outputs: the
    /// commit drops the files an earlier commit wrote there that are not outputs now, and keeps
    /// the others ([`Committed::kept`]).
    pub fn replacing_folder(mut self, folder: impl Into<PathBuf>) -> Self {
        self.replaced.insert(folder.into());
        self
    }

    /// Writes `files` (paths relative to the target) as the new contents of their places and
    /// swaps the folder in (module doc).
    ///
    /// # Errors
    /// [`Error::OutputConflict`] if an output's place holds a folder or a path is not a plain
    /// relative path; [`Error::Io`] on any failure to write. The target is then unchanged.
    pub fn commit<'a>(
        self,
        files: impl IntoIterator<Item = (&'a Path, &'a [u8])>,
    ) -> Result<Committed> {
        let files: Vec<(&Path, &[u8])> = files.into_iter().collect();
        self.commit_with(&files, &mut |_| Ok(()))
    }

    /// [`Self::commit`] with a hook that can fail at each [`Step`] (tests inject failures).
    pub(crate) fn commit_with(
        self,
        files: &[(&Path, &[u8])],
        hook: &mut dyn FnMut(Step) -> std::io::Result<()>,
    ) -> Result<Committed> {
        let outputs = check_outputs(&self.target, files)?;
        // Only a folder with owned folders (a run's) keeps a manifest.
        let keeps_manifest = !self.replaced.is_empty();
        let earlier = if keeps_manifest {
            read_manifest(&self.target.join(MANIFEST))
        } else {
            HashSet::new()
        };
        let owned = |p: &Path| self.replaced.iter().any(|f| p.starts_with(f));
        // Left out of the new folder: the outputs (written anew), the manifest, and what an
        // earlier commit wrote in the owned folders.
        let mut dropped = outputs.clone();
        if keeps_manifest {
            dropped.insert(PathBuf::from(MANIFEST));
        }
        dropped.extend(earlier.iter().filter(|p| owned(p)).cloned());
        let mut kept = Vec::new();
        if self.target.exists() {
            mirror(&self.target, &self.staging, Path::new(""), &dropped)?;
            for folder in &self.replaced {
                files_below(&self.staging, folder, &mut kept);
            }
            kept.sort();
        }
        // Still servolab's: the outputs and the earlier outputs kept (outside the owned folders).
        let mut listed: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
        listed.extend(
            earlier
                .iter()
                .filter(|p| !dropped.contains(*p) && self.staging.join(p).is_file())
                .map(PathBuf::as_path),
        );
        listed.sort();
        let manifest = manifest_text(&listed);
        let files_and_manifest = files
            .iter()
            .copied()
            .chain(keeps_manifest.then_some((Path::new(MANIFEST), manifest.as_bytes())));
        for (index, (relative, bytes)) in files_and_manifest.enumerate() {
            let path = self.staging.join(relative);
            if index < files.len() {
                hook(Step::Write(index)).map_err(|e| io_error(&path, e))?;
            }
            write_unsynced(&path, bytes).map_err(|e| io_error(&path, e))?;
        }
        hook(Step::Flush).map_err(|e| io_error(&self.staging, e))?;
        let staged: Vec<PathBuf> = files
            .iter()
            .map(|(r, _)| self.staging.join(r))
            .chain(keeps_manifest.then(|| self.staging.join(MANIFEST)))
            .collect();
        flush_all(&staged)?;
        hook(Step::Swap).map_err(|e| io_error(&self.target, e))?;
        self.swap()?;
        let _ = fs::remove_dir_all(&self.staging);
        if let Some(parent) = self.target.parent()
            && let Ok(dir) = fs::File::open(parent)
        {
            let _ = dir.sync_all();
        }
        Ok(Committed { kept })
    }

    /// Puts the staging folder in the target's place; the old folder ends in the staging place.
    fn swap(&self) -> Result<()> {
        if !self.target.exists() {
            return fs::rename(&self.staging, &self.target).map_err(|e| io_error(&self.target, e));
        }
        match exchange(&self.staging, &self.target) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::CrossesDevices => Err(Error::Io {
                path: self.target.clone(),
                message: "the folder is a mount point and cannot be replaced as a whole; write \
                          into a folder below it"
                    .into(),
            }),
            Err(_) => self.swap_by_two_renames(),
        }
    }

    fn swap_by_two_renames(&self) -> Result<()> {
        let old = self.staging.with_extension("old");
        fs::rename(&self.target, &old).map_err(|e| io_error(&self.target, e))?;
        if let Err(e) = fs::rename(&self.staging, &self.target) {
            let _ = fs::rename(&old, &self.target);
            return Err(io_error(&self.target, e));
        }
        fs::rename(&old, &self.staging).map_err(|e| io_error(&old, e))
    }
}

impl Drop for OutputTransaction {
    fn drop(&mut self) {
        // After a commit the staging folder is gone already; after a failure it holds only new
        // files and links, so removing it never touches the target.
        let _ = fs::remove_dir_all(&self.staging);
        if !self.target.exists() && !self.created.is_empty() {
            // The lock file sits in a folder this run created: both go.
            let _ = fs::remove_file(&self.lock_path);
            remove_created(&self.created);
        }
    }
}

/// Linux: swap two paths atomically.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(std::io::Error::from)
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

fn io_error(path: &Path, e: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// The target as an absolute path with its symbolic links resolved where it exists.
fn absolute_target(target: &Path) -> Result<PathBuf> {
    if let Ok(real) = fs::canonicalize(target) {
        if !real.is_dir() {
            return Err(Error::Io {
                path: target.to_path_buf(),
                message: "is a file, not a folder; choose a folder for the outputs".into(),
            });
        }
        return Ok(real);
    }
    std::path::absolute(target).map_err(|e| io_error(target, e))
}

fn file_name(target: &Path) -> Result<String> {
    match target.components().next_back() {
        Some(Component::Normal(name)) => Ok(name.to_string_lossy().into_owned()),
        _ => Err(Error::Io {
            path: target.to_path_buf(),
            message: "is not a folder name; give the output folder by name".into(),
        }),
    }
}

/// Creates `dir` and its missing ancestors; returns those it created, outermost first.
fn create_ancestors(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut missing: Vec<PathBuf> = dir
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
        .map(Path::to_path_buf)
        .collect();
    missing.reverse();
    if let Err(e) = fs::create_dir_all(dir) {
        remove_created(&missing);
        return Err(io_error(dir, e));
    }
    Ok(missing)
}

/// Removes the folders a failed run created, innermost first and only while empty.
fn remove_created(created: &[PathBuf]) {
    for dir in created.iter().rev() {
        let _ = fs::remove_dir(dir);
    }
}

/// Staging folders of runs that were killed (the lock is held, so no other run owns one).
fn remove_stale_staging(parent: &Path, name: &str) {
    let prefix = format!(".{name}.servolab-staging-");
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        if entry.file_name().to_string_lossy().starts_with(&prefix) {
            let _ = fs::remove_dir_all(entry.path());
        }
    }
}

/// The outputs' relative paths; refuses a path that is not plain or whose place is a folder.
fn check_outputs(target: &Path, files: &[(&Path, &[u8])]) -> Result<HashSet<PathBuf>> {
    let conflict = |path: &Path, reason: &str| Error::OutputConflict {
        path: target.join(path),
        reason: reason.into(),
    };
    let mut outputs = HashSet::new();
    for (relative, _) in files {
        if relative.as_os_str().is_empty()
            || !relative
                .components()
                .all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(conflict(
                relative,
                "is not a plain relative path inside the folder",
            ));
        }
        let place = target.join(relative);
        if fs::symlink_metadata(&place).is_ok_and(|m| m.is_dir()) {
            return Err(conflict(
                relative,
                "is a folder where servolab writes a file; move it away or choose another \
                 output folder",
            ));
        }
        for ancestor in relative.ancestors().skip(1) {
            if !ancestor.as_os_str().is_empty()
                && fs::symlink_metadata(target.join(ancestor)).is_ok_and(|m| !m.is_dir())
            {
                return Err(conflict(
                    ancestor,
                    "is a file where servolab needs a folder; move it away or choose another \
                     output folder",
                ));
            }
        }
        if !outputs.insert(relative.to_path_buf()) {
            return Err(conflict(relative, "is given twice among the outputs"));
        }
    }
    Ok(outputs)
}

/// Recreates `from/relative` in `to/relative`, without `skipped` (the outputs and the replaced
/// folders) and stale temporaries.
fn mirror(from: &Path, to: &Path, relative: &Path, outputs: &HashSet<PathBuf>) -> Result<()> {
    let source_dir = from.join(relative);
    let entries = fs::read_dir(&source_dir).map_err(|e| io_error(&source_dir, e))?;
    for entry in entries {
        let entry = entry.map_err(|e| io_error(&source_dir, e))?;
        let rel = relative.join(entry.file_name());
        if outputs.contains(&rel) || is_stale_temporary(&entry.file_name().to_string_lossy()) {
            continue;
        }
        let (source, dest) = (from.join(&rel), to.join(&rel));
        let kind = entry.file_type().map_err(|e| io_error(&source, e))?;
        let copied = if kind.is_dir() {
            fs::create_dir(&dest)
                .map_err(|e| io_error(&dest, e))
                .and_then(|()| mirror(from, to, &rel, outputs))
                .and_then(|()| copy_permissions(&source, &dest))
        } else if kind.is_symlink() {
            fs::read_link(&source)
                .and_then(|link| symlink(&link, &dest))
                .map_err(|e| io_error(&dest, e))
        } else {
            fs::hard_link(&source, &dest)
                .or_else(|_| fs::copy(&source, &dest).map(|_| ()))
                .map_err(|e| io_error(&dest, e))
        };
        copied?;
    }
    Ok(())
}

/// The paths an earlier commit listed in `manifest` (none when it is missing or unreadable);
/// lines that are not plain relative paths are ignored.
fn read_manifest(manifest: &Path) -> HashSet<PathBuf> {
    let Ok(text) = fs::read_to_string(manifest) else {
        return HashSet::new();
    };
    text.lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(PathBuf::from)
        .filter(|p| p.components().all(|c| matches!(c, Component::Normal(_))))
        .collect()
}

fn manifest_text(paths: &[&Path]) -> String {
    let mut text = String::from(
        "# The files servolab wrote in this folder. A re-run replaces them; it keeps every \
         other file.\n",
    );
    for p in paths {
        text.push_str(&p.to_string_lossy());
        text.push('\n');
    }
    text
}

/// Every file below `root/relative`, as paths relative to `root`.
fn files_below(root: &Path, relative: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(root.join(relative)) else {
        return;
    };
    for entry in entries.flatten() {
        let rel = relative.join(entry.file_name());
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            files_below(root, &rel, out);
        } else {
            out.push(rel);
        }
    }
}

fn copy_permissions(source: &Path, dest: &Path) -> Result<()> {
    let permissions = fs::metadata(source)
        .map_err(|e| io_error(source, e))?
        .permissions();
    fs::set_permissions(dest, permissions).map_err(|e| io_error(dest, e))
}

#[cfg(unix)]
fn symlink(link: &Path, dest: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(link, dest)
}

#[cfg(not(unix))]
fn symlink(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// A temporary of the per-file atomic writes of a killed run: `.<name>.tmp-<digits>`, or the old
/// writability probe `.servolab-write-test-<digits>`.
fn is_stale_temporary(name: &str) -> bool {
    let digits_after = |prefix_end: Option<usize>, marker: &str| {
        prefix_end.is_some_and(|i| {
            let tail = &name[i + marker.len()..];
            !tail.is_empty() && tail.bytes().all(|b| b.is_ascii_digit())
        })
    };
    (name.starts_with('.') && digits_after(name.rfind(".tmp-"), ".tmp-"))
        || digits_after(
            name.strip_prefix(".servolab-write-test-").map(|_| 0),
            ".servolab-write-test-",
        )
}

fn write_unsynced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(parent) = path.parent() {
        fs::create_dir_all(parent)?;
    }
    fs::File::create(path)?.write_all(bytes)
}

/// Threads that flush the staged files: a flush waits on the disk, not on a core, so more threads
/// than cores pay; eight let the file system gather them into a few journal commits.
const FLUSH_THREADS: usize = 8;

/// Flushes every file to disk, from [`FLUSH_THREADS`] threads taking files in turn; the first
/// failure (in file order) is the error.
fn flush_all(paths: &[PathBuf]) -> Result<()> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let failures = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..FLUSH_THREADS.min(paths.len()) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(path) = paths.get(i) else { break };
                    if let Err(e) = fs::File::open(path).and_then(|f| f.sync_all()) {
                        failures
                            .lock()
                            .unwrap_or_else(|p| p.into_inner())
                            .push((i, e));
                    }
                }
            });
        }
    });
    let mut failures = failures.into_inner().unwrap_or_else(|p| p.into_inner());
    failures.sort_by_key(|(i, _)| *i);
    match failures.into_iter().next() {
        Some((i, e)) => Err(io_error(&paths[i], e)),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("servolab-tx-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Every entry below `dir` (files with their bytes, folders as `None`), hidden ones included.
    fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Option<Vec<u8>>> {
        let mut out = BTreeMap::new();
        let mut stack = vec![dir.to_path_buf()];
        while let Some(d) = stack.pop() {
            for entry in fs::read_dir(&d).unwrap().flatten() {
                let path = entry.path();
                let rel = path.strip_prefix(dir).unwrap().to_path_buf();
                if path.is_dir() {
                    out.insert(rel, None);
                    stack.push(path);
                } else {
                    out.insert(rel, Some(fs::read(&path).unwrap()));
                }
            }
        }
        out
    }

    fn outputs(tag: &[u8]) -> Vec<(PathBuf, Vec<u8>)> {
        [
            "report.html",
            "summary.json",
            "controllers/gslead.m",
            "designs/lead-tuned.json",
        ]
        .into_iter()
        .map(|p| (PathBuf::from(p), [p.as_bytes(), tag].concat()))
        .collect()
    }

    fn commit(
        target: &Path,
        files: &[(PathBuf, Vec<u8>)],
        fail_at: Option<Step>,
    ) -> Result<Committed> {
        let files: Vec<(&Path, &[u8])> = files
            .iter()
            .map(|(p, b)| (p.as_path(), b.as_slice()))
            .collect();
        OutputTransaction::begin(target)?.commit_with(&files, &mut |step| {
            if Some(step) == fail_at {
                Err(std::io::Error::other("injected failure"))
            } else {
                Ok(())
            }
        })
    }

    /// A failure at each write, and at the swap, leaves the folder and its place exactly as they
    /// were (every file's bytes compared); a success replaces the outputs, keeps the user's files
    /// and drops stale temporaries.
    #[test]
    fn a_failed_commit_changes_nothing() {
        let place = scratch("fail");
        let target = place.join("out");
        commit(&target, &outputs(b" old"), None).unwrap();
        fs::write(target.join("notes.txt"), b"mine").unwrap();
        fs::write(target.join("designs/.x.json.tmp-123"), b"stale").unwrap();
        let before = snapshot(&place);
        let steps = (0..4).map(Step::Write).chain([Step::Flush, Step::Swap]);
        for step in steps {
            let err = commit(&target, &outputs(b" new"), Some(step)).unwrap_err();
            assert!(err.to_string().contains("injected failure"), "{err}");
            assert_eq!(snapshot(&place), before, "after a failure at {step:?}");
        }
        commit(&target, &outputs(b" new"), None).unwrap();
        let after = snapshot(&target);
        assert_eq!(after[Path::new("notes.txt")].as_deref(), Some(&b"mine"[..]));
        assert_eq!(
            after[Path::new("summary.json")].as_deref(),
            Some(&b"summary.json new"[..])
        );
        assert!(!after.contains_key(Path::new("designs/.x.json.tmp-123")));
        let hidden: Vec<_> = fs::read_dir(&place)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(hidden.len(), 2, "only the folder and its lock: {hidden:?}");
        fs::remove_dir_all(&place).unwrap();
    }

    /// In a replaced folder, the files an earlier commit wrote go when they are not outputs any
    /// more, and every other file stays and is named; the manifest lists what servolab wrote.
    /// A folder without a manifest keeps every file that is not an output.
    #[test]
    fn a_replaced_folder_drops_only_what_servolab_wrote() {
        let place = scratch("replaced");
        let target = place.join("out");
        let commit_replacing = |files: &[(PathBuf, Vec<u8>)]| {
            let files: Vec<(&Path, &[u8])> = files
                .iter()
                .map(|(p, b)| (p.as_path(), b.as_slice()))
                .collect();
            OutputTransaction::begin(&target)
                .unwrap()
                .replacing_folder("designs")
                .replacing_folder("controllers")
                .commit(files)
                .unwrap()
        };
        let mut first = outputs(b" old");
        first.push(("designs/p-analytic.json".into(), b"an older run's".to_vec()));
        assert_eq!(commit_replacing(&first), Committed::default());
        fs::write(target.join("controllers/mine.m"), b"a student's").unwrap();
        fs::write(target.join("notes.txt"), b"mine").unwrap();
        let committed = commit_replacing(&outputs(b" new"));
        assert_eq!(committed.kept, vec![PathBuf::from("controllers/mine.m")]);
        let after = snapshot(&target);
        assert!(!after.contains_key(Path::new("designs/p-analytic.json")));
        assert_eq!(
            after[Path::new("designs/lead-tuned.json")].as_deref(),
            Some(&b"designs/lead-tuned.json new"[..])
        );
        assert_eq!(
            after[Path::new("controllers/mine.m")].as_deref(),
            Some(&b"a student's"[..])
        );
        assert_eq!(after[Path::new("notes.txt")].as_deref(), Some(&b"mine"[..]));
        let manifest = String::from_utf8(after[Path::new(MANIFEST)].clone().unwrap()).unwrap();
        let listed: Vec<&str> = manifest.lines().filter(|l| !l.starts_with('#')).collect();
        let mut expected: Vec<String> = outputs(b"")
            .into_iter()
            .map(|(p, _)| p.to_string_lossy().into_owned())
            .collect();
        expected.sort();
        assert_eq!(listed, expected);
        // Without the manifest nothing is known to be servolab's: every file stays.
        fs::remove_file(target.join(MANIFEST)).unwrap();
        fs::write(target.join("designs/old.json"), b"unknown").unwrap();
        let committed = commit_replacing(&outputs(b" newer"));
        assert_eq!(
            committed.kept,
            vec![
                PathBuf::from("controllers/mine.m"),
                PathBuf::from("designs/old.json")
            ]
        );
        fs::remove_dir_all(&place).unwrap();
    }

    /// A new folder that fails leaves no folder (nor the parents it created).
    #[test]
    fn a_failed_first_run_leaves_no_folder() {
        let place = scratch("first");
        let target = place.join("a/b/out");
        assert!(commit(&target, &outputs(b""), Some(Step::Write(2))).is_err());
        assert!(!place.join("a/b").exists());
        fs::remove_dir_all(&place).unwrap();
    }

    #[test]
    fn conflicts_locks_and_stale_staging() {
        let place = scratch("conflict");
        let target = place.join("out");
        fs::create_dir_all(target.join("summary.json/x")).unwrap();
        let err = commit(&target, &outputs(b""), None).unwrap_err();
        assert!(matches!(err, Error::OutputConflict { .. }), "{err}");
        assert!(
            err.to_string()
                .contains("is a folder where servolab writes a file")
        );
        assert!(target.join("summary.json/x").is_dir());
        fs::remove_dir_all(target.join("summary.json")).unwrap();
        fs::write(target.join("designs"), b"a file").unwrap();
        let err = commit(&target, &outputs(b""), None).unwrap_err();
        assert!(
            err.to_string()
                .contains("is a file where servolab needs a folder")
        );
        fs::remove_file(target.join("designs")).unwrap();
        // A killed run's staging folder goes; a second transaction meanwhile is refused.
        fs::create_dir_all(place.join(".out.servolab-staging-999999/x")).unwrap();
        let first = OutputTransaction::begin(&target).unwrap();
        assert!(!place.join(".out.servolab-staging-999999").exists());
        let second = OutputTransaction::begin(&target).unwrap_err();
        assert!(matches!(second, Error::OutputLocked { .. }), "{second}");
        drop(first);
        commit(&target, &outputs(b""), None).unwrap();
        fs::remove_dir_all(&place).unwrap();
    }

    #[test]
    fn stale_temporary_names() {
        assert!(is_stale_temporary(".report.html.tmp-4242"));
        assert!(is_stale_temporary(".servolab-write-test-17"));
        assert!(!is_stale_temporary("report.html.tmp-4242"));
        assert!(!is_stale_temporary(".report.html.tmp-"));
        assert!(!is_stale_temporary(".notes.tmp-x1"));
    }
}
