//! The files kinatlas writes, and the one rule for what a path it writes may name: a new
//! path, or an existing regular file of the same kind (a library over a library, a
//! manifest over a manifest, a yield table over a yield table, a verification record over
//! a record; any regular file for a drawing), or an empty regular file. Anything else — a
//! symbolic link (never written through), a directory, a FIFO, a device, a socket, a file
//! of another kind, or one of the command's own inputs — is refused before any work, with
//! a message naming the path and what it is.
//!
//! Every file is written beside its destination (`FILE.partial`) and moved into place
//! only when complete ([`replace`]), which checks the destination again: a new path is
//! taken with a hard link, which never replaces anything that appeared meanwhile, and an
//! existing file is replaced by a rename only once it is seen to be a regular file of the
//! kind.

use std::io::{Read, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::input::kind_of;
use crate::library::shard_set::MANIFEST_FORMAT;
use crate::library::store::APPLICATION_ID;
use crate::library::yields::YIELDS_FORMAT;

/// What a written file holds: an existing file is replaced only by one of its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputKind {
    /// A library or a shard: an SQLite file with the kinatlas application id.
    Library,
    /// A shard set's manifest.
    Manifest,
    /// A yield table (`build --count-yields`).
    YieldTable,
    /// The record of a verified library (`FILE.verified`, a small JSON object).
    Record,
    /// A picture, an SVG or DXF drawing: any regular file but a library or a manifest may
    /// be replaced.
    Drawing,
}

/// Bytes of an existing file read to tell its kind.
const KIND_PREFIX: u64 = 64 * 1024;

/// Largest verification record replaced.
const MAX_RECORD_BYTES: u64 = 64 * 1024;

impl OutputKind {
    /// The kind in words, with its article.
    pub fn noun(self) -> &'static str {
        match self {
            OutputKind::Library => "a kinatlas library",
            OutputKind::Manifest => "a shard-set manifest",
            OutputKind::YieldTable => "a yield table",
            OutputKind::Record => "a verification record",
            OutputKind::Drawing => "a drawing",
        }
    }

    /// Whether the existing regular file at `path` of `len` bytes holds this kind.
    fn holds(self, path: &Path, len: u64) -> Result<bool> {
        if len == 0 {
            return Ok(true);
        }
        let mut prefix = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(KIND_PREFIX).read_to_end(&mut prefix))
            .map_err(|e| io_error(path, e))?;
        let sqlite = prefix.starts_with(b"SQLite format 3\0");
        let text = String::from_utf8_lossy(&prefix);
        Ok(match self {
            // The application id is the header's big-endian 32-bit word at offset 68.
            OutputKind::Library => {
                sqlite
                    && prefix.get(68..72).is_some_and(|id| {
                        i64::from(u32::from_be_bytes([id[0], id[1], id[2], id[3]]))
                            == APPLICATION_ID
                    })
            }
            OutputKind::Manifest => {
                !sqlite
                    && text.contains(MANIFEST_FORMAT.trim_end_matches(|c: char| c.is_ascii_digit()))
            }
            OutputKind::YieldTable => {
                !sqlite
                    && text.contains(YIELDS_FORMAT.trim_end_matches(|c: char| c.is_ascii_digit()))
            }
            OutputKind::Record => {
                len <= MAX_RECORD_BYTES
                    && serde_json::from_slice::<serde_json::Value>(&prefix)
                        .is_ok_and(|v| v.is_object())
            }
            // Any file but the data at stake.
            OutputKind::Drawing => {
                !OutputKind::Library.holds(path, len)? && !OutputKind::Manifest.holds(path, len)?
            }
        })
    }
}

fn io_error(path: &Path, e: std::io::Error) -> Error {
    Error::Io(std::io::Error::new(
        e.kind(),
        format!("{}: {e}", path.display()),
    ))
}

fn refused(path: &Path, problem: String) -> Error {
    Error::Output {
        path: path.to_path_buf(),
        problem,
    }
}

/// What the non-regular file `meta` describes is, in words.
fn what_is(path: &Path, meta: &std::fs::Metadata) -> String {
    if meta.file_type().is_symlink() {
        let target =
            std::fs::read_link(path).map_or_else(|_| "?".into(), |t| t.display().to_string());
        format!("a symbolic link (to {target}), which kinatlas does not write through")
    } else {
        kind_of(meta).into()
    }
}

/// Refuses `path` as a file of `kind` to write unless nothing is there yet, or an empty
/// regular file, or a regular file holding `kind` (see the [module](self) docs).
pub fn check_output(path: &Path, kind: OutputKind) -> Result<()> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_error(path, e)),
    };
    let advice = match kind {
        OutputKind::Drawing => {
            "name a new file or a regular one (not a library or a manifest)".to_string()
        }
        kind => format!("name a new file or {}", kind.noun()),
    };
    if !meta.file_type().is_file() {
        let what = what_is(path, &meta);
        let advice = if meta.is_dir() {
            "name a file (a new one, or one inside it)".to_string()
        } else {
            advice
        };
        return Err(refused(path, format!("it is {what}; {advice}")));
    }
    if !kind.holds(path, meta.len())? {
        let what = match kind {
            OutputKind::Drawing => "a kinatlas library or manifest".to_string(),
            kind => format!("a file that is not {}", kind.noun()),
        };
        return Err(refused(path, format!("it is {what}; {advice}")));
    }
    Ok(())
}

