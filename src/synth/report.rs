//! What [`synthesize`](super::synthesize) reports: each design's structural error, the
//! input-angle range it runs over, the honest fit error of the placed linkage, its
//! parameters in the reference's and the DESIGN contract's terms; as JSON, a table or SVG.

use std::f64::consts::TAU;

use serde::Serialize;

use super::fourier_synthesis::{ReferenceParameters, SynthesizedDesign, TimedTask};
use super::{SynthOptions, Timing};
use crate::kinematics::geom::{to_complex, Point};
use crate::kinematics::linkage::{Branch, FourBar, Linkage};
use crate::library::mechanism::Mechanism;
use crate::shape::curve::rms_radius;
use crate::shape::curve::Closure;

/// Samples per circuit when finding which circuit a position lies on.
const TRACE_SAMPLES: usize = 256;

/// The task as synthesized.
#[derive(Clone, Debug, Serialize)]
pub struct TaskReport {
    /// Always `path`.
    pub kind: &'static str,
    /// Points read.
    pub points: usize,
    /// Closed or open, given or detected.
    pub closure: Closure,
    /// How the points were timed.
    pub timing: Timing,
    /// Input range `Δφ` the task spans (radians).
    pub input_range: f64,
    /// Harmonic order `p`.
    pub harmonics: usize,
    /// Maximum link ratio `K_max` (eq. 6.32).
    pub kmax: f64,
}

/// A four-bar as the DESIGN contract writes it, with its type and Grashof class.
#[derive(Clone, Debug, Serialize)]
pub struct MechanismReport {
    /// Always `four-bar`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// Pivots, lengths and coupler point.
    #[serde(flatten)]
    pub linkage: FourBar,
    /// Grashof class name.
    pub grashof: &'static str,
    /// The general linkage form at the start of the input range (`φ0` on the design's
    /// branch); omitted where the linkage does not assemble there.
    #[serde(rename = "linkage", skip_serializing_if = "Option::is_none")]
    pub general: Option<Linkage>,
}

/// The input angles a design runs over: `φ0` to `φ0 + Δφ`, relative to the ground line.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct InputAngles {
    /// `φ0`, in `[0, 2π)`.
    pub start: f64,
    /// `φ0 + Δφ`.
    pub end: f64,
    /// `Δφ`.
    pub range: f64,
}

/// One synthesized design.
#[derive(Clone, Debug, Serialize)]
pub struct SynthResult {
    /// 1-based rank by structural error.
    pub rank: usize,
    /// Always `four-bar`.
    pub family: &'static str,
    /// `I` of eq. 6.27 (task units squared).
    pub structural_error: f64,
    /// RMS distance from the task points to the linkage's traced circuit, over the RMS
    /// radius of the task points about their centroid (DESIGN `fit_error`).
    pub fit_error: f64,
    /// RMS distance from each timed task point to the coupler point at its own input
    /// angle `φ0 + ωt_i`, over the same radius: the error with the timing kept.
    pub timing_error: f64,
    /// The input-angle range used.
    pub input_angle: InputAngles,
    /// The assembly configuration (the `±` of eq. 6.8).
    pub branch: Branch,
    /// `[l2/l1, l3/l1, l4/l1]`.
    pub ratios: [f64; 3],
    /// The reference's ten design variables.
    pub parameters: ReferenceParameters,
    /// The placed linkage.
    pub mechanism: MechanismReport,
}

/// The outcome of [`synthesize`](super::synthesize).
#[derive(Clone, Debug, Serialize)]
pub struct Synthesis {
    /// The task.
    pub task: TaskReport,
    /// `grid`, `anneal` or `seeds`.
    pub method: &'static str,
    /// Wall time of the synthesis, milliseconds.
    pub elapsed_ms: f64,
    /// Structural-error evaluations made.
    pub evaluations: usize,
    /// Something the user should know (e.g. which harmonic orders the points allowed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
    /// Distinct designs, best first.
    pub results: Vec<SynthResult>,
    #[serde(skip)]
    pub(crate) task_points: Vec<Point>,
}

