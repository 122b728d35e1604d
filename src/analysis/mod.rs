//! Analysis of a linkage in the general form over its circuit (`kinatlas analyze`,
//! library/guide/analysis.md): the traced point's position, velocity and acceleration at a
//! constant input speed ([`rates`], by implicit differentiation of the dyads' circle
//! constraints), the input angle at each task point, every dyad's transmission angle, the
//! input torque and link forces holding a static load ([`statics`]), and the tolerance
//! band: how far the path moves when every dimension is made within `±D` ([`tolerance`]).
//!
//! The pipeline: [`Linkage::circuit`] traces the joints; at each sample the rates, the
//! balance and the sensitivities are solved from the joints' positions alone, in the
//! dyads' solving order.

pub mod rates;
pub mod statics;
pub mod tolerance;

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::Vector2;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::kinematics::geom::Point;
use crate::kinematics::linkage::Linkage;
use rates::{joint_rates, perp};
use statics::{balance, virtual_work_torque};
use tolerance::{dimensions, point_jacobian, Dimension};

/// Relative change of a dyad's two known joints' distance over the circuit below which the
/// dyad extends a rigid body (its "transmission angle" is then fixed, not a loop's).
const RIGID: f64 = 1e-9;

/// What an analysis computes, checked by the task layer
/// ([`crate::task::analyze::AnalyzeRequest`]).
#[derive(Clone, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// Crank steps per turn of the traced circuit.
    pub samples: usize,
    /// The input's constant speed, revolutions per minute.
    pub speed_rpm: f64,
    /// A static load `[Fx, Fy]` at the traced point.
    pub load: Option<[f64; 2]>,
    /// The tolerance `D` every dimension is made within (`±D`).
    pub tolerance: Option<f64>,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            samples: 360,
            speed_rpm: 60.0,
            load: None,
            tolerance: None,
        }
    }
}

/// A value and the input angle where it occurs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AtInput {
    /// The value.
    pub value: f64,
    /// The input angle (crank rotation from the reference, radians).
    pub input: f64,
}

/// One dyad's transmission angle over the circuit: the angle at its new joint between its
/// two links, in `[0, π]` (best near π/2).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Transmission {
    /// The dyad's index in `dyads`.
    pub dyad: usize,
    /// Its new joint.
    pub joint: usize,
    /// The angle at each sample, radians.
    pub angles: Vec<f64>,
    /// The least and greatest angle, radians.
    pub range: [f64; 2],
    /// The least deviation from a straight line, `min(μ, π − μ)` over the circuit, radians.
    pub worst: AtInput,
}

/// Where a task point meets the circuit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// The input angle of the circuit's nearest point, radians.
    pub input: f64,
    /// The task point's distance from the circuit.
    pub distance: f64,
}

/// The forces holding a static load at the traced point, per sample; `null` at a toggle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Statics {
    /// The load `[Fx, Fy]`.
    pub load: [f64; 2],
    /// The input torque holding it, counterclockwise positive (virtual work).
    pub torque: Vec<Option<f64>>,
    /// The force the crank exerts on its moving joint.
    pub crank_force: Vec<Option<[f64; 2]>>,
    /// Each dyad link's axial force (tension positive), in the order of `links` after the
    /// crank; an entry is `null` for the two links of an in-line rigid dyad.
    pub link_forces: Vec<Option<Vec<Option<f64>>>>,
    /// The force the ground exerts at each fixed joint, in `fixed` order.
    pub ground_reactions: Vec<Option<Vec<[f64; 2]>>>,
    /// The largest torque magnitude.
    pub peak_torque: Option<AtInput>,
}

/// One dimension's effect on the path.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The dimension.
    #[serde(flatten)]
    pub dimension: Dimension,
    /// The largest path deviation (normal to the path) per unit change of it.
    pub peak: AtInput,
}

/// How far the path moves when every dimension is made within `±D`, to first order, per
/// sample (`null` where the path has no normal: a toggle or a cusp).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ToleranceBand {
    /// `D`.
    pub deviation: f64,
    /// Half-width of the worst case, `D Σ |∂d/∂x_k|`: every dimension at its worst end.
    pub worst: Vec<Option<f64>>,
    /// The RMS deviation for independent errors uniform in `[−D, D]`,
    /// `D / √3 · √(Σ (∂d/∂x_k)²)`.
    pub rms: Vec<Option<f64>>,
    /// The largest worst-case and RMS half-widths.
    pub max: [f64; 2],
    /// Each dimension's sensitivity, most sensitive first.
    pub dimensions: Vec<Sensitivity>,
    /// The most sensitive dimension's name.
    pub most_sensitive: String,
}