/// Refuses `output` when it is one of `inputs`: the same file (device and inode) or the
/// same canonical path. Inputs that do not exist are not compared.
pub fn check_not_input(output: &Path, inputs: &[&Path]) -> Result<()> {
    let (Ok(out), canonical) = (std::fs::metadata(output), std::fs::canonicalize(output)) else {
        return Ok(());
    };
    for input in inputs {
        let same_file =
            std::fs::metadata(input).is_ok_and(|m| (m.dev(), m.ino()) == (out.dev(), out.ino()));
        let same_path = canonical
            .as_ref()
            .is_ok_and(|c| std::fs::canonicalize(input).is_ok_and(|i| &i == c));
        if same_file || same_path {
            return Err(refused(
                output,
                format!(
                    "it is {}, one of the command's inputs; name another file",
                    input.display()
                ),
            ));
        }
    }
    Ok(())
}

/// Refuses `dir` as a folder to write pictures into unless it is new or a directory (or a
/// symbolic link to one: the files in it are checked one by one as they are written).
pub fn check_folder(dir: &Path) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => Err(refused(
            dir,
            format!(
                "it is {}, not a folder; name a new folder or an existing one",
                match meta.file_type().is_file() {
                    true => "a file".to_string(),
                    false => what_is(dir, &meta),
                }
            ),
        )),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io_error(dir, e)),
    }
}

/// The temporary file a write of `out` fills before [`replace`] moves it into place.
pub fn partial_path(out: &Path) -> PathBuf {
    let mut name = out.file_name().unwrap_or_default().to_os_string();
    name.push(".partial");
    out.with_file_name(name)
}

/// Moves the complete file `temp` to `out` after checking `out` again ([`check_output`]):
/// a new `out` is taken with a hard link (never replacing what may have appeared since),
/// an existing regular file of `kind` is replaced by a rename. Syncs the folder.
pub fn replace(temp: &Path, out: &Path, kind: OutputKind) -> Result<()> {
    check_output(out, kind)?;
    let linked = match std::fs::symlink_metadata(out) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            match std::fs::hard_link(temp, out) {
                Ok(()) => true,
                // Something appeared at `out` meanwhile: judge it again.
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    check_output(out, kind)?;
                    false
                }
                // File systems without hard links: the rename below.
                Err(_) => false,
            }
        }
        _ => false,
    };
    if linked {
        std::fs::remove_file(temp).map_err(|e| io_error(temp, e))?;
    } else {
        std::fs::rename(temp, out).map_err(|e| io_error(out, e))?;
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        // Make the move durable; not every platform can open a directory.
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// A temporary file, removed when dropped (once moved into place it is gone already).
struct Partial<'a>(&'a Path);

impl Drop for Partial<'_> {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(self.0);
    }
}

/// Writes `bytes` to `out`, a file of `kind`: checked ([`check_output`]), written to
/// [`partial_path`] (a new file: whatever was left there is removed, never written
/// through), synced and moved into place by [`replace`].
pub fn write_output(out: &Path, kind: OutputKind, bytes: &[u8]) -> Result<()> {
    check_output(out, kind)?;
    let temp = partial_path(out);
    match std::fs::remove_file(&temp) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io_error(&temp, e)),
        _ => {}
    }
    let partial = Partial(&temp);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(partial.0)
        .and_then(|mut f| {
            f.write_all(bytes)?;
            f.sync_all()
        })
        .map_err(|e| io_error(partial.0, e))?;
    replace(partial.0, out, kind)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::FileTypeExt;

    #[test]
    fn new_paths_and_files_of_the_kind_are_accepted_others_refused() {
        let dir = tempfile::tempdir().unwrap();
        let new = dir.path().join("new.sqlite");
        check_output(&new, OutputKind::Library).unwrap();
        let empty = dir.path().join("empty");
        std::fs::write(&empty, "").unwrap();
        check_output(&empty, OutputKind::Manifest).unwrap();
        let csv = dir.path().join("task.csv");
        std::fs::write(&csv, "x,y\n0,0\n").unwrap();
        for kind in [
            OutputKind::Library,
            OutputKind::Manifest,
            OutputKind::YieldTable,
            OutputKind::Record,
        ] {
            let e = check_output(&csv, kind).unwrap_err().to_string();
            assert!(e.contains("task.csv") && e.contains(kind.noun()), "{e}");
        }
        check_output(&csv, OutputKind::Drawing).unwrap();
        let e = check_output(dir.path(), OutputKind::Drawing)
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a directory"), "{e}");
        let link = dir.path().join("link.svg");
        std::os::unix::fs::symlink(&csv, &link).unwrap();
        let e = check_output(&link, OutputKind::Drawing)
            .unwrap_err()
            .to_string();
        assert!(e.contains("symbolic link") && e.contains("task.csv"), "{e}");
    }

    #[test]
    fn a_write_replaces_a_file_of_its_kind_and_refuses_its_input() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.svg");
        write_output(&out, OutputKind::Drawing, b"one").unwrap();
        write_output(&out, OutputKind::Drawing, b"two").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"two");
        assert!(!partial_path(&out).exists());
        let e = check_not_input(&out, &[Path::new("missing"), &out])
            .unwrap_err()
            .to_string();
        assert!(e.contains("inputs"), "{e}");
        // What appeared at the destination since the first check is judged again.
        let temp = dir.path().join("c.partial");
        std::fs::write(&temp, "three").unwrap();
        let fifo = dir.path().join("c.svg");
        assert!(std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let e = replace(&temp, &fifo, OutputKind::Drawing)
            .unwrap_err()
            .to_string();
        assert!(e.contains("FIFO"), "{e}");
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        let hard = dir.path().join("b.svg");
        std::fs::hard_link(&out, &hard).unwrap();
        assert!(check_not_input(&hard, &[&out]).is_err());
    }
}
