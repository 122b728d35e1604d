//! The full check of a library file (`kinatlas verify`), beyond the cheap checks of every
//! open: SQLite's own integrity check, the schema, the entry and class rows, every tree's
//! checksum and contents, and a seeded sample of entries regenerated and re-described to
//! match the vectors their trees hold. A library that passes is recorded as verified
//! ([`store::is_verified`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use rusqlite::Connection;
use serde::Serialize;

use crate::error::Result;
use crate::library::candidates::{index_vectors, vector_range};
use crate::library::family::{four_bar_linkage, FamilyKind, Generated};
use crate::library::file::LibraryFile;
use crate::library::index::dims;
use crate::library::shard::Shard;
use crate::library::shard_set::{self, Manifest};
use crate::library::store::{self, read_error};
use crate::numeric::rng::SplitMix64;
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

/// Entries regenerated and re-described by default, besides each family's first and last.
pub const DEFAULT_SAMPLE: usize = 200;

/// Families of at most this many entries are re-described whole.
const SMALL_FAMILY: usize = 1_000;

/// Largest difference between a stored index-vector component and its re-description
/// (both are `f32` roundings of the same deterministic computation).
const VECTOR_TOLERANCE: f32 = 1e-5;

/// One check and what it found.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    /// What was checked.
    pub name: &'static str,
    /// Whether it passed.
    pub ok: bool,
    /// What was found, in words.
    pub detail: String,
}

