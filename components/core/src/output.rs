//! The one way torsion writes a file: [`OutFile`].
//!
//! Every writer (the runner's CSVs, tables, figures and logs, `torsion simulate`, `merge`,
//! the FMU and SSP exporters) goes through here, so one rule holds everywhere: **torsion never
//! writes over a file it did not write.** A target is
//! - absent: written;
//! - a regular file: replaced only when [`Replace`] says it is ours — listed in the
//!   [`MANIFEST`] of its folder (the runner, `simulate` and `merge` keep one), or an archive
//!   carrying torsion's [`ARCHIVE_COMMENT`] (the exported FMUs and SSPs);
//! - a symbolic link, folder, FIFO, device or socket: refused (never written through, never
//!   replaced, never opened — a FIFO would block).
//!
//! The bytes go to a hidden partial file `.<name>.<pid>-<n>.partial` next to the target,
//! created exclusively (`create_new`: never through a planted link), and are renamed over the
//! target by [`OutFile::commit`]; an `OutFile` dropped uncommitted (an error on the way)
//! removes its partial file, so none is ever left behind.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Name of the manifest torsion keeps in every output folder it writes to: the files it wrote
/// there, one name a line. Only the files it lists are ever removed or replaced.
pub const MANIFEST: &str = ".torsion-manifest";

/// The zip archive comment of every FMU and SSP torsion exports: an existing file at the
/// exporter's target that ends with it is a file torsion wrote and may be replaced.
pub const ARCHIVE_COMMENT: &str = "written by torsion";

/// Which existing regular file at the target may be replaced (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Replace {
    /// None: the target must not exist.
    Nothing,
    /// A file the [`MANIFEST`] of the target's folder lists.
    Listed,
    /// A listed file, or a zip archive whose comment is [`ARCHIVE_COMMENT`].
    ListedOrArchive,
    /// Any regular file (torsion's own bookkeeping files: the manifest, caches).
    Regular,
}

/// Why a file was not written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A regular file that is not ours ([`Replace`]).
    #[error("{path} exists and was not written by torsion (it is not in {MANIFEST}{archive}); it is left alone: move it or choose another output path")]
    Foreign {
        /// The existing file.
        path: String,
        /// ` nor an archive torsion wrote` where an archive would have been replaced.
        archive: &'static str,
    },
    /// Not a regular file: a link, folder, FIFO, device or socket.
    #[error("{path} is {what}, not a regular file; torsion writes only files it created and never through or over {what}: choose another output path")]
    NotRegular {
        /// The path.
        path: String,
        /// `a symbolic link`, `a folder`, `a FIFO (named pipe)`, `a device`, `a socket`.
        what: &'static str,
    },
    /// A folder that should hold the output is not a folder.
    #[error("{path} is {what}, not a folder: give a folder to write into")]
    NotFolder {
        /// The path.
        path: String,
        /// What it is instead (`a file`, `a symbolic link`, ...).
        what: &'static str,
    },
    /// A path without a file name (`/`, `..`).
    #[error("{path}: not a file path (it has no file name)")]
    NoName {
        /// The path.
        path: String,
    },
    /// The system refused an operation.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        /// The path.
        path: String,
        /// What was tried (`create the folder`, `write`, `move the partial file into place`, ...).
        action: &'static str,
        /// The underlying error.
        source: std::io::Error,
    },
}

impl From<OutputError> for std::io::Error {
    fn from(e: OutputError) -> Self {
        let kind = match &e {
            OutputError::Io { source, .. } => source.kind(),
            OutputError::Foreign { .. } => std::io::ErrorKind::AlreadyExists,
            _ => std::io::ErrorKind::InvalidInput,
        };
        std::io::Error::new(kind, e.to_string())
    }
}

fn io_err<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> OutputError + 'a {
    move |source| OutputError::Io { path: path.display().to_string(), action, source }
}