/// The peaks a designer reads first.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The traced point's bounding box `[[x_min, y_min], [x_max, y_max]]`.
    pub point_range: [[f64; 2]; 2],
    /// The input's range on the circuit `[lo, hi]`, radians from the reference.
    pub input_range: [f64; 2],
    /// The traced point's largest speed.
    pub peak_speed: Option<AtInput>,
    /// Its largest acceleration magnitude.
    pub peak_acceleration: Option<AtInput>,
    /// The least transmission quality `min(μ, π − μ)` over every loop, radians, and its
    /// dyad.
    pub min_transmission: Option<LoopAtInput>,
}

/// A loop's least transmission quality.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopAtInput {
    /// The dyad.
    pub dyad: usize,
    /// `min(μ, π − μ)`, radians.
    pub value: f64,
    /// The input angle where it occurs, radians.
    pub input: f64,
}

/// An analysis of a linkage over its circuit (library/guide/analysis.md, "JSON").
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Analysis {
    /// The linkage analysed.
    pub linkage: Linkage,
    /// Its links `[joint, joint]`: the crank, then each dyad's two.
    pub links: Vec<[usize; 2]>,
    /// Crank steps per turn of the trace.
    pub samples: usize,
    /// The input speed, revolutions per minute.
    pub speed_rpm: f64,
    /// The input's angular speed, radians per second.
    pub omega: f64,
    /// Whether the crank turns fully round (else it rocks between toggles, the trace going
    /// out and back).
    pub full_rotation: bool,
    /// The input angle of each sample, radians from the reference.
    pub input_angles: Vec<f64>,
    /// The traced point at each sample.
    pub points: Vec<[f64; 2]>,
    /// Its velocity at each sample (per second, along the trace's direction of travel);
    /// `null` at a toggle.
    pub velocity: Vec<Option<[f64; 2]>>,
    /// Its acceleration at each sample; `null` at a toggle.
    pub acceleration: Vec<Option<[f64; 2]>>,
    /// Each loop's transmission angle (dyads that are not rigid extensions of a body).
    pub transmission: Vec<Transmission>,
    /// The input angle at each task point, when a task is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<Vec<Timing>>,
    /// The forces holding the load, when one is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub statics: Option<Statics>,
    /// The tolerance band, when a tolerance is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceBand>,
    /// The peaks.
    pub summary: Summary,
}

fn xy(v: Vector2<f64>) -> [f64; 2] {
    [v.x, v.y]
}

/// The largest of `values` with its input angle.
fn peak(values: impl IntoIterator<Item = Option<f64>>, inputs: &[f64]) -> Option<AtInput> {
    values
        .into_iter()
        .zip(inputs)
        .filter_map(|(v, &input)| v.map(|value| AtInput { value, input }))
        .fold(None, |best: Option<AtInput>, x| match best {
            Some(b) if b.value >= x.value => Some(b),
            _ => Some(x),
        })
}

