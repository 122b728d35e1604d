//! The library file: one SQLite database with a versioned schema.
//!
//! ```text
//! meta        (key, value)                       format and build parameters, as text / JSON
//! families    (id, name, version, mechanism, settings, first_entry, entries)
//! classes     (id, name)                         class labels within families
//! entries     (id, params, class)                params: f64 little-endian, regenerate the curve
//! indexes     (kind, scope, version, dims, entries, checksum, tree)
//!                                                k-d trees as rkyv archives, CRC-32 checked
//! ```
//!
//! An entry's family follows from its id (families number their entries consecutively) and
//! its descriptors live only in the trees, which hold every index vector: `scope` is `all`
//! for a kind's tree over the whole library, or the name of a family whose own tree queries
//! scan besides it (the simple families, see [`own_tree`]).
//!
//! `PRAGMA application_id` marks the file as a kinatlas library and `PRAGMA user_version`
//! holds [`FORMAT_VERSION`]; both are checked on open. A library is written to a temporary
//! file beside its destination and renamed into place only once complete.

use std::path::{Path, PathBuf};
use std::time::UNIX_EPOCH;

use rusqlite::{params, Connection, OpenFlags, OptionalExtension};
use serde::{Deserialize, Serialize};

pub use crate::error::StoreError;
use crate::error::{Error, Result};
use crate::library::family::FamilyKind;
use crate::library::index::{self, KdIndex};
use crate::library::output::{self, OutputKind};
use crate::shape::descriptor::DescriptorKind;

/// The schema version this kinatlas reads and writes.
pub const FORMAT_VERSION: i64 = 3;
/// `PRAGMA application_id` of kinatlas libraries ("KATL").
pub const APPLICATION_ID: i64 = 0x4b41_544c;

const SCHEMA: &str = "
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE families (
    id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, version INTEGER NOT NULL,
    mechanism TEXT NOT NULL, settings TEXT NOT NULL,
    first_entry INTEGER NOT NULL, entries INTEGER NOT NULL);
CREATE TABLE classes (id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE);
CREATE TABLE entries (
    id INTEGER PRIMARY KEY, params BLOB NOT NULL, class INTEGER REFERENCES classes(id));
CREATE TABLE indexes (
    kind TEXT NOT NULL, scope TEXT NOT NULL, version INTEGER NOT NULL, dims INTEGER NOT NULL,
    entries INTEGER NOT NULL, checksum INTEGER NOT NULL, tree BLOB NOT NULL,
    PRIMARY KEY (kind, scope));
";

/// The `scope` of a kind's tree over every entry.
pub const ALL: &str = "all";

/// Whether family `name` has trees of its own beside the whole library's: the families
/// other than the four-bar ones, few enough to scan at every query, so that four-bars
/// crowding the whole tree's answer never hide them.
pub fn own_tree(name: &str) -> bool {
    name != FamilyKind::FourBar.name() && name != FamilyKind::FourBarPortion.name()
}

/// The tables of [`SCHEMA`].
pub(crate) const TABLES: [&str; 5] = ["meta", "families", "classes", "entries", "indexes"];

/// An empty in-memory database of the current schema, to compare a file's with.
pub(crate) fn fresh_schema() -> rusqlite::Result<Connection> {
    let conn = Connection::open_in_memory()?;
    conn.execute_batch(SCHEMA)?;
    Ok(conn)
}

/// The error of a damaged library at `path`.
pub(crate) fn corrupt(path: &Path, detail: impl std::fmt::Display) -> Error {
    StoreError::Corrupt {
        path: path.to_path_buf(),
        detail: detail.to_string(),
    }
    .into()
}

/// SQLite errors while reading an opened library mean damage.
pub(crate) fn read_error(path: &Path) -> impl Fn(rusqlite::Error) -> Error + '_ {
    move |e| corrupt(path, e)
}

/// An I/O error on `path`, naming it.
fn io_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| {
        Error::Io(std::io::Error::new(
            e.kind(),
            format!("{}: {e}", path.display()),
        ))
    }
}

