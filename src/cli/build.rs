//! `kinatlas build`: a library from a preset, written atomically.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use kinatlas::library::preset::Preset;

use super::library::{build_with_progress, preset_path};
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
    /// Print the summary as one JSON document.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &BuildArgs, out: &mut impl Write) -> Result<()> {
    let preset = Preset::named(&args.preset)?;
    let file = args
        .out
        .clone()
        .unwrap_or_else(|| preset_path(&args.preset));
    let summary = build_with_progress(&preset, &file, args.threads)?;
    print(out, args.json, &summary, || summary.to_table())
}
