//! The library file: one SQLite database with a versioned schema.
//!
//! ```text
//! meta        (key, value)                       format and build parameters, as text / JSON
//! families    (id, name, version, mechanism, settings, first_entry, entries)
//! classes     (id, name)                         class labels within families
//! entries     (id, params, class)                params: f64 little-endian, regenerate the curve
//! indexes     (kind, scope, version, dims, entries, checksum, tree)
//!                                                k-d trees: a header, then an rkyv archive;
//!                                                CRC-32 checked
//! ```
//!
//! A tree's blob opens with a [`TREE_HEADER`]-byte header naming its kind, scope, dimension
//! and entry count, inside what its checksum covers: a tree moved to another kind's or
//! scope's row, or of another dimension, is refused on load even with its checksum fixed.
//! `meta` holds `entries_checksum`, the CRC-32 of every entry's id, parameters and class
//! name ([`EntryChecksum`]), which `verify` and `shards write` compare with the rows.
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

use rusqlite::{params, Connection, OpenFlags, OptionalExtension};
use serde::{Deserialize, Serialize};

pub use crate::error::StoreError;
use crate::error::{Error, Result};
use crate::library::family::FamilyKind;
use crate::library::index::{self, KdIndex};
use crate::library::output::{self, OutputKind};
use crate::shape::descriptor::DescriptorKind;

/// The schema version this kinatlas reads and writes.
pub const FORMAT_VERSION: i64 = 4;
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

    /// Stores a tree of `scope` ([`ALL`] or a family name): its [`tree_header`] and
    /// archive, checksummed together.
    pub fn index(&mut self, scope: &str, version: u32, tree: &KdIndex) -> Result<()> {
        let kind = tree.kind();
        let header = tree_header(kind, scope, tree.len())?;
        let archive = tree.as_bytes();
        let mut crc = crc32fast::Hasher::new();
        crc.update(&header);
        crc.update(archive);
        let temp = &self.temp.0;
        let len = i32::try_from(header.len() + archive.len()).map_err(|_| {
            Error::TooLarge(format!(
                "the {kind} tree of `{scope}` is {} bytes, more than a library row holds",
                archive.len()
            ))
        })?;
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
                    crc.finalize() as i64,
                    rusqlite::blob::ZeroBlob(len)
                ],
            )
            .map_err(write_error(temp))?;
        let row = self.conn.last_insert_rowid();
        let mut blob = self
            .conn
            .blob_open("main", "indexes", "tree", row, false)
            .map_err(write_error(temp))?;
        blob.write_all_at(&header, 0).map_err(write_error(temp))?;
        blob.write_all_at(archive, header.len())
            .map_err(write_error(temp))?;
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

/// The journal SQLite would roll back before reading `path`: `PATH-journal`.
pub fn journal_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_os_string();
    name.push("-journal");
    PathBuf::from(name)
}

/// The error of a library at `path` that exists but cannot be read, saying why.
fn unreadable(path: &Path, reason: impl std::fmt::Display) -> Error {
    StoreError::Unreadable {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
    .into()
}

/// An I/O error opening `path`: a missing file, one this user may not read, or another.
fn open_io_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| match e.kind() {
        std::io::ErrorKind::NotFound => StoreError::Missing(path.to_path_buf()).into(),
        std::io::ErrorKind::PermissionDenied => {
            unreadable(path, "permission denied: this user may not read it")
        }
        _ => io_error(path)(e),
    }
}

/// An SQLite error while opening `path` or reading its first page: damage only when SQLite
/// says so; otherwise what stops the read (permissions, locks, a journal to roll back).
fn open_failure(path: &Path) -> impl Fn(rusqlite::Error) -> Error + '_ {
    move |e| {
        use rusqlite::ErrorCode as C;
        match e.sqlite_error_code() {
            Some(C::NotADatabase | C::DatabaseCorrupt) | None => corrupt(path, e),
            Some(
                C::CannotOpen
                | C::PermissionDenied
                | C::ReadOnly
                | C::AuthorizationForStatementDenied,
            ) => unreadable(path, format!("SQLite cannot open it: {e}")),
            Some(C::DatabaseBusy | C::DatabaseLocked) => unreadable(
                path,
                format!("another program holds it locked ({e}); try again when it is done"),
            ),
            Some(_) => unreadable(path, e),
        }
    }
}

