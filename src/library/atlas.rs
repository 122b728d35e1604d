//! An opened library: its build information, entries, and k-nearest-neighbour queries per
//! descriptor kind, over one library file or a shard set. Each part is a [`Shard`]; k-NN
//! answers are gathered from every part and merged by `(distance, id)`, so a shard set
//! answers exactly as the unsharded file does.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::error::{Error, Result, StoreError};
use crate::library::file::LibraryFile;
use crate::library::index::Neighbour;
pub use crate::library::info::{DescriptorInfo, Entry, FamilyInfo, LibraryInfo};
use crate::library::shard::{merge_nearest, Shard};
use crate::library::shard_set::{self, Manifest};
use crate::library::store;
use crate::shape::descriptor::DescriptorKind;

/// Environment variable that overrides the default library location.
pub const LIBRARY_ENV: &str = "KINATLAS_LIBRARY";

/// Where the default library lives: `$KINATLAS_LIBRARY` if set, else
/// `$XDG_DATA_HOME/kinatlas/default-v4.sqlite` (the format version in its name) (`~/.local/share/kinatlas/...` without
/// `XDG_DATA_HOME`).
pub fn default_library_path() -> PathBuf {
    if let Some(p) = std::env::var_os(LIBRARY_ENV).filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let base = std::env::var_os("XDG_DATA_HOME")
        .filter(|p| !p.is_empty())
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
        .unwrap_or_else(|| PathBuf::from("."));
    base.join("kinatlas")
        .join(format!("default-v{}.sqlite", store::FORMAT_VERSION))
}

/// What the default library at `file` ([`default_library_path`]) needs before it is opened.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefaultLibrary {
    /// Nothing: open it.
    Ready,
    /// A first build: there is no file yet.
    Missing,
    /// A rebuild: the file at the default path was built from another default preset than
    /// this version ships (one before the six-bar families, say). A library that
    /// `$KINATLAS_LIBRARY` names is the user's own and is never outdated.
    Outdated,
}

impl DefaultLibrary {
    /// The state of `file`, the default library's path. A file that does not open is
    /// `Ready`: opening it reports why.
    pub fn of(file: &Path) -> DefaultLibrary {
        if !file.exists() {
            return DefaultLibrary::Missing;
        }
        let own = std::env::var_os(LIBRARY_ENV).is_some_and(|p| !p.is_empty());
        let shipped = crate::library::preset::Preset::named("default")
            .ok()
            .and_then(|p| serde_json::to_value(p).ok());
        match (own, shipped, LibraryFile::open(file)) {
            (false, Some(shipped), Ok(f)) if f.info().preset != shipped => DefaultLibrary::Outdated,
            _ => DefaultLibrary::Ready,
        }
    }

    /// The line a front end prints before it builds, `None` when `Ready`.
    pub fn notice(self, file: &Path) -> Option<String> {
        let file = file.display();
        match self {
            DefaultLibrary::Ready => None,
            DefaultLibrary::Missing => Some(format!(
                "no library at {file} yet; building the default library once (about a minute)"
            )),
            DefaultLibrary::Outdated => Some(format!(
                "the library at {file} was built from an older default preset; rebuilding it \
                 once (about a minute; the old file stays until the new one is complete)"
            )),
        }
    }
}

/// Which `k` nearest a position query takes of its two traversal directions (the curve as
/// given and reversed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Directions {
    /// The `k` nearest to each direction: up to `2k` entries.
    Each,
    /// The `k` nearest by the nearer direction's distance, then id. The near direction's
    /// `k`-th distance bounds the other's search, so a direction far from every entry costs
    /// little: what many queries of a map need.
    Nearer,
}

/// An opened library: one file, or the shards of a set.
pub struct Atlas {
    path: PathBuf,
    info: LibraryInfo,
    /// The parts, in id order.
    shards: Vec<Box<dyn Shard>>,
    /// Each part's first id, ascending.
    starts: Vec<u32>,
}