/// What `verify` found.
#[derive(Clone, Debug, Serialize)]
pub struct VerifyReport {
    /// The library file.
    pub file: PathBuf,
    /// Every check passed.
    pub ok: bool,
    /// The checks, in order.
    pub checks: Vec<Check>,
    /// Entries regenerated and re-described.
    pub sampled: usize,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Checks the library at `path` fully, re-describing `sample` seeded random entries
/// besides the small families whole and each other family's first and last (a `sample` of
/// at least the entry count re-describes every entry); records a passing library as
/// verified. A shard set's manifest is checked as a set and each shard file as above (with
/// `sample` entries each), their checks named after the file. Errors only when the file is
/// not a kinatlas library (or manifest) of this version at all, or when a record
/// (`FILE.verified`) must not be written (a link, not a record, the library itself:
/// refused before any check); damage is reported.
pub fn verify(path: &Path, sample: usize, seed: u64) -> Result<VerifyReport> {
    if !shard_set::is_manifest(path) {
        store::check_record(path)?;
        return verify_file(path, sample, seed);
    }
    let start = Instant::now();
    let manifest = Manifest::read(path)?;
    for file in manifest.files(path) {
        store::check_record(&file)?;
    }
    let mut checks = Vec::new();
    let mut sampled = 0;
    let mut infos = Vec::new();
    for file in manifest.files(path) {
        match verify_file(&file, sample, seed) {
            Ok(report) => {
                sampled += report.sampled;
                checks.extend(report.checks.into_iter().map(|mut c| {
                    c.detail = format!("{}: {}", file.display(), c.detail);
                    c
                }));
            }
            Err(e) => checks.push(failed("shard file", e.to_string())),
        }
        if let Ok(f) = shard_set::open_shard(path, &file) {
            infos.push(f.info().clone());
        }
    }
    let set = if infos.len() == manifest.shards.len() {
        let refs: Vec<_> = infos.iter().collect();
        match shard_set::combine(path, Some(&manifest), &refs) {
            Ok((_, info)) => passed(
                "shard set",
                format!(
                    "{} shards, entries 0..{} each in one shard",
                    refs.len(),
                    info.entries
                ),
            ),
            Err(e) => failed("shard set", e.to_string()),
        }
    } else {
        failed(
            "shard set",
            format!(
                "{} of {} shard files open",
                infos.len(),
                manifest.shards.len()
            ),
        )
    };
    checks.insert(0, set);
    Ok(VerifyReport {
        file: path.to_path_buf(),
        ok: checks.iter().all(|c| c.ok),
        checks,
        sampled,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// [`verify`] of one library file (a whole library or one shard).
fn verify_file(path: &Path, sample: usize, seed: u64) -> Result<VerifyReport> {
    let start = Instant::now();
    let conn = store::open(path)?;
    let mut checks = vec![integrity(&conn, path), schema(&conn, path)];
    let mut sampled = 0;
    match LibraryFile::open(path) {
        Err(e) => checks.push(failed("metadata", e.to_string())),
        Ok(atlas) => {
            let shard = atlas
                .info()
                .shard
                .as_ref()
                .map(|s| {
                    format!(
                        " (shard {} of {}: entries {}..{})",
                        s.index, s.count, s.first, s.end
                    )
                })
                .unwrap_or_default();
            checks.push(passed(
                "metadata",
                format!(
                    "{} entries in {} families, {} samples, {} harmonics{shard}",
                    atlas.info().entries,
                    atlas.info().families.len(),
                    atlas.info().samples,
                    atlas.info().harmonics
                ),
            ));
            checks.push(family_counts(&conn, path, &atlas));
            checks.push(entries_checksum(&atlas));
            checks.push(trees(&atlas));
            let ids = sample_ids(&atlas, sample, seed);
            sampled = ids.len();
            checks.push(entries(&atlas, &ids));
        }
    }
    let ok = checks.iter().all(|c| c.ok);
    if ok {
        store::record_verified(path)?;
    }
    Ok(VerifyReport {
        file: path.to_path_buf(),
        ok,
        checks,
        sampled,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The first id a file holds (0 but for a shard).
fn first_id(atlas: &LibraryFile) -> u32 {
    atlas.info().shard.as_ref().map_or(0, |s| s.first)
}

fn passed(name: &'static str, detail: String) -> Check {
    Check {
        name,
        ok: true,
        detail,
    }
}

fn failed(name: &'static str, detail: String) -> Check {
    Check {
        name,
        ok: false,
        detail,
    }
}

/// `PRAGMA integrity_check`: every page, index and constraint of the SQLite file.
fn integrity(conn: &Connection, path: &Path) -> Check {
    let found: Result<Vec<String>> = conn
        .prepare("PRAGMA integrity_check(20)")
        .and_then(|mut s| {
            s.query_map([], |r| r.get(0))?
                .collect::<rusqlite::Result<Vec<String>>>()
        })
        .map_err(read_error(path));
    match found {
        Ok(rows) if rows == ["ok"] => passed("sqlite integrity", "ok".into()),
        Ok(rows) => failed("sqlite integrity", rows.join("; ")),
        Err(e) => failed("sqlite integrity", e.to_string()),
    }
}

/// Every table of the schema with exactly its columns, compared with a fresh schema.
fn schema(conn: &Connection, path: &Path) -> Check {
    let columns = |c: &Connection, table: &str| -> Result<Vec<(String, String)>> {
        c.prepare(&format!("PRAGMA table_info({table})"))
            .and_then(|mut s| {
                s.query_map([], |r| Ok((r.get(1)?, r.get(2)?)))?
                    .collect::<rusqlite::Result<Vec<_>>>()
            })
            .map_err(read_error(path))
    };
    let check = || -> Result<std::result::Result<usize, String>> {
        let fresh = store::fresh_schema().map_err(read_error(path))?;
        let tables = store::TABLES;
        for table in tables {
            let (want, found) = (columns(&fresh, table)?, columns(conn, table)?);
            if want != found {
                let found: Vec<_> = found.iter().map(|c| c.0.as_str()).collect();
                return Ok(Err(format!(
                    "table `{table}` has columns [{}]",
                    found.join(", ")
                )));
            }
        }
        Ok(Ok(tables.len()))
    };
    match check() {
        Ok(Ok(n)) => passed("schema", format!("{n} tables as written")),
        Ok(Err(e)) => failed("schema", e),
        Err(e) => failed("schema", e.to_string()),
    }
}

/// The entry rows: ids `0..entries` (from a shard's first), each class one of the class rows.
fn family_counts(conn: &Connection, path: &Path, atlas: &LibraryFile) -> Check {
    let check = || -> Result<std::result::Result<String, String>> {
        let (count, min, max): (i64, Option<i64>, Option<i64>) = conn
            .query_row("SELECT count(*), min(id), max(id) FROM entries", [], |r| {
                Ok((r.get(0)?, r.get(1)?, r.get(2)?))
            })
            .map_err(read_error(path))?;
        let entries = atlas.info().entries as i64;
        let first = i64::from(first_id(atlas));
        let ids = (entries > 0).then_some((first, first + entries - 1));
        if count != entries || min.zip(max) != ids {
            return Ok(Err(format!(
                "{count} entry rows, ids {min:?}..{max:?}, for {entries} entries"
            )));
        }
        let unknown: i64 = conn
            .query_row(
                "SELECT count(*) FROM entries WHERE class IS NOT NULL
                 AND class NOT IN (SELECT id FROM classes)",
                [],
                |r| r.get(0),
            )
            .map_err(read_error(path))?;
        if unknown > 0 {
            return Ok(Err(format!("{unknown} entries have an unknown class")));
        }
        Ok(Ok(format!(
            "{entries} entries in {} families as declared",
            atlas.info().families.len()
        )))
    };
    match check() {
        Ok(Ok(detail)) => passed("entry counts", detail),
        Ok(Err(detail)) => failed("entry counts", detail),
        Err(e) => failed("entry counts", e.to_string()),
    }
}

/// Every entry row read and checksummed: the entries the build recorded, none edited since
/// (parameters, classes), which no sample can promise.
fn entries_checksum(atlas: &LibraryFile) -> Check {
    match atlas.entries_checksum() {
        Ok(found) if found == atlas.recorded_checksum() => passed(
            "entries checksum",
            format!("{} entries as built ({found})", atlas.info().entries),
        ),
        Ok(found) => failed(
            "entries checksum",
            format!(
                "the entries' checksum is {found}, the build recorded {}: entries (parameters \
                 or classes) were edited since",
                atlas.recorded_checksum()
            ),
        ),
        Err(e) => failed("entries checksum", e.to_string()),
    }
}

/// Every tree: its checksum, its archive and its entry count; and the trees of the
/// families with their own hold the very vectors of the whole library's tree.
fn trees(atlas: &LibraryFile) -> Check {
    let check = || -> Result<std::result::Result<String, String>> {
        let count = atlas.load_indexes()?;
        for kind in DescriptorKind::ALL {
            let all = atlas.vectors(kind)?;
            for (first, own) in atlas.family_vectors(kind)? {
                let start = (first - first_id(atlas)) as usize * dims(kind);
                if all.get(start..start + own.len()) != Some(&own[..]) {
                    return Ok(Err(format!(
                        "the {kind} tree of the family from entry {first} differs from the whole tree"
                    )));
                }
            }
        }
        Ok(Ok(format!("{count} trees, checksums match")))
    };
    match check() {
        Ok(Ok(detail)) => passed("k-d trees", detail),
        Ok(Err(detail)) => failed("k-d trees", detail),
        Err(e) => failed("k-d trees", e.to_string()),
    }
}

/// Every entry of the small families (which every query scans), each other family's first
/// and last entry, and `sample` seeded random ones; sorted.
fn sample_ids(atlas: &LibraryFile, sample: usize, seed: u64) -> Vec<u32> {
    let entries = atlas.info().entries as u64;
    let base = first_id(atlas);
    let mut ids: Vec<u32> = atlas
        .info()
        .families
        .iter()
        .filter(|f| f.entries > 0)
        .flat_map(|f| {
            let last = f.first_entry + f.entries as u32 - 1;
            if f.entries <= SMALL_FAMILY {
                (f.first_entry..=last).collect()
            } else {
                vec![f.first_entry, last]
            }
        })
        .collect();
    let mut rng = SplitMix64::new(seed);
    if sample as u64 >= entries {
        ids = (base..base + entries as u32).collect();
    } else {
        ids.extend((0..sample).map(|_| base + (rng.next_u64() % entries) as u32));
    }
    ids.sort_unstable();
    ids.dedup();
    ids
}

/// The entries `ids` regenerated from their parameters and re-described: their vectors
/// must be the ones each kind's tree holds for them, and be found there by a query.
fn entries(atlas: &LibraryFile, ids: &[u32]) -> Check {
    let stored = match DescriptorKind::ALL
        .into_iter()
        .map(|kind| atlas.vectors(kind))
        .collect::<Result<Vec<_>>>()
    {
        Ok(v) => v,
        Err(e) => return failed("entries re-described", e.to_string()),
    };
    let info = atlas.info();
    let options = DescriptorOptions {
        samples: info.samples,
        harmonics: info.harmonics,
    };
    let check_one = |id: u32| -> std::result::Result<(), String> {
        let entry = atlas.entry(id).map_err(|e| e.to_string())?;
        let curve = entry
            .curve()
            .map_err(|e| format!("entry {id} does not regenerate: {e}"))?;
        if matches!(
            entry.family,
            FamilyKind::FourBar | FamilyKind::FourBarPortion
        ) {
            let class = four_bar_linkage(&entry.params)
                .map(|l| l.grashof().name())
                .map_err(|e| format!("entry {id} is no linkage: {e}"))?;
            if entry.class.as_deref() != Some(class) {
                return Err(format!(
                    "entry {id}: its class {:?} is not its linkage's Grashof class `{class}`",
                    entry.class.as_deref().unwrap_or("(none)")
                ));
            }
        }
        let generated = Generated {
            params: entry.params.clone(),
            class: None,
            curve,
        };
        let vectors = index_vectors(&generated, &options)
            .ok_or_else(|| format!("entry {id} has no finite descriptors"))?;
        for (kind, all) in DescriptorKind::ALL.into_iter().zip(&stored) {
            let d = dims(kind);
            let at = (id - first_id(atlas)) as usize;
            let stored = all.get(at * d..(at + 1) * d).unwrap_or_default();
            let fresh = &vectors[vector_range(kind)];
            let same = stored.len() == fresh.len()
                && stored
                    .iter()
                    .zip(fresh)
                    .all(|(a, b)| (a - b).abs() <= VECTOR_TOLERANCE * (1.0 + b.abs()));
            if !same {
                return Err(format!(
                    "entry {id}: its stored {kind} descriptor is not its curve's"
                ));
            }
            let nearest = atlas.nearest(kind, fresh, 1).map_err(|e| e.to_string())?;
            if nearest
                .first()
                .is_none_or(|n| n.distance > VECTOR_TOLERANCE)
            {
                return Err(format!("entry {id}: the {kind} tree does not hold it"));
            }
        }
        Ok(())
    };
    let failures: Vec<String> = ids.iter().filter_map(|&id| check_one(id).err()).collect();
    match failures.first() {
        None => passed(
            "entries re-described",
            format!("{} entries match their descriptors and trees", ids.len()),
        ),
        Some(first) => failed(
            "entries re-described",
            format!("{} of {} differ; first: {first}", failures.len(), ids.len()),
        ),
    }
}
