//! `kinatlas build`: a library from a preset, written atomically.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use kinatlas::library::preset::Preset;
use kinatlas::library::shard::ShardSpec;

use super::library::{build_with_progress, preset_path, Built, Target};
use super::output::print;

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct BuildArgs {
    /// Preset: tiny (seconds; what tests use), default (1,000,000 four-bar curves), large
    /// (10,000,000); see library/presets/.
    #[arg(long, default_value = "default")]
    preset: String,
    /// Library file to write [default: the default library path for `default`, the same
    /// folder with the preset's name otherwise].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads, 1 to 1024 [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Write shard I of N only (1 <= I <= N <= 4096): the entries of its id range, with
    /// the unsharded library's ids.
    #[arg(long, value_name = "I/N", conflicts_with = "shards")]
    shard: Option<String>,
    /// Write all N shards (1 to 4096) beside the --out manifest, which lists them (e.g.
    /// --out set.toml writes set.shard-1-of-N.sqlite, ...).
    #[arg(long, value_name = "N")]
    shards: Option<u32>,
    /// Print the summary as one JSON document.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &BuildArgs, out: &mut impl Write) -> Result<()> {
    let preset = Preset::named(&args.preset)?;
    let shard = args.shard.as_deref().map(ShardSpec::parse).transpose()?;
    if let Some(count) = args.shards {
        ShardSpec::new(1, count)?;
    }
    let file = match (&args.out, shard.is_some() || args.shards.is_some()) {
        (Some(f), _) => f.clone(),
        (None, false) => preset_path(&args.preset),
        (None, true) => anyhow::bail!("--shard and --shards need --out: the file to write"),
    };
    let target = match (shard, args.shards) {
        (Some(spec), _) => Target::Shard(spec),
        (None, Some(count)) => Target::Set(count),
        (None, None) => Target::Whole,
    };
    match build_with_progress(&preset, &file, args.threads, target)? {
        Built::One(summary) => print(out, args.json, &summary, || summary.to_table()),
        Built::Set(summary) => print(out, args.json, &summary, || summary.to_table()),
    }
}
