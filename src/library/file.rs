//! One library file opened ([`LibraryFile`]): a whole library, or one shard of a set. It
//! answers the [`Shard`] calls from its SQLite file and k-d trees, with global entry ids.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use rayon::prelude::*;
use rusqlite::Connection;

use crate::error::{Error, Result};
use crate::library::family::FamilyKind;
use crate::library::index::{dims, KdIndex, Neighbour, INDEX_HARMONICS};
use crate::library::info::{DescriptorInfo, Entry, FamilyInfo, LibraryInfo};
use crate::library::shard::{Shard, ShardPart};
use crate::library::store::{self, read_error};
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

/// One library file opened: a whole library or one shard of a set. Its trees load on first
/// use of their kind, read into memory as archives and queried in place.
pub struct LibraryFile {
    path: PathBuf,
    /// Its first id (0 unless a shard): tree items count from it.
    first: u32,
    conn: Mutex<Connection>,
    info: LibraryInfo,
    /// Class labels by id.
    classes: Vec<String>,
    /// `meta`'s checksum of the entries ([`store::EntryChecksum`]).
    entries_checksum: String,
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

impl LibraryFile {
    /// Opens a library file, checking that it is one and of this format version.
    pub fn open(path: &Path) -> Result<LibraryFile> {
        let conn = store::open(path)?;
        let info = read_info(&conn, path)?;
        let mut trees = vec![(store::ALL, info.entries)];
        trees.extend(own_trees(&info).map(|f| (f.name.as_str(), f.entries)));
        store::check_tables(&conn, path, first_id(&info), info.entries, &trees)?;
        let classes = read_classes(&conn, path)?;
        let entries_checksum = store::meta_value(&conn, path, "entries_checksum")?;
        // Entries are read at random by queries: map the file rather than copy its pages.
        conn.pragma_update(None, "mmap_size", 1i64 << 31)
            .map_err(read_error(path))?;
        let file = LibraryFile {
            first: first_id(&info),
            path: path.to_path_buf(),
            conn: Mutex::new(conn),
            info,
            classes,
            entries_checksum,
            indexes: Default::default(),
            family_trees: Default::default(),
        };
        // A shard's last entry is the one its meta names (one row: cheap).
        if let Some(part) = &file.info.shard {
            let last = file.entry(part.end.saturating_sub(1))?;
            let found = store::entry_checksum(last.id, &last.params, last.class.as_deref());
            if found != part.last {
                return Err(store::corrupt(
                    path,
                    format!(
                        "its last entry {} is not the one its meta records (checksum {found}, \
                         not {})",
                        last.id, part.last
                    ),
                ));
            }
        }
        Ok(file)
    }

    /// The checksum of the entries its `meta` records ([`store::EntryChecksum`]).
    pub fn recorded_checksum(&self) -> &str {
        &self.entries_checksum
    }

