//! The offline library build: every family's entries generated in parallel (collected by
//! candidate index, so any thread count gives the same library), described with all four
//! descriptors, stored, and indexed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::library::candidates::{describe_candidates, vector_range, Described};
use crate::library::family::Family;
use crate::library::index::{dims, KdIndex};
use crate::library::output::{check_output, OutputKind};
use crate::library::preset::Preset;
use crate::library::progress::BuildEvent;
use crate::library::shard::{preset_hash, ShardPart, ShardSpec};
use crate::library::shard_set::{Manifest, MANIFEST_FORMAT};
use crate::library::store::{
    entry_checksum, own_tree, EntryChecksum, EntryRow, StoreWriter, ALL, FORMAT_VERSION,
};
use crate::library::yields::YieldTable;
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

/// Candidates generated per parallel step.
const CHUNK: usize = 16_384;

/// What a finished build made.
#[derive(Clone, Debug, Serialize)]
pub struct BuildSummary {
    /// The library file.
    pub file: PathBuf,
    /// Preset name.
    pub preset: String,
    /// Entries per family, in library order.
    pub families: Vec<FamilyCount>,
    /// All entries.
    pub entries: usize,
    /// Wall time, seconds.
    pub seconds: f64,
    /// File size, bytes.
    pub bytes: u64,
    /// Worker threads used.
    pub threads: usize,
    /// The shard written, when one was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardPart>,
}

/// A family's entry count.
#[derive(Clone, Debug, Serialize)]
pub struct FamilyCount {
    /// Family name.
    pub name: String,
    /// Entries.
    pub entries: usize,
}