impl Atlas {
    /// Opens a library file, or the shard set a manifest at `path` lists ([`shard_set`]),
    /// checking that the file is a library of this format version and that a set is
    /// complete and consistent.
    pub fn open(path: &Path) -> Result<Atlas> {
        if !shard_set::is_manifest(path) {
            let file = LibraryFile::open(path)?;
            if let Some(s) = &file.info().shard {
                if s.count > 1 {
                    return Err(StoreError::ShardSet {
                        manifest: path.to_path_buf(),
                        detail: format!(
                            "this file is shard {} of {}: open the set's manifest, which \
                             `kinatlas build --shards N` or `kinatlas shards write` writes",
                            s.index, s.count
                        ),
                    }
                    .into());
                }
            }
            return Atlas::from_shards(path, None, vec![Box::new(file)]);
        }
        let manifest = Manifest::read(path)?;
        let shards = manifest
            .files(path)
            .iter()
            .map(|f| shard_set::open_shard(path, f).map(|s| Box::new(s) as Box<dyn Shard>))
            .collect::<Result<Vec<_>>>()?;
        Atlas::from_shards(path, Some(&manifest), shards)
    }

    /// A library over `shards`: one whole library (its `shard` info `None`, or shard 1 of
    /// 1), or every shard of a set, in any order, checked as [`shard_set::combine`] does
    /// (against `manifest` when given). `path` names the library in answers and errors.
    pub fn from_shards(
        path: &Path,
        manifest: Option<&Manifest>,
        shards: Vec<Box<dyn Shard>>,
    ) -> Result<Atlas> {
        // A manifest lists shards: a whole library in one is refused by `combine`.
        let whole = manifest.is_none() && shards.len() == 1 && shards[0].info().shard.is_none();
        let (shards, info) = if whole {
            let info = shards[0].info().clone();
            (shards, info)
        } else {
            let infos: Vec<&LibraryInfo> = shards.iter().map(|s| s.info()).collect();
            let (order, info) = shard_set::combine(path, manifest, &infos)?;
            let mut slots: Vec<Option<Box<dyn Shard>>> = shards.into_iter().map(Some).collect();
            let ordered = order.iter().filter_map(|&i| slots[i].take()).collect();
            (ordered, info)
        };
        let starts = shards
            .iter()
            .map(|s| s.info().shard.as_ref().map_or(0, |p| p.first))
            .collect();
        Ok(Atlas {
            path: path.to_path_buf(),
            info,
            shards,
            starts,
        })
    }

    /// What the library holds (a set's: its shards' summed).
    pub fn info(&self) -> &LibraryInfo {
        &self.info
    }

    /// Whether every file of the library passed `kinatlas verify` and its content is
    /// unchanged since ([`store::is_verified`], which reads each file whole), recorded in
    /// [`LibraryInfo::verified`] (`false` until this is called).
    pub fn check_verified(&mut self) -> bool {
        let files = if self.info.shards.is_empty() {
            vec![self.path.clone()]
        } else {
            self.info.shards.clone()
        };
        self.info.verified = !files.is_empty() && files.iter().all(|f| store::is_verified(f));
        self.info.verified
    }

    /// The file (a set's manifest).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The parts, in id order (one for a library file).
    pub fn shards(&self) -> &[Box<dyn Shard>] {
        &self.shards
    }

    /// Loads the trees of `kind` of every part now (otherwise each loads on first use);
    /// how many.
    pub fn load(&self, kind: DescriptorKind) -> Result<usize> {
        self.shards.iter().try_fold(0, |n, s| Ok(n + s.load(kind)?))
    }

    /// Loads every tree now; the number of trees.
    pub fn load_indexes(&self) -> Result<usize> {
        DescriptorKind::ALL
            .into_iter()
            .try_fold(0, |n, k| Ok(n + self.load(k)?))
    }

    /// The `k` entries whose `kind` index vectors are nearest to `query`: exactly the first
    /// `k` by `(distance, id)`, in that order ([`Atlas::nearest_many`] of one query).
    pub fn nearest(&self, kind: DescriptorKind, query: &[f32], k: usize) -> Result<Vec<Neighbour>> {
        let mut lists = self.nearest_many(kind, &[query.to_vec()], k)?;
        Ok(lists.pop().unwrap_or_default())
    }

    /// The `k` entries of family `family` nearest to `query` by its own trees, by
    /// `(distance, id)`.
    pub fn family_nearest(
        &self,
        kind: DescriptorKind,
        family: &str,
        query: &[f32],
        k: usize,
    ) -> Result<Vec<Neighbour>> {
        let mut lists = self.family_nearest_many(kind, family, &[query.to_vec()], k)?;
        Ok(lists.pop().unwrap_or_default())
    }

