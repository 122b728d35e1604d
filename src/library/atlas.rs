//! An opened library: its build information, entries, and k-nearest-neighbour queries per
//! descriptor kind. Trees load on first use of their kind, read into memory as archives and
//! queried in place.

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
/// `$XDG_DATA_HOME/kinatlas/default-v2.sqlite` (`~/.local/share/kinatlas/...` without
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
    /// Class labels by id.
    classes: Vec<String>,
    /// Each kind's tree over every entry.
    indexes: [OnceLock<KdIndex>; 4],
    /// Each kind's trees of the families with their own ([`store::own_tree`]), in family
    /// order.
    family_trees: [OnceLock<Vec<(u32, KdIndex)>>; 4],
}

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
        let mut trees = vec![(store::ALL, info.entries)];
        trees.extend(own_trees(&info).map(|f| (f.name.as_str(), f.entries)));
        store::check_tables(&conn, path, info.entries, &trees)?;
        let classes = read_classes(&conn, path)?;
        // Entries are read at random by queries: map the file rather than copy its pages.
        conn.pragma_update(None, "mmap_size", 1i64 << 31)
            .map_err(read_error(path))?;
        Ok(Atlas {
            path: path.to_path_buf(),
            conn: Mutex::new(conn),
            info,
            classes,
            indexes: Default::default(),
            family_trees: Default::default(),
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

    /// The tree of `kind` over every entry, loaded on first use.
    pub fn index(&self, kind: DescriptorKind) -> Result<&KdIndex> {
        let cell = &self.indexes[position(kind)];
        if let Some(index) = cell.get() {
            return Ok(index);
        }
        let index = store::read_tree(&self.conn(), &self.path, kind, store::ALL)?;
        self.check_len(&index, store::ALL, self.info.entries)?;
        Ok(cell.get_or_init(|| index))
    }

    fn check_len(&self, index: &KdIndex, scope: &str, entries: usize) -> Result<()> {
        if index.len() == entries {
            return Ok(());
        }
        Err(store::corrupt(
            &self.path,
            format!(
                "the {} index of `{scope}` has {} of {entries} entries",
                index.kind(),
                index.len()
            ),
        ))
    }

    /// The trees of `kind` of the families with their own, with each family's first entry
    /// (their items count from it), loaded on first use.
    fn family_trees(&self, kind: DescriptorKind) -> Result<&[(u32, KdIndex)]> {
        let cell = &self.family_trees[position(kind)];
        if let Some(trees) = cell.get() {
            return Ok(trees);
        }
        let conn = self.conn();
        let trees = own_trees(&self.info)
            .map(|f| {
                let tree = store::read_tree(&conn, &self.path, kind, &f.name)?;
                self.check_len(&tree, &f.name, f.entries)?;
                Ok((f.first_entry, tree))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(cell.get_or_init(|| trees))
    }

    /// Loads every tree now (otherwise each loads on first use); the number of trees.
    pub fn load_indexes(&self) -> Result<usize> {
        DescriptorKind::ALL.into_iter().try_fold(0, |count, k| {
            self.index(k)?;
            Ok(count + 1 + self.family_trees(k)?.len())
        })
    }

    /// The `k` entries whose `kind` index vectors are nearest to `query`, nearest first.
    pub fn nearest(&self, kind: DescriptorKind, query: &[f32], k: usize) -> Result<Vec<Neighbour>> {
        self.index(kind)?.nearest(query, k)
    }

    /// One entry.
    pub fn entry(&self, id: u32) -> Result<Entry> {
        let conn = self.conn();
        let (params, class): (Vec<u8>, Option<i64>) = conn
            .prepare_cached("SELECT params, class FROM entries WHERE id = ?1")
            .and_then(|mut s| s.query_row([id], |r| Ok((r.get(0)?, r.get(1)?))))
            .map_err(|e| match e {
                rusqlite::Error::QueryReturnedNoRows => {
                    Error::InvalidOption(format!("no entry {id}"))
                }
                e => read_error(&self.path)(e),
            })?;
        let corrupt = |detail: String| store::corrupt(&self.path, detail);
        let families = &self.info.families;
        // Families number their entries consecutively from 0 (checked on open).
        let family = families
            .partition_point(|f| f.first_entry <= id)
            .checked_sub(1)
            .and_then(|f| FamilyKind::from_name(&families[f].name))
            .ok_or_else(|| corrupt(format!("entry {id} is in no family")))?;
        let params = store::f64s(&params)
            .ok_or_else(|| corrupt(format!("entry {id} has malformed parameters")))?;
        let class = class
            .map(|c| {
                usize::try_from(c)
                    .ok()
                    .and_then(|c| self.classes.get(c))
                    .cloned()
                    .ok_or_else(|| corrupt(format!("entry {id} has an unknown class {c}")))
            })
            .transpose()?;
        Ok(Entry {
            id,
            family,
            params,
            class,
        })
    }

    /// Every entry's `kind` index vector, end to end in entry order, as the tree holds
    /// them (the linear-scan oracle's input, and what the tree was built from).
    pub fn vectors(&self, kind: DescriptorKind) -> Result<Vec<f32>> {
        self.index(kind)?
            .vectors()
            .map_err(|e| store::corrupt(&self.path, e))
    }

    /// The `kind` index vectors of the families with their own trees, each with its
    /// family's first entry: what those trees hold, end to end in entry order.
    pub fn family_vectors(&self, kind: DescriptorKind) -> Result<Vec<(u32, Vec<f32>)>> {
        self.family_trees(kind)?
            .iter()
            .map(|(first, tree)| {
                let v = tree.vectors().map_err(|e| store::corrupt(&self.path, e))?;
                Ok((*first, v))
            })
            .collect()
    }

    /// The library entries a query vector of `kind` is compared with: its `k` nearest by
    /// the tree (for the position kind, also those of the reversed curve, since reversal
    /// swaps the harmonics `n` and `-n`), plus the `per_simple_family` nearest entries of
    /// every family with its own tree, so that four-bars crowding the whole tree's answer
    /// never hide them. With `only`, just the entries of those families are wanted: when
    /// each has its own tree and `k <= per_simple_family`, the whole tree is not searched,
    /// as its `k` nearest of a family are that family's `k` nearest (ties of equal distance
    /// aside). Sorted, no duplicates.
    pub fn candidates(
        &self,
        kind: DescriptorKind,
        query: &[f32],
        k: usize,
        per_simple_family: usize,
        only: Option<&[&str]>,
    ) -> Result<Vec<u32>> {
        let mut queries = vec![query.to_vec()];
        if kind == DescriptorKind::Position {
            queries.push(reversed_position(query));
        }
        let own: Vec<&str> = own_trees(&self.info).map(|f| f.name.as_str()).collect();
        let whole = only.is_none_or(|only| {
            k > per_simple_family || only.iter().any(|name| !own.contains(name))
        });
        let mut ids = Vec::new();
        if whole {
            for q in &queries {
                ids.extend(self.nearest(kind, q, k)?.iter().map(|n| n.entry));
            }
        }
        for (name, (first, tree)) in own.iter().zip(self.family_trees(kind)?) {
            if only.is_some_and(|only| !only.contains(name)) {
                continue;
            }
            for q in &queries {
                let near = tree.nearest(q, per_simple_family)?;
                ids.extend(near.iter().map(|n| first + n.entry));
            }
        }
        ids.sort_unstable();
        ids.dedup();
        Ok(ids)
    }

    /// The stored archive of the `kind` tree over every entry.
    pub fn tree_bytes(&self, kind: DescriptorKind) -> Result<Vec<u8>> {
        Ok(self.index(kind)?.as_bytes().to_vec())
    }
}

/// The families with trees of their own ([`store::own_tree`]) that hold entries.
fn own_trees(info: &LibraryInfo) -> impl Iterator<Item = &FamilyInfo> {
    info.families
        .iter()
        .filter(|f| f.entries > 0 && store::own_tree(&f.name))
}

/// The class labels, by id.
fn read_classes(conn: &Connection, path: &Path) -> Result<Vec<String>> {
    let rows: Vec<(i64, String)> = conn
        .prepare("SELECT id, name FROM classes ORDER BY id")
        .and_then(|mut s| {
            s.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?
                .collect::<rusqlite::Result<_>>()
        })
        .map_err(read_error(path))?;
    if rows.iter().enumerate().any(|(i, (id, _))| *id != i as i64) {
        return Err(store::corrupt(path, "class ids are not numbered from 0"));
    }
    Ok(rows.into_iter().map(|(_, name)| name).collect())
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