/// Analyses `linkage` over its circuit with `options`; `task` points, when given, are
/// timed on it. The options are taken as checked ([`AnalysisOptions`]' limits are the task
/// layer's); the linkage is validated here.
pub fn analyze(
    linkage: &Linkage,
    task: Option<&[Point]>,
    options: &AnalysisOptions,
) -> Result<Analysis> {
    linkage.validate()?;
    let trace = linkage.circuit(options.samples).ok_or_else(|| {
        Error::InvalidMechanism("linkage: it does not assemble at its reference".into())
    })?;
    let positions = &trace.positions;
    let count = positions.len();
    let rigid: Vec<bool> = linkage
        .dyads
        .iter()
        .map(|&[_, from, to]| {
            let d: Vec<f64> = positions
                .iter()
                .map(|at| (at[from] - at[to]).norm())
                .collect();
            let (lo, hi) = d
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
            hi - lo <= RIGID * hi
        })
        .collect();
    let omega = options.speed_rpm * TAU / 60.0;
    let inputs = &trace.input_angles;
    let direction = |i: usize| {
        let step = if i + 1 < count {
            inputs[i + 1] - inputs[i]
        } else if i > 0 {
            inputs[i] - inputs[i - 1]
        } else {
            1.0
        };
        if step < 0.0 {
            -1.0
        } else {
            1.0
        }
    };
    let rates: Vec<_> = positions
        .iter()
        .map(|at| joint_rates(linkage, at, &rigid))
        .collect();
    let point = linkage.point;
    // dP/dφ at each sample.
    let dp: Vec<Option<Vector2<f64>>> = rates
        .iter()
        .map(|r| r.as_ref().map(|(v, _)| v[point]))
        .collect();
    let velocity: Vec<Option<[f64; 2]>> = dp
        .iter()
        .enumerate()
        .map(|(i, d)| d.map(|d| xy(d * omega * direction(i))))
        .collect();
    let acceleration: Vec<Option<[f64; 2]>> = rates
        .iter()
        .map(|r| r.as_ref().map(|(_, a)| xy(a[point] * omega * omega)))
        .collect();
    let points: Vec<[f64; 2]> = positions
        .iter()
        .map(|at| [at[point].x, at[point].y])
        .collect();

    let transmission: Vec<Transmission> = linkage
        .dyads
        .iter()
        .enumerate()
        .filter(|(k, _)| !rigid[*k])
        .map(|(k, &[new, from, to])| {
            let angles: Vec<f64> = positions
                .iter()
                .map(|at| (at[from] - at[new]).angle(&(at[to] - at[new])))
                .collect();
            let range = angles
                .iter()
                .fold([PI, 0.0f64], |[l, h], &a| [l.min(a), h.max(a)]);
            let worst = peak(angles.iter().map(|&a| Some(-(a.min(PI - a)))), inputs).map_or(
                AtInput {
                    value: FRAC_PI_2,
                    input: 0.0,
                },
                |p| AtInput {
                    value: -p.value,
                    input: p.input,
                },
            );
            Transmission {
                dyad: k,
                joint: new,
                angles,
                range,
                worst,
            }
        })
        .collect();

    let timing = task.map(|task| time_points(task, &points, inputs));

    let statics = options.load.map(|load| {
        let f = Vector2::new(load[0], load[1]);
        let balances: Vec<_> = positions
            .iter()
            .map(|at| balance(linkage, at, &rigid, f))
            .collect();
        let torque: Vec<Option<f64>> = dp
            .iter()
            .map(|d| d.map(|d| virtual_work_torque(f, d)))
            .collect();
        let peak_torque = peak(torque.iter().map(|t| t.map(f64::abs)), inputs);
        Statics {
            load,
            peak_torque,
            torque,
            crank_force: balances
                .iter()
                .map(|b| b.as_ref().map(|b| xy(b.crank_force)))
                .collect(),
            link_forces: balances
                .iter()
                .map(|b| b.as_ref().map(|b| b.link_forces.clone()))
                .collect(),
            ground_reactions: balances
                .iter()
                .map(|b| {
                    b.as_ref()
                        .map(|b| b.ground.iter().map(|g| xy(*g)).collect())
                })
                .collect(),
        }
    });

    let tolerance = options
        .tolerance
        .map(|d| tolerance_band(linkage, positions, &rigid, &dp, inputs, d));

    let (lo, hi) = points
        .iter()
        .fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(l, h), p| {
            (
                [l[0].min(p[0]), l[1].min(p[1])],
                [h[0].max(p[0]), h[1].max(p[1])],
            )
        });
    let input_range = inputs
        .iter()
        .fold([f64::INFINITY, f64::NEG_INFINITY], |[l, h], &a| {
            [l.min(a), h.max(a)]
        });
    let norm = |v: &Option<[f64; 2]>| v.map(|v| v[0].hypot(v[1]));
    let summary = Summary {
        point_range: [lo, hi],
        input_range,
        peak_speed: peak(velocity.iter().map(norm), inputs),
        peak_acceleration: peak(acceleration.iter().map(norm), inputs),
        min_transmission: transmission
            .iter()
            .map(|t| LoopAtInput {
                dyad: t.dyad,
                value: t.worst.value,
                input: t.worst.input,
            })
            .fold(None, |best: Option<LoopAtInput>, x| match best {
                Some(b) if b.value <= x.value => Some(b),
                _ => Some(x),
            }),
    };
    Ok(Analysis {
        linkage: linkage.clone(),
        links: linkage.links(),
        samples: options.samples,
        speed_rpm: options.speed_rpm,
        omega,
        full_rotation: trace.full_rotation,
        input_angles: inputs.clone(),
        points,
        velocity,
        acceleration,
        transmission,
        timing,
        statics,
        tolerance,
        summary,
    })
}

