//! Searching the reduced space `S̄1 = {l2/l1, l3/l1, l4/l1, φ0}` (eq. 6.30) on both
//! assembly configurations: the reference's direct search (a grid), simulated annealing
//! with a seeded generator, and starts from given seed points; each followed by a
//! Nelder–Mead refinement.
//!
//! Ratios are searched as logarithms in `[-ln K_max, ln K_max]` with the pairwise bound of
//! eq. 6.32. For a closed task `φ0` is not searched: `C_k` are computed once per ratio
//! triple at `φ0 = 0` and the best `φ0` follows from a one-dimensional maximization
//! ([`TimedTask::best_phase`]).

use std::f64::consts::TAU;

use num_complex::Complex64;

use super::fourier_synthesis::{DesignPoint, TimedTask};
use crate::kinematics::linkage::Branch;
use crate::numeric::rng::SplitMix64;

/// A design point and its structural error `I` (eq. 6.27); while searching, designs a
/// little outside the feasible range are scored with the clamped extension of eq. 6.8.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Candidate {
    pub(crate) x: DesignPoint,
    pub(crate) error: f64,
}

/// Violation of eq. 6.31 tolerated while searching, as a fraction of the input range.
///
/// When the task runs into a toggle position (as Table 6.4's does at both ends), the
/// optimum lies on the feasibility boundary, and there `I` grows like the square root of
/// the distance to the toggle on the feasible side: a kink the simplex stalls on. Inside
/// this band `I` is smooth on the infeasible side, so the search converges to the
/// boundary from outside, and [`Searcher::refine`] then restores feasibility exactly. Only
/// feasible designs are ever reported.
const VIOLATION_BAND: f64 = 0.01;

/// Evaluates design points of one task, reusing buffers and counting evaluations.
pub(crate) struct Searcher<'a> {
    task: &'a TimedTask,
    samples: Vec<Complex64>,
    d: Vec<Complex64>,
    /// Structural-error evaluations so far.
    pub(crate) evaluations: usize,
}

/// Simulated-annealing schedule.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AnnealSchedule {
    pub(crate) chains: usize,
    pub(crate) steps: usize,
    pub(crate) seed: u64,
}

/// Grid resolution: ratio values per axis, and `φ0` values for open tasks.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GridResolution {
    pub(crate) ratios: usize,
    pub(crate) phases: usize,
}

impl<'a> Searcher<'a> {
    pub(crate) fn new(task: &'a TimedTask) -> Self {
        Searcher {
            task,
            samples: Vec::new(),
            d: vec![Complex64::new(0.0, 0.0); task.dim()],
            evaluations: 0,
        }
    }

    fn log_kmax(&self) -> f64 {
        self.task.log_kmax
    }

    /// `I` at `x` and its violation of eq. 6.31 (radians), if `x` passes eq. 6.32 and
    /// violates eq. 6.31 by at most the band. For a closed task `x.phi0` is replaced by
    /// the best one.
    fn score(&mut self, mut x: DesignPoint) -> Option<(Candidate, f64)> {
        let task = self.task;
        if !task.ratios_allowed(&x.ratios) {
            return None;
        }
        let violation = task.violation(&x);
        if violation > VIOLATION_BAND * task.range {
            return None;
        }
        self.evaluations += 1;
        if task.closed {
            x.phi0 = 0.0;
        }
        if !task.lambda_coefficients(&x, &mut self.samples, &mut self.d) {
            return None;
        }
        if task.closed {
            x.phi0 = task.best_phase(&self.d);
            task.turn(&mut self.d, x.phi0);
        }
        let error = task.solve(&self.d).error;
        error
            .is_finite()
            .then_some((Candidate { x, error }, violation))
    }

    /// [`score`](Self::score) without the violation.
    pub(crate) fn evaluate(&mut self, x: DesignPoint) -> Option<Candidate> {
        self.score(x).map(|(c, _)| c)
    }