/// What a non-regular file is, in words (`None` for a regular file).
pub fn kind_of(ft: std::fs::FileType) -> Option<&'static str> {
    if ft.is_file() {
        return None;
    }
    if ft.is_symlink() {
        return Some("a symbolic link");
    }
    if ft.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if ft.is_char_device() || ft.is_block_device() {
            return Some("a device");
        }
        if ft.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// The folder of `path` (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Check that `path` may be written under `replace` (module doc), without writing.
pub fn check_target(path: &Path, replace: Replace) -> Result<(), OutputError> {
    let shown = || path.display().to_string();
    let name = path.file_name().ok_or_else(|| OutputError::NoName { path: shown() })?;
    let m = match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err(path, "inspect the target")(e)),
        Ok(m) => m,
    };
    if let Some(what) = kind_of(m.file_type()) {
        return Err(OutputError::NotRegular { path: shown(), what });
    }
    let listed = || read_manifest(&folder_of(path)).iter().any(|n| std::ffi::OsStr::new(n) == name);
    let ours = match replace {
        Replace::Nothing => false,
        Replace::Listed => listed(),
        Replace::ListedOrArchive => listed() || is_torsion_archive(path),
        Replace::Regular => true,
    };
    if ours {
        return Ok(());
    }
    let archive = if replace == Replace::ListedOrArchive { " nor an archive torsion wrote" } else { "" };
    Err(OutputError::Foreign { path: shown(), archive })
}

/// Create the folder `dir` (and its parents) unless it exists; refuse a `dir` that is a file
/// or anything else but a folder (its message names what it is). A link to a folder is taken
/// (a user's `--out` may be one); a folder torsion creates itself inside an output folder
/// (the runner's `DIR/<stem>/`) is checked with [`own_dir`].
pub fn output_dir(dir: &Path) -> Result<(), OutputError> {
    match std::fs::symlink_metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(m) if m.file_type().is_symlink() && dir.is_dir() => Ok(()),
        Ok(m) => Err(OutputError::NotFolder {
            path: dir.display().to_string(),
            what: kind_of(m.file_type()).unwrap_or("a file"),
        }),
        Err(_) => {
            if let Some(p) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
                if !p.exists() {
                    output_dir(p)?;
                }
            }
            match std::fs::create_dir(dir) {
                Ok(()) => Ok(()),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => Ok(()),
                Err(e) => Err(io_err(dir, "create the folder")(e)),
            }
        }
    }
}

/// [`output_dir`] for a folder torsion names inside an output folder (the runner's
/// `DIR/<stem>/`): a symbolic link there is refused (it would lead the writes elsewhere).
pub fn own_dir(dir: &Path) -> Result<(), OutputError> {
    if let Ok(m) = std::fs::symlink_metadata(dir) {
        if m.file_type().is_symlink() {
            return Err(OutputError::NotFolder { path: dir.display().to_string(), what: "a symbolic link" });
        }
    }
    output_dir(dir)
}

/// A zip archive whose comment is [`ARCHIVE_COMMENT`] (read from the file's last bytes: the
/// comment ends a zip file, after its 2-byte length).
pub fn is_torsion_archive(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let c = ARCHIVE_COMMENT.as_bytes();
    let tail = c.len() as u64 + 2;
    let Ok(mut f) = File::open(path) else { return false };
    if f.seek(SeekFrom::End(-(tail as i64))).is_err() {
        return false;
    }
    let mut b = vec![0u8; tail as usize];
    f.read_exact(&mut b).is_ok() && b[..2] == (c.len() as u16).to_le_bytes() && &b[2..] == c
}

