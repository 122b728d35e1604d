//! An opened library: its build information, entries, and k-nearest-neighbour queries per
//! descriptor kind. Trees load on first use of their kind.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use rusqlite::Connection;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::library::family::FamilyKind;
use crate::library::index::{dims, KdIndex, Neighbour, INDEX_HARMONICS};
use crate::library::store::{self, read_error};
use crate::shape::curve::Curve;
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

/// Environment variable that overrides the default library location.
pub const LIBRARY_ENV: &str = "KINATLAS_LIBRARY";

/// Where the default library lives: `$KINATLAS_LIBRARY` if set, else
/// `$XDG_DATA_HOME/kinatlas/default-v1.sqlite` (`~/.local/share/kinatlas/...` without
/// `XDG_DATA_HOME`).
pub fn default_library_path() -> PathBuf {
    if let Some(p) = std::env::var_os(LIBRARY_ENV).filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let base = std::env::var_os("XDG_DATA_HOME")
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .unwrap_or_else(|| PathBuf::from("."));
    base.join("kinatlas")
        .join(format!("default-v{}.sqlite", store::FORMAT_VERSION))
}

/// A family as stored.
#[derive(Clone, Debug, Serialize)]
pub struct FamilyInfo {
    /// Stable name.
    pub name: String,
    /// Generator version.
    pub version: u32,
    /// Mechanism type realizing it.
    pub mechanism: String,
    /// Entries.
    pub entries: usize,
    /// Id of its first entry (entries are consecutive).
    pub first_entry: u32,
    /// Generator settings.
    pub settings: serde_json::Value,
}

/// A descriptor kind as indexed.
#[derive(Clone, Debug, Serialize)]
pub struct DescriptorInfo {
    /// Stable name.
    pub name: String,
    /// Version.
    pub version: u32,
    /// Index-vector length.
    pub dims: usize,
}

/// What a library holds and how it was built.
#[derive(Clone, Debug, Serialize)]
pub struct LibraryInfo {
    /// The file.
    pub file: PathBuf,
    /// File size, bytes.
    pub bytes: u64,
    /// Format version.
    pub format_version: i64,
    /// kinatlas version that built it.
    pub kinatlas_version: String,
    /// All entries.
    pub entries: usize,
    /// Arc-length samples per curve.
    pub samples: usize,
    /// Harmonics per descriptor.
    pub harmonics: usize,
    /// Indexed descriptor kinds.
    pub descriptors: Vec<DescriptorInfo>,
    /// Families in entry order.
    pub families: Vec<FamilyInfo>,
    /// Build wall time, seconds.
    pub build_seconds: f64,
    /// The preset it was built from.
    pub preset: serde_json::Value,
    /// Whether `kinatlas verify` passed it and it has not changed since.
    pub verified: bool,
}

impl LibraryInfo {
    /// The summary as `kinatlas info` prints it.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let preset = self.preset["name"].as_str().unwrap_or("?");
        let mut out = String::new();
        let verified = if self.verified {
            "verified"
        } else {
            "not verified: run `kinatlas verify`"
        };
        let _ = writeln!(out, "library      {} ({verified})", self.file.display());
        let _ = writeln!(
            out,
            "format       v{} (kinatlas {})",
            self.format_version, self.kinatlas_version
        );
        let _ = writeln!(
            out,
            "size         {:.1} MB, built in {:.1} s",
            self.bytes as f64 / 1e6,
            self.build_seconds
        );
        let _ = writeln!(
            out,
            "preset       {preset}: {}",
            self.preset["description"].as_str().unwrap_or("")
        );
        let _ = writeln!(
            out,
            "descriptors  {} samples, {} harmonics:",
            self.samples, self.harmonics
        );
        for d in &self.descriptors {
            let _ = writeln!(out, "  {:<18} v{}  {} dims", d.name, d.version, d.dims);
        }
        let _ = writeln!(out, "entries      {}", self.entries);
        for f in &self.families {
            let _ = writeln!(
                out,
                "  {:<12} {:>10}  {} v{}",
                f.name, f.entries, f.mechanism, f.version
            );
        }
        out
    }
}

/// A library entry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Entry {
    /// Entry id (the k-d trees' item).
    pub id: u32,
    /// Its family.
    pub family: FamilyKind,
    /// Parameters regenerating its curve.
    pub params: Vec<f64>,
    /// Class within the family (a four-bar's Grashof class).
    pub class: Option<String>,
}

