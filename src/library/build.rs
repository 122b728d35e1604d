//! The offline library build: every family's entries generated in parallel (collected by
//! candidate index, so any thread count gives the same library), described with all four
//! descriptors, stored, and indexed.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::Result;
use crate::library::family::{Family, Generated};
use crate::library::index::{dims, KdIndex};
use crate::library::preset::Preset;
use crate::library::store::{own_tree, EntryRow, StoreWriter, ALL, FORMAT_VERSION};
use crate::numeric::fourier::Spectrum;
use crate::shape::descriptor::{Descriptor, DescriptorKind, DescriptorOptions};
use crate::shape::signature::Signature;

/// Candidates generated per parallel step.
const CHUNK: usize = 16_384;

/// What a build reports while it runs.
#[derive(Clone, Copy, Debug)]
pub enum BuildEvent<'a> {
    /// A family starts; `expected` entries when known.
    Family {
        /// Family name.
        name: &'a str,
        /// Entries expected.
        expected: Option<usize>,
    },
    /// The current family has this many entries so far.
    Entries(usize),
    /// Building and storing the tree of one descriptor kind.
    Indexing(DescriptorKind),
}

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
}

impl BuildSummary {
    /// The summary as `kinatlas build` prints it.
    pub fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "built {} (preset {}) in {:.1} s on {} threads: {} entries, {:.1} MB",
            self.file.display(),
            self.preset,
            self.seconds,
            self.threads,
            self.entries,
            self.bytes as f64 / 1e6
        );
        for f in &self.families {
            let _ = writeln!(out, "  {:<12} {:>10}", f.name, f.entries);
        }
        out
    }
}

/// A family's entry count.
#[derive(Clone, Debug, Serialize)]
pub struct FamilyCount {
    /// Family name.
    pub name: String,
    /// Entries.
    pub entries: usize,
}

/// Index vectors of all four kinds, end to end in [`DescriptorKind::ALL`] order.
pub const VECTOR_LEN: usize = dims(DescriptorKind::Position)
    + dims(DescriptorKind::CentroidDistance)
    + dims(DescriptorKind::Curvature)
    + dims(DescriptorKind::CumulativeAngle);

/// The index vectors of all four kinds for a curve, end to end (`None` if any is not finite).
pub fn index_vectors(
    generated: &Generated,
    options: &DescriptorOptions,
) -> Option<[f32; VECTOR_LEN]> {
    let samples = generated.curve.closed_samples(options.samples).ok()?;
    let mut out = [0f32; VECTOR_LEN];
    let mut at = 0;
    let signatures = Signature::all_uniform(
        &DescriptorKind::ALL.map(|k| k.descriptor().signature()),
        &samples,
    );
    for (kind, signature) in DescriptorKind::ALL.into_iter().zip(&signatures) {
        let spectrum = Spectrum::of(&signature.values);
        let v = Descriptor::from_spectrum(kind, &spectrum, options.harmonics).index_vector();
        for x in v {
            if !x.is_finite() {
                return None;
            }
            out[at] = x as f32;
            at += 1;
        }
    }
    Some(out)
}

/// Offsets of each kind's vector within [`index_vectors`]' output.
pub fn vector_range(kind: DescriptorKind) -> std::ops::Range<usize> {
    let start: usize = DescriptorKind::ALL
        .iter()
        .take_while(|k| **k != kind)
        .map(|k| dims(*k))
        .sum();
    start..start + dims(kind)
}

struct Described {
    params: Vec<f64>,
    class: Option<&'static str>,
    vectors: [f32; VECTOR_LEN],
}