/// The file names (no folders, no hidden names) listed in `dir`'s [`MANIFEST`].
pub fn read_manifest(dir: &Path) -> Vec<String> {
    let p = dir.join(MANIFEST);
    if std::fs::symlink_metadata(&p).map_or(true, |m| !m.is_file()) {
        return Vec::new();
    }
    std::fs::read_to_string(p)
        .map(|t| {
            t.lines()
                .map(str::trim)
                .filter(|n| !n.is_empty() && !n.starts_with('.') && !n.starts_with('#') && !n.contains(['/', '\\']))
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// Write `dir`'s [`MANIFEST`]: exactly the names in `names`.
pub fn write_manifest(dir: &Path, names: &[String]) -> Result<(), OutputError> {
    let mut text = String::from("# files written by torsion; only these are removed or overwritten by the next run\n");
    for n in names {
        text.push_str(n);
        text.push('\n');
    }
    write_bytes(&dir.join(MANIFEST), Replace::Regular, text.as_bytes()).map(|_| ())
}

/// Add `names` to `dir`'s [`MANIFEST`] (those listed stay listed).
pub fn add_to_manifest(dir: &Path, names: &[String]) -> Result<(), OutputError> {
    let mut all = read_manifest(dir);
    for n in names {
        if !all.contains(n) {
            all.push(n.clone());
        }
    }
    write_manifest(dir, &all)
}

/// Write `bytes` to `path` through an [`OutFile`]; the bytes written.
pub fn write_bytes(path: &Path, replace: Replace, bytes: &[u8]) -> Result<u64, OutputError> {
    let mut f = OutFile::create(path, replace)?;
    f.write_all(bytes).map_err(io_err(path, "write"))?;
    f.commit()
}

/// A file being written (module doc): a [`Write`] into the partial file, renamed over the
/// target by [`OutFile::commit`]; dropped uncommitted, the partial file is removed.
#[derive(Debug)]
pub struct OutFile {
    target: PathBuf,
    tmp: PathBuf,
    w: Option<BufWriter<File>>,
    replace: Replace,
    bytes: u64,
}

impl OutFile {
    /// Check `target` ([`check_target`]), create its folder ([`output_dir`]) and an exclusive
    /// partial file next to it.
    pub fn create(target: &Path, replace: Replace) -> Result<OutFile, OutputError> {
        static N: AtomicU64 = AtomicU64::new(0);
        check_target(target, replace)?;
        let dir = folder_of(target);
        output_dir(&dir)?;
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        loop {
            let tmp = dir.join(format!(".{name}.{}-{}.partial", std::process::id(), N.fetch_add(1, Ordering::Relaxed)));
            match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
                Ok(f) => {
                    return Ok(OutFile {
                        target: target.to_path_buf(),
                        tmp,
                        w: Some(BufWriter::with_capacity(1 << 16, f)),
                        replace,
                        bytes: 0,
                    })
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(io_err(target, "create the partial file next to it")(e)),
            }
        }
    }

    /// The target path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Bytes written so far (through [`Write`]).
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Flush, check the target again and rename the partial file over it; the file's length.
    pub fn commit(mut self) -> Result<u64, OutputError> {
        let Some(w) = self.w.take() else { return Ok(self.bytes) };
        let f = w.into_inner().map_err(|e| io_err(&self.target, "write")(e.into_error()))?;
        self.bytes = f.metadata().map_or(self.bytes, |m| m.len());
        drop(f);
        check_target(&self.target, self.replace)?;
        std::fs::rename(&self.tmp, &self.target).map_err(io_err(&self.target, "move the partial file into place"))?;
        self.tmp = PathBuf::new();
        Ok(self.bytes)
    }
}

impl Write for OutFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let w = self.w.as_mut().ok_or_else(|| std::io::Error::other("the file is committed"))?;
        let n = w.write(buf)?;
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

/// Seeking (a zip writer's directory) flushes the buffer; [`OutFile::bytes`] then counts
/// the bytes written, not the file's length ([`OutFile::commit`] returns the length).
impl std::io::Seek for OutFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        let w = self.w.as_mut().ok_or_else(|| std::io::Error::other("the file is committed"))?;
        w.seek(pos)
    }
}

impl Drop for OutFile {
    fn drop(&mut self) {
        self.w.take();
        if !self.tmp.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Refuse to open `path` for reading unless it is a regular file (following links): a FIFO
/// or a device would block or never end. `what` names the reader in the message.
pub fn check_regular(path: &Path) -> Result<std::fs::Metadata, std::io::Error> {
    let m = std::fs::metadata(path)?;
    match kind_of(m.file_type()) {
        None => Ok(m),
        Some(what) => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("it is {what}, not a regular file (torsion reads only regular files)"),
        )),
    }
}

/// Largest text file torsion reads whole (a description, a script, a CSV table): 256 MiB.
pub const MAX_READ_BYTES: u64 = 256 << 20;

/// Most entries an archive torsion reads (an FMU, an SSP) may have.
pub const MAX_ARCHIVE_ENTRIES: usize = 10_000;
/// Largest uncompressed entry of an archive torsion reads or unpacks (bytes): 1 GiB.
pub const MAX_ENTRY_BYTES: u64 = 1 << 30;
/// Largest archive file (an FMU, an SSP) torsion reads, and the most bytes it unpacks from
/// one archive (bytes): 2 GiB.
pub const MAX_ARCHIVE_BYTES: u64 = 2 << 30;

/// The file `name` (a relative path as an archive or a description writes it) inside the
/// folder `dir`: refused when absolute, when a `..` leaves the folder, when a symbolic link
/// leads out of it, or when it is not a regular file. `Ok(None)` when it does not exist.
pub fn resolve_inside(dir: &Path, name: &str) -> Result<Option<PathBuf>, String> {
    let p = Path::new(name);
    if p.is_absolute() || p.has_root() {
        return Err(format!(
            "'{}' is an absolute path; only files inside {} may be referenced",
            clip(name),
            dir.display()
        ));
    }
    let root = dir.canonicalize().map_err(|e| format!("{}: {e}", dir.display()))?;
    let joined = root.join(p);
    let full = match joined.canonicalize() {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if p.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
                return Err(format!("'{}' leaves the folder {}", clip(name), dir.display()));
            }
            return Ok(None);
        }
        Err(e) => return Err(format!("'{}': {e}", clip(name))),
    };
    if !full.starts_with(&root) {
        return Err(format!(
            "'{}' is {}, outside the folder {} (through '..' or a symbolic link); only files inside it may be referenced",
            clip(name),
            full.display(),
            dir.display()
        ));
    }
    check_regular(&full).map_err(|e| format!("'{}': {e}", clip(name)))?;
    Ok(Some(full))
}