    /// The reference's direct search: a log-uniform grid of ratio triples (and of `φ0` for
    /// open tasks), both branches. Returns every grid point scored.
    pub(crate) fn grid(&mut self, resolution: GridResolution) -> Vec<Candidate> {
        let n = resolution.ratios.max(2);
        let lk = self.log_kmax();
        let axis: Vec<f64> = (0..n)
            .map(|i| (-lk + 2.0 * lk * i as f64 / (n - 1) as f64).exp())
            .collect();
        let phases: Vec<f64> = if self.task.closed {
            vec![0.0]
        } else {
            let m = resolution.phases.max(1);
            (0..m).map(|i| TAU * i as f64 / m as f64).collect()
        };
        let mut out = Vec::new();
        for &a in &axis {
            for &b in &axis {
                for &c in &axis {
                    let ratios = [a, b, c];
                    if !self.task.ratios_allowed(&ratios) {
                        continue;
                    }
                    for &phi0 in &phases {
                        for branch in [Branch::Plus, Branch::Minus] {
                            let x = DesignPoint {
                                ratios,
                                phi0,
                                branch,
                            };
                            if let Some(c) = self.evaluate(x) {
                                out.push(c);
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// Simulated annealing (the reference's chapter 6.3): `chains` independent chains on
    /// `ln` ratios (and `φ0` for open tasks), Metropolis acceptance on `ln I`, geometric
    /// cooling, Gaussian steps shrinking with the temperature; the branch flips rarely.
    /// Returns the best point of each chain.
    pub(crate) fn anneal(&mut self, schedule: AnnealSchedule) -> Vec<Candidate> {
        let mut rng = SplitMix64::new(schedule.seed);
        let lk = self.log_kmax();
        let floor = 1e-18 * (self.task.shape_energy + 1e-300);
        let energy = |c: &Candidate| (c.error + floor).ln();
        let (t0, t1) = (2.0f64, 2e-3f64);
        let steps = schedule.steps.max(1);
        let cooling = (t1 / t0).powf(1.0 / steps as f64);
        let mut bests = Vec::new();
        for chain in 0..schedule.chains {
            let branch = if chain.is_multiple_of(2) {
                Branch::Minus
            } else {
                Branch::Plus
            };
            let Some(mut current) = self.random_start(&mut rng, branch, 2000) else {
                continue;
            };
            let mut best = current;
            let mut temperature = t0;
            for _ in 0..steps {
                let s = (temperature / t0).sqrt().max(0.01);
                let mut x = current.x;
                for r in &mut x.ratios {
                    *r = reflect(r.ln() + 0.35 * s * rng.normal(), lk).exp();
                }
                x.phi0 = (x.phi0 + 0.6 * s * rng.normal()).rem_euclid(TAU);
                if rng.uniform() < 0.02 {
                    x.branch = x.branch.other();
                }
                if let Some(c) = self.evaluate(x) {
                    let delta = energy(&c) - energy(&current);
                    if delta <= 0.0 || rng.uniform() < (-delta / temperature).exp() {
                        current = c;
                        if c.error < best.error {
                            best = c;
                        }
                    }
                }
                temperature *= cooling;
            }
            bests.push(best);
        }
        bests
    }

    fn random_start(
        &mut self,
        rng: &mut SplitMix64,
        branch: Branch,
        tries: usize,
    ) -> Option<Candidate> {
        let lk = self.log_kmax();
        for _ in 0..tries {
            let ratios = [0; 3].map(|_| (lk * (2.0 * rng.uniform() - 1.0)).exp());
            let x = DesignPoint {
                ratios,
                phi0: TAU * rng.uniform(),
                branch,
            };
            if let Some(c) = self.evaluate(x) {
                return Some(c);
            }
        }
        None
    }

    /// Nelder–Mead on `ln` ratios (and `φ0` for open tasks), restarted until it stops
    /// improving, then feasibility restored exactly: when the simplex ends just outside
    /// the feasible set (within the band), the segment from there to the best feasible
    /// point seen is bisected for its feasible end nearest the simplex. Returns the best
    /// feasible design found, if any.
    pub(crate) fn refine(&mut self, start: DesignPoint) -> Option<Candidate> {
        let closed = self.task.closed;
        let branch = start.branch;
        let to_point = |y: &[f64]| DesignPoint {
            ratios: [y[0].exp(), y[1].exp(), y[2].exp()],
            phi0: if closed { 0.0 } else { y[3] },
            branch,
        };
        let mut y: Vec<f64> = start.ratios.iter().map(|r| r.ln()).collect();
        if !closed {
            y.push(start.phi0);
        }
        // The best feasible point seen, in search coordinates.
        let mut feasible: Option<(Vec<f64>, Candidate)> = None;
        let mut objective = |this: &mut Self, y: &[f64]| -> f64 {
            match this.score(to_point(y)) {
                Some((c, violation)) => {
                    if violation == 0.0 && feasible.as_ref().is_none_or(|(_, b)| c.error < b.error)
                    {
                        feasible = Some((y.to_vec(), c));
                    }
                    c.error
                }
                None => f64::INFINITY,
            }
        };
        let mut step = 0.05;
        let mut last = f64::INFINITY;
        for _ in 0..6 {
            let steps = vec![step; y.len()];
            let (y_new, f) = nelder_mead(|y| objective(self, y), &y, &steps, 700);
            y = y_new;
            if f.is_nan() || f >= last * (1.0 - 1e-6) {
                break;
            }
            last = f;
            step = 0.01;
        }
        let (y_feasible, mut best) = feasible?;
        if self.task.violation(&to_point(&y)) > 0.0 {
            // Bisect [y (outside), y_feasible (inside)] for the boundary.
            let (mut out, mut inside) = (0.0f64, 1.0f64);
            let at = |t: f64| -> Vec<f64> {
                y.iter()
                    .zip(&y_feasible)
                    .map(|(a, b)| a + t * (b - a))
                    .collect()
            };
            for _ in 0..60 {
                let mid = 0.5 * (out + inside);
                if self.task.violation(&to_point(&at(mid))) == 0.0 {
                    inside = mid;
                } else {
                    out = mid;
                }
            }
            if let Some((c, 0.0)) = self.score(to_point(&at(inside))) {
                if c.error < best.error {
                    best = c;
                }
            }
        } else if let Some((c, 0.0)) = self.score(to_point(&y)) {
            if c.error < best.error {
                best = c;
            }
        }
        Some(best)
    }
}

/// Reflects `v` into `[-bound, bound]`.
fn reflect(v: f64, bound: f64) -> f64 {
    let period = 4.0 * bound;
    let w = (v + bound).rem_euclid(period);
    if w <= 2.0 * bound {
        w - bound
    } else {
        3.0 * bound - w
    }
}

/// The Nelder–Mead simplex method (reflection 1, expansion 2, contraction ½, shrink ½)
/// from `x0` with initial steps `steps`; stops after `max_evals` or when the simplex has
/// collapsed in value and size. Returns the best vertex and its value.
pub(crate) fn nelder_mead(
    mut f: impl FnMut(&[f64]) -> f64,
    x0: &[f64],
    steps: &[f64],
    max_evals: usize,
) -> (Vec<f64>, f64) {
    let n = x0.len();
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    simplex.push((x0.to_vec(), f(x0)));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += steps[i];
        let v = f(&x);
        simplex.push((x, v));
    }
    let mut evals = n + 1;
    let point = |c: &[f64], d: &[f64], t: f64| -> Vec<f64> {
        c.iter().zip(d).map(|(c, d)| c + t * (d - c)).collect()
    };
    while evals < max_evals {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (lo, hi) = (simplex[0].1, simplex[n].1);
        let size = simplex[1..]
            .iter()
            .flat_map(|(x, _)| x.iter().zip(&simplex[0].0).map(|(a, b)| (a - b).abs()))
            .fold(0.0, f64::max);
        if (hi - lo).abs() <= 1e-14 * lo.abs() + 1e-300 && size < 1e-10 || size < 1e-13 {
            break;
        }
        let mut centroid = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for (c, xi) in centroid.iter_mut().zip(x) {
                *c += xi / n as f64;
            }
        }
        let worst = simplex[n].0.clone();
        let reflected = point(&centroid, &worst, -1.0);
        let fr = f(&reflected);
        evals += 1;
        if fr < simplex[0].1 {
            let expanded = point(&centroid, &worst, -2.0);
            let fe = f(&expanded);
            evals += 1;
            simplex[n] = if fe < fr {
                (expanded, fe)
            } else {
                (reflected, fr)
            };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (reflected, fr);
        } else {
            // Outside contraction when the reflection improved on the worst, else inside.
            let towards = if fr < simplex[n].1 {
                point(&centroid, &reflected, 0.5)
            } else {
                point(&centroid, &worst, 0.5)
            };
            let fc = f(&towards);
            evals += 1;
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (towards, fc);
            } else {
                let best = simplex[0].0.clone();
                for vertex in simplex.iter_mut().skip(1) {
                    let x = point(&best, &vertex.0, 0.5);
                    let v = f(&x);
                    *vertex = (x, v);
                }
                evals += n;
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, v) = simplex.swap_remove(0);
    (x, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nelder_mead_finds_the_rosenbrock_minimum() {
        let rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let (x, v) = nelder_mead(rosen, &[-1.2, 1.0], &[0.1, 0.1], 2000);
        assert!(v < 1e-12 && (x[0] - 1.0).abs() < 1e-5, "{x:?} {v}");
    }

    #[test]
    fn reflection_stays_in_bounds() {
        for v in [-7.3, -1.0, 0.2, 1.9, 5.5] {
            let r = reflect(v, 1.5);
            assert!((-1.5..=1.5).contains(&r), "{v} -> {r}");
        }
        assert!((reflect(0.3, 1.5) - 0.3).abs() < 1e-12);
        assert!((reflect(1.7, 1.5) - 1.3).abs() < 1e-12);
    }
}
