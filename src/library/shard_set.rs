//! Shard-set manifests: a small TOML file listing the shard files of one library, relative
//! to the manifest, and the checks that a set of shards is complete and consistent.
//!
//! ```toml
//! format = "kinatlas-shard-set-1"
//! preset = "default"
//! preset_hash = "1a2b3c4d"
//! shards = ["default.shard-1-of-4.sqlite", "default.shard-2-of-4.sqlite",
//!           "default.shard-3-of-4.sqlite", "default.shard-4-of-4.sqlite"]
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, StoreError};
use crate::library::info::{FamilyInfo, LibraryInfo};
use crate::library::output::{check_not_input, check_output, write_output, OutputKind};
use crate::library::shard::{ShardPart, MAX_SHARDS};

/// The `format` of a manifest this kinatlas reads and writes.
pub const MANIFEST_FORMAT: &str = "kinatlas-shard-set-1";

/// Manifests are small: anything larger is not one.
const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// A shard set's manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// The preset's name.
    pub preset: String,
    /// The preset's hash ([`preset_hash`](crate::library::shard::preset_hash)).
    pub preset_hash: String,
    /// The shard files, relative to the manifest's folder (or absolute), in shard order.
    pub shards: Vec<PathBuf>,
}

fn set_error(manifest: &Path, detail: impl std::fmt::Display) -> Error {
    StoreError::ShardSet {
        manifest: manifest.to_path_buf(),
        detail: detail.to_string(),
    }
    .into()
}

/// Bytes at the start of a file looked at to tell a manifest.
const MANIFEST_PREFIX: u64 = 64 * 1024;

/// Whether `path` is a shard-set manifest rather than a library file: a regular file that
/// is not SQLite and names the manifest format near its start (one too large to be a
/// manifest is still one, refused as such by [`Manifest::read`]).
pub fn is_manifest(path: &Path) -> bool {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::metadata(path).is_ok_and(|m| m.is_file())
        && std::fs::File::open(path)
            .and_then(|f| f.take(MANIFEST_PREFIX).read_to_end(&mut bytes))
            .is_ok()
        && !bytes.starts_with(b"SQLite format 3\0")
        && String::from_utf8_lossy(&bytes).contains("kinatlas-shard-set")
}

/// A manifest's text, read bounded by [`MAX_MANIFEST_BYTES`].
fn manifest_text(path: &Path) -> Result<String> {
    let bytes = crate::input::read_bounded(path, MAX_MANIFEST_BYTES, "shard-set manifest")?;
    String::from_utf8(bytes).map_err(|_| Error::Input {
        file: path.to_path_buf(),
        line: None,
        problem: "not a shard-set manifest: not UTF-8 text".into(),
    })
}

/// Opens shard file `file` of the manifest `manifest`, refusing another manifest and
/// naming the manifest in every error.
pub fn open_shard(manifest: &Path, file: &Path) -> Result<crate::library::file::LibraryFile> {
    if is_manifest(file) {
        return Err(set_error(
            manifest,
            format!(
                "{} is a shard-set manifest itself: a manifest lists shard files, not manifests",
                file.display()
            ),
        ));
    }
    crate::library::file::LibraryFile::open(file).map_err(|e| set_error(manifest, e))
}

impl Manifest {
    /// Reads and checks a manifest: at most 1 MiB (read no further), its format, and 1 to
    /// [`MAX_SHARDS`] distinct files.
    pub fn read(path: &Path) -> Result<Manifest> {
        let text = manifest_text(path)?;
        let manifest: Manifest = toml::from_str(&text).map_err(|e| Error::Input {
            file: path.to_path_buf(),
            line: e.span().map(|s| text[..s.start].matches('\n').count() + 1),
            problem: format!("not a shard-set manifest: {}", e.message()),
        })?;
        if manifest.format != MANIFEST_FORMAT {
            return Err(set_error(
                path,
                format!(
                    "format `{}`, but this kinatlas reads `{MANIFEST_FORMAT}`",
                    manifest.format
                ),
            ));
        }
        if manifest.shards.is_empty() || manifest.shards.len() > MAX_SHARDS as usize {
            return Err(set_error(
                path,
                format!(
                    "lists {} shard files; a set has 1 to {MAX_SHARDS}",
                    manifest.shards.len()
                ),
            ));
        }
        let files = manifest.files(path);
        for (i, f) in files.iter().enumerate() {
            if files[..i].contains(f) {
                return Err(set_error(path, format!("{} is listed twice", f.display())));
            }
        }
        Ok(manifest)
    }