    /// [`Atlas::nearest`] for each of `queries`: one call per shard for all of them.
    pub fn nearest_many(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        self.nearest_many_within(kind, queries, k, &vec![f32::INFINITY; queries.len()])
    }

    /// [`Atlas::nearest_many`] with query `i` searched within `radius[i]` of it only: the
    /// first `k` by `(distance, id)` of the entries that near.
    pub fn nearest_many_within(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
        radius: &[f32],
    ) -> Result<Vec<Vec<Neighbour>>> {
        let [first, rest @ ..] = &self.shards[..] else {
            return Ok(vec![Vec::new(); queries.len()]);
        };
        let bounds = checked(
            first.nearest_many_within(kind, queries, k, radius)?,
            queries.len(),
        )?;
        if rest.is_empty() {
            return Ok(bounds);
        }
        // The first part's k-th distance bounds the merged k-th: the others search only
        // within it, so a part whose entries are all far (four-bar portions, for a closed
        // task) is not searched through.
        let radius: Vec<f32> = bounds
            .iter()
            .zip(radius)
            .map(|(b, &r)| kth_radius(b, k).min(r))
            .collect();
        let mut answers = vec![bounds.into_iter()];
        answers.extend(
            rest.par_iter()
                .map(|s| {
                    checked(
                        s.nearest_many_within(kind, queries, k, &radius)?,
                        queries.len(),
                    )
                })
                .collect::<Result<Vec<_>>>()?
                .into_iter()
                .map(Vec::into_iter),
        );
        Ok(merge_each(answers, queries.len(), k))
    }

    /// [`Atlas::family_nearest`] for each of `queries`: one call per shard for all of them.
    pub fn family_nearest_many(
        &self,
        kind: DescriptorKind,
        family: &str,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        self.merged(
            |s| s.family_nearest_many(kind, family, queries, k),
            queries.len(),
            k,
        )
    }

    /// The answers of every shard to `ask` (a list per query), merged query by query.
    fn merged(
        &self,
        ask: impl Fn(&dyn Shard) -> Result<Vec<Vec<Neighbour>>> + Sync,
        queries: usize,
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        if let [one] = &self.shards[..] {
            return ask(one.as_ref());
        }
        let answers = self
            .shards
            .par_iter()
            .map(|s| checked(ask(s.as_ref())?, queries).map(Vec::into_iter))
            .collect::<Result<Vec<_>>>()?;
        Ok(merge_each(answers, queries, k))
    }

    /// The part holding `id`.
    fn shard_of(&self, id: u32) -> Result<&dyn Shard> {
        self.starts
            .partition_point(|&s| s <= id)
            .checked_sub(1)
            .map(|i| self.shards[i].as_ref())
            .filter(|_| (id as usize) < self.info.entries)
            .ok_or_else(|| Error::InvalidOption(format!("no entry {id}")))
    }

    /// One entry.
    pub fn entry(&self, id: u32) -> Result<Entry> {
        self.shard_of(id)?
            .entries(&[id])?
            .pop()
            .ok_or_else(|| Error::InvalidOption(format!("no entry {id}")))
    }

    /// The entries `ids` that can be read, in the order given: one call per shard (a shard
    /// reached over a network answers all of its ids at once), and one by one within a
    /// shard whose batch fails, so that one unreadable entry costs only itself.
    pub fn entries(&self, ids: &[u32]) -> Vec<Entry> {
        let mut by_shard: Vec<Vec<u32>> = vec![Vec::new(); self.shards.len()];
        for &id in ids {
            if (id as usize) < self.info.entries {
                let i = self.starts.partition_point(|&s| s <= id).saturating_sub(1);
                by_shard[i].push(id);
            }
        }
        let mut found: std::collections::HashMap<u32, Entry> = std::collections::HashMap::new();
        for (shard, ids) in self.shards.iter().zip(&by_shard) {
            if ids.is_empty() {
                continue;
            }
            let entries = shard.entries(ids).unwrap_or_else(|_| {
                ids.iter()
                    .filter_map(|&id| shard.entries(&[id]).ok()?.pop())
                    .collect()
            });
            found.extend(entries.into_iter().map(|e| (e.id, e)));
        }
        ids.iter().filter_map(|id| found.remove(id)).collect()
    }