impl Entry {
    /// The entry's curve, regenerated.
    pub fn curve(&self) -> Result<Curve> {
        self.family.curve(&self.params)
    }
}

/// An opened library.
pub struct Atlas {
    path: PathBuf,
    conn: Mutex<Connection>,
    info: LibraryInfo,
    indexes: [OnceLock<KdIndex>; 4],
    vector_cache: Mutex<VectorCache>,
    family_trees: Mutex<FamilyTrees>,
}

/// Index vectors of entry ranges already read, by kind and range.
type VectorCache = std::collections::HashMap<(DescriptorKind, u32, u32), std::sync::Arc<Vec<f32>>>;
/// k-d trees over one family's vectors, by kind and entry range.
type FamilyTrees = std::collections::HashMap<(DescriptorKind, u32, u32), std::sync::Arc<KdIndex>>;

fn position(kind: DescriptorKind) -> usize {
    DescriptorKind::ALL
        .iter()
        .position(|k| *k == kind)
        .unwrap_or(0)
}

impl Atlas {
    /// Opens a library, checking that it is one and of this format version.
    pub fn open(path: &Path) -> Result<Atlas> {
        let conn = store::open(path)?;
        let info = read_info(&conn, path)?;
        store::check_tables(&conn, path, info.entries)?;
        // Entries are read at random by queries: map the file rather than copy its pages.
        conn.pragma_update(None, "mmap_size", 1i64 << 31)
            .map_err(read_error(path))?;
        Ok(Atlas {
            path: path.to_path_buf(),
            conn: Mutex::new(conn),
            info,
            indexes: Default::default(),
            vector_cache: Mutex::new(VectorCache::new()),
            family_trees: Mutex::new(FamilyTrees::new()),
        })
    }