    /// The shard files, resolved against the manifest at `path`.
    pub fn files(&self, path: &Path) -> Vec<PathBuf> {
        let dir = path.parent().unwrap_or(Path::new(""));
        self.shards.iter().map(|f| dir.join(f)).collect()
    }

    /// Writes the manifest to `path` atomically (a temporary file moved into place), where
    /// `path` is new or a manifest already ([`write_output`]).
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = toml::to_string(self)
            .map_err(|e| Error::InvalidOption(format!("cannot write a manifest: {e}")))?;
        let text = format!(
            "# A kinatlas shard set: the shard files of one library, relative to this file.\n{text}"
        );
        write_output(path, OutputKind::Manifest, text.as_bytes())
    }
}

/// Checks that `shards` (each file with what it holds) make exactly one library described
/// by `manifest`: every shard `I` of `N` present once, of the manifest's preset and the
/// same build, their ranges disjoint and covering, their families in order. Returns the
/// shards' order by shard number and the whole library's information.
pub fn combine(
    path: &Path,
    manifest: Option<&Manifest>,
    shards: &[&LibraryInfo],
) -> Result<(Vec<usize>, LibraryInfo)> {
    let err = |detail: String| set_error(path, detail);
    let name = |info: &LibraryInfo| info.file.display().to_string();
    let parts: Vec<&ShardPart> = shards
        .iter()
        .map(|s| {
            s.shard
                .as_ref()
                .ok_or_else(|| err(format!("{} is a whole library, not a shard", name(s))))
        })
        .collect::<Result<_>>()?;
    let Some((first, first_part)) = shards.first().zip(parts.first()) else {
        return Err(err("lists no shards".into()));
    };
    let count = first_part.count;
    for (s, p) in shards.iter().zip(&parts) {
        if let Some(m) = manifest {
            if p.preset != m.preset || p.preset_hash != m.preset_hash {
                return Err(err(format!(
                    "{} is of preset `{}` ({}), the manifest's is `{}` ({})",
                    name(s),
                    p.preset,
                    p.preset_hash,
                    m.preset,
                    m.preset_hash
                )));
            }
        }
        if p.count != count {
            return Err(err(format!(
                "{} is shard {} of {}, {} is shard {} of {count}",
                name(s),
                p.index,
                p.count,
                name(first),
                first_part.index
            )));
        }
        let same_build = s.preset == first.preset
            && p.preset_hash == first_part.preset_hash
            && s.samples == first.samples
            && s.harmonics == first.harmonics
            && s.format_version == first.format_version
            && same_families(&s.families, &first.families)
            && s.descriptors.len() == first.descriptors.len()
            && s.descriptors
                .iter()
                .zip(&first.descriptors)
                .all(|(a, b)| a.name == b.name && a.version == b.version && a.dims == b.dims);
        if !same_build {
            return Err(err(format!(
                "{} and {} are not shards of the same build (preset, descriptors or families differ)",
                name(s),
                name(first)
            )));
        }
    }
    let mut order: Vec<usize> = (0..shards.len()).collect();
    order.sort_by_key(|&i| parts[i].index);
    for w in order.windows(2) {
        if parts[w[0]].index == parts[w[1]].index {
            return Err(err(format!(
                "{} and {} are both shard {} of {count}",
                name(shards[w[0]]),
                name(shards[w[1]]),
                parts[w[0]].index
            )));
        }
    }
    if let Some(missing) = (1..=count).find(|i| !parts.iter().any(|p| p.index == *i)) {
        return Err(err(format!(
            "shard {missing} of {count} is missing ({} listed)",
            shards.len()
        )));
    }
    // Ranges chain from 0; families run in order across the chain.
    let mut next = 0u32;
    let mut family = 0usize;
    let mut previous: Option<usize> = None;
    for &i in &order {
        let p = parts[i];
        let follows = match previous {
            None => p.previous.is_none(),
            Some(j) => p.previous.as_ref() == Some(&parts[j].last),
        };
        if p.first == next && !follows {
            let before = previous.map_or("the start".to_string(), |j| {
                format!("the last entry of {} ({})", name(shards[j]), parts[j].last)
            });
            return Err(err(format!(
                "{} (shard {} of {count}, entries {}..{}) does not follow on from {before}: the \
                 entry before its range was {}, so its entries are numbered otherwise than the \
                 whole library's (as a shard built from a wrong yield table would be); rebuild it",
                name(shards[i]),
                p.index,
                p.first,
                p.end,
                p.previous.as_deref().unwrap_or("none")
            )));
        }
        if p.first != next {
            let detail = match previous {
                Some(j) if p.first < next => format!(
                    "{} (entries {}..{}) overlaps {} (entries {}..{})",
                    name(shards[i]),
                    p.first,
                    p.end,
                    name(shards[j]),
                    parts[j].first,
                    parts[j].end
                ),
                _ => format!(
                    "entries {next}..{} are in no shard (before {})",
                    p.first,
                    name(shards[i])
                ),
            };
            return Err(err(detail));
        }
        for (f, fam) in shards[i].families.iter().enumerate() {
            if fam.entries == 0 {
                continue;
            }
            if f < family {
                return Err(err(format!(
                    "{} holds family `{}` after a later family's entries",
                    name(shards[i]),
                    fam.name
                )));
            }
            family = f;
        }
        next = p.end;
        previous = Some(i);
    }
    let mut families: Vec<FamilyInfo> = first.families.clone();
    let mut at = 0u32;
    for (f, family) in families.iter_mut().enumerate() {
        family.entries = shards.iter().map(|s| s.families[f].entries).sum();
        family.first_entry = at;
        at = at.saturating_add(family.entries as u32);
    }
    let info = LibraryInfo {
        file: path.to_path_buf(),
        bytes: std::fs::metadata(path).map_or(0, |m| m.len())
            + shards.iter().map(|s| s.bytes).sum::<u64>(),
        format_version: first.format_version,
        kinatlas_version: first.kinatlas_version.clone(),
        entries: shards.iter().map(|s| s.entries).sum(),
        samples: first.samples,
        harmonics: first.harmonics,
        descriptors: first.descriptors.clone(),
        families,
        build_seconds: shards.iter().map(|s| s.build_seconds).sum(),
        preset: first.preset.clone(),
        verified: shards.iter().all(|s| s.verified),
        shard: None,
        shards: order.iter().map(|&i| shards[i].file.clone()).collect(),
    };
    Ok((order, info))
}

