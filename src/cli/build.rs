//! `kinatlas build`: a library from a preset, written atomically.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::input::read_bounded;
use kinatlas::library::output::{write_output, OutputKind};
use kinatlas::library::preset::Preset;
use kinatlas::library::shard::ShardSpec;
use kinatlas::library::yields::{YieldCount, YieldTable, MAX_YIELD_TABLE_BYTES, YIELD_BLOCK};
use serde::Serialize;

use super::library::{build_with_progress, preset_path, Built, Target};
use super::output::{check_outputs, print};

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct BuildArgs {
    /// Preset: tiny (seconds; what tests use), default (1,000,000 four-bar curves), large
    /// (10,000,000); see library/presets/.
    #[arg(long, default_value = "default")]
    preset: String,
    /// Library file to write: a new path or a library to replace (never a link, a device
    /// or another kind of file) [default: the default library path for `default`, the
    /// same folder with the preset's name otherwise].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads, 1 to 1024 [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Write shard I of N only (1 <= I <= N <= 4096): the entries of its id range, with
    /// the unsharded library's ids.
    #[arg(long, value_name = "I/N", conflicts_with = "shards")]
    shard: Option<String>,
    /// With --shard: yield tables of the preset (from --count-yields; several are merged)
    /// that let the shard skip to its range and generate only its own share.
    ///
    /// Example: kinatlas build --preset tiny --shard 3/4 --yields tiny.yields.json --out s3.sqlite
    #[arg(long, value_name = "FILE", requires = "shard")]
    yields: Vec<PathBuf>,
    /// Build nothing: count the entries each block of 1,024 candidates of FAMILY yields
    /// (blocks FIRST..END; all of it without them, up to its target for a sampled family;
    /// `all`: every family whole) and write the yield table to --out (JSON). Repeatable;
    /// the counts of any machines merge with --yields.
    ///
    /// Example: kinatlas build --preset tiny --count-yields four-bar:0..8 --out part.json
    #[arg(long, value_name = "FAMILY[:FIRST..END]|all", conflicts_with_all = ["shard", "shards"])]
    count_yields: Vec<String>,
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
    let names: Vec<&str> = preset.families().iter().map(|f| f.kind().name()).collect();
    let counts = args
        .count_yields
        .iter()
        .flat_map(|c| match c.as_str() {
            "all" => names.clone(),
            one => vec![one],
        })
        .map(YieldCount::parse)
        .collect::<kinatlas::Result<Vec<_>>>()?;
    let file = match (&args.out, shard.is_some() || args.shards.is_some()) {
        (Some(f), _) => f.clone(),
        (None, _) if !counts.is_empty() => {
            anyhow::bail!("--count-yields needs --out: the yield table to write")
        }
        (None, false) => preset_path(&args.preset),
        (None, true) => anyhow::bail!("--shard and --shards need --out: the file to write"),
    };
    let kind = match (counts.is_empty(), args.shards) {
        (false, _) => OutputKind::YieldTable,
        (true, Some(_)) => OutputKind::Manifest,
        (true, None) => OutputKind::Library,
    };
    let inputs: Vec<&Path> = args.yields.iter().map(PathBuf::as_path).collect();
    check_outputs(&[Some(&file)], kind, &inputs)?;
    let yields = read_yields(&preset, &args.yields)?;
    let target = match (shard, args.shards) {
        _ if !counts.is_empty() => Target::Yields(&counts),
        (Some(spec), _) => Target::Shard(spec, yields.as_ref()),
        (None, Some(count)) => Target::Set(count),
        (None, None) => Target::Whole,
    };
    let start = Instant::now();
    match build_with_progress(&preset, &file, args.threads, target)? {
        Built::One(summary) => print(out, args.json, &summary, || summary.to_table()),
        Built::Set(summary) => print(out, args.json, &summary, || summary.to_table()),
        Built::Yields(table) => {
            write_output(&file, OutputKind::YieldTable, table.to_json().as_bytes())
                .with_context(|| format!("cannot write {}", file.display()))?;
            let summary = CountSummary::of(&table, &file, start.elapsed().as_secs_f64());
            print(out, args.json, &summary, || summary.to_table())
        }
    }
}

/// The tables `files`, merged and checked against `preset` (`None` for no files).
fn read_yields(preset: &Preset, files: &[PathBuf]) -> Result<Option<YieldTable>> {
    if files.is_empty() {
        return Ok(None);
    }
    let tables = files
        .iter()
        .map(|f| {
            let bytes = read_bounded(f, MAX_YIELD_TABLE_BYTES, "yield table")?;
            let text = String::from_utf8(bytes)
                .with_context(|| format!("{}: the yield table is not UTF-8 text", f.display()))?;
            Ok(YieldTable::from_json(&text, &f.to_string_lossy())?)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Some(YieldTable::merge(preset, tables)?))
}

/// What `--count-yields` wrote.
#[derive(Serialize)]
struct CountSummary {
    file: PathBuf,
    preset: String,
    seconds: f64,
    runs: Vec<CountedRun>,
}

/// One family's counted blocks.
#[derive(Serialize)]
struct CountedRun {
    family: String,
    first_block: usize,
    end_block: usize,
    entries: usize,
}

impl CountSummary {
    fn of(table: &YieldTable, file: &Path, seconds: f64) -> CountSummary {
        let runs = table
            .runs
            .iter()
            .map(|r| CountedRun {
                family: r.family.clone(),
                first_block: r.first_block,
                end_block: r.first_block + r.entries.len(),
                entries: r.entries.iter().sum(),
            })
            .collect();
        CountSummary {
            file: file.to_path_buf(),
            preset: table.preset.clone(),
            seconds,
            runs,
        }
    }

    fn to_table(&self) -> String {
        use std::fmt::Write;
        let mut out = format!(
            "counted yields of preset {} into {} in {:.1} s (blocks of {YIELD_BLOCK} candidates)\n",
            self.preset,
            self.file.display(),
            self.seconds
        );
        for r in &self.runs {
            let blocks = format!("blocks {}..{}", r.first_block, r.end_block);
            let _ = writeln!(
                out,
                "  {:<16} {blocks:<16} {:>10} entries",
                r.family, r.entries
            );
        }
        out
    }
}