    /// Every entry's `kind` index vector, end to end in entry order, as the trees hold
    /// them (the linear-scan oracle's input, and what the trees were built from).
    pub fn vectors(&self, kind: DescriptorKind) -> Result<Vec<f32>> {
        let mut all = Vec::new();
        for s in &self.shards {
            all.extend(s.vectors(kind)?);
        }
        Ok(all)
    }

    /// The `kind` index vectors of the families with their own trees, each with its
    /// family's first entry: what those trees hold, end to end in entry order (a family
    /// split between shards is joined).
    pub fn family_vectors(&self, kind: DescriptorKind) -> Result<Vec<(u32, Vec<f32>)>> {
        let d = crate::library::index::dims(kind);
        let mut out: Vec<(u32, Vec<f32>)> = Vec::new();
        for s in &self.shards {
            for (first, v) in s.family_vectors(kind)? {
                match out.last_mut() {
                    Some((f, joined)) if *f as usize + joined.len() / d == first as usize => {
                        joined.extend(v)
                    }
                    _ => out.push((first, v)),
                }
            }
        }
        Ok(out)
    }

    /// The library entries a query vector of `kind` is compared with: its `k` nearest by
    /// the tree, taken as `directions` says for the position kind (reversal swaps its
    /// harmonics `n` and `-n`), plus the `per_simple_family` nearest entries each way of
    /// every family with its own tree, so that four-bars crowding the whole tree's answer
    /// never hide them. With `only`, just the entries of those families are wanted: when
    /// each has its own tree and `k <= per_simple_family`, the whole tree is not searched,
    /// as its `k` nearest of a family are that family's `k` nearest. Sorted, no duplicates.
    pub fn candidates(
        &self,
        kind: DescriptorKind,
        query: &[f32],
        k: usize,
        directions: Directions,
        per_simple_family: usize,
        only: Option<&[&str]>,
    ) -> Result<Vec<u32>> {
        let mut all = self.candidates_many(
            kind,
            &[query.to_vec()],
            k,
            directions,
            per_simple_family,
            only,
        )?;
        Ok(all.pop().unwrap_or_default())
    }

    /// [`Atlas::candidates`] of each of `queries`, each tree of each shard asked once for
    /// all of them.
    pub fn candidates_many(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
        directions: Directions,
        per_simple_family: usize,
        only: Option<&[&str]>,
    ) -> Result<Vec<Vec<u32>>> {
        // Each query, then (position) its reverse.
        let ways = if kind == DescriptorKind::Position {
            2
        } else {
            1
        };
        let asked: Vec<Vec<f32>> = queries
            .iter()
            .flat_map(|q| {
                let reverse = (ways == 2).then(|| reversed_position(q));
                std::iter::once(q.clone()).chain(reverse)
            })
            .collect();
        let own: Vec<&str> = self
            .info
            .families
            .iter()
            .filter(|f| f.entries > 0 && store::own_tree(&f.name))
            .map(|f| f.name.as_str())
            .collect();
        let whole = only.is_none_or(|only| {
            k > per_simple_family || only.iter().any(|name| !own.contains(name))
        });
        let mut ids = vec![Vec::new(); queries.len()];
        let mut add = |lists: Vec<Vec<Neighbour>>, ways: usize| {
            for (i, list) in lists.into_iter().enumerate() {
                if let Some(to) = ids.get_mut(i / ways) {
                    to.extend(list.iter().map(|n| n.entry));
                }
            }
        };
        if whole {
            // Six-bar entries are answered from their families' own trees: the whole tree's
            // nearest are asked for twice over and its six-bars left out, so that they do
            // not crowd out the four-bars (a library without six-bars is asked as before).
            let six_bars: Vec<std::ops::Range<u32>> = self
                .info
                .families
                .iter()
                .filter(|f| {
                    f.entries > 0
                        && crate::library::family::FamilyKind::SIX_BARS
                            .iter()
                            .any(|s| s.name() == f.name)
                })
                .map(|f| f.first_entry..f.first_entry.saturating_add(f.entries as u32))
                .collect();
            let asked_k = if six_bars.is_empty() { k } else { 2 * k };
            let without_six_bars = |mut lists: Vec<Vec<Neighbour>>| {
                for list in &mut lists {
                    list.retain(|n| !six_bars.iter().any(|r| r.contains(&n.entry)));
                    list.truncate(k);
                }
                lists
            };
            match directions {
                Directions::Each => add(
                    without_six_bars(self.nearest_many(kind, &asked, asked_k)?),
                    ways,
                ),
                Directions::Nearer => add(
                    without_six_bars(self.nearest_either_way(kind, queries, asked_k)?),
                    1,
                ),
            }
        }
        for name in &own {
            if only.is_none_or(|only| only.contains(name)) {
                add(
                    self.family_nearest_many(kind, name, &asked, per_simple_family)?,
                    ways,
                );
            }
        }
        for list in &mut ids {
            list.sort_unstable();
            list.dedup();
        }
        Ok(ids)
    }

