//! Where libraries are and how the commands get one: the default path per preset, a build
//! with a progress bar, and opening (building the default library on first use).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use kinatlas::library::atlas::{default_library_path, Atlas, DefaultLibrary};
use kinatlas::library::build::{
    build, build_shard, build_shard_set, BuildSummary, ShardSetSummary,
};
use kinatlas::library::preset::Preset;
use kinatlas::library::progress::BuildEvent;
use kinatlas::library::shard::ShardSpec;
use kinatlas::library::yields::{count_yields, YieldCount, YieldTable};
use kinatlas::limits::{within, THREADS};

/// Where a preset's library goes by default.
pub fn preset_path(preset: &str) -> PathBuf {
    let default = default_library_path();
    if preset == "default" {
        default
    } else {
        default.with_file_name(format!(
            "{preset}-v{}.sqlite",
            kinatlas::library::store::FORMAT_VERSION
        ))
    }
}

/// What a build writes.
#[derive(Clone, Copy)]
pub enum Target<'a> {
    /// The whole library.
    Whole,
    /// One shard, starting where a yield table says when one is given.
    Shard(ShardSpec, Option<&'a YieldTable>),
    /// Every shard of a set and its manifest.
    Set(u32),
    /// No library: the yields of these blocks, merged into one table.
    Yields(&'a [YieldCount]),
}

/// What a build wrote.
pub enum Built {
    /// A library or a shard.
    One(BuildSummary),
    /// A shard set.
    Set(ShardSetSummary),
    /// A yield table (not yet written).
    Yields(YieldTable),
}

/// Builds `preset`'s `target` into `out` with a progress bar on stderr.
pub fn build_with_progress(
    preset: &Preset,
    out: &Path,
    threads: Option<usize>,
    target: Target<'_>,
) -> Result<Built> {
    let threads = threads
        .map(|n| within("--threads", n, THREADS))
        .transpose()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("cannot start worker threads")?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{msg:>24} [{bar:32}] {human_pos}/{human_len} {per_sec} eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let on_event = |event: BuildEvent<'_>| match event {
        BuildEvent::Family { name, expected } => {
            bar.reset();
            bar.set_length(expected.unwrap_or(0) as u64);
            bar.set_message(name.to_string());
        }
        BuildEvent::Entries(n) => bar.set_position(n as u64),
        BuildEvent::Indexing(kind) => {
            bar.set_length(0);
            bar.set_message(format!("indexing {kind}"));
        }
    };
    let built = pool
        .install(|| -> kinatlas::Result<Built> {
            Ok(match target {
                Target::Whole => Built::One(build(preset, out, &on_event)?),
                Target::Shard(spec, yields) => {
                    Built::One(build_shard(preset, spec, yields, out, &on_event)?)
                }
                Target::Set(count) => Built::Set(build_shard_set(preset, count, out, &on_event)?),
                Target::Yields(counts) => {
                    let tables = counts
                        .iter()
                        .map(|c| count_yields(preset, c, &on_event))
                        .collect::<kinatlas::Result<Vec<_>>>()?;
                    Built::Yields(YieldTable::merge(preset, tables)?)
                }
            })
        })
        .with_context(|| format!("cannot build {}", out.display()))?;
    bar.finish_and_clear();
    Ok(built)
}

/// The library file a command reads: `given`, else the default one.
pub fn library_file(given: &Option<PathBuf>) -> PathBuf {
    given.clone().unwrap_or_else(default_library_path)
}

/// Opens a library; the default one is built first (with a progress bar) if it does not exist
/// or was built from an older default preset ([`DefaultLibrary`]).
pub fn open_library(given: &Option<PathBuf>) -> Result<Atlas> {
    let file = library_file(given);
    if let Some(notice) = given
        .is_none()
        .then(|| DefaultLibrary::of(&file).notice(&file))
        .flatten()
    {
        eprintln!("kinatlas: {notice}");
        build_with_progress(&Preset::named("default")?, &file, None, Target::Whole)?;
    }
    Ok(Atlas::open(&file)?)
}