fn write_error(path: &Path) -> impl Fn(rusqlite::Error) -> Error + '_ {
    move |e| Error::Io(std::io::Error::other(format!("{}: {e}", path.display())))
}

/// `f64`s as little-endian bytes.
pub(crate) fn f64_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// Little-endian bytes back to `f64`s.
pub(crate) fn f64s(bytes: &[u8]) -> Option<Vec<f64>> {
    bytes.len().is_multiple_of(8).then(|| {
        bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()))
            .collect()
    })
}

/// One entry row to write.
pub struct EntryRow<'a> {
    /// Parameters regenerating the curve.
    pub params: &'a [f64],
    /// Class label within the family.
    pub class: Option<&'a str>,
}

/// Writes a library to a temporary file and renames it into place on [`StoreWriter::finish`].
/// Dropped unfinished (an error, a panic), it removes the temporary file; a killed process
/// leaves it behind, and the next build to the same destination replaces it.
pub struct StoreWriter {
    // Declared before `temp`: dropped (closed) before the partial file is removed.
    conn: Connection,
    temp: Partial,
    out: PathBuf,
    next_entry: i64,
    /// Class labels written, with their ids.
    classes: std::collections::HashMap<String, i64>,
    /// `out`'s lock file, held (an exclusive advisory lock) for the whole build.
    _lock: std::fs::File,
}

impl StoreWriter {
    /// The temporary file a build of `out` writes.
    pub fn temp_path(out: &Path) -> PathBuf {
        Self::beside(out, ".partial")
    }

    /// The lock file a build of `out` holds: one build at a time per destination, so no
    /// build removes or renames another's partial file. The lock goes with the process, so
    /// a killed build does not keep it; the file itself stays.
    pub fn lock_path(out: &Path) -> PathBuf {
        Self::beside(out, ".lock")
    }

    fn beside(out: &Path, suffix: &str) -> PathBuf {
        let mut name = out.file_name().unwrap_or_default().to_os_string();
        name.push(suffix);
        out.with_file_name(name)
    }

