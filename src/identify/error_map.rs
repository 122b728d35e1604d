//! Error maps (chapters 8.5 and 9.6): for every point of a grid over a region of the moving
//! body, how well its trajectory matches each library family.
//!
//! Each grid point's trajectory (closed if the motion is) is described like a library curve
//! ([`index_vector`]), its `k` nearest library entries by the chosen descriptor kind are
//! aligned exactly ([`align`] on [`curve_spectrum`]s: the similarity of eq. 7.2 with the
//! best start shift, the continuous counterpart of the shift search of chapter 7.5), and the
//! smallest alignment error of each family is recorded. The nearest entries of every simple
//! family are always aligned too ([`Atlas::candidates`]), so their maps are complete.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, RwLock};

use rayon::prelude::*;

use super::least_squares::{check_region, grid_point};
use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::motion::Motion;
use crate::library::atlas::{Atlas, Directions};
use crate::limits::GRID;
use crate::numeric::fourier::Spectrum;
use crate::shape::align::{align, curve_spectrum, AlignOptions, Alignment};
use crate::shape::curve::Curve;
use crate::shape::descriptor::index_vector;
use crate::shape::descriptor::{DescriptorKind, DescriptorOptions};

/// A trajectory shorter than this fraction of the longest corner trajectory of the region
/// counts as a point that does not move (a rotation centre).
const STILL: f64 = 1e-9;
/// Nearest entries of each simple family aligned at every point, however many four-bars
/// the tree returns.
const PER_SIMPLE_FAMILY: usize = 1;
/// Samples of the spectra aligned: trajectories of a body region are smooth, and their
/// errors are refined by least squares once chosen.
const ALIGN_SAMPLES: usize = 64;
/// Grid points matched together: their candidates are asked of the library in one call
/// per tree and shard.
const CHUNK: usize = 4096;
/// Most trajectory points held at once by a run of grid points (each run holds its
/// trajectories and their curves: about 100 MB), so a map's memory is bounded whatever
/// the motion's pose count.
const CHUNK_POINTS: usize = 1 << 22;

/// The best grid point of one family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BestPoint {
    /// The body point, moving frame.
    pub body_point: [f64; 2],
    /// Its grid cell `[ix, iy]`.
    pub cell: [usize; 2],
    /// The library entry that matched best.
    pub entry: u32,
    /// Its alignment onto the trajectory (`error` is the map's value there).
    pub alignment: Alignment,
}

/// Alignment errors over a grid of body points, one grid per library family.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorMap {
    /// The body region `[x0, y0, x1, y1]`; grid points span it corner to corner.
    pub region: [f64; 4],
    /// Grid points per side.
    pub grid: usize,
    /// The descriptor kind that chose the candidates.
    pub kind: DescriptorKind,
    /// Family name → errors at the grid points, index `iy * grid + ix`. NaN where the point
    /// is degenerate or its trajectory could not be described; infinite where no entry of
    /// the family was among the candidates.
    pub errors: BTreeMap<String, Vec<f64>>,
    /// Grid points whose trajectory has (nearly) zero length, index `iy * grid + ix`.
    pub degenerate: Vec<bool>,
    /// Family name → its best grid point (absent if the family never had a finite error).
    pub best: BTreeMap<String, BestPoint>,
    /// Candidate entries that could not be read or regenerated from their stored
    /// parameters and were left out: none in an intact library.
    pub unusable: usize,
}

impl ErrorMap {
    /// The body point of grid cell `(ix, iy)`.
    pub fn body_point(&self, ix: usize, iy: usize) -> Point {
        grid_point(self.region, self.grid, ix, iy)
    }

    /// The error of `family` at cell `(ix, iy)`, if both exist.
    pub fn error(&self, family: &str, ix: usize, iy: usize) -> Option<f64> {
        (ix < self.grid && iy < self.grid)
            .then(|| self.errors.get(family).map(|e| e[iy * self.grid + ix]))
            .flatten()
    }
}

/// Best `(error, entry, alignment)` per family name.
pub(crate) type FamilyMatches = HashMap<&'static str, (f64, u32, Alignment)>;

/// What one grid point gave.
enum Cell {
    /// The point does not move.
    Still,
    /// Its trajectory could not be described or aligned.
    Failed,
    /// Its matches.
    Matched(FamilyMatches),
}

