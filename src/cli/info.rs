//! `kinatlas info`: what a library holds.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use kinatlas::library::atlas::{default_library_path, Atlas};

use super::output::print;

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct InfoArgs {
    /// Library file [default: $KINATLAS_LIBRARY or the default library path].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Print one JSON document.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &InfoArgs, out: &mut impl Write) -> Result<()> {
    let file = args.library.clone().unwrap_or_else(default_library_path);
    let mut atlas = Atlas::open(&file)?;
    atlas.check_verified();
    let info = atlas.info();
    print(out, args.json, info, || info.to_table())
}
