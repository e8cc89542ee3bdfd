//! Output files that are never half written and never overwrite an input.
//!
//! * [`OutputFile`] writes into a temporary file beside the target and renames it into place
//!   when done ([`OutputFile::commit`]), so an interrupted run leaves the old file (or none),
//!   never half a file; creating it checks that the target's directory is writable, so a
//!   bad path fails before a run starts, not after it.
//! * [`check_outputs`] refuses an output that names an input (the model file, a file it
//!   includes) or the same file as another output.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// An output file being written: a temporary file beside `path`, renamed onto it by
/// [`commit`](Self::commit). Dropped without a commit, it is removed.
#[derive(Debug)]
pub struct OutputFile {
    path: PathBuf,
    tmp: tempfile::NamedTempFile,
}

fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

impl OutputFile {
    /// Creates the temporary file in `path`'s directory (which must exist and be writable).
    pub fn create(path: &Path) -> io::Result<Self> {
        if path.is_dir() {
            return Err(io::Error::new(io::ErrorKind::IsADirectory, "is a directory"));
        }
        let mut b = tempfile::Builder::new();
        b.prefix(".phs-").suffix(".part");
        // the file ends up where the user asked for it: readable as an ordinary output file
        // (a temporary file is created private), or with the permissions of the file it replaces
        #[cfg(unix)]
        let perms = {
            use std::os::unix::fs::PermissionsExt;
            std::fs::metadata(path).map(|m| m.permissions()).unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644))
        };
        #[cfg(unix)]
        b.permissions(perms);
        let tmp = b.tempfile_in(dir_of(path))?;
        Ok(Self { path: path.to_owned(), tmp })
    }

    /// The target path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A buffered writer into the temporary file.
    pub fn writer(&self) -> io::Result<BufWriter<File>> {
        Ok(BufWriter::new(self.tmp.as_file().try_clone()?))
    }

    /// Renames the temporary file onto the target.
    pub fn commit(self) -> io::Result<()> {
        self.tmp.as_file().sync_all()?;
        self.tmp.persist(&self.path).map(|_| ()).map_err(|e| e.error)
    }
}

/// Writes `bytes` to `path` through an [`OutputFile`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let f = OutputFile::create(path)?;
    {
        let mut w = f.writer()?;
        w.write_all(bytes)?;
        w.flush()?;
    }
    f.commit()
}

/// The absolute, symlink-free form of a path that may not exist yet (its directory must).
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let dir = dir_of(path).canonicalize().unwrap_or_else(|_| dir_of(path).to_owned());
    match path.file_name() {
        Some(name) => dir.join(name),
        None => dir,
    }
}

/// Fails with `"OPTION PATH: why"` when an output (`(option, path)`) names one of `inputs` or
/// the same file as another output.
pub fn check_outputs(outputs: &[(&str, &Path)], inputs: &[PathBuf]) -> Result<(), String> {
    let ins: Vec<PathBuf> = inputs.iter().map(|p| resolved(p)).collect();
    let mut seen: Vec<(PathBuf, &str)> = Vec::new();
    for &(option, path) in outputs {
        let r = resolved(path);
        if let Some((k, (_, input))) = ins.iter().zip(inputs).enumerate().find(|(_, (i, _))| **i == r) {
            let what = if k == 0 { "the model file" } else { "a file the model includes" };
            return Err(format!(
                "{option} {}: that is {what} ({}); choose another output path",
                path.display(),
                input.display()
            ));
        }
        if let Some((_, other)) = seen.iter().find(|(p, _)| *p == r) {
            return Err(format!("{option} {}: the same file as {other}", path.display()));
        }
        seen.push((r, option));
    }
    Ok(())
}