/// A library entry's family name and spectrum.
type Candidate = Arc<(&'static str, Spectrum)>;

/// The error map of `motion` over the body `region` (`grid × grid` points), candidates
/// chosen as the `k` nearest entries by `kind`. Grid points are evaluated in parallel on
/// the current rayon pool and collected by index, so the map does not depend on the thread
/// count.
///
/// [`Error::InvalidOption`] for a bad region, `grid` outside `2..=1000` or `k == 0`; store
/// errors of the library are passed on.
pub fn error_map(
    atlas: &Atlas,
    motion: &Motion,
    region: [f64; 4],
    grid: usize,
    kind: DescriptorKind,
    k: usize,
) -> Result<ErrorMap> {
    check_region(region)?;
    if !GRID.contains(&grid) || k == 0 {
        return Err(Error::InvalidOption(format!(
            "an error map needs {} to {} grid points per side and k >= 1, got grid {grid}, k {k}",
            GRID.start(),
            GRID.end()
        )));
    }
    let matcher = Matcher::new(atlas, kind, k, motion.is_closed(), None)?;
    let closed = motion.is_closed();
    let reference = [(0, 0), (grid - 1, 0), (0, grid - 1), (grid - 1, grid - 1)]
        .iter()
        .map(|&(ix, iy)| path_length(&motion.trajectory(grid_point(region, grid, ix, iy)), closed))
        .fold(0.0, f64::max);

    let mut cells = Vec::with_capacity(grid * grid);
    for chunk in chunks(grid * grid, motion.poses().len()) {
        // Each point's trajectory: `None` if it does not move, else its curve if it has one.
        let paths: Vec<Option<Option<Curve>>> = chunk
            .into_par_iter()
            .map(|cell| {
                crate::cancel::check()?;
                let p = grid_point(region, grid, cell % grid, cell / grid);
                let path = motion.trajectory(p);
                Ok((path_length(&path, closed) > STILL * reference)
                    .then(|| Curve::new(path, closed).ok()))
            })
            .collect::<Result<_>>()?;
        let curves: Vec<Curve> = paths.iter().flatten().flatten().cloned().collect();
        let mut matched = matcher.matches_many(&curves)?.into_iter();
        cells.extend(paths.iter().map(|path| match path {
            None => Cell::Still,
            Some(None) => Cell::Failed,
            Some(Some(_)) => matched.next().flatten().map_or(Cell::Failed, Cell::Matched),
        }));
    }

    let mut errors: BTreeMap<String, Vec<f64>> = atlas
        .info()
        .families
        .iter()
        .filter(|f| f.entries > 0)
        .map(|f| (f.name.clone(), vec![f64::INFINITY; grid * grid]))
        .collect();
    let mut best: BTreeMap<String, BestPoint> = BTreeMap::new();
    let mut degenerate = vec![false; grid * grid];
    for (i, cell) in cells.iter().enumerate() {
        let matched = match cell {
            Cell::Matched(m) => m,
            Cell::Still | Cell::Failed => {
                degenerate[i] = matches!(cell, Cell::Still);
                errors.values_mut().for_each(|e| e[i] = f64::NAN);
                continue;
            }
        };
        for (&family, &(error, entry, alignment)) in matched {
            if let Some(e) = errors.get_mut(family) {
                e[i] = error;
            }
            if best.get(family).is_none_or(|b| error < b.alignment.error) {
                let (ix, iy) = (i % grid, i / grid);
                let p = grid_point(region, grid, ix, iy);
                best.insert(
                    family.to_string(),
                    BestPoint {
                        body_point: [p.x, p.y],
                        cell: [ix, iy],
                        entry,
                        alignment,
                    },
                );
            }
        }
    }
    Ok(ErrorMap {
        region,
        grid,
        kind,
        errors,
        degenerate,
        best,
        unusable: matcher.unusable(),
    })
}

/// Matches curves against a library: each curve's `k` nearest entries by one descriptor
/// kind (and every simple family's nearest), aligned exactly, best per family. Spectra of
/// the entries are regenerated once and shared between curves.
pub(crate) struct Matcher<'a> {
    atlas: &'a Atlas,
    kind: DescriptorKind,
    options: DescriptorOptions,
    k: usize,
    /// The spectra of the entries seen so far, regenerated once per matcher.
    spectra: RwLock<HashMap<u32, Option<Candidate>>>,
    /// Entry ranges never matched.
    excluded: Vec<std::ops::Range<u32>>,
    /// When given, the only families matched.
    families: Option<&'static [&'static str]>,
    /// Entries that could not be read or regenerated.
    unusable: std::sync::atomic::AtomicUsize,
}

