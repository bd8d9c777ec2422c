//! File plumbing shared by every command: atomic writes and round-trip number formatting.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The folder a file at `path` goes in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Temporary files being written, removed by [`remove_temporaries`] (the CLI calls it on
/// SIGINT and SIGTERM, so an interrupted write leaves nothing behind).
static LIVE: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes every temporary file still being written (for a signal handler before exiting).
pub fn remove_temporaries() {
    for p in live().drain(..) {
        let _ = std::fs::remove_file(p);
    }
}

/// Where a write to `path` lands: `path` itself, or the file a symbolic link at `path` points
/// to (followed through up to 40 links, relative links from their own folder).
fn resolve_links(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(&p).map_err(|e| Error::io(path, e))?;
                p = if target.is_absolute() {
                    target
                } else {
                    folder_of(&p).join(target)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::io(path, "too many levels of symbolic links"))
}

/// An exclusively created temporary file with an unpredictable name in `dir`, registered for
/// removal on a signal; removed when dropped unless persisted.
pub struct Temporary {
    file: Option<tempfile::NamedTempFile>,
}

impl Temporary {
    /// Creates one in `dir` with the file-name `suffix` (`.png` for a chart).
    pub fn new_in(dir: &Path, suffix: &str) -> std::io::Result<Temporary> {
        let mut builder = tempfile::Builder::new();
        builder.prefix(".normfit-").suffix(suffix);
        // An output file gets the usual mode, 0666 less the umask (tempfile's default is 0600).
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let file = builder.tempfile_in(dir)?;
        live().push(file.path().to_path_buf());
        Ok(Temporary { file: Some(file) })
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        self.file.as_ref().map_or(Path::new(""), |f| f.path())
    }

    /// The open file.
    pub fn as_file_mut(&mut self) -> Option<&mut std::fs::File> {
        self.file.as_mut().map(|f| f.as_file_mut())
    }

    /// Flushes it to disk and renames it over `target`.
    pub fn persist(mut self, target: &Path) -> std::io::Result<()> {
        let Some(file) = self.file.take() else {
            return Err(std::io::Error::other("already persisted"));
        };
        let tmp = file.path().to_path_buf();
        let result = file
            .as_file()
            .sync_all()
            .and_then(|()| file.persist(target).map(drop).map_err(|e| e.error));
        live().retain(|p| p != &tmp);
        result
    }
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if let Some(f) = self.file.take() {
            live().retain(|p| p != f.path());
        }
    }
}

/// How an output path is written.
enum Target {
    /// A regular file (or none yet): atomically, by rename over it.
    File(PathBuf),
    /// A device, FIFO or socket: written through in place, as shell redirection would.
    Through(PathBuf),
}

/// The one check of an output path: a folder is refused; a symbolic link is followed (its
/// target is replaced, never the link itself); a device or FIFO is written through.
fn target(path: &Path) -> Result<Target> {
    if path.as_os_str().is_empty() || path.file_name().is_none() {
        return Err(Error::io(path, "has no file name"));
    }
    let real = resolve_links(path)?;
    match std::fs::metadata(&real) {
        Ok(m) if m.is_dir() => Err(Error::io(path, "is a directory, expected a file path")),
        Ok(m) if !m.is_file() => Ok(Target::Through(real)),
        _ => {
            if real.file_name().is_none() {
                return Err(Error::io(path, "has no file name"));
            }
            Ok(Target::File(real))
        }
    }
}

/// Writes `bytes` to `path` atomically: an exclusively created temporary file with an
/// unpredictable name beside the target, flushed to disk, then renamed over it, so a reader
/// never sees a half-written file; the temporary is removed on every failure path. A symbolic
/// link is followed and its target replaced; a device or FIFO is written through; a folder is
/// refused. The one writer of every output file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let fail = |e: std::io::Error| Error::io(path, format!("cannot write: {e}"));
    match target(path)? {
        Target::Through(dev) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(&dev)
                .map_err(fail)?;
            f.write_all(bytes).map_err(fail)
        }
        Target::File(real) => {
            let mut tmp = Temporary::new_in(folder_of(&real), ".tmp").map_err(fail)?;
            // A replaced file keeps its permissions.
            if let Ok(m) = std::fs::metadata(&real) {
                let _ = std::fs::set_permissions(tmp.path(), m.permissions());
            }
            match tmp.as_file_mut() {
                Some(f) => f.write_all(bytes).map_err(fail)?,
                None => return Err(fail(std::io::Error::other("no temporary file"))),
            }
            tmp.persist(&real).map_err(fail)
        }
    }
}