    /// What the library holds.
    pub fn info(&self) -> &LibraryInfo {
        &self.info
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The tree of `kind`, loaded (and checksum-verified) on first use.
    pub fn index(&self, kind: DescriptorKind) -> Result<&KdIndex> {
        let cell = &self.indexes[position(kind)];
        if let Some(index) = cell.get() {
            return Ok(index);
        }
        let bytes = store::tree_bytes(&self.conn(), &self.path, kind)?;
        let index = KdIndex::from_bytes(kind, &bytes)
            .map_err(|e| store::corrupt(&self.path, format!("the {kind} index: {e}")))?;
        if index.len() != self.info.entries {
            return Err(store::corrupt(
                &self.path,
                format!(
                    "the {kind} index has {} of {} entries",
                    index.len(),
                    self.info.entries
                ),
            ));
        }
        Ok(cell.get_or_init(|| index))
    }

    /// Loads every tree now (otherwise each loads on first use).
    pub fn load_indexes(&self) -> Result<()> {
        DescriptorKind::ALL
            .into_iter()
            .try_for_each(|k| self.index(k).map(|_| ()))
    }

    /// The `k` entries whose `kind` index vectors are nearest to `query`, nearest first.
    pub fn nearest(&self, kind: DescriptorKind, query: &[f32], k: usize) -> Result<Vec<Neighbour>> {
        self.index(kind)?.nearest(query, k)
    }

    /// One entry.
    pub fn entry(&self, id: u32) -> Result<Entry> {
        let conn = self.conn();
        let (family, params, class): (i64, Vec<u8>, Option<String>) = conn
            .prepare_cached("SELECT family, params, class FROM entries WHERE id = ?1")
            .and_then(|mut s| s.query_row([id], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?))))
            .map_err(|e| match e {
                rusqlite::Error::QueryReturnedNoRows => {
                    Error::InvalidOption(format!("no entry {id}"))
                }
                e => read_error(&self.path)(e),
            })?;
        let corrupt = |detail: String| store::corrupt(&self.path, detail);
        let family = usize::try_from(family)
            .ok()
            .and_then(|f| self.info.families.get(f))
            .and_then(|f| FamilyKind::from_name(&f.name))
            .ok_or_else(|| corrupt(format!("entry {id} has an unknown family {family}")))?;
        let params = store::f64s(&params)
            .ok_or_else(|| corrupt(format!("entry {id} has malformed parameters")))?;
        Ok(Entry {
            id,
            family,
            params,
            class,
        })
    }

    /// Every entry's `kind` index vector, end to end in entry order (the linear-scan oracle's
    /// input, and what the tree was built from).
    pub fn vectors(&self, kind: DescriptorKind) -> Result<Vec<f32>> {
        self.vectors_of(kind, 0..self.info.entries as u32)
    }

    /// The `kind` index vectors of the entries `ids`, end to end.
    pub fn vectors_of(&self, kind: DescriptorKind, ids: std::ops::Range<u32>) -> Result<Vec<f32>> {
        let conn = self.conn();
        let sql = format!(
            "SELECT {} FROM descriptors WHERE entry >= ?1 AND entry < ?2 ORDER BY entry",
            store::column(kind)
        );
        let mut stmt = conn.prepare(&sql).map_err(read_error(&self.path))?;
        let mut rows = stmt
            .query([ids.start, ids.end])
            .map_err(read_error(&self.path))?;
        let mut out = Vec::with_capacity(ids.len() * dims(kind));
        while let Some(row) = rows.next().map_err(read_error(&self.path))? {
            let bytes: Vec<u8> = row.get(0).map_err(read_error(&self.path))?;
            match store::f32s(&bytes) {
                Some(v) if v.len() == dims(kind) => out.extend(v),
                _ => {
                    return Err(store::corrupt(
                        &self.path,
                        format!("a stored {kind} descriptor is malformed"),
                    ))
                }
            }
        }
        if out.len() != ids.len() * dims(kind) {
            return Err(store::corrupt(
                &self.path,
                format!("{kind} descriptors are missing"),
            ));
        }
        Ok(out)
    }

    /// [`Atlas::vectors_of`], kept in memory after the first read (for the small families
    /// every query scans).
    pub fn cached_vectors_of(
        &self,
        kind: DescriptorKind,
        ids: std::ops::Range<u32>,
    ) -> Result<std::sync::Arc<Vec<f32>>> {
        let key = (kind, ids.start, ids.end);
        if let Some(v) = self
            .vector_cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&key)
        {
            return Ok(v.clone());
        }
        let v = std::sync::Arc::new(self.vectors_of(kind, ids)?);
        self.vector_cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, v.clone());
        Ok(v)
    }

    /// The library entries a query vector of `kind` is compared with: its `k` nearest by
    /// the tree (for the position kind, also those of the reversed curve, since reversal
    /// swaps the harmonics `n` and `-n`), plus the `per_simple_family` nearest entries of
    /// every family other than the four-bar ones, found by a scan of their (few, cached)
    /// vectors so that four-bars crowding the tree's answer never hide them. Sorted, no
    /// duplicates.
    pub fn candidates(
        &self,
        kind: DescriptorKind,
        query: &[f32],
        k: usize,
        per_simple_family: usize,
    ) -> Result<Vec<u32>> {
        let mut queries = vec![query.to_vec()];
        if kind == DescriptorKind::Position {
            queries.push(reversed_position(query));
        }
        let mut ids = Vec::new();
        for q in &queries {
            ids.extend(self.nearest(kind, q, k)?.iter().map(|n| n.entry));
        }
        for f in self.info.families.iter().filter(|f| {
            f.entries > 0
                && f.name != FamilyKind::FourBar.name()
                && f.name != FamilyKind::FourBarPortion.name()
        }) {
            let tree = self.family_tree(kind, f.first_entry..f.first_entry + f.entries as u32)?;
            for q in &queries {
                let near = tree.nearest(q, per_simple_family)?;
                ids.extend(near.iter().map(|n| f.first_entry + n.entry));
            }
        }
        ids.sort_unstable();
        ids.dedup();
        Ok(ids)
    }

    /// A k-d tree over the `kind` vectors of the entries `ids` alone (one family's), built
    /// on first use and kept; its entry ids count from `ids.start`.
    fn family_tree(
        &self,
        kind: DescriptorKind,
        ids: std::ops::Range<u32>,
    ) -> Result<std::sync::Arc<KdIndex>> {
        let key = (kind, ids.start, ids.end);
        let lock = || self.family_trees.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(t) = lock().get(&key) {
            return Ok(t.clone());
        }
        let tree = std::sync::Arc::new(KdIndex::build(kind, &self.cached_vectors_of(kind, ids)?)?);
        lock().insert(key, tree.clone());
        Ok(tree)
    }

    /// The serialized tree of `kind`, as stored.
    pub fn tree_bytes(&self, kind: DescriptorKind) -> Result<Vec<u8>> {
        store::tree_bytes(&self.conn(), &self.path, kind)
    }
}

/// The position index vector of the same curve traced the other way (harmonics `n` and
/// `-n` swap; layout `n = -h..-1` then `1..h`).
pub fn reversed_position(v: &[f32]) -> Vec<f32> {
    let h = v.len() / 2;
    v[h..]
        .iter()
        .rev()
        .chain(v[..h].iter().rev())
        .copied()
        .collect()
}