    /// [`Directions::Nearer`]: the `k` entries nearest to each of `queries` or, for the
    /// position kind, to the same curve traced the other way, by the nearer of the two
    /// distances, then id. The way a probe of the first part finds nearer is searched
    /// first, and its `k`-th distance bounds the search of the other way, so the way far
    /// from every entry (the mirror image of a shape the library holds in one hand only)
    /// costs little.
    pub fn nearest_either_way(
        &self,
        kind: DescriptorKind,
        queries: &[Vec<f32>],
        k: usize,
    ) -> Result<Vec<Vec<Neighbour>>> {
        if kind != DescriptorKind::Position || queries.is_empty() {
            return self.nearest_many(kind, queries, k);
        }
        let reversed: Vec<Vec<f32>> = queries.iter().map(|q| reversed_position(q)).collect();
        let probes = match self.shards.first() {
            Some(s) => checked(
                s.probe_many(kind, &[queries, &reversed[..]].concat())?,
                2 * queries.len(),
            )?,
            None => vec![f32::INFINITY; 2 * queries.len()],
        };
        let (forward_probe, reversed_probe) = probes.split_at(queries.len());
        let reverse_first: Vec<bool> = forward_probe
            .iter()
            .zip(reversed_probe)
            .map(|(f, r)| r < f)
            .collect();
        let (first, second): (Vec<Vec<f32>>, Vec<Vec<f32>>) = queries
            .iter()
            .zip(&reversed)
            .zip(&reverse_first)
            .map(|((q, r), &swap)| {
                if swap {
                    (r.clone(), q.clone())
                } else {
                    (q.clone(), r.clone())
                }
            })
            .unzip();
        let near = self.nearest_many(kind, &first, k)?;
        let radius: Vec<f32> = near.iter().map(|n| kth_radius(n, k)).collect();
        let far = self.nearest_many_within(kind, &second, k, &radius)?;
        Ok(near
            .into_iter()
            .zip(far)
            .map(|(a, b)| {
                let mut both = merge_nearest(vec![a, b], usize::MAX);
                let mut seen = std::collections::HashSet::new();
                both.retain(|n| seen.insert(n.entry));
                both.truncate(k);
                both
            })
            .collect())
    }
}

/// A search radius that keeps every entry as near as the `k`-th of `nearest` (widened by a
/// few units in the last place); infinite when fewer than `k` were found.
fn kth_radius(nearest: &[Neighbour], k: usize) -> f32 {
    match nearest.get(k.saturating_sub(1)) {
        Some(n) if nearest.len() >= k => n.distance * (1.0 + 1e-5),
        _ => f32::INFINITY,
    }
}

/// A shard's answer to `queries` queries, refused if it answered another number.
fn checked<T>(lists: Vec<T>, queries: usize) -> Result<Vec<T>> {
    if lists.len() == queries {
        Ok(lists)
    } else {
        Err(Error::InvalidOption(format!(
            "a shard answered {} of {queries} queries",
            lists.len()
        )))
    }
}

/// Every shard's list for each of `queries` queries, merged query by query.
fn merge_each(
    mut answers: Vec<std::vec::IntoIter<Vec<Neighbour>>>,
    queries: usize,
    k: usize,
) -> Vec<Vec<Neighbour>> {
    (0..queries)
        .map(|_| {
            let lists = answers.iter_mut().filter_map(Iterator::next).collect();
            merge_nearest(lists, k)
        })
        .collect()
}

/// The position index vector of the same curve traced the other way (harmonics `n` and
/// `-n` swap; layout `n = -h..-1` then `1..h`).
pub fn reversed_position(v: &[f32]) -> Vec<f32> {
    let h = v.len() / 2;
    v[h..]
        .iter()
        .rev()
        .chain(v[..h].iter().rev())
        .copied()
        .collect()
}