/// Writes a file at `path` atomically through `draw`, which is given a temporary path in the
/// target's folder to write (for libraries that write files by name, such as chart backends).
pub fn write_atomic_with(
    path: &Path,
    suffix: &str,
    draw: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let fail = |e: std::io::Error| Error::io(path, format!("cannot write: {e}"));
    let real = match target(path)? {
        Target::File(real) => real,
        Target::Through(_) => {
            return Err(Error::io(path, "is a device or FIFO, expected a file path"));
        }
    };
    let tmp = Temporary::new_in(folder_of(&real), suffix).map_err(fail)?;
    if let Ok(m) = std::fs::metadata(&real) {
        let _ = std::fs::set_permissions(tmp.path(), m.permissions());
    }
    draw(tmp.path())?;
    tmp.persist(&real).map_err(fail)
}

/// Fails at once unless a file can be written at `path`: its folder exists and takes a new
/// file (checked by creating and removing an exclusive temporary there), and `path` is not a
/// folder. Commands call it before long work.
pub fn check_writable(path: &Path) -> Result<()> {
    match target(path)? {
        // Not opened: opening a FIFO blocks until a reader comes, and closing it would hand that
        // reader an early end of file. Its write reports any failure.
        Target::Through(_) => Ok(()),
        Target::File(real) => {
            let dir = folder_of(&real);
            if !dir.is_dir() {
                return Err(Error::io(path, "cannot write: its folder does not exist"));
            }
            Temporary::new_in(dir, ".tmp")
                .map(drop)
                .map_err(|e| Error::io(path, format!("cannot write: {e}")))
        }
    }
}

/// Opens a file for reading; a folder, a FIFO or a socket is a typed error at once (opening a
/// FIFO would wait for a writer forever).
pub fn open_for_reading(path: &Path) -> Result<std::fs::File> {
    let m = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if m.is_dir() {
        return Err(Error::io(path, "is a directory, expected a file"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = m.file_type();
        if t.is_fifo() || t.is_socket() {
            return Err(Error::io(
                path,
                "is a FIFO or a socket: normfit reads regular files",
            ));
        }
    }
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// Reads a text file of at most `max_bytes` (a larger one, or one that is not UTF-8, is an
/// error naming the file).
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String> {
    use std::io::Read;
    let f = open_for_reading(path)?;
    let mut buf = Vec::new();
    f.take(max_bytes + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Error::io(path, e))?;
    if buf.len() as u64 > max_bytes {
        return Err(Error::io(
            path,
            format!("larger than the {} MiB allowed", max_bytes >> 20),
        ));
    }
    String::from_utf8(buf).map_err(|_| Error::io(path, "is not UTF-8 text"))
}

/// The CSV text of a header and rows, through the csv crate (fields quoted where needed).
pub fn csv_text<S: AsRef<str>>(header: &[&str], rows: &[Vec<S>]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let err = |e: csv::Error| Error::data("csv", e);
    w.write_record(header).map_err(err)?;
    for r in rows {
        w.write_record(r.iter().map(AsRef::as_ref)).map_err(err)?;
    }
    let bytes = w.into_inner().map_err(|e| Error::data("csv", e.error()))?;
    String::from_utf8(bytes).map_err(|e| Error::data("csv", e))
}

/// How old a `.normfit-*` temporary must be before [`FolderWriter`] takes it for a leftover of
/// a killed writer and removes it (a live writer's temporary is seconds old).
pub const STALE_TEMPORARY: std::time::Duration = std::time::Duration::from_secs(3600);

/// One writer's hold on an output folder (`normfit report --out`): an advisory lock on the
/// folder itself, released when the writer ends, however it ends (`kill -9` included). While it
/// is held a second writer is refused, so two reports never leave one folder mixed. Taking it
/// removes the `.normfit-*` temporaries a killed writer left there ([`STALE_TEMPORARY`]).
#[derive(Debug)]
pub struct FolderWriter {
    _lock: std::fs::File,
}

impl FolderWriter {
    /// Creates `dir` if needed and holds it; a typed error if another writer holds it.
    pub fn hold(dir: &Path) -> Result<FolderWriter> {
        ensure_dir(dir)?;
        let lock = std::fs::File::open(dir)
            .map_err(|e| Error::io(dir, format!("cannot open the folder: {e}")))?;
        match lock.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(Error::io(
                    dir,
                    "another normfit is writing a report into this folder: wait for it, or write this one elsewhere",
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(Error::io(dir, format!("cannot lock the folder: {e}")));
            }
        }
        remove_stale_temporaries(dir);
        Ok(FolderWriter { _lock: lock })
    }
}

/// Removes the `.normfit-*` regular files of `dir` older than [`STALE_TEMPORARY`] (what a killed
/// writer leaves); what it cannot remove it leaves.
pub fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        if !name.to_string_lossy().starts_with(".normfit-") {
            continue;
        }
        let Ok(meta) = e.metadata() else { continue };
        let old = meta
            .modified()
            .ok()
            .and_then(|m| m.elapsed().ok())
            .is_some_and(|age| age >= STALE_TEMPORARY);
        if meta.file_type().is_file() && old {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Creates `dir` (and its parents) for output; an existing regular file there is an error.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::io(dir, "exists and is not a directory"));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, format!("cannot create: {e}")))
}