fn read_info(conn: &Connection, path: &Path) -> Result<LibraryInfo> {
    let get = |key: &str| store::meta_value(conn, path, key);
    let corrupt = |key: &str| store::corrupt(path, format!("meta `{key}` is malformed"));
    let number = |key: &str| -> Result<usize> { get(key)?.parse().map_err(|_| corrupt(key)) };
    let json = |key: &str| -> Result<serde_json::Value> {
        serde_json::from_str(&get(key)?).map_err(|_| corrupt(key))
    };
    let descriptors: Vec<DescriptorInfo> = json("descriptors")?
        .as_array()
        .ok_or_else(|| corrupt("descriptors"))?
        .iter()
        .map(|d| DescriptorInfo {
            name: d["name"].as_str().unwrap_or_default().to_string(),
            version: d["version"].as_u64().unwrap_or_default() as u32,
            dims: d["dims"].as_u64().unwrap_or_default() as usize,
        })
        .collect();
    let mut stmt = conn
        .prepare("SELECT name, version, mechanism, entries, first_entry, settings FROM families ORDER BY id")
        .map_err(read_error(path))?;
    let families = stmt
        .query_map([], |r| {
            Ok((
                r.get::<_, i64>(3)?,
                r.get::<_, i64>(4)?,
                FamilyInfo {
                    name: r.get(0)?,
                    version: r.get(1)?,
                    mechanism: r.get(2)?,
                    entries: 0,
                    first_entry: 0,
                    settings: serde_json::from_str(&r.get::<_, String>(5)?).unwrap_or_default(),
                },
            ))
        })
        .and_then(|rows| rows.collect::<rusqlite::Result<Vec<_>>>())
        .map_err(read_error(path))?
        .into_iter()
        .map(|(entries, first, mut f)| {
            let count = |v: i64, what: &str| {
                u32::try_from(v).map_err(|_| {
                    store::corrupt(path, format!("family `{}`: {what} is {v}", f.name))
                })
            };
            f.entries = count(entries, "entries")? as usize;
            f.first_entry = count(first, "first_entry")?;
            Ok(f)
        })
        .collect::<Result<Vec<_>>>()?;
    let info = LibraryInfo {
        file: path.to_path_buf(),
        bytes: std::fs::metadata(path).map(|m| m.len()).unwrap_or(0),
        format_version: store::FORMAT_VERSION,
        kinatlas_version: get("kinatlas_version")?,
        entries: number("entries")?,
        samples: number("samples")?,
        harmonics: number("harmonics")?,
        descriptors,
        families,
        build_seconds: get("build_seconds")?
            .parse()
            .map_err(|_| corrupt("build_seconds"))?,
        preset: json("preset")?,
        verified: store::is_verified(path),
    };
    check_info(&info).map_err(|e| store::corrupt(path, e))?;
    Ok(info)
}

/// The cheap consistency checks of every open: build parameters in range, the descriptor
/// kinds this kinatlas indexes, known families numbering their entries consecutively from 0
/// and adding up to the entry count.
pub(crate) fn check_info(info: &LibraryInfo) -> std::result::Result<(), String> {
    DescriptorOptions {
        samples: info.samples,
        harmonics: info.harmonics,
    }
    .validate()
    .map_err(|e| {
        format!(
            "meta samples {} / harmonics {}: {e}",
            info.samples, info.harmonics
        )
    })?;
    if info.harmonics < INDEX_HARMONICS {
        return Err(format!(
            "meta harmonics {} is below the {INDEX_HARMONICS} the trees index",
            info.harmonics
        ));
    }
    for kind in DescriptorKind::ALL {
        let stored = info.descriptors.iter().find(|d| d.name == kind.name());
        if stored.is_none_or(|d| d.dims != dims(kind)) {
            return Err(format!(
                "meta descriptors: {kind} is missing or not of {} dimensions",
                dims(kind)
            ));
        }
    }
    let mut next = 0usize;
    for f in &info.families {
        if FamilyKind::from_name(&f.name).is_none() {
            return Err(format!("unknown family `{}`", f.name));
        }
        if f.first_entry as usize != next {
            return Err(format!(
                "family `{}` starts at entry {}, not {next}",
                f.name, f.first_entry
            ));
        }
        next += f.entries;
    }
    if next != info.entries || info.entries > u32::MAX as usize {
        return Err(format!(
            "the families hold {next} entries, meta says {}",
            info.entries
        ));
    }
    Ok(())
}