impl Synthesis {
    pub(crate) fn new(
        points: &[Point],
        task: &TimedTask,
        closure: Closure,
        options: &SynthOptions,
        designs: Vec<SynthesizedDesign>,
        evaluations: usize,
        elapsed_ms: f64,
    ) -> Synthesis {
        let radius = rms_radius(points);
        let results = designs
            .into_iter()
            .enumerate()
            .map(|(i, d)| {
                let phi0 = d.parameters.phi0;
                let mid = phi0 + 0.5 * task.range;
                SynthResult {
                    rank: i + 1,
                    family: "four-bar",
                    structural_error: d.structural_error,
                    fit_error: fit_error(&d.linkage, mid, d.point.branch, points),
                    timing_error: timing_error(&d, task, radius),
                    input_angle: InputAngles {
                        start: phi0,
                        end: phi0 + task.range,
                        range: task.range,
                    },
                    branch: d.point.branch,
                    ratios: d.point.ratios,
                    parameters: d.parameters,
                    mechanism: MechanismReport {
                        kind: "four-bar",
                        linkage: d.linkage,
                        grashof: d.linkage.grashof().name(),
                        general: Linkage::of_four_bar(&d.linkage, phi0, d.point.branch),
                    },
                }
            })
            .collect();
        Synthesis {
            task: TaskReport {
                kind: "path",
                points: points.len(),
                closure,
                timing: options.timing,
                input_range: task.range,
                harmonics: task.harmonics(),
                kmax: options.kmax,
            },
            method: options.start.name(),
            elapsed_ms,
            evaluations,
            note: None,
            results,
            task_points: points.to_vec(),
        }
    }

    /// The best design placed on its circuit at mid-range input, labelled, as
    /// [`crate::report::svg::synthesis_svg`] draws it.
    pub fn drawn(&self) -> Vec<(String, Mechanism)> {
        self.results
            .iter()
            .take(1)
            .filter_map(|r| {
                let mid = r.input_angle.start + 0.5 * r.input_angle.range;
                let m = placed(&r.mechanism.linkage, mid, r.branch)?;
                Some((
                    format!(
                        "1 four-bar, I {:.3e}, fit {:.3}%",
                        r.structural_error,
                        100.0 * r.fit_error
                    ),
                    m,
                ))
            })
            .collect()
    }
}

/// `m` as a placed mechanism on the circuit through its position at input `phi` on
/// `branch`.
fn placed(m: &FourBar, phi: f64, branch: Branch) -> Option<Mechanism> {
    let at = m.position(phi, branch)?.coupler_point;
    let distance = |points: &[Point]| {
        points
            .iter()
            .map(|p| (p - at).norm())
            .fold(f64::INFINITY, f64::min)
    };
    let circuits = m.circuits(TRACE_SAMPLES);
    let circuit = (0..circuits.len())
        .min_by(|&a, &b| distance(&circuits[a].points).total_cmp(&distance(&circuits[b].points)))?;
    Some(Mechanism::FourBar {
        linkage: *m,
        grashof: m.grashof(),
        circuit,
    })
}

/// DESIGN `fit_error` ([`crate::mechanism::fit::fit_error`]) of the linkage on its own circuit, the
/// one through its position at input `phi` on `branch`. Infinite when the linkage cannot
/// be assembled there.
pub fn fit_error(m: &FourBar, phi: f64, branch: Branch, task: &[Point]) -> f64 {
    placed(m, phi, branch).map_or(f64::INFINITY, |mechanism| {
        crate::mechanism::fit::fit_error(task, &mechanism)
    })
}

/// RMS of `|T_i - P(φ0 + ωt_i)|` over the timed task points, over `radius`.
fn timing_error(d: &SynthesizedDesign, task: &TimedTask, radius: f64) -> f64 {
    let n = task.points.len();
    let step = if task.closed {
        TAU / n as f64
    } else {
        task.range / (n - 1) as f64
    };
    let (mut sum, mut count) = (0.0, 0usize);
    for (i, t) in task.points.iter().enumerate() {
        let phi = d.parameters.phi0 + step * i as f64;
        if let Some(p) = d.linkage.position(phi, d.point.branch) {
            sum += (to_complex(p.coupler_point) - to_complex(*t)).norm_sqr();
            count += 1;
        }
    }
    if count == 0 {
        f64::INFINITY
    } else {
        (sum / count as f64).sqrt() / radius
    }
}