pub use normfit_gp::text::{NumberOrText, fmt_f64, nullable_f64, short, stderr_text};

/// `eprintln!` that cannot panic ([`stderr_text`]).
#[macro_export]
macro_rules! say_err {
    ($($t:tt)*) => {
        $crate::io::stderr_text(&(format!($($t)*) + "\n"))
    };
}

/// serde for an `f64` that may not be finite: a JSON number, or the strings `"NaN"`, `"inf"`,
/// `"-inf"` (what Python's `float()` reads).
pub mod finite_or_text {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes a number, or its text when not finite.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_str(&super::fmt_f64(*v))
        }
    }

    /// Reads a number or `"NaN"`, `"inf"`, `"-inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        use super::NumberOrText;
        match NumberOrText::deserialize(d)? {
            NumberOrText::Num(v) => Ok(v),
            NumberOrText::Text(t) => match t.as_str() {
                "NaN" | "nan" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => Err(serde::de::Error::custom(format!(
                    "'{}' is not a number",
                    super::short(&t)
                ))),
            },
        }
    }

    /// The same for an optional value (`null` is `None`).
    pub mod option {
        use serde::{Deserialize, Deserializer, Serializer};

        /// Writes `null`, a number, or its text when not finite.
        pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
            match v {
                Some(v) => super::serialize(v, s),
                None => s.serialize_none(),
            }
        }

        /// Reads `null`, a number or `"NaN"`, `"inf"`, `"-inf"`.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            #[derive(Deserialize)]
            struct Wrap(#[serde(with = "super")] f64);
            Ok(Option::<Wrap>::deserialize(d)?.map(|w| w.0))
        }
    }
}

/// A number from text as every input reads one: `None` for text that is not a number, or a
/// nonzero number below the smallest f64 (`1e-400` would otherwise read as 0, silently).
pub fn parse_number(text: &str) -> Option<f64> {
    let t = text.trim();
    let v: f64 = t.parse().ok()?;
    let mantissa = t.split(['e', 'E']).next().unwrap_or("");
    let nonzero = mantissa.chars().any(|c| ('1'..='9').contains(&c));
    (v != 0.0 || !nonzero).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formatting_round_trips() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-300,
            6.02e23,
            -2.5e-7,
            123456.789,
            1.0 - 1e-9,
        ] {
            let s = fmt_f64(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(fmt_f64(0.1), "0.1");
        assert_eq!(fmt_f64(1e-300), "1e-300");
    }

    #[test]
    fn atomic_write_replaces_and_cleans_up() {
        let dir = std::env::temp_dir().join(format!("normfit-io-{}", std::process::id()));
        ensure_dir(&dir).unwrap();
        let p = dir.join("x.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        assert!(write_atomic(&dir.join("no/such/dir/x"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