    /// Takes `out`'s build lock, refusing a destination another build holds.
    fn lock(out: &Path) -> Result<std::fs::File> {
        let path = Self::lock_path(out);
        // The lock file is only opened, never written: any regular file will do, but a
        // FIFO would block the open and a link would lock what it names.
        if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.file_type().is_file()) {
            output::check_output(&path, OutputKind::Drawing)?;
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io_error(&path))?;
        match file.try_lock() {
            Ok(()) => Ok(file),
            Err(std::fs::TryLockError::WouldBlock) => Err(Error::InvalidOption(format!(
                "another build is writing {} ({} is locked): wait for it, or build elsewhere",
                out.display(),
                path.display()
            ))),
            Err(std::fs::TryLockError::Error(e)) => Err(Error::Io(std::io::Error::new(
                e.kind(),
                format!("{}: cannot lock: {e}", path.display()),
            ))),
        }
    }

    /// Starts a library destined for `out`, its entries numbered from `first` (0 but for
    /// a shard). `out` must be new or a library already ([`output::check_output`]).
    pub fn create(out: &Path, first: u32) -> Result<StoreWriter> {
        output::check_output(out, OutputKind::Library)?;
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        }
        let lock = Self::lock(out)?;
        let temp = Self::temp_path(out);
        match std::fs::remove_file(&temp) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io_error(&temp)(e)),
            _ => {}
        }
        let conn = Connection::open(&temp).map_err(write_error(&temp))?;
        conn.execute_batch(&format!(
            "PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF; PRAGMA page_size = 65536;
             PRAGMA application_id = {APPLICATION_ID}; PRAGMA user_version = {FORMAT_VERSION};
             {SCHEMA} BEGIN;"
        ))
        .map_err(write_error(&temp))?;
        Ok(StoreWriter {
            conn,
            temp: Partial(temp),
            out: out.to_path_buf(),
            next_entry: i64::from(first),
            classes: Default::default(),
            _lock: lock,
        })
    }

    /// Records a meta value.
    pub fn meta(&mut self, key: &str, value: &str) -> Result<()> {
        self.conn
            .execute(
                "INSERT OR REPLACE INTO meta (key, value) VALUES (?1, ?2)",
                params![key, value],
            )
            .map_err(write_error(&self.temp.0))?;
        Ok(())
    }

    /// Records a family; its entries follow with [`StoreWriter::entries`].
    pub fn family(
        &mut self,
        id: i64,
        name: &str,
        version: u32,
        mechanism: &str,
        settings: &str,
    ) -> Result<()> {
        self.conn
            .execute(
                "INSERT INTO families (id, name, version, mechanism, settings, first_entry, entries)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, 0)",
                params![id, name, version, mechanism, settings, self.next_entry],
            )
            .map_err(write_error(&self.temp.0))?;
        Ok(())
    }

    /// Appends entries of family `family`, numbered on from the last.
    pub fn entries(&mut self, family: i64, rows: &[EntryRow<'_>]) -> Result<()> {
        let temp = &self.temp.0;
        let first = self.next_entry;
        let conn = &self.conn;
        let mut entry = conn
            .prepare_cached("INSERT INTO entries (id, params, class) VALUES (?1, ?2, ?3)")
            .map_err(write_error(temp))?;
        for (i, row) in rows.iter().enumerate() {
            let class = match row.class {
                None => None,
                Some(name) => Some(match self.classes.get(name) {
                    Some(&id) => id,
                    None => {
                        let id = self.classes.len() as i64;
                        conn.execute(
                            "INSERT INTO classes (id, name) VALUES (?1, ?2)",
                            params![id, name],
                        )
                        .map_err(write_error(temp))?;
                        self.classes.insert(name.to_string(), id);
                        id
                    }
                }),
            };
            entry
                .execute(params![first + i as i64, f64_bytes(row.params), class])
                .map_err(write_error(temp))?;
        }
        conn.execute(
            "UPDATE families SET entries = entries + ?1 WHERE id = ?2",
            params![rows.len() as i64, family],
        )
        .map_err(write_error(temp))?;
        self.next_entry += rows.len() as i64;
        Ok(())
    }

    /// Stores a tree of `scope` ([`ALL`] or a family name), checksummed.
    pub fn index(&mut self, scope: &str, version: u32, tree: &KdIndex) -> Result<()> {
        let kind = tree.kind();
        self.conn
            .execute(
                "INSERT INTO indexes (kind, scope, version, dims, entries, checksum, tree)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    kind.name(),
                    scope,
                    version,
                    index::dims(kind) as i64,
                    tree.len() as i64,
                    crc32fast::hash(tree.as_bytes()) as i64,
                    tree.as_bytes()
                ],
            )
            .map_err(write_error(&self.temp.0))?;
        Ok(())
    }

    /// Commits, syncs and moves the file into place ([`output::replace`]), replacing any
    /// previous library; `out` is checked again first.
    pub fn finish(self) -> Result<()> {
        let StoreWriter {
            conn, temp, out, ..
        } = self;
        conn.execute_batch("COMMIT;")
            .map_err(write_error(&temp.0))?;
        conn.close().map_err(|(_, e)| write_error(&temp.0)(e))?;
        std::fs::File::open(&temp.0)
            .and_then(|f| f.sync_all())
            .map_err(io_error(&temp.0))?;
        output::replace(&temp.0, &out, OutputKind::Library)
    }
}

/// A build's partial file, removed when dropped (renamed into place, it is gone already).
struct Partial(PathBuf);

