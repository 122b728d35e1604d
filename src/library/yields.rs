//! Yield tables: how many entries each block of [`YIELD_BLOCK`] consecutive candidates of a
//! family yields, so that a shard build can start generating at its own first entry.
//!
//! Entry ids are dense (the count of entries generated before), and a candidate yields
//! none or several entries, so without a table shard `I` must generate every entry before
//! its range to number them. With the yields of the blocks before it, it knows where each
//! family starts and which block holds the entry before its first id, and generates from
//! there. Counting is as costly as generating, but any machine counts any blocks, so the
//! count splits over workers as the shards do (`kinatlas.ray.build_shards` does both
//! phases on Ray).
//!
//! A table is JSON: the preset's name and [`preset_hash`], the kinatlas version (generators
//! and descriptors may change between versions), the block size, and runs of consecutive
//! blocks' yields per family. Partial tables, of any blocks, [`YieldTable::merge`] into one.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::library::candidates::describe_candidates;
use crate::library::family::Family;
use crate::library::preset::Preset;
use crate::library::progress::BuildEvent;
use crate::library::shard::preset_hash;

/// Candidates per block of a yield table: a shard generates at most this many candidates
/// before its first entry.
pub const YIELD_BLOCK: usize = 1024;

/// The most blocks of one family a table holds (about 4.3 billion candidates).
pub const MAX_YIELD_BLOCKS: usize = 1 << 22;

/// Largest yield table file read, 64 MiB: a family counted to its [`MAX_YIELD_BLOCKS`]
/// writes about 20 MB.
pub const MAX_YIELD_TABLE_BYTES: u64 = 64 << 20;

/// The format tag of a yield table.
pub const YIELDS_FORMAT: &str = "kinatlas-yields-1";

/// The yields of blocks of candidates of a preset's families.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YieldTable {
    /// [`YIELDS_FORMAT`].
    pub format: String,
    /// The preset's name.
    pub preset: String,
    /// Its [`preset_hash`].
    pub preset_hash: String,
    /// The kinatlas version that counted.
    pub kinatlas_version: String,
    /// Candidates per block ([`YIELD_BLOCK`]).
    pub block: usize,
    /// Runs of consecutive blocks, in family order then block order.
    pub runs: Vec<YieldRun>,
}

/// The yields of consecutive blocks of one family.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YieldRun {
    /// The family's name.
    pub family: String,
    /// The run's first block.
    pub first_block: usize,
    /// Entries each block yields (after the finite-descriptor filter, before any target
    /// cut), from `first_block` on.
    pub entries: Vec<usize>,
}

impl YieldRun {
    fn end_block(&self) -> usize {
        self.first_block + self.entries.len()
    }
}

/// What to count: a family's blocks `FIRST..END`, or all of it (every block of a family
/// with a known number of candidates; up to the block that reaches a target otherwise).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct YieldCount {
    /// The family's name.
    pub family: String,
    /// The blocks; `None` for the whole family.
    pub blocks: Option<Range<usize>>,
}

impl YieldCount {
    /// Parses `FAMILY` or `FAMILY:FIRST..END`.
    pub fn parse(text: &str) -> Result<YieldCount> {
        let bad = || {
            Error::InvalidOption(format!(
                "--count-yields `{}`: expected FAMILY or FAMILY:FIRST..END, blocks FIRST \
                 to END-1 (e.g. four-bar:0..8)",
                crate::error::echo(text)
            ))
        };
        let Some((family, range)) = text.split_once(':') else {
            return Ok(YieldCount {
                family: text.trim().into(),
                blocks: None,
            });
        };
        let (first, end) = range.split_once("..").ok_or_else(bad)?;
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
        Ok(YieldCount {
            family: family.trim().into(),
            blocks: Some(number(first)?..number(end)?),
        })
    }
}

/// The blocks of `family`'s candidates (for a family sampled until a target, of its
/// unbounded candidates: more than any table holds).
pub fn family_blocks(family: &dyn Family) -> usize {
    family.candidates().div_ceil(YIELD_BLOCK)
}