    /// The checksum of the entries as the `entries` table holds them now: every row read
    /// (a scan of the table).
    pub fn entries_checksum(&self) -> Result<String> {
        let conn = self.conn();
        let mut stmt = conn
            .prepare("SELECT id, params, class FROM entries ORDER BY id")
            .map_err(read_error(&self.path))?;
        let mut rows = stmt.query([]).map_err(read_error(&self.path))?;
        let mut checksum = store::EntryChecksum::default();
        let corrupt = |detail: String| store::corrupt(&self.path, detail);
        while let Some(row) = rows.next().map_err(read_error(&self.path))? {
            let read = || -> rusqlite::Result<(i64, Vec<u8>, Option<i64>)> {
                Ok((row.get(0)?, row.get(1)?, row.get(2)?))
            };
            let (id, params, class) = read().map_err(read_error(&self.path))?;
            let id = u32::try_from(id).map_err(|_| corrupt(format!("an entry id {id}")))?;
            let (params, class) = self.decode(id, &params, class)?;
            checksum.add(id, &params, class);
        }
        Ok(checksum.hex())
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
        // Threads that ask at once wait for the connection; the first one reads the tree.
        let conn = self.conn();
        if let Some(index) = cell.get() {
            return Ok(index);
        }
        let index = store::read_tree(&conn, &self.path, kind, store::ALL, self.info.entries)?;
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
        if let Some(trees) = cell.get() {
            return Ok(trees);
        }
        let trees = own_trees(&self.info)
            .map(|f| {
                let tree = store::read_tree(&conn, &self.path, kind, &f.name, f.entries)?;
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

    /// One entry.
    pub fn entry(&self, id: u32) -> Result<Entry> {
        let end = self.first as u64 + self.info.entries as u64;
        if !(u64::from(id) >= u64::from(self.first) && u64::from(id) < end) {
            return Err(Error::InvalidOption(format!(
                "no entry {id} in {} (it holds entries {}..{end})",
                self.path.display(),
                self.first
            )));
        }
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
        let (params, class) = self.decode(id, &params, class)?;
        Ok(Entry {
            id,
            family,
            params,
            class: class.map(str::to_string),
        })
    }

    /// Entry `id`'s parameters and class label from its stored row.
    fn decode(
        &self,
        id: u32,
        params: &[u8],
        class: Option<i64>,
    ) -> Result<(Vec<f64>, Option<&str>)> {
        let corrupt = |detail: String| store::corrupt(&self.path, detail);
        let params = store::f64s(params)
            .ok_or_else(|| corrupt(format!("entry {id} has malformed parameters")))?;
        let class = class
            .map(|c| {
                usize::try_from(c)
                    .ok()
                    .and_then(|c| self.classes.get(c))
                    .map(String::as_str)
                    .ok_or_else(|| corrupt(format!("entry {id} has an unknown class {c}")))
            })
            .transpose()?;
        Ok((params, class))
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

    /// The stored archive of the `kind` tree over every entry.
    pub fn tree_bytes(&self, kind: DescriptorKind) -> Result<Vec<u8>> {
        Ok(self.index(kind)?.as_bytes().to_vec())
    }
}

impl Shard for LibraryFile {
    fn info(&self) -> &LibraryInfo {
        &self.info
    }

    fn load(&self, kind: DescriptorKind) -> Result<usize> {
        self.index(kind)?;
        Ok(1 + self.family_trees(kind)?.len())
    }

    fn nearest(&self, kind: DescriptorKind, query: &[f32], k: usize) -> Result<Vec<Neighbour>> {
        let mut near = self.index(kind)?.nearest(query, k)?;
        near.iter_mut().for_each(|n| n.entry += self.first);
        Ok(near)
    }

    fn family_nearest(
        &self,
        kind: DescriptorKind,
        family: &str,
        query: &[f32],
        k: usize,
    ) -> Result<Vec<Neighbour>> {
        let trees = self.family_trees(kind)?;
        let Some((first, tree)) = own_trees(&self.info)
            .zip(trees)
            .find(|(f, _)| f.name == family)
            .map(|(_, t)| t)
        else {
            return Ok(Vec::new());
        };
        let mut near = tree.nearest(query, k)?;
        near.iter_mut().for_each(|n| n.entry += first);
        Ok(near)
    }

    fn nearest_many(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        queries
            .par_iter()
            .map(|q| Shard::nearest(self, kind, q, k))
            .collect()
    }

    fn nearest_many_within(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
        radius: &[f32],
    ) -> Result<Vec<Vec<Neighbour>>> {
        let index = self.index(kind)?;
        queries
            .par_iter()
            .zip(radius)
            .map(|(q, &r)| {
                let mut near = index.nearest_within(q, k, r)?;
                near.iter_mut().for_each(|n| n.entry += self.first);
                Ok(near)
            })
            .collect()
    }

    fn probe_many(&self, kind: DescriptorKind, queries: &[Vec<f32>]) -> Result<Vec<f32>> {
        let index = self.index(kind)?;
        queries.par_iter().map(|q| index.probe(q)).collect()
    }

    fn family_nearest_many(
        &self,
        kind: DescriptorKind,
        family: &str,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        queries
            .par_iter()
            .map(|q| Shard::family_nearest(self, kind, family, q, k))
            .collect()
    }

    fn entries(&self, ids: &[u32]) -> Result<Vec<Entry>> {
        ids.iter().map(|&id| self.entry(id)).collect()
    }

    fn vectors(&self, kind: DescriptorKind) -> Result<Vec<f32>> {
        LibraryFile::vectors(self, kind)
    }

    fn family_vectors(&self, kind: DescriptorKind) -> Result<Vec<(u32, Vec<f32>)>> {
        LibraryFile::family_vectors(self, kind)
    }
}

/// The first id a library file holds: its shard's first, or 0.
fn first_id(info: &LibraryInfo) -> u32 {
    info.shard.as_ref().map_or(0, |s| s.first)
}

/// The families with trees of their own ([`store::own_tree`]) that hold entries.
pub(crate) fn own_trees(info: &LibraryInfo) -> impl Iterator<Item = &FamilyInfo> {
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
        // Reading every byte is for `info` alone ([`crate::library::atlas::Atlas::check_verified`]).
        verified: false,
        shard: store::meta_option(conn, path, "shard")?
            .map(|text| serde_json::from_str::<ShardPart>(&text).map_err(|_| corrupt("shard")))
            .transpose()?,
        shards: Vec::new(),
    };
    check_info(&info).map_err(|e| store::corrupt(path, e))?;
    // A shard names the preset its meta holds, by name and by the hash of its settings.
    if let Some(part) = &info.shard {
        let hash = format!("{:08x}", crc32fast::hash(get("preset")?.as_bytes()));
        let name = info.preset["name"].as_str().unwrap_or_default();
        if part.preset_hash != hash || part.preset != name {
            return Err(store::corrupt(
                path,
                format!(
                    "meta shard names preset `{}` ({}), but the file was built from `{name}` \
                     ({hash})",
                    part.preset, part.preset_hash
                ),
            ));
        }
    }
    Ok(info)
}

/// The cheap consistency checks of every open: build parameters in range, the descriptor
/// kinds this kinatlas indexes, known families numbering their entries consecutively from 0
/// (from a shard's first id) and adding up to the entry count.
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
    let first = first_id(info) as usize;
    if let Some(s) = &info.shard {
        if s.end as usize != first + info.entries || s.index == 0 || s.index > s.count {
            return Err(format!(
                "meta shard {}/{} of entries {}..{} does not match its {} entries",
                s.index, s.count, s.first, s.end, info.entries
            ));
        }
    }
    let mut next = first;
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
    if next - first != info.entries || next > u32::MAX as usize {
        return Err(format!(
            "the families hold {} entries, meta says {}",
            next - first,
            info.entries
        ));
    }
    Ok(())
}