/// Builds the library `preset` describes into `out` (atomically: see [`StoreWriter`]), on
/// the current rayon thread pool.
pub fn build(
    preset: &Preset,
    out: &Path,
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<BuildSummary> {
    let mut built = build_parts(preset, &[(None, out.to_path_buf())], None, progress)?;
    built
        .pop()
        .ok_or_else(|| Error::InvalidOption("the build wrote no library".into()))
}

/// Builds shard `spec` of the library `preset` describes into `out` (atomically): the
/// entries of its id range ([`ShardSpec::range`]), with their ids, parameters and
/// descriptors as the unsharded library has them, and trees over just them.
///
/// Without `yields` the entries before the range are generated too, to number them, but
/// not stored. With a [`YieldTable`] of the preset the shard skips the families before its
/// range and starts generating at the block that holds the entry just before its first id
/// (whose checksum it records, [`ShardPart::previous`]), so it generates about its own
/// share; the file is the same. A table that does not reach the range's
/// start is an error naming the blocks to count.
pub fn build_shard(
    preset: &Preset,
    spec: ShardSpec,
    yields: Option<&YieldTable>,
    out: &Path,
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<BuildSummary> {
    let parts = [(Some(spec), out.to_path_buf())];
    let mut built = build_parts(preset, &parts, yields, progress)?;
    built
        .pop()
        .ok_or_else(|| Error::InvalidOption("the build wrote no shard".into()))
}

/// What a shard-set build made.
#[derive(Clone, Debug, Serialize)]
pub struct ShardSetSummary {
    /// The manifest.
    pub manifest: PathBuf,
    /// Each shard's build, in shard order.
    pub shards: Vec<BuildSummary>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// The file of shard `index` of `count` of a set whose manifest is `manifest`: beside it,
/// named after it (`set.toml` → `set.shard-2-of-4.sqlite`).
pub fn shard_file(manifest: &Path, index: u32, count: u32) -> PathBuf {
    let stem = manifest
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "library".into());
    manifest.with_file_name(format!("{stem}.shard-{index}-of-{count}.sqlite"))
}

/// Builds all `count` shards of the library `preset` describes in one pass (each entry
/// generated once), beside the manifest `manifest` ([`shard_file`]), and writes the
/// manifest last. Each shard file is written atomically. The manifest and every shard file
/// must be new or of their kind ([`check_output`]), checked before any work.
pub fn build_shard_set(
    preset: &Preset,
    count: u32,
    manifest: &Path,
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<ShardSetSummary> {
    let start = Instant::now();
    check_output(manifest, OutputKind::Manifest)?;
    let parts = (1..=count)
        .map(|i| {
            Ok((
                Some(ShardSpec::new(i, count)?),
                shard_file(manifest, i, count),
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let shards = build_parts(preset, &parts, None, progress)?;
    let names = parts
        .iter()
        .map(|(_, f)| PathBuf::from(f.file_name().unwrap_or_default()))
        .collect();
    Manifest {
        format: MANIFEST_FORMAT.into(),
        preset: preset.name.clone(),
        preset_hash: preset_hash(preset),
        shards: names,
    }
    .write(manifest)?;
    Ok(ShardSetSummary {
        manifest: manifest.to_path_buf(),
        shards,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// One file being built: a whole library or one shard, the ids `first..end` it takes.
struct Part {
    writer: StoreWriter,
    out: PathBuf,
    spec: Option<ShardSpec>,
    first: u32,
    end: Option<u32>,
    vectors: [Vec<f32>; 4],
    families: Vec<FamilyCount>,
    /// The checksum of its entries so far.
    checksum: EntryChecksum,
    /// The checksum of the entry just before its range, once generated.
    previous: Option<String>,
    /// The checksum of its last entry so far.
    last: Option<String>,
}

impl Part {
    fn takes(&self, id: usize) -> bool {
        id >= self.first as usize && self.end.is_none_or(|e| id < e as usize)
    }
}

/// Builds the files `parts` (a whole library, `None`, or a shard) in one generation pass;
/// with `yields`, each family's generation starts where the first part's range needs it
/// ([`YieldTable::start`]).
fn build_parts(
    preset: &Preset,
    parts: &[(Option<ShardSpec>, PathBuf)],
    yields: Option<&YieldTable>,
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<Vec<BuildSummary>> {
    preset.validate()?;
    if let Some(table) = yields {
        table.check(preset)?;
    }
    let estimate = estimated_entries(preset);
    for (spec, out) in parts {
        let share = spec.map_or(1.0, |s| 1.0 / f64::from(s.count));
        check_space(preset, out, share)?;
    }
    let start = Instant::now();
    let options = preset.descriptor_options();
    let mut files = Vec::new();
    for (spec, out) in parts {
        let (first, end) = spec.map_or((0, None), |s| s.range(estimate));
        files.push(Part {
            writer: StoreWriter::create(out, first)?,
            out: out.clone(),
            spec: *spec,
            first,
            end,
            vectors: Default::default(),
            families: Vec::new(),
            checksum: EntryChecksum::default(),
            previous: None,
            last: None,
        });
    }
    // Generation stops once every part is full.
    let limit = files
        .iter()
        .map(|p| p.end)
        .try_fold(0u32, |m, e| e.map(|e| m.max(e)));
    // With a yield table, each family is generated from where the earliest part needs it:
    // from the entry before its range, whose checksum the shard records.
    let first = files
        .iter()
        .map(|p| (p.first as usize).saturating_sub(1))
        .min()
        .unwrap_or(0);
    let mut total = 0usize;
    for (id, family) in preset.families().into_iter().enumerate() {
        let from = match yields {
            Some(table) => table.start(family, total, first)?,
            None => (0, 0),
        };
        total += write_family(
            &mut files,
            id as i64,
            family,
            &options,
            (total, limit),
            from,
            progress,
        )?;
    }
    let mut summaries = Vec::new();
    let mut done = Vec::new();
    for mut part in files {
        let entries: usize = part.families.iter().map(|f| f.entries).sum();
        let shard = match part.spec {
            None => None,
            Some(spec) if entries == 0 => {
                return Err(Error::InvalidOption(format!(
                    "shard {spec} of the {} preset would hold no entries (the library has \
                     {total}): use fewer shards",
                    preset.name
                )))
            }
            Some(spec) => Some(ShardPart {
                index: spec.index,
                count: spec.count,
                first: part.first,
                end: part.first + entries as u32,
                preset: preset.name.clone(),
                preset_hash: preset_hash(preset),
                previous: match part.first {
                    0 => None,
                    first => Some(part.previous.clone().ok_or_else(|| {
                        Error::InvalidOption(format!(
                            "shard {spec}: entry {} before its range was never generated",
                            first - 1
                        ))
                    })?),
                },
                last: part.last.clone().unwrap_or_default(),
            }),
        };
        let checksum = std::mem::take(&mut part.checksum).hex();
        part.writer.meta("entries_checksum", &checksum)?;
        write_indexes(&mut part.writer, &part.vectors, &part.families, progress)?;
        write_meta(
            &mut part.writer,
            preset,
            &options,
            entries,
            start.elapsed().as_secs_f64(),
        )?;
        if let Some(shard) = &shard {
            let json = serde_json::to_string(shard)
                .map_err(|e| Error::InvalidOption(format!("cannot record the shard: {e}")))?;
            part.writer.meta("shard", &json)?;
        }
        summaries.push(BuildSummary {
            file: part.out.clone(),
            preset: preset.name.clone(),
            families: part.families,
            entries,
            seconds: 0.0,
            bytes: 0,
            threads: rayon::current_num_threads(),
            shard,
        });
        done.push(part.writer);
    }
    // Every part complete: rename them into place.
    for (writer, summary) in done.into_iter().zip(&mut summaries) {
        writer.finish()?;
        summary.seconds = start.elapsed().as_secs_f64();
        summary.bytes = std::fs::metadata(&summary.file).map_or(0, |m| m.len());
    }
    Ok(summaries)
}

/// The entries a preset is expected to make: its families' targets, else their
/// candidates (what shard ranges split).
pub fn estimated_entries(preset: &Preset) -> u64 {
    preset
        .families()
        .iter()
        .map(|f| f.target_entries().unwrap_or(f.candidates()) as u64)
        .fold(0u64, u64::saturating_add)
}

/// File bytes per entry, with margin (the built presets take 192–205).
const BYTES_PER_ENTRY: u64 = 300;

/// Refuses a build that would not fit on the destination's file system, before any work:
/// the estimate is the preset's entries (its targets, else its candidates) at
/// [`BYTES_PER_ENTRY`], times the `share` of them the file holds. A destination whose
/// folder does not exist yet is not estimated.
fn check_space(preset: &Preset, out: &Path, share: f64) -> Result<()> {
    let entries = (estimated_entries(preset) as f64 * share) as u64;
    let need = entries.saturating_mul(BYTES_PER_ENTRY);
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match fs4::available_space(dir) {
        Ok(free) if free < need => Err(std::io::Error::new(
            std::io::ErrorKind::StorageFull,
            format!(
                "{}: {:.0} MB free, but the {} preset needs about {:.0} MB",
                dir.display(),
                free as f64 / 1e6,
                preset.name,
                need as f64 / 1e6
            ),
        )
        .into()),
        _ => Ok(()),
    }
}

/// Generates and describes one family's entries in parallel chunks, numbered on from
/// `at.0`, and stores in each part the ones of its range, appending their index vectors to
/// the part's (one list per descriptor kind); stops at `at.1`, past every part's range.
/// Generation starts at candidate `start.0`, with the family's `start.1` entries before it
/// (known from a [`YieldTable`]). Returns the family's entries.
fn write_family(
    parts: &mut [Part],
    id: i64,
    family: &dyn Family,
    options: &DescriptorOptions,
    at: (usize, Option<u32>),
    start: (usize, usize),
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<usize> {
    let (before, limit) = at;
    let (mut next, mut count) = start;
    let kind = family.kind();
    let settings = family.settings().to_string();
    for part in parts.iter_mut() {
        part.writer
            .family(id, kind.name(), kind.version(), kind.mechanism(), &settings)?;
        part.families.push(FamilyCount {
            name: kind.name().into(),
            entries: 0,
        });
    }
    let target = family.target_entries();
    let candidates = family.candidates();
    progress(BuildEvent::Family {
        name: kind.name(),
        expected: target.or(Some(candidates)),
    });
    while next < candidates
        && target.is_none_or(|t| count < t)
        && limit.is_none_or(|l| before + count < l as usize)
    {
        // Sized for what the target or the parts still need, whichever is nearer.
        let need = limit.map(|l| l as usize - before);
        let goal = [target, need].into_iter().flatten().min();
        let end = next
            .saturating_add(chunk_size(goal, count, next))
            .min(candidates);
        let mut described = describe_candidates(family, next..end, options);
        if let Some(t) = target {
            described.truncate(t - count);
        }
        for part in parts.iter_mut() {
            let first = before + count;
            if let Some(at) = (part.first as usize)
                .checked_sub(1)
                .and_then(|p| p.checked_sub(first))
                .filter(|&at| at < described.len())
            {
                let d = &described[at];
                part.previous = Some(entry_checksum((first + at) as u32, &d.params, d.class));
            }
            let taken: Vec<(usize, &Described)> = described
                .iter()
                .enumerate()
                .filter(|(j, _)| part.takes(first + j))
                .collect();
            let Some(&(last, last_entry)) = taken.last() else {
                continue;
            };
            let rows: Vec<EntryRow<'_>> = taken
                .iter()
                .map(|(_, d)| EntryRow {
                    params: &d.params,
                    class: d.class,
                })
                .collect();
            part.writer.entries(id, &rows)?;
            for (j, d) in &taken {
                part.checksum.add((first + j) as u32, &d.params, d.class);
                for (k, kind) in DescriptorKind::ALL.iter().enumerate() {
                    part.vectors[k].extend_from_slice(&d.vectors[vector_range(*kind)]);
                }
            }
            part.last = Some(entry_checksum(
                (first + last) as u32,
                &last_entry.params,
                last_entry.class,
            ));
            if let Some(f) = part.families.last_mut() {
                f.entries += taken.len();
            }
        }
        count += described.len();
        next = end;
        progress(BuildEvent::Entries(count));
    }
    Ok(count)
}

/// Candidates to take next: a whole chunk without a target; near a target (of entries)
/// only about as many as its yield so far needs (a small first step measures the yield).
fn chunk_size(target: Option<usize>, count: usize, next: usize) -> usize {
    match target {
        Some(t) if count > 0 && next > 0 => {
            let per_candidate = count as f64 / next as f64;
            (((t - count) as f64 / per_candidate * 1.05) as usize + 64).min(CHUNK)
        }
        Some(t) => t.clamp(64, 1024),
        None => CHUNK,
    }
}

/// Indexes each kind: one tree over every entry, and one per family with its own
/// ([`own_tree`]).
fn write_indexes(
    writer: &mut StoreWriter,
    vectors: &[Vec<f32>; 4],
    families: &[FamilyCount],
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<()> {
    for (k, kind) in DescriptorKind::ALL.into_iter().enumerate() {
        progress(BuildEvent::Indexing(kind));
        let version = kind.descriptor().version();
        writer.index(ALL, version, &KdIndex::build(kind, &vectors[k])?)?;
        let mut first = 0;
        for f in families {
            let range = first * dims(kind)..(first + f.entries) * dims(kind);
            if f.entries > 0 && own_tree(&f.name) {
                writer.index(&f.name, version, &KdIndex::build(kind, &vectors[k][range])?)?;
            }
            first += f.entries;
        }
    }
    Ok(())
}

fn write_meta(
    writer: &mut StoreWriter,
    preset: &Preset,
    options: &DescriptorOptions,
    entries: usize,
    seconds: f64,
) -> Result<()> {
    let descriptors: Vec<_> = DescriptorKind::ALL
        .iter()
        .map(|k| serde_json::json!({"name": k.name(), "version": k.descriptor().version(), "dims": dims(*k)}))
        .collect();
    for (key, value) in [
        ("format_version", FORMAT_VERSION.to_string()),
        ("kinatlas_version", env!("CARGO_PKG_VERSION").to_string()),
        ("preset", serde_json::to_string(preset).unwrap_or_default()),
        ("samples", options.samples.to_string()),
        ("harmonics", options.harmonics.to_string()),
        (
            "descriptors",
            serde_json::Value::from(descriptors).to_string(),
        ),
        ("entries", entries.to_string()),
        ("build_seconds", format!("{seconds:.3}")),
    ] {
        writer.meta(key, &value)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_build_larger_than_the_free_space_is_refused_before_any_work() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("huge.sqlite");
        let text = "name = \"huge\"\ndescription = \"test\"\n[descriptors]\nsamples = 256\n\
                    harmonics = 5\n[four_bar]\ncurves = 1000000000000000\nmax_link_ratio = 5.0\n\
                    coupler_region = [-1.0, -1.5, 2.0, 1.5]\nsampling = \"halton\"\n";
        let preset = Preset::from_toml(text, "test").unwrap();
        let err = build(&preset, &out, &|_| {}).err().unwrap().to_string();
        assert!(
            err.contains("MB free, but the huge preset needs about"),
            "{err}"
        );
        assert!(!StoreWriter::temp_path(&out).exists() && !out.exists());
        let tiny = Preset::named("tiny").unwrap();
        assert!(check_space(&tiny, &out, 1.0).is_ok());
    }
}