/// Builds the library `preset` describes into `out` (atomically: see [`StoreWriter`]), on
/// the current rayon thread pool.
pub fn build(
    preset: &Preset,
    out: &Path,
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<BuildSummary> {
    preset.validate()?;
    check_space(preset, out)?;
    let start = Instant::now();
    let options = preset.descriptor_options();
    let mut writer = StoreWriter::create(out)?;
    let mut vectors: [Vec<f32>; 4] = Default::default();
    let mut families = Vec::new();
    for (id, family) in preset.families().into_iter().enumerate() {
        let entries = write_family(
            &mut writer,
            id as i64,
            family,
            &options,
            &mut vectors,
            progress,
        )?;
        families.push(FamilyCount {
            name: family.kind().name().into(),
            entries,
        });
    }
    let entries: usize = families.iter().map(|f| f.entries).sum();
    write_indexes(&mut writer, &vectors, &families, progress)?;
    write_meta(
        &mut writer,
        preset,
        &options,
        entries,
        start.elapsed().as_secs_f64(),
    )?;
    writer.finish()?;
    Ok(BuildSummary {
        file: out.to_path_buf(),
        preset: preset.name.clone(),
        families,
        entries,
        seconds: start.elapsed().as_secs_f64(),
        bytes: std::fs::metadata(out).map(|m| m.len()).unwrap_or(0),
        threads: rayon::current_num_threads(),
    })
}

/// File bytes per entry, with margin (the built presets take 192–205).
const BYTES_PER_ENTRY: u64 = 300;

/// Refuses a build that would not fit on the destination's file system, before any work:
/// the estimate is the preset's entries (its targets, else its candidates) at
/// [`BYTES_PER_ENTRY`]. A destination whose folder does not exist yet is not estimated.
fn check_space(preset: &Preset, out: &Path) -> Result<()> {
    let entries: u64 = preset
        .families()
        .iter()
        .map(|f| f.target_entries().unwrap_or(f.candidates()) as u64)
        .sum();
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

/// Generates, describes and stores one family's entries in parallel chunks, appending
/// their index vectors to `vectors` (one list per descriptor kind); returns the count.
fn write_family(
    writer: &mut StoreWriter,
    id: i64,
    family: &dyn Family,
    options: &DescriptorOptions,
    vectors: &mut [Vec<f32>; 4],
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<usize> {
    let kind = family.kind();
    let settings = family.settings().to_string();
    writer.family(id, kind.name(), kind.version(), kind.mechanism(), &settings)?;
    let target = family.target_entries();
    let candidates = family.candidates();
    progress(BuildEvent::Family {
        name: kind.name(),
        expected: target.or(Some(candidates)),
    });
    let (mut next, mut count) = (0usize, 0usize);
    while next < candidates && target.is_none_or(|t| count < t) {
        let end = next
            .saturating_add(chunk_size(target, count, next))
            .min(candidates);
        let mut described = describe_candidates(family, next..end, options);
        if let Some(t) = target {
            described.truncate(t - count);
        }
        let rows: Vec<EntryRow<'_>> = described
            .iter()
            .map(|d| EntryRow {
                params: &d.params,
                class: d.class,
            })
            .collect();
        writer.entries(id, &rows)?;
        for d in &described {
            for (k, kind) in DescriptorKind::ALL.iter().enumerate() {
                vectors[k].extend_from_slice(&d.vectors[vector_range(*kind)]);
            }
        }
        count += described.len();
        next = end;
        progress(BuildEvent::Entries(count));
    }
    Ok(count)
}

/// Candidates to take next: a whole chunk without a target; near a target only about as
/// many as its yield so far needs (a small first step measures the yield).
fn chunk_size(target: Option<usize>, count: usize, next: usize) -> usize {
    match target {
        Some(t) if count > 0 => {
            let per_candidate = count as f64 / next as f64;
            (((t - count) as f64 / per_candidate * 1.05) as usize + 64).min(CHUNK)
        }
        Some(t) => t.clamp(64, 1024),
        None => CHUNK,
    }
}

/// The entries a range of a family's candidates generate, described, in candidate order
/// (curves whose descriptors are not finite left out).
fn describe_candidates(
    family: &dyn Family,
    range: std::ops::Range<usize>,
    options: &DescriptorOptions,
) -> Vec<Described> {
    let chunk: Vec<Vec<Described>> = range
        .into_par_iter()
        .map(|i| {
            family
                .generate(i)
                .into_iter()
                .filter_map(|g| {
                    let vectors = index_vectors(&g, options)?;
                    Some(Described {
                        params: g.params,
                        class: g.class,
                        vectors,
                    })
                })
                .collect()
        })
        .collect();
    chunk.into_iter().flatten().collect()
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
        assert!(check_space(&tiny, &out).is_ok());
    }
}