fn clip(s: &str) -> String {
    crate::fmt::clip_text(s, crate::fmt::MAX_ECHO_CHARS)
}

/// Read `path` whole, refusing what is not a regular file ([`check_regular`]: a FIFO would
/// block forever) and a file over `max_bytes` (the bound is in the message; the read stops
/// there even when the file grows).
pub fn read_bounded(path: &Path, max_bytes: u64) -> Result<Vec<u8>, std::io::Error> {
    use std::io::Read;
    let m = check_regular(path)?;
    let too_big = |n: u64| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("it has {n} bytes, more than the limit of {max_bytes} bytes for this file"),
        )
    };
    if m.len() > max_bytes {
        return Err(too_big(m.len()));
    }
    let mut out = Vec::with_capacity(m.len() as usize);
    File::open(path)?.take(max_bytes.saturating_add(1)).read_to_end(&mut out)?;
    if out.len() as u64 > max_bytes {
        return Err(too_big(out.len() as u64));
    }
    Ok(out)
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text_bounded(path: &Path, max_bytes: u64) -> Result<String, std::io::Error> {
    String::from_utf8(read_bounded(path, max_bytes)?)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, format!("it is not UTF-8 text: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder, removed when the test ends.
    fn tmp() -> tempfile::TempDir {
        tempfile::Builder::new().prefix("torsion-output-").tempdir().unwrap()
    }

    fn no_partial(d: &Path) {
        let left: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().ends_with(".partial"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn a_new_file_is_written_and_a_foreign_file_is_left_alone() {
        let t = tmp();
        let d = t.path();
        let p = d.join("a.csv");
        assert_eq!(write_bytes(&p, Replace::Listed, b"x,y\n").unwrap(), 4);
        // Not listed: refused, untouched.
        let e = write_bytes(&p, Replace::Listed, b"new").unwrap_err();
        assert!(matches!(e, OutputError::Foreign { .. }), "{e}");
        assert!(e.to_string().contains("a.csv exists and was not written by torsion"), "{e}");
        assert_eq!(std::fs::read(&p).unwrap(), b"x,y\n");
        add_to_manifest(d, &["a.csv".into()]).unwrap();
        write_bytes(&p, Replace::Listed, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let e = write_bytes(&p, Replace::Nothing, b"n").unwrap_err();
        assert!(matches!(e, OutputError::Foreign { .. }), "{e}");
        no_partial(d);
    }

    #[cfg(unix)]
    #[test]
    fn links_folders_fifos_and_devices_are_never_written() {
        let t = tmp();
        let d = t.path();
        let victim = d.join("victim.txt");
        std::fs::write(&victim, b"keep").unwrap();
        let link = d.join("run.csv");
        std::os::unix::fs::symlink(&victim, &link).unwrap();
        add_to_manifest(d, &["run.csv".into(), "sub".into(), "pipe".into()]).unwrap();
        let e = write_bytes(&link, Replace::Regular, b"evil").unwrap_err();
        assert!(e.to_string().contains("is a symbolic link, not a regular file"), "{e}");
        assert_eq!(std::fs::read(&victim).unwrap(), b"keep");
        std::fs::create_dir(d.join("sub")).unwrap();
        let e = write_bytes(&d.join("sub"), Replace::Listed, b"x").unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
        let fifo = d.join("pipe");
        assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        let e = write_bytes(&fifo, Replace::Listed, b"x").unwrap_err();
        assert!(e.to_string().contains("is a FIFO (named pipe)"), "{e}");
        let e = write_bytes(Path::new("/dev/null"), Replace::Regular, b"x").unwrap_err();
        assert!(e.to_string().contains("/dev/null is a device"), "{e}");
        let e = check_regular(&fifo).unwrap_err();
        assert!(e.to_string().contains("FIFO"), "{e}");
        // A folder given where a folder is needed, and a file where a folder is needed.
        let e = output_dir(&victim).unwrap_err();
        assert!(e.to_string().contains("victim.txt is a file, not a folder"), "{e}");
        no_partial(d);
    }

    #[test]
    fn an_error_while_writing_leaves_no_partial_file() {
        let t = tmp();
        let d = t.path();
        let p = d.join("x.bin");
        {
            let mut f = OutFile::create(&p, Replace::Nothing).unwrap();
            f.write_all(b"half").unwrap();
        }
        assert!(!p.exists());
        no_partial(d);
    }

    #[test]
    fn an_archive_with_torsion_comment_is_ours() {
        let t = tmp();
        let d = t.path();
        let p = d.join("a.fmu");
        let mut z = b"PK\x05\x06 not really a zip ".to_vec();
        z.extend((ARCHIVE_COMMENT.len() as u16).to_le_bytes());
        z.extend(ARCHIVE_COMMENT.as_bytes());
        std::fs::write(&p, &z).unwrap();
        assert!(is_torsion_archive(&p));
        write_bytes(&p, Replace::ListedOrArchive, b"replaced").unwrap();
        let e = write_bytes(&p, Replace::ListedOrArchive, b"again").unwrap_err();
        assert!(e.to_string().contains("nor an archive torsion wrote"), "{e}");
    }
}