impl Drop for Partial {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Opens a library read-only and checks that it is a kinatlas library of this format version.
pub(crate) fn open(path: &Path) -> Result<Connection> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => StoreError::Missing(path.to_path_buf()).into(),
        _ => io_error(path)(e),
    })?;
    let foreign = |reason: &str| -> Error {
        StoreError::Foreign {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
        .into()
    };
    if !meta.is_file() {
        return Err(foreign("not a regular file"));
    }
    // The 100-byte SQLite header: magic, page size (offset 16) and page count (offset 28).
    let mut header = [0u8; 100];
    {
        use std::io::Read;
        let mut f = std::fs::File::open(path).map_err(io_error(path))?;
        if f.read_exact(&mut header).is_err() || &header[..16] != b"SQLite format 3\0" {
            return Err(foreign("not an SQLite database"));
        }
    }
    let page_size = match u16::from_be_bytes([header[16], header[17]]) {
        1 => 65536,
        n => u64::from(n),
    };
    let pages = u64::from(u32::from_be_bytes([
        header[28], header[29], header[30], header[31],
    ]));
    if meta.len() < page_size * pages {
        return Err(corrupt(
            path,
            format!("truncated: {} of {} bytes", meta.len(), page_size * pages),
        ));
    }
    let conn = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(read_error(path))?;
    let pragma = |name: &str| -> Result<i64> {
        conn.query_row(&format!("PRAGMA {name}"), [], |r| r.get(0))
            .map_err(read_error(path))
    };
    if pragma("application_id")? != APPLICATION_ID {
        return Err(foreign("an SQLite database of another application"));
    }
    let version = pragma("user_version")?;
    if version != FORMAT_VERSION {
        return Err(StoreError::IncompatibleVersion {
            path: path.to_path_buf(),
            found: version,
            expected: FORMAT_VERSION,
        }
        .into());
    }
    Ok(conn)
}

/// The cheap checks of every open: the smallest and largest ids of the `entries` from id
/// `first` (index lookups, no scan), and for every descriptor kind a tree of each `(scope,
/// entries)` of `trees`.
pub(crate) fn check_tables(
    conn: &Connection,
    path: &Path,
    first: u32,
    entries: usize,
    trees: &[(&str, usize)],
) -> Result<()> {
    let (low, last): (Option<i64>, Option<i64>) = conn
        // Two subqueries: SQLite answers a lone min() or max() from the primary key, but
        // scans the table for both in one select.
        .query_row(
            "SELECT (SELECT min(id) FROM entries), (SELECT max(id) FROM entries)",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .map_err(read_error(path))?;
    let expected = entries
        .checked_sub(1)
        .map(|n| (i64::from(first), i64::from(first) + n as i64));
    if low.zip(last) != expected {
        return Err(corrupt(
            path,
            format!("the entries table does not hold the {entries} entries meta counts"),
        ));
    }
    for kind in DescriptorKind::ALL {
        for &(scope, count) in trees {
            let indexed: Option<i64> = conn
                .query_row(
                    "SELECT entries FROM indexes WHERE kind = ?1 AND scope = ?2",
                    [kind.name(), scope],
                    |r| r.get(0),
                )
                .optional()
                .map_err(read_error(path))?;
            if indexed != Some(count as i64) {
                return Err(corrupt(
                    path,
                    format!("no {kind} index of the {count} entries of `{scope}`"),
                ));
            }
        }
    }
    Ok(())
}

/// A meta value, `None` when the key is absent.
pub(crate) fn meta_option(conn: &Connection, path: &Path, key: &str) -> Result<Option<String>> {
    conn.query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
        .optional()
        .map_err(read_error(path))
}

/// A meta value.
pub(crate) fn meta_value(conn: &Connection, path: &Path, key: &str) -> Result<String> {
    conn.query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
        .optional()
        .map_err(read_error(path))?
        .ok_or_else(|| corrupt(path, format!("meta has no `{key}`")))
}

/// Bytes of a tree read from its blob at a time, checksummed while in cache.
const TREE_CHUNK: usize = 1 << 20;

/// The `kind` tree of `scope`, read straight from its blob into aligned memory, its CRC-32
/// compared chunk by chunk as it is read and its archive validated: nothing is decoded.
/// (A blob spans SQLite's overflow pages, so it cannot be queried where the file maps it;
/// this one copy is the whole cost of a load.)
pub(crate) fn read_tree(
    conn: &Connection,
    path: &Path,
    kind: DescriptorKind,
    scope: &str,
) -> Result<KdIndex> {
    let (row, stored, len, dims): (i64, i64, i64, i64) = conn
        .query_row(
            "SELECT rowid, checksum, length(tree), dims FROM indexes WHERE kind = ?1 AND scope = ?2",
            [kind.name(), scope],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)),
        )
        .optional()
        .map_err(read_error(path))?
        .ok_or_else(|| corrupt(path, format!("no {kind} index of `{scope}`")))?;
    // The archive does not record its dimension: a tree of another is refused here.
    if dims != index::dims(kind) as i64 {
        return Err(corrupt(
            path,
            format!(
                "the {kind} index of `{scope}` has {dims} dimensions, not {}",
                index::dims(kind)
            ),
        ));
    }
    let len = usize::try_from(len).map_err(|_| corrupt(path, "a tree of negative length"))?;
    let blob = conn
        .blob_open("main", "indexes", "tree", row, true)
        .map_err(read_error(path))?;
    KdIndex::from_archive(kind, len, |buffer| {
        let mut crc = crc32fast::Hasher::new();
        for (i, chunk) in buffer.chunks_mut(TREE_CHUNK).enumerate() {
            blob.read_at_exact(chunk, i * TREE_CHUNK)
                .map_err(read_error(path))?;
            crc.update(chunk);
        }
        if i64::from(crc.finalize()) != stored {
            return Err(Error::Degenerate("it fails its checksum".into()));
        }
        Ok(())
    })
    .map_err(|e| match e {
        Error::Degenerate(detail) => {
            corrupt(path, format!("the {kind} index of `{scope}`: {detail}"))
        }
        e => e,
    })
}

