//! `kinatlas shards write`: the manifest of a shard set built shard by shard.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand};
use kinatlas::library::shard_set::write_manifest;

use super::output::print;

#[derive(Subcommand)]
pub enum ShardsCommand {
    /// Check that shard files (from `kinatlas build --shard I/N`) make one complete,
    /// consistent set and write its manifest, which opens wherever a library does.
    ///
    /// Example: kinatlas shards write --out set.toml s1.sqlite s2.sqlite s3.sqlite s4.sqlite
    Write(WriteArgs),
}

#[derive(Args)]
pub struct WriteArgs {
    /// The manifest to write (TOML): a new path or a manifest to replace, not one of the
    /// shard files.
    #[arg(long)]
    out: PathBuf,
    /// The shard files, in any order.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print the manifest as one JSON document.
    #[arg(long)]
    json: bool,
}

pub fn run(command: &ShardsCommand, out: &mut impl Write) -> Result<()> {
    match command {
        ShardsCommand::Write(args) => {
            let manifest = write_manifest(&args.out, &args.files)?;
            print(out, args.json, &manifest, || {
                format!(
                    "wrote {}: {} shards of preset {}\n",
                    args.out.display(),
                    manifest.shards.len(),
                    manifest.preset
                )
            })
        }
    }
}