fn find_family<'a>(preset: &'a Preset, name: &str) -> Result<&'a dyn Family> {
    let families = preset.families();
    let names: Vec<&str> = families.iter().map(|f| f.kind().name()).collect();
    families
        .into_iter()
        .find(|f| f.kind().name() == name)
        .ok_or_else(|| {
            Error::InvalidOption(format!(
                "the {} preset has no family `{}`: its families are {}",
                preset.name,
                crate::error::echo(name),
                names.join(", ")
            ))
        })
}

/// The entries candidates `range` of `family` yield: those the build keeps
/// ([`describe_candidates`]), counted; nothing is kept.
fn count_candidates(family: &dyn Family, range: Range<usize>, preset: &Preset) -> usize {
    describe_candidates(family, range, &preset.descriptor_options()).len()
}

/// Counts the yields `what` asks for, on the current rayon thread pool: a table of one run.
pub fn count_yields(
    preset: &Preset,
    what: &YieldCount,
    progress: &(dyn Fn(BuildEvent<'_>) + Sync),
) -> Result<YieldTable> {
    preset.validate()?;
    let family = find_family(preset, &what.family)?;
    let name = family.kind().name();
    let blocks = family_blocks(family);
    let target = family.target_entries();
    if let Some(range) = &what.blocks {
        let most = blocks.min(MAX_YIELD_BLOCKS);
        if range.start >= range.end || range.end > most {
            let why = if blocks > MAX_YIELD_BLOCKS {
                "the most blocks of a family a table holds"
            } else {
                "the family's blocks"
            };
            return Err(Error::InvalidOption(format!(
                "--count-yields {name}:{}..{}: blocks FIRST..END need FIRST < END <= {most} \
                 ({why} of {YIELD_BLOCK} candidates)",
                range.start, range.end
            )));
        }
    }
    progress(BuildEvent::Family {
        name,
        expected: target.filter(|_| what.blocks.is_none()),
    });
    let first = what.blocks.as_ref().map_or(0, |r| r.start);
    let mut entries = Vec::new();
    let mut total = 0usize;
    for block in first.. {
        let done = match &what.blocks {
            Some(range) => block >= range.end,
            None => block >= blocks || target.is_some_and(|t| total >= t),
        };
        if done {
            break;
        }
        if block >= MAX_YIELD_BLOCKS {
            return Err(Error::TooLarge(format!(
                "the {name} family reaches no target within {MAX_YIELD_BLOCKS} blocks of \
                 {YIELD_BLOCK} candidates"
            )));
        }
        let start = block * YIELD_BLOCK;
        let end = (start + YIELD_BLOCK).min(family.candidates());
        let yields = count_candidates(family, start..end, preset);
        entries.push(yields);
        total = total.saturating_add(yields);
        progress(BuildEvent::Entries(total));
    }
    Ok(YieldTable::new(
        preset,
        vec![YieldRun {
            family: name.into(),
            first_block: first,
            entries,
        }],
    ))
}

impl YieldTable {
    /// A table of `preset` holding `runs`, counted by this version.
    fn new(preset: &Preset, runs: Vec<YieldRun>) -> YieldTable {
        YieldTable {
            format: YIELDS_FORMAT.into(),
            preset: preset.name.clone(),
            preset_hash: preset_hash(preset),
            kinatlas_version: env!("CARGO_PKG_VERSION").into(),
            block: YIELD_BLOCK,
            runs,
        }
    }

    /// Parses a table's JSON text; `source` names it in errors.
    pub fn from_json(text: &str, source: &str) -> Result<YieldTable> {
        serde_json::from_str(text).map_err(|e| Error::Input {
            file: source.into(),
            line: Some(e.line()),
            problem: format!("not a kinatlas yield table: {e}"),
        })
    }

    /// The table as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Refuses a table that is not for `preset` (another preset, its settings changed,
    /// another kinatlas version or block size) or whose runs do not fit its families.
    pub fn check(&self, preset: &Preset) -> Result<()> {
        let hash = preset_hash(preset);
        let version = env!("CARGO_PKG_VERSION");
        if self.format != YIELDS_FORMAT {
            return Err(Error::InvalidOption(format!(
                "the yield table's format is `{}`, not {YIELDS_FORMAT}",
                self.format
            )));
        }
        if self.preset_hash != hash || self.preset != preset.name {
            return Err(Error::InvalidOption(format!(
                "the yield table is for preset {} (hash {}), not {} (hash {hash}): count the \
                 yields of this preset",
                self.preset, self.preset_hash, preset.name
            )));
        }
        if self.kinatlas_version != version || self.block != YIELD_BLOCK {
            return Err(Error::InvalidOption(format!(
                "the yield table was counted by kinatlas {} in blocks of {}, not by this \
                 kinatlas {version} in blocks of {YIELD_BLOCK}: count the yields again",
                self.kinatlas_version, self.block
            )));
        }
        for run in &self.runs {
            let family = find_family(preset, &run.family)?;
            let blocks = family_blocks(family).min(MAX_YIELD_BLOCKS);
            if run.first_block.saturating_add(run.entries.len()) > blocks {
                return Err(Error::InvalidOption(format!(
                    "the yield table has {} blocks {}..{}, past the family's {blocks}",
                    run.family,
                    run.first_block,
                    run.first_block.saturating_add(run.entries.len())
                )));
            }
        }
        Ok(())
    }

    /// The tables `tables` as one, checked against `preset`: their runs sorted by family
    /// then block and joined where they meet; blocks counted twice must agree.
    pub fn merge(preset: &Preset, tables: Vec<YieldTable>) -> Result<YieldTable> {
        let order: Vec<&str> = preset.families().iter().map(|f| f.kind().name()).collect();
        let mut runs = Vec::new();
        for table in &tables {
            table.check(preset)?;
            runs.extend(table.runs.iter().filter(|r| !r.entries.is_empty()).cloned());
        }
        let rank = |r: &YieldRun| order.iter().position(|n| *n == r.family);
        runs.sort_by_key(|r| (rank(r), r.first_block));
        let mut merged: Vec<YieldRun> = Vec::new();
        for run in runs {
            match merged.last_mut() {
                Some(last) if last.family == run.family && run.first_block <= last.end_block() => {
                    let overlap = last.end_block() - run.first_block;
                    let at = run.first_block - last.first_block;
                    let (same, more) = run.entries.split_at(overlap.min(run.entries.len()));
                    if last.entries[at..at + same.len()] != *same {
                        return Err(Error::InvalidOption(format!(
                            "two yield tables disagree on {} blocks {}..{}",
                            run.family,
                            run.first_block,
                            run.first_block + same.len()
                        )));
                    }
                    last.entries.extend_from_slice(more);
                }
                _ => merged.push(run),
            }
        }
        Ok(YieldTable::new(preset, merged))
    }

    /// The yields of `family`'s blocks from block 0 on, as far as they run without a gap.
    fn prefix(&self, family: &str) -> &[usize] {
        self.runs
            .iter()
            .find(|r| r.family == family && r.first_block == 0)
            .map_or(&[], |r| &r.entries)
    }

    /// Where a build whose first id is `first` starts in `family`, whose entries start at
    /// id `before`: the candidate to generate from and the family's entries before it. A
    /// family wholly before `first` is skipped: the start is past its end (its last
    /// candidate, or its target reached). Respects the family's target cut as the build
    /// does (a family contributes at most its target's entries).
    pub fn start(
        &self,
        family: &dyn Family,
        before: usize,
        first: usize,
    ) -> Result<(usize, usize)> {
        let Some(local) = first.checked_sub(before).filter(|l| *l > 0) else {
            return Ok((0, 0));
        };
        let name = family.kind().name();
        let target = family.target_entries();
        let yields = self.prefix(name);
        let mut count = 0usize;
        for (block, &y) in yields.iter().enumerate() {
            let end = count.saturating_add(y);
            let cut = target.map_or(end, |t| end.min(t));
            if local < cut {
                return Ok((block * YIELD_BLOCK, count));
            }
            if target.is_some_and(|t| end >= t) {
                return Ok(((block + 1) * YIELD_BLOCK, cut));
            }
            count = end;
        }
        if yields.len() >= family_blocks(family) {
            return Ok((family.candidates(), count));
        }
        Err(Error::InvalidOption(format!(
            "the yield table does not reach entry {local} of the {name} family (id {first}): \
             it has {name} blocks 0..{} ({count} entries{}); count blocks {}.. too",
            yields.len(),
            target.map_or(String::new(), |t| format!(", of a target of {t}")),
            yields.len()
        )))
    }
}