impl<'a> Matcher<'a> {
    /// A matcher of `closed` (or open) curves; `families` limits the families matched.
    pub(crate) fn new(
        atlas: &'a Atlas,
        kind: DescriptorKind,
        k: usize,
        closed: bool,
        families: Option<&'static [&'static str]>,
    ) -> Result<Self> {
        atlas.load(kind)?;
        let info = atlas.info();
        // A closed curve is never an open portion of a coupler curve.
        let excluded = info
            .families
            .iter()
            .filter(|f| {
                closed && f.name == crate::library::family::FamilyKind::FourBarPortion.name()
            })
            .map(|f| f.first_entry..f.first_entry + f.entries as u32)
            .collect();
        Ok(Self {
            atlas,
            kind,
            options: DescriptorOptions {
                samples: info.samples,
                harmonics: info.harmonics,
            },
            k,
            spectra: RwLock::new(HashMap::new()),
            excluded,
            families,
            unusable: Default::default(),
        })
    }

    /// The candidate entries that could not be read or regenerated so far.
    pub(crate) fn unusable(&self) -> usize {
        self.unusable.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Each family's best `(error, entry, alignment)` for each of `curves`; `None` for a
    /// curve that cannot be described. The curves' candidates are asked of the library
    /// together, and the spectra of those not yet seen are regenerated in parallel.
    pub(crate) fn matches_many(&self, curves: &[Curve]) -> Result<Vec<Option<FamilyMatches>>> {
        let described: Vec<Option<(Vec<f32>, Spectrum)>> = curves
            .par_iter()
            .map(|curve| {
                crate::cancel::check()?;
                Ok(index_vector(curve, self.kind, &self.options)
                    .and_then(|query| Some((query, curve_spectrum(curve, ALIGN_SAMPLES).ok()?))))
            })
            .collect::<Result<_>>()?;
        let queries: Vec<Vec<f32>> = described.iter().flatten().map(|d| d.0.clone()).collect();
        let mut candidates = self
            .atlas
            .candidates_many(
                self.kind,
                &queries,
                self.k,
                Directions::Nearer,
                PER_SIMPLE_FAMILY,
                self.families,
            )?
            .into_iter();
        let candidates: Vec<Option<Vec<u32>>> = described
            .iter()
            .map(|d| d.as_ref().and_then(|_| candidates.next()))
            .collect();
        self.regenerate(candidates.iter().flatten().flatten())?;
        let spectra = self.spectra.read().unwrap_or_else(|e| e.into_inner());
        described
            .par_iter()
            .zip(&candidates)
            .map(|(d, ids)| {
                crate::cancel::check()?;
                Ok(d.as_ref()
                    .zip(ids.as_ref())
                    .map(|((_, target), ids)| self.best_per_family(target, ids, &spectra)))
            })
            .collect()
    }

    /// Regenerates the spectra of the entries `ids` not yet held (each once; an entry that
    /// cannot be read or regenerated is held as `None`: one bad entry never fails a map).
    fn regenerate<'i>(&self, ids: impl Iterator<Item = &'i u32>) -> Result<()> {
        let mut missing: Vec<u32> = {
            let held = self.spectra.read().unwrap_or_else(|e| e.into_inner());
            ids.filter(|id| !held.contains_key(id)).copied().collect()
        };
        missing.sort_unstable();
        missing.dedup();
        if missing.is_empty() {
            return Ok(());
        }
        let entries = self.atlas.entries(&missing);
        let unreadable = missing.len() - entries.len();
        let made: Vec<Option<(u32, Candidate)>> = entries
            .into_par_iter()
            .map(|entry| {
                crate::cancel::check()?;
                let Ok(curve) = entry.curve() else {
                    self.unusable
                        .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    return Ok(None);
                };
                Ok(curve_spectrum(&curve, ALIGN_SAMPLES)
                    .ok()
                    .map(|spectrum| (entry.id, Arc::new((entry.family.name(), spectrum)))))
            })
            .collect::<Result<_>>()?;
        self.unusable
            .fetch_add(unreadable, std::sync::atomic::Ordering::Relaxed);
        let mut spectra = self.spectra.write().unwrap_or_else(|e| e.into_inner());
        spectra.extend(missing.iter().map(|&id| (id, None)));
        spectra.extend(made.into_iter().flatten().map(|(id, c)| (id, Some(c))));
        Ok(())
    }

    /// Each family's best `(error, entry, alignment)` for the spectrum `target` among the
    /// entries `ids`: a family's several candidates are compared at whole-sample shifts
    /// first, and only its best is aligned between samples.
    fn best_per_family(
        &self,
        target: &Spectrum,
        ids: &[u32],
        spectra: &HashMap<u32, Option<Candidate>>,
    ) -> FamilyMatches {
        let mut by_family: HashMap<&'static str, Vec<(u32, &Candidate)>> = HashMap::new();
        for &id in ids {
            if self.excluded.iter().any(|r| r.contains(&id)) {
                continue;
            }
            if let Some(Some(candidate)) = spectra.get(&id) {
                if self.families.is_none_or(|f| f.contains(&candidate.0)) {
                    by_family
                        .entry(candidate.0)
                        .or_default()
                        .push((id, candidate));
                }
            }
        }
        let coarse = AlignOptions {
            subsample: false,
            ..AlignOptions::default()
        };
        by_family
            .into_iter()
            .filter_map(|(family, candidates)| {
                let (id, candidate) = if candidates.len() == 1 {
                    candidates.into_iter().next()?
                } else {
                    candidates
                        .into_iter()
                        .filter_map(|(id, c)| {
                            let e = align(target, &c.1, &coarse).ok()?.error;
                            Some((e, id, c))
                        })
                        .min_by(|a, b| a.0.total_cmp(&b.0))
                        .map(|(_, id, c)| (id, c))?
                };
                let found = align(target, &candidate.1, &AlignOptions::default()).ok()?;
                Some((family, (found.error, id, found)))
            })
            .collect()
    }
}

