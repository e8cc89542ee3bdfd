//! Output files that are never half written and never overwrite an input.
//!
//! * [`OutputFile`] writes into a temporary file beside the target and renames it into place
//!   when done ([`OutputFile::commit`]), so an interrupted run leaves the old file (or none),
//!   never half a file; creating it checks that the target's directory is writable, so a
//!   bad path fails before a run starts, not after it. Only a regular file (or a new path) is
//!   replaced that way: a symbolic link is followed to its target, a character device or a
//!   FIFO is written as a stream, anything else is refused; `-` is standard output.
//! * [`check_outputs`] refuses an output that names an input (the model file, a file it
//!   includes) or the same file as another output.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// An output file being written. A regular file (or a new path) is written into a temporary
/// file beside it and renamed onto it by [`commit`](Self::commit) (dropped without a commit,
/// the temporary file is removed). A symbolic link is followed: its target is what is written,
/// the link stays. A character device (`/dev/null`) or a FIFO is written as a stream, in place:
/// a rename would replace the node with a regular file. Anything else (a block device, a
/// socket) is refused.
#[derive(Debug)]
pub struct OutputFile {
    path: PathBuf,
    kind: Kind,
}

#[derive(Debug)]
enum Kind {
    /// Through a temporary file renamed onto `target` (the path with its links followed).
    Atomic { target: PathBuf, tmp: tempfile::NamedTempFile },
    /// Written in place.
    Stream(File),
}

fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// `path` with its symbolic links followed, also when the last one dangles (then the path it
/// names, which the output creates). At most 40 links, as the kernel allows.
fn follow_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_owned();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p)?;
                p = if target.is_absolute() { target } else { dir_of(&p).join(target) };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}

impl OutputFile {
    /// Prepares the output at `path`: the temporary file in the directory of the file it will
    /// replace (which must exist and be writable), or the device or FIFO opened for writing.
    pub fn create(path: &Path) -> io::Result<Self> {
        let target = follow_links(path)?;
        // a directory (or a path written as one) is not a file to write: say what to write
        let example = |dir: &Path| dir.join("…").display().to_string();
        match std::fs::metadata(&target) {
            Ok(m) if m.is_dir() => {
                let message = format!("is a directory: give the path of the file to write ({})", example(path));
                return Err(io::Error::new(io::ErrorKind::IsADirectory, message));
            }
            Ok(m) if !m.is_file() => return Self::stream(path, &target, &m),
            _ => {}
        }
        if path.as_os_str().to_string_lossy().ends_with('/') {
            let message = format!("names a directory (it ends with '/'): give the path of a file ({})", example(path));
            return Err(io::Error::new(io::ErrorKind::InvalidInput, message));
        }
        let mut b = tempfile::Builder::new();
        b.prefix(".phs-").suffix(".part");
        // the file ends up where the user asked for it: readable as an ordinary output file
        // (a temporary file is created private), or with the permissions of the file it replaces
        #[cfg(unix)]
        let perms = {
            use std::os::unix::fs::PermissionsExt;
            std::fs::metadata(&target)
                .map(|m| m.permissions())
                .unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644))
        };
        #[cfg(unix)]
        b.permissions(perms);
        let tmp = b.tempfile_in(dir_of(&target))?;
        if let Ok(mut pending) = PENDING.lock() {
            pending.push((tmp.path().to_owned(), target.clone()));
        }
        Ok(Self { path: path.to_owned(), kind: Kind::Atomic { target, tmp } })
    }

    /// A character device or a FIFO, written in place; anything else that is not a regular
    /// file is refused (replacing it by a rename would destroy it).
    fn stream(path: &Path, target: &Path, m: &std::fs::Metadata) -> io::Result<Self> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            let t = m.file_type();
            if t.is_char_device() || t.is_fifo() {
                let file = std::fs::OpenOptions::new().write(true).open(target)?;
                return Ok(Self { path: path.to_owned(), kind: Kind::Stream(file) });
            }
            let what = if t.is_block_device() {
                "a block device"
            } else if t.is_socket() {
                "a socket"
            } else {
                "not a regular file"
            };
            Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "is {what}: phs writes to a regular file (through a temporary file renamed into place), a character device, a FIFO or - (standard output), and replaces nothing else"
                ),
            ))
        }
        #[cfg(not(unix))]
        {
            let _ = (path, target, m);
            Err(io::Error::new(io::ErrorKind::InvalidInput, "is not a regular file"))
        }
    }

    /// Whether it is written in place (a character device or a FIFO), as it goes, rather than
    /// renamed into place when done.
    pub fn is_stream(&self) -> bool {
        matches!(self.kind, Kind::Stream(_))
    }

    /// The target path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A buffered writer into the temporary file, or into the device or FIFO.
    pub fn writer(&self) -> io::Result<BufWriter<File>> {
        Ok(BufWriter::new(match &self.kind {
            Kind::Atomic { tmp, .. } => tmp.as_file().try_clone()?,
            Kind::Stream(f) => f.try_clone()?,
        }))
    }

    /// Renames the temporary file onto the target (a stream has nothing left to do).
    pub fn commit(self) -> io::Result<()> {
        match self.kind {
            Kind::Atomic { target, tmp } => {
                tmp.as_file().sync_all()?;
                let at = tmp.path().to_owned();
                let r = tmp.persist(&target).map(|_| ()).map_err(|e| e.error);
                if let Ok(mut pending) = PENDING.lock() {
                    pending.retain(|(t, _)| *t != at);
                }
                r
            }
            Kind::Stream(_) => Ok(()),
        }
    }
}

/// The temporary files being written and their targets, for [`rescue_pending`].
static PENDING: std::sync::Mutex<Vec<(PathBuf, PathBuf)>> = std::sync::Mutex::new(Vec::new());

/// Moves every output still being written onto its target, as it is (the rows so far), and
/// says where: what a second Ctrl-C does before the process ends, so that no hidden
/// `.phs-*.part` file is left behind. Returns the targets it wrote.
pub fn rescue_pending() -> Vec<PathBuf> {
    let Ok(mut pending) = PENDING.lock() else { return Vec::new() };
    let mut rescued = Vec::new();
    for (tmp, target) in pending.drain(..) {
        if tmp.exists() && std::fs::rename(&tmp, &target).is_ok() {
            rescued.push(target);
        }
    }
    rescued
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

/// Whether `a` and `b` name the same file (with their links followed; either may not exist yet).
pub fn same_path(a: &Path, b: &Path) -> bool {
    resolved(a) == resolved(b)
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