/// The same families in the same order, with the same generators and settings.
fn same_families(a: &[FamilyInfo], b: &[FamilyInfo]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(a, b)| {
            a.name == b.name
                && a.version == b.version
                && a.mechanism == b.mechanism
                && a.settings == b.settings
        })
}

/// Writes the manifest `path` of the shard files `files` (any order) after checking that
/// they make one complete, consistent set; lists them in shard order, relative to the
/// manifest's folder where they are inside it.
///
/// Refused before any file is opened: more than [`MAX_SHARDS`] files, a `path` that is one
/// of them, or one that is neither new nor a manifest ([`check_output`]).
pub fn write_manifest(path: &Path, files: &[PathBuf]) -> Result<Manifest> {
    if files.len() > MAX_SHARDS as usize {
        return Err(set_error(
            path,
            format!(
                "{} shard files given; a set has 1 to {MAX_SHARDS}",
                files.len()
            ),
        ));
    }
    let inputs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    check_not_input(path, &inputs)?;
    check_output(path, OutputKind::Manifest)?;
    let opened = files
        .iter()
        .map(|f| open_shard(path, f))
        .collect::<Result<Vec<_>>>()?;
    // Each shard holds the entries its meta records (a scan of each file's entries).
    for f in &opened {
        let found = f.entries_checksum()?;
        if found != f.recorded_checksum() {
            return Err(set_error(
                path,
                format!(
                    "{}: its entries are not the ones its build recorded (checksum {found}, \
                     not {}): they were edited since; rebuild it",
                    f.path().display(),
                    f.recorded_checksum()
                ),
            ));
        }
    }
    let infos: Vec<&LibraryInfo> = opened.iter().map(|f| f.info()).collect();
    let (order, _) = combine(path, None, &infos)?;
    let part = infos
        .first()
        .and_then(|i| i.shard.clone())
        .ok_or_else(|| set_error(path, "lists no shards"))?;
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    let shards = order
        .iter()
        .map(|&i| {
            let file = std::fs::canonicalize(&files[i]).unwrap_or_else(|_| files[i].clone());
            file.strip_prefix(&dir)
                .map(Path::to_path_buf)
                .unwrap_or(file)
        })
        .collect();
    let manifest = Manifest {
        format: MANIFEST_FORMAT.into(),
        preset: part.preset,
        preset_hash: part.preset_hash,
        shards,
    };
    manifest.write(path)?;
    Ok(manifest)
}