/// `path` as an SQLite URI opening it immutable: a library is never written in place
/// (builds write a new file and rename it), so SQLite takes no locks and needs no write
/// access, to the file or its folder.
fn immutable_uri(path: &Path) -> String {
    let bytes = path.as_os_str().as_encoded_bytes();
    // An absolute path after an empty authority (`file:///tmp/x`), so that one starting
    // with `//` is never read as a host.
    let mut uri = String::from(if bytes.starts_with(b"/") {
        "file://"
    } else {
        "file:"
    });
    for &b in bytes {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri.push_str("?immutable=1");
    uri
}

/// Opens a library read-only and checks that it is a kinatlas library of this format
/// version. Nothing is written, locked or rolled back: a read-only library (or one in a
/// read-only folder) opens as any other, and a journal beside it that SQLite would have to
/// roll back first is refused, naming it, rather than ignored.
pub(crate) fn open(path: &Path) -> Result<Connection> {
    let meta = std::fs::metadata(path).map_err(open_io_error(path))?;
    let foreign = |reason: &str| -> Error {
        StoreError::Foreign {
            path: path.to_path_buf(),
            reason: reason.into(),
        }
        .into()
    };
    // Checked before any open: opening a FIFO or a device could block or read forever.
    if meta.is_dir() {
        return Err(foreign("a directory"));
    }
    if !meta.is_file() {
        return Err(foreign("not a regular file"));
    }
    // The 100-byte SQLite header: magic, page size (offset 16) and page count (offset 28).
    let mut header = [0u8; 100];
    {
        use std::io::Read;
        let mut f = std::fs::File::open(path).map_err(open_io_error(path))?;
        if f.read_exact(&mut header).is_err() || &header[..16] != b"SQLite format 3\0" {
            return Err(foreign(if crate::library::shard_set::is_manifest(path) {
                "a shard-set manifest"
            } else {
                "not an SQLite database"
            }));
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
    // SQLite's test of a hot journal: one that exists and does not start with a zero byte.
    let journal = journal_path(path);
    if let Ok(j) = std::fs::metadata(&journal) {
        let mut first = [0u8; 1];
        let hot = j.is_file()
            && j.len() > 0
            && std::fs::File::open(&journal)
                .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut first))
                .is_ok_and(|_| first[0] != 0);
        if hot || !j.is_file() {
            return Err(unreadable(
                path,
                format!(
                    "{} lies beside it, a rollback journal SQLite would have to apply before \
                     reading it; kinatlas never writes a library in place, so another program \
                     left it: if no program is writing the library, move the journal away and \
                     run `kinatlas verify`",
                    journal.display()
                ),
            ));
        }
    }
    let conn = Connection::open_with_flags(
        immutable_uri(path),
        OpenFlags::SQLITE_OPEN_READ_ONLY
            | OpenFlags::SQLITE_OPEN_NO_MUTEX
            | OpenFlags::SQLITE_OPEN_URI,
    )
    .map_err(open_failure(path))?;
    let pragma = |name: &str| -> Result<i64> {
        conn.query_row(&format!("PRAGMA {name}"), [], |r| r.get(0))
            .map_err(open_failure(path))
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

/// Bytes of the header opening every tree's blob.
pub const TREE_HEADER: usize = 128;

/// The first bytes of a tree's header.
const TREE_MAGIC: &[u8; 8] = b"kdtree\0\x01";

/// Header fields' places: magic, dimension (`u32`), entries (`u64`), kind name, scope name
/// (both zero-padded UTF-8).
const DIMS_AT: usize = 8;
const ENTRIES_AT: usize = 12;
const KIND_AT: usize = 20;
const SCOPE_AT: usize = 52;

/// The header of the `kind` tree of `scope` over `entries` entries: what it is, recorded
/// where its checksum covers it.
pub fn tree_header(kind: DescriptorKind, scope: &str, entries: usize) -> Result<[u8; TREE_HEADER]> {
    let mut h = [0u8; TREE_HEADER];
    h[..8].copy_from_slice(TREE_MAGIC);
    h[DIMS_AT..ENTRIES_AT].copy_from_slice(&(index::dims(kind) as u32).to_le_bytes());
    h[ENTRIES_AT..KIND_AT].copy_from_slice(&(entries as u64).to_le_bytes());
    let (name, scope_bytes) = (kind.name().as_bytes(), scope.as_bytes());
    if name.len() > SCOPE_AT - KIND_AT || scope_bytes.len() > TREE_HEADER - SCOPE_AT {
        return Err(Error::InvalidOption(format!(
            "a tree's kind and scope names are at most {} and {} bytes: `{kind}`, `{scope}`",
            SCOPE_AT - KIND_AT,
            TREE_HEADER - SCOPE_AT
        )));
    }
    h[KIND_AT..KIND_AT + name.len()].copy_from_slice(name);
    h[SCOPE_AT..SCOPE_AT + scope_bytes.len()].copy_from_slice(scope_bytes);
    Ok(h)
}

/// What a tree's header says it is: kind name, scope, dimension and entry count; `None`
/// when it is not a tree header.
fn parse_tree_header(h: &[u8; TREE_HEADER]) -> Option<(String, String, u32, u64)> {
    if &h[..8] != TREE_MAGIC {
        return None;
    }
    let text = |b: &[u8]| {
        let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
        String::from_utf8_lossy(&b[..end]).into_owned()
    };
    let dims = u32::from_le_bytes(h[DIMS_AT..ENTRIES_AT].try_into().ok()?);
    let entries = u64::from_le_bytes(h[ENTRIES_AT..KIND_AT].try_into().ok()?);
    Some((
        text(&h[KIND_AT..SCOPE_AT]),
        text(&h[SCOPE_AT..]),
        dims,
        entries,
    ))
}

/// The `kind` tree of `scope` over `entries` entries, read straight from its blob into
/// aligned memory, its CRC-32 compared chunk by chunk as it is read and its archive
/// validated: nothing is decoded. (A blob spans SQLite's overflow pages, so it cannot be
/// queried where the file maps it; this one copy is the whole cost of a load.) Its row's
/// and its header's kind, scope, dimension and entry count must be the ones asked for: a
/// tree of another kind, scope or size is refused, whatever its checksum.
pub(crate) fn read_tree(
    conn: &Connection,
    path: &Path,
    kind: DescriptorKind,
    scope: &str,
    entries: usize,
) -> Result<KdIndex> {
    let (row, stored, len, dims, count): (i64, i64, i64, i64, i64) = conn
        .query_row(
            "SELECT rowid, checksum, length(tree), dims, entries FROM indexes
             WHERE kind = ?1 AND scope = ?2",
            [kind.name(), scope],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?, r.get(4)?)),
        )
        .optional()
        .map_err(read_error(path))?
        .ok_or_else(|| corrupt(path, format!("no {kind} index of `{scope}`")))?;
    let want = index::dims(kind);
    let damaged = |detail: String| corrupt(path, format!("the {kind} index of `{scope}` {detail}"));
    if dims != want as i64 {
        return Err(damaged(format!("has {dims} dimensions, not {want}")));
    }
    if count != entries as i64 {
        return Err(damaged(format!("has {count} of {entries} entries")));
    }
    let len = usize::try_from(len)
        .ok()
        .and_then(|l| l.checked_sub(TREE_HEADER))
        .ok_or_else(|| damaged("is shorter than its header".into()))?;
    let blob = conn
        .blob_open("main", "indexes", "tree", row, true)
        .map_err(read_error(path))?;
    let mut header = [0u8; TREE_HEADER];
    blob.read_at_exact(&mut header, 0)
        .map_err(read_error(path))?;
    let Some((held_kind, held_scope, held_dims, held_entries)) = parse_tree_header(&header) else {
        return Err(damaged("has no tree header (its bytes are damaged)".into()));
    };
    if held_kind != kind.name()
        || held_scope != scope
        || held_dims as usize != want
        || held_entries != entries as u64
    {
        return Err(damaged(format!(
            "holds the {held_kind} tree of `{held_scope}` ({held_dims} dimensions, \
             {held_entries} entries), not its own ({want} dimensions, {entries} entries)"
        )));
    }
    let mut crc = crc32fast::Hasher::new();
    crc.update(&header);
    KdIndex::from_archive(kind, len, |buffer| {
        for (i, chunk) in buffer.chunks_mut(TREE_CHUNK).enumerate() {
            blob.read_at_exact(chunk, TREE_HEADER + i * TREE_CHUNK)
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

/// The CRC-32 of a run of entries, in id order: each one's id, parameters and class name
/// (what a build wrote, so that any edit of a row shows).
pub struct EntryChecksum(crc32fast::Hasher);

impl Default for EntryChecksum {
    fn default() -> Self {
        EntryChecksum(crc32fast::Hasher::new())
    }
}

impl EntryChecksum {
    /// Adds entry `id`.
    pub fn add(&mut self, id: u32, params: &[f64], class: Option<&str>) {
        let h = &mut self.0;
        h.update(&id.to_le_bytes());
        h.update(&(params.len() as u32).to_le_bytes());
        for p in params {
            h.update(&p.to_le_bytes());
        }
        match class {
            None => h.update(&[0]),
            Some(c) => {
                h.update(&[1]);
                h.update(&(c.len() as u32).to_le_bytes());
                h.update(c.as_bytes());
            }
        }
    }

    /// The checksum, as 8 hex digits.
    pub fn hex(self) -> String {
        format!("{:08x}", self.0.finalize())
    }
}

/// [`EntryChecksum`] of one entry.
pub fn entry_checksum(id: u32, params: &[f64], class: Option<&str>) -> String {
    let mut c = EntryChecksum::default();
    c.add(id, params, class);
    c.hex()
}

/// The CRC-32 of the file at `path`, read in 1 MB steps.
pub fn file_checksum(path: &Path) -> std::io::Result<String> {
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let mut crc = crc32fast::Hasher::new();
    let mut buffer = vec![0u8; TREE_CHUNK];
    loop {
        let n = f.read(&mut buffer)?;
        if n == 0 {
            return Ok(format!("{:08x}", crc.finalize()));
        }
        crc.update(&buffer[..n]);
    }
}

/// What a verified library's record (a small file beside it) holds: the file's size and
/// the CRC-32 of its every byte when it passed, so that any later change to its content
/// (even one that keeps its size and modification time) makes the record stale.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct Record {
    bytes: u64,
    checksum: String,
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
        checksum: file_checksum(library).ok()?,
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

/// Whether `library` passed `verify` and its content has not changed since: its size and
/// the checksum of its every byte are the recorded ones (this reads the whole file).
pub fn is_verified(library: &Path) -> bool {
    // A record is a few hundred bytes; anything else (a FIFO, a large file) is no record.
    let recorded = crate::input::read_bounded(&record_path(library), 64 * 1024, "record")
        .ok()
        .and_then(|t| serde_json::from_slice::<Record>(&t).ok());
    let Some(recorded) = recorded else {
        return false;
    };
    // The size first: a changed size needs no read.
    std::fs::metadata(library).is_ok_and(|m| m.len() == recorded.bytes)
        && current_record(library).is_some_and(|now| now == recorded)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tree_header_says_what_its_tree_is() {
        for kind in DescriptorKind::ALL {
            let h = tree_header(kind, "four-bar-portion", 26_071).unwrap();
            assert_eq!(
                parse_tree_header(&h),
                Some((
                    kind.name().to_string(),
                    "four-bar-portion".to_string(),
                    index::dims(kind) as u32,
                    26_071
                ))
            );
        }
        let mut h = tree_header(DescriptorKind::Position, ALL, 5).unwrap();
        h[0] ^= 1;
        assert_eq!(parse_tree_header(&h), None);
        assert!(tree_header(DescriptorKind::Position, &"x".repeat(77), 5).is_err());
    }

    #[test]
    fn entry_checksums_see_every_field() {
        let base = entry_checksum(7, &[1.0, 2.0], Some("crank-rocker"));
        for other in [
            entry_checksum(8, &[1.0, 2.0], Some("crank-rocker")),
            entry_checksum(7, &[1.0, 0.0], Some("crank-rocker")),
            entry_checksum(7, &[1.0, 2.0, 0.0], Some("crank-rocker")),
            entry_checksum(7, &[1.0, 2.0], Some("double-crank")),
            entry_checksum(7, &[1.0, 2.0], None),
        ] {
            assert_ne!(base, other);
        }
        assert_eq!(base, entry_checksum(7, &[1.0, 2.0], Some("crank-rocker")));
    }

    #[test]
    fn paths_become_immutable_uris_with_their_bytes_escaped() {
        assert_eq!(
            immutable_uri(Path::new("/tmp/a b/lib?#%.sqlite")),
            "file:///tmp/a%20b/lib%3F%23%25.sqlite?immutable=1"
        );
        assert_eq!(
            immutable_uri(Path::new("//srv/lib.sqlite")),
            "file:////srv/lib.sqlite?immutable=1"
        );
        assert_eq!(
            immutable_uri(Path::new("lib.sqlite")),
            "file:lib.sqlite?immutable=1"
        );
        // Such URIs open the files they name.
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a b?#%.sqlite");
        Connection::open(&file)
            .unwrap()
            .execute_batch("CREATE TABLE t (x); INSERT INTO t VALUES (42);")
            .unwrap();
        let doubled = format!("/{}", file.display());
        for path in [file.clone(), PathBuf::from(doubled)] {
            let conn = Connection::open_with_flags(
                immutable_uri(&path),
                OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_URI,
            )
            .unwrap();
            let x: i64 = conn.query_row("SELECT x FROM t", [], |r| r.get(0)).unwrap();
            assert_eq!(x, 42, "{}", path.display());
        }
    }
}