/// The cells `0..n` in runs of at most [`CHUNK`], and of at most [`CHUNK_POINTS`] points of
/// trajectories of `poses` points: each run's curves and spectra are held at once and its
/// candidates asked of the library together.
pub(crate) fn chunks(n: usize, poses: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    let run = (CHUNK_POINTS / poses.max(1)).clamp(1, CHUNK);
    (0..n).step_by(run).map(move |s| s..(s + run).min(n))
}

/// The length of a trajectory, with the closing segment when `closed`.
pub(crate) fn path_length(points: &[Point], closed: bool) -> f64 {
    let open: f64 = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    match (closed, points.first(), points.last()) {
        (true, Some(a), Some(b)) => open + (a - b).norm(),
        _ => open,
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::*;
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn crank_rocker_map_and_still_point() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("tiny.kinatlas");
        let preset = crate::library::preset::Preset::named("tiny").unwrap();
        crate::library::build::build(&preset, &file, &|_| {}).unwrap();
        let atlas = Atlas::open(&file).unwrap();

        // The crank pin A = (0, 0) and rocker pin B = (5, 0) are grid points (2, 7), (12, 7).
        let (_, motion) = crank_rocker();
        let region = [-1.0, -1.0, 6.0, 1.0];
        let map = error_map(&atlas, &motion, region, 15, DescriptorKind::Position, 8).unwrap();
        assert!(map.degenerate.iter().all(|d| !d));
        let circle = map.best["circle"];
        let near = |cell: [usize; 2], at: [usize; 2]| {
            cell[0].abs_diff(at[0]) <= 1 && cell[1].abs_diff(at[1]) <= 1
        };
        assert!(
            near(circle.cell, [2, 7]) || near(circle.cell, [12, 7]),
            "{circle:?}"
        );
        assert!(circle.alignment.error < 1e-3, "{circle:?}");
        assert_eq!(
            map.error("circle", circle.cell[0], circle.cell[1]),
            Some(circle.alignment.error)
        );
        // B rocks on an arc: some family matches its trajectory closely.
        let at_b = map
            .errors
            .values()
            .map(|e| e[7 * 15 + 12])
            .fold(f64::INFINITY, f64::min);
        assert!(at_b < 0.05, "{at_b}");
        assert!(map.errors["circle"].iter().all(|e| e.is_finite()));

        // A pure rotation about the body point (1, 0.5), grid point (2, 2) of 5 x 5.
        let c = Point::new(1.0, 0.5);
        let poses = rotation_about(c, (0..40).map(|i| TAU * i as f64 / 40.0));
        let motion = Motion::new(poses, true).unwrap();
        let map = error_map(
            &atlas,
            &motion,
            [0.0, 0.0, 2.0, 1.0],
            5,
            DescriptorKind::Position,
            4,
        )
        .unwrap();
        let still: Vec<usize> = (0..25).filter(|&i| map.degenerate[i]).collect();
        assert_eq!(still, vec![2 * 5 + 2]);
        assert!(map.errors.values().all(|e| e[12].is_nan()));
        // Every other point turns on a circle, sampled as a 40-gon.
        let worst = (0..25)
            .filter(|&i| i != 12)
            .map(|i| map.errors["circle"][i])
            .fold(0.0, f64::max);
        assert!(worst < 1e-2, "{worst}");

        assert!(matches!(
            error_map(
                &atlas,
                &motion,
                [0.0, 0.0, 2.0, 1.0],
                1,
                DescriptorKind::Position,
                4
            ),
            Err(Error::InvalidOption(_))
        ));
    }
}