/// Each task point's nearest point on the traced polyline, and the input angle there
/// (interpolated along the segment).
fn time_points(task: &[Point], points: &[[f64; 2]], inputs: &[f64]) -> Vec<Timing> {
    let at = |i: usize| Point::new(points[i][0], points[i][1]);
    task.iter()
        .map(|q| {
            let mut best = Timing {
                input: inputs[0],
                distance: (q - at(0)).norm(),
            };
            for i in 1..points.len() {
                let (a, b) = (at(i - 1), at(i));
                let ab = b - a;
                let s = if ab.norm_squared() > 0.0 {
                    ((q - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let distance = (q - (a + ab * s)).norm();
                if distance < best.distance {
                    best = Timing {
                        input: inputs[i - 1] + s * (inputs[i] - inputs[i - 1]),
                        distance,
                    };
                }
            }
            best
        })
        .collect()
}

/// The tolerance band for errors within `±d` on every dimension.
fn tolerance_band(
    linkage: &Linkage,
    positions: &[Vec<Point>],
    rigid: &[bool],
    dp: &[Option<Vector2<f64>>],
    inputs: &[f64],
    d: f64,
) -> ToleranceBand {
    let dims = dimensions(linkage);
    let scale = positions[0]
        .iter()
        .map(|p| (p - positions[0][0]).norm())
        .fold(0.0, f64::max);
    // The path's normal sensitivity to each dimension at each sample.
    let normal: Vec<Option<Vec<f64>>> = positions
        .iter()
        .zip(dp)
        .map(|(at, dp)| {
            let dp = (*dp)?;
            // A cusp: the point stands still, and the path has no normal there.
            if dp.norm() <= 1e-9 * scale {
                return None;
            }
            let n = perp(dp) / dp.norm();
            let jac = point_jacobian(linkage, at, rigid)?;
            Some(jac.iter().map(|j| n.dot(j)).collect())
        })
        .collect();
    let worst: Vec<Option<f64>> = normal
        .iter()
        .map(|s| {
            s.as_ref()
                .map(|s| d * s.iter().map(|x| x.abs()).sum::<f64>())
        })
        .collect();
    let rms: Vec<Option<f64>> = normal
        .iter()
        .map(|s| {
            s.as_ref()
                .map(|s| d / 3f64.sqrt() * s.iter().map(|x| x * x).sum::<f64>().sqrt())
        })
        .collect();
    let max = |v: &[Option<f64>]| v.iter().flatten().fold(0.0, |m: f64, &x| m.max(x));
    let mut sensitivities: Vec<Sensitivity> = dims
        .into_iter()
        .enumerate()
        .map(|(k, dimension)| Sensitivity {
            dimension,
            peak: peak(
                normal.iter().map(|s| s.as_ref().map(|s| s[k].abs())),
                inputs,
            )
            .unwrap_or(AtInput {
                value: 0.0,
                input: 0.0,
            }),
        })
        .collect();
    sensitivities.sort_by(|a, b| b.peak.value.total_cmp(&a.peak.value));
    ToleranceBand {
        deviation: d,
        max: [max(&worst), max(&rms)],
        most_sensitive: sensitivities
            .first()
            .map_or_else(String::new, |s| s.dimension.name.clone()),
        dimensions: sensitivities,
        worst,
        rms,
    }
}

#[cfg(test)]
mod tests {
    use super::tolerance::perturbed;
    use super::*;
    use crate::kinematics::linkage::{fixtures, Branch, FourBar};
    use crate::numeric::rng::SplitMix64;

    fn crank_rocker(coupler_point: [f64; 2]) -> Linkage {
        Linkage::of_four_bar(&fixtures::crank_rocker(coupler_point), 0.3, Branch::Plus).unwrap()
    }

    /// A rocking (non-Grashof) four-bar, and the input angle of its reference: its circuit
    /// runs between two toggles.
    fn rocking_bar() -> (FourBar, f64) {
        let f = FourBar::new(
            [Point::new(0.0, 0.0), Point::new(2.0, 0.0)],
            3.0,
            1.5,
            2.2,
            [0.5, 0.8],
        )
        .unwrap();
        let range = f.input_ranges()[0];
        (f, 0.5 * (range.lo + range.hi))
    }

    fn rocking() -> Linkage {
        let (f, mid) = rocking_bar();
        Linkage::of_four_bar(&f, mid, Branch::Plus).unwrap()
    }

    /// A Stephenson six-bar built by hand: the crank-rocker above with a third fixed pivot
    /// D0 (joint 5); a binary link from the coupler's point C (joint 4) to E (joint 6), a
    /// rocker D0 E, and the traced point F (joint 7) on link C E, off its line.
    fn stephenson() -> Linkage {
        let four = crank_rocker([1.5, 1.2]);
        let d0 = Point::new(2.0, 4.5);
        let reach: Vec<f64> = (0..360)
            .map(|k| {
                let at = four.positions(k as f64 * TAU / 360.0).unwrap();
                (at[4] - d0).norm()
            })
            .collect();
        let far = reach.iter().fold(0.0f64, |m, &r| m.max(r));
        let r = 0.75 * far;
        let at = four.positions(0.0).unwrap();
        let c = at[4];
        let cd = d0 - c;
        let along = 0.5 * cd.norm();
        let h = (r * r - along * along).sqrt();
        let e = c + cd / cd.norm() * along + perp(cd / cd.norm()) * h;
        let ce = e - c;
        let f = c + ce * 0.4 + perp(ce) * 0.3;
        let mut joints = four.joints.clone();
        joints.extend([[d0.x, d0.y], [e.x, e.y], [f.x, f.y]]);
        let linkage = Linkage {
            joints,
            fixed: vec![0, 1, 5],
            crank: [0, 2],
            dyads: vec![[3, 2, 1], [4, 2, 3], [6, 4, 5], [7, 4, 6]],
            point: 7,
        };
        linkage.validate().unwrap();
        linkage
    }

    /// The traced point at a crank rotation from the reference, by an independent simulator.
    type Truth = Box<dyn Fn(f64) -> Option<Point>>;

    /// Each test linkage with its truth: a four-bar's own position analysis (the coupler
    /// point placed by the coupler's rigid frame), the general form's solver for the
    /// six-bar.
    fn linkages() -> Vec<(&'static str, Linkage, Truth)> {
        let four = |coupler_point: [f64; 2]| -> Truth {
            let f = fixtures::crank_rocker(coupler_point);
            Box::new(move |x| Some(f.position(0.3 + x, Branch::Plus)?.coupler_point))
        };
        let (f, mid) = rocking_bar();
        let six = stephenson();
        let solver = six.clone();
        vec![
            ("crank-rocker", crank_rocker([1.5, 1.2]), four([1.5, 1.2])),
            (
                "coupler point in line with A B",
                crank_rocker([1.5, 0.0]),
                four([1.5, 0.0]),
            ),
            (
                "rocking",
                rocking(),
                Box::new(move |x| Some(f.position(mid + x, Branch::Plus)?.coupler_point)),
            ),
            (
                "Stephenson six-bar",
                six,
                Box::new(move |x| Some(solver.positions(x)?[solver.point])),
            ),
        ]
    }

    fn options() -> AnalysisOptions {
        AnalysisOptions {
            samples: 72,
            speed_rpm: 45.0,
            load: Some([0.7, -1.3]),
            tolerance: Some(1e-4),
        }
    }

    /// The samples whose configuration the simulator gives at their input angle (on the
    /// reference's dyad sides), as (index, joints).
    fn on_reference_sides(
        linkage: &Linkage,
        truth: &Truth,
        a: &Analysis,
    ) -> Vec<(usize, Vec<Point>)> {
        a.input_angles
            .iter()
            .enumerate()
            .filter_map(|(i, &phi)| {
                let at = linkage.positions(phi)?;
                let p = Point::new(a.points[i][0], a.points[i][1]);
                ((truth(phi)? - p).norm() < 1e-7).then_some((i, at))
            })
            .collect()
    }

    fn largest(values: &[Option<[f64; 2]>]) -> f64 {
        values
            .iter()
            .flatten()
            .fold(0.0, |m: f64, v| m.max(v[0].hypot(v[1])))
    }

    #[test]
    fn velocity_and_acceleration_equal_central_differences_of_the_positions() {
        for (name, linkage, truth) in linkages() {
            let a = analyze(&linkage, None, &options()).unwrap();
            let w = a.omega;
            let (v_peak, a_peak) = (largest(&a.velocity), largest(&a.acceleration));
            let samples = on_reference_sides(&linkage, &truth, &a);
            assert!(samples.len() > 20, "{name}: {}", samples.len());
            let mut checked = 0;
            for (i, _) in samples {
                let (Some(v), Some(acc)) = (a.velocity[i], a.acceleration[i]) else {
                    continue;
                };
                let phi = a.input_angles[i];
                // Central differences at steps h and h/2, Richardson-extrapolated (error
                // O(h⁴)): near a toggle the path's higher derivatives grow fast.
                let differences = |h: f64| {
                    let (lo, mid, hi) = (truth(phi - h)?, truth(phi)?, truth(phi + h)?);
                    Some((
                        (hi - lo) / (2.0 * h),
                        (hi.coords - 2.0 * mid.coords + lo.coords) / (h * h),
                    ))
                };
                let (Some((v1, a1)), Some((v2, a2))) = (differences(2e-4), differences(1e-4))
                else {
                    continue;
                };
                let sign = if i + 1 < a.input_angles.len() && a.input_angles[i + 1] < phi {
                    -1.0
                } else {
                    1.0
                };
                let v_fd = (4.0 * v2 - v1) / 3.0 * w * sign;
                let a_fd = (4.0 * a2 - a1) / 3.0 * w * w;
                let dv = (Vector2::new(v[0], v[1]) - v_fd).norm();
                let da = (Vector2::new(acc[0], acc[1]) - a_fd).norm();
                assert!(
                    dv <= 1e-6 * v_peak,
                    "{name} sample {i}: velocity off by {dv}"
                );
                assert!(
                    da <= 1e-6 * a_peak,
                    "{name} sample {i}: acceleration off by {da}"
                );
                checked += 1;
            }
            assert!(checked > 20, "{name}: {checked} samples checked");
        }
    }

    #[test]
    fn a_rocking_circuit_has_no_rates_at_its_toggles_and_reverses_its_velocity() {
        let a = analyze(&rocking(), None, &options()).unwrap();
        assert!(!a.full_rotation);
        let toggles = a.velocity.iter().filter(|v| v.is_none()).count();
        assert_eq!(toggles, 2, "the two toggles have no velocity");
        assert!(a
            .statics
            .as_ref()
            .unwrap()
            .torque
            .iter()
            .any(Option::is_none));
        let t = &a.transmission;
        assert_eq!(t.len(), 1, "the coupler point's dyad is rigid, no loop");
        assert!(
            t[0].worst.value < 1e-3,
            "a toggle is a straight transmission"
        );
    }

    #[test]
    fn the_input_torque_by_virtual_work_equals_the_balance_and_finite_differences() {
        for (name, linkage, truth) in linkages() {
            let a = analyze(&linkage, None, &options()).unwrap();
            let s = a.statics.as_ref().unwrap();
            let f = Vector2::new(s.load[0], s.load[1]);
            let peak = s.peak_torque.unwrap().value;
            let mut checked = 0;
            for (i, at) in on_reference_sides(&linkage, &truth, &a) {
                let (Some(t), Some(fc)) = (s.torque[i], s.crank_force[i]) else {
                    continue;
                };
                let [pivot, driven] = linkage.crank;
                let balance = (at[driven] - at[pivot]).perp(&Vector2::new(fc[0], fc[1]));
                assert!(
                    (t - balance).abs() <= 1e-9 * peak,
                    "{name} {i}: {t} vs {balance}"
                );
                let h = 1e-5;
                let phi = a.input_angles[i];
                let (Some(lo), Some(hi)) = (truth(phi - h), truth(phi + h)) else {
                    continue;
                };
                let work = -f.dot(&((hi - lo) / (2.0 * h)));
                assert!((t - work).abs() <= 1e-6 * peak, "{name} {i}: {t} vs {work}");
                checked += 1;
            }
            assert!(checked > 20, "{name}: {checked}");
        }
    }

    #[test]
    fn every_joint_is_in_equilibrium_and_the_ground_holds_the_load() {
        for (name, linkage, _) in linkages() {
            let a = analyze(&linkage, None, &options()).unwrap();
            let s = a.statics.as_ref().unwrap();
            let f = Vector2::new(s.load[0], s.load[1]);
            let links = linkage.links();
            let mut checked = 0;
            for (i, at) in linkage
                .circuit(options().samples)
                .unwrap()
                .positions
                .into_iter()
                .enumerate()
            {
                let (Some(t), Some(fc), Some(forces), Some(ground)) = (
                    s.torque[i],
                    s.crank_force[i],
                    &s.link_forces[i],
                    &s.ground_reactions[i],
                ) else {
                    continue;
                };
                let scale = f.norm()
                    + forces
                        .iter()
                        .flatten()
                        .fold(0.0, |m: f64, x| m.max(x.abs()));
                // The whole linkage: forces and moments about the origin.
                let mut sum = f;
                let mut moment = at[linkage.point].coords.perp(&f) + t;
                for (g, r) in linkage.fixed.iter().zip(ground) {
                    let r = Vector2::new(r[0], r[1]);
                    sum += r;
                    moment += at[*g].coords.perp(&r);
                }
                assert!(sum.norm() <= 1e-9 * scale, "{name} {i}: {sum}");
                assert!(moment.abs() <= 1e-8 * scale, "{name} {i}: moment {moment}");
                checked += 1;
                // Each moving joint: its links' axial forces, the load, the crank.
                if forces.iter().any(Option::is_none) {
                    continue;
                }
                let mut on = vec![Vector2::zeros(); at.len()];
                on[linkage.point] += f;
                on[linkage.crank[1]] += Vector2::new(fc[0], fc[1]);
                for ([j, k], tension) in links[1..].iter().zip(forces.iter().flatten()) {
                    let e = (at[*k] - at[*j]) / (at[*k] - at[*j]).norm();
                    on[*j] += *tension * e;
                    on[*k] -= *tension * e;
                }
                for (j, force) in on.iter().enumerate() {
                    if !linkage.fixed.contains(&j) {
                        assert!(
                            force.norm() <= 1e-9 * scale,
                            "{name} {i}: joint {j} {force}"
                        );
                    }
                }
            }
            assert!(checked > 20, "{name}: {checked}");
        }
    }

    #[test]
    fn the_first_order_tolerance_band_matches_a_monte_carlo_of_2000_linkages() {
        for (name, linkage) in [
            ("crank-rocker", crank_rocker([1.5, 1.2])),
            ("Stephenson six-bar", stephenson()),
        ] {
            let d = 1e-4;
            let a = analyze(&linkage, None, &options()).unwrap();
            let band = a.tolerance.as_ref().unwrap();
            let m = band.dimensions.len();
            let mut rng = SplitMix64::new(35);
            let draws: Vec<Linkage> = (0..2000)
                .map(|_| {
                    let deltas: Vec<f64> = (0..m).map(|_| rng.range(-d, d)).collect();
                    perturbed(&linkage, &deltas).unwrap()
                })
                .collect();
            for i in (0..a.input_angles.len()).step_by(6) {
                let (Some(rms), Some(worst), Some(v)) = (band.rms[i], band.worst[i], a.velocity[i])
                else {
                    continue;
                };
                let phi = a.input_angles[i];
                let p = Point::new(a.points[i][0], a.points[i][1]);
                let n = perp(Vector2::new(v[0], v[1])).normalize();
                let deviations: Vec<f64> = draws
                    .iter()
                    .map(|l| n.dot(&(l.positions(phi).unwrap()[l.point] - p)))
                    .collect();
                let mc = (deviations.iter().map(|x| x * x).sum::<f64>() / 2000.0).sqrt();
                assert!((mc - rms).abs() <= 0.1 * rms, "{name} {i}: {mc} vs {rms}");
                let farthest = deviations.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(farthest <= worst * 1.01, "{name} {i}: {farthest} > {worst}");
            }
            assert!(!band.most_sensitive.is_empty());
            assert_eq!(band.most_sensitive, band.dimensions[0].dimension.name);
        }
    }

    #[test]
    fn task_points_are_timed_on_the_circuit() {
        let linkage = crank_rocker([1.5, 1.2]);
        let task: Vec<Point> = [0.5, 2.0, 4.0]
            .iter()
            .map(|&phi| linkage.positions(phi).unwrap()[linkage.point])
            .collect();
        let a = analyze(&linkage, Some(&task), &AnalysisOptions::default()).unwrap();
        for (t, phi) in a.timing.unwrap().iter().zip([0.5, 2.0, 4.0]) {
            assert!((t.input - phi).abs() < 1e-3, "{} vs {phi}", t.input);
            assert!(t.distance < 1e-4);
        }
    }
}