/// What a verified library's record (a small file beside it) holds: the file's size and modification time when it
/// passed, so any later change makes the record stale.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Record {
    bytes: u64,
    modified_ns: u128,
    kinatlas_version: String,
}

/// The file recording that `library` passed `verify`.
pub fn record_path(library: &Path) -> PathBuf {
    let mut name = library.file_name().unwrap_or_default().to_os_string();
    name.push(".verified");
    library.with_file_name(name)
}

fn current_record(library: &Path) -> Option<Record> {
    let meta = std::fs::metadata(library).ok()?;
    Some(Record {
        bytes: meta.len(),
        modified_ns: meta
            .modified()
            .ok()?
            .duration_since(UNIX_EPOCH)
            .ok()?
            .as_nanos(),
        kinatlas_version: env!("CARGO_PKG_VERSION").into(),
    })
}

/// Refuses, before a verification, a record path that must not be written: not new and
/// not a record ([`output::check_output`]), or the library itself.
pub(crate) fn check_record(library: &Path) -> Result<()> {
    let record = record_path(library);
    output::check_not_input(&record, &[library])?;
    output::check_output(&record, OutputKind::Record)
}

/// Records `library` as verified (written as every output is, never through a link); a
/// library in a read-only folder simply stays unrecorded, but a record path that must not
/// be written is an error.
pub(crate) fn record_verified(library: &Path) -> Result<()> {
    check_record(library)?;
    let Some(text) = current_record(library).and_then(|r| serde_json::to_string(&r).ok()) else {
        return Ok(());
    };
    match output::write_output(&record_path(library), OutputKind::Record, text.as_bytes()) {
        Err(Error::Io(_)) => Ok(()),
        done => done,
    }
}

/// Whether `library` passed `verify` and has not changed since.
pub fn is_verified(library: &Path) -> bool {
    let recorded = std::fs::read_to_string(record_path(library))
        .ok()
        .and_then(|t| serde_json::from_str::<Record>(&t).ok());
    recorded.is_some() && recorded == current_record(library)
}
