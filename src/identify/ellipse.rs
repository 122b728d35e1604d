//! Ellipse points (chapter 7.5 with the ellipse as the constraint curve): the distance from
//! a point to an ellipse.

use crate::geom::Point;

/// The distance from `q` to the ellipse with `center`, semi-axes `[a, b]` and its `a` axis
/// at `angle`: the root of Eberly's function `F(t) = (a y0 / (t + a²))² + (b y1 / (t + b²))²
/// − 1` in the ellipse frame, found by bisection (robust for every point, inside or out).
pub fn distance(q: Point, center: [f64; 2], semi_axes: [f64; 2], angle: f64) -> f64 {
    let (c, s) = (angle.cos(), angle.sin());
    let (dx, dy) = (q.x - center[0], q.y - center[1]);
    // The quadrant of the ellipse frame with the larger axis first.
    let (mut x, mut y) = ((c * dx + s * dy).abs(), (-s * dx + c * dy).abs());
    let (mut a, mut b) = (semi_axes[0].abs(), semi_axes[1].abs());
    if a < b {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut x, &mut y);
    }
    if b == 0.0 {
        // A segment from -a to a on the x-axis.
        return (x - x.min(a)).hypot(y);
    }
    let nearest = if y > 0.0 {
        if x > 0.0 {
            let (z0, z1) = (x / a, y / b);
            let g = z0 * z0 + z1 * z1 - 1.0;
            if g == 0.0 {
                return 0.0;
            }
            let r0 = (a / b).powi(2);
            let s = bisect_root(r0, z0, z1, g);
            let x0 = r0 * x / (s + r0);
            // Near the major axis inside, s + 1 underflows: take y0 on the ellipse instead.
            let y0 = if s + 1.0 > 1e-6 {
                y / (s + 1.0)
            } else {
                b * (1.0 - (x0 / a).powi(2)).max(0.0).sqrt()
            };
            (x0, y0)
        } else {
            (0.0, b)
        }
    } else {
        let numer = a * x;
        let denom = a * a - b * b;
        if numer < denom {
            let xde = numer / denom;
            (a * xde, b * (1.0 - xde * xde).max(0.0).sqrt())
        } else {
            (a, 0.0)
        }
    };
    (x - nearest.0).hypot(y - nearest.1)
}

/// The root of `(r0 z0 / (s + r0))² + (z1 / (s + 1))² − 1` (Eberly, "Distance from a point
/// to an ellipse"), `g` its value at `s = 0`.
fn bisect_root(r0: f64, z0: f64, z1: f64, g: f64) -> f64 {
    let n0 = r0 * z0;
    let mut s0 = z1 - 1.0;
    let mut s1 = if g < 0.0 {
        0.0
    } else {
        (n0 * n0 + z1 * z1).sqrt() - 1.0
    };
    let mut s = 0.0;
    for _ in 0..200 {
        s = 0.5 * (s0 + s1);
        if s == s0 || s == s1 {
            break;
        }
        let ratio0 = n0 / (s + r0);
        let ratio1 = z1 / (s + 1.0);
        let g = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
        if g > 0.0 {
            s0 = s;
        } else if g < 0.0 {
            s1 = s;
        } else {
            break;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// The slow oracle: the nearest of many points along the ellipse.
    fn sampled(q: Point, center: [f64; 2], axes: [f64; 2], angle: f64) -> f64 {
        (0..200_000)
            .map(|i| {
                let t = TAU * i as f64 / 200_000.0;
                let (x, y) = (axes[0] * t.cos(), axes[1] * t.sin());
                let p = Point::new(
                    center[0] + angle.cos() * x - angle.sin() * y,
                    center[1] + angle.sin() * x + angle.cos() * y,
                );
                (p - q).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn matches_a_dense_sampling_inside_outside_and_on_axes() {
        let (center, axes, angle) = ([1.0, -2.0], [2.5, 1.5], 0.5_f64);
        let mut queries = vec![
            Point::new(1.0, -2.0),
            Point::new(1.0 + 0.3 * angle.cos(), -2.0 + 0.3 * angle.sin()),
            Point::new(5.0, 3.0),
            Point::new(-2.0, -1.0),
        ];
        for i in 0..40 {
            let t = 0.37 * i as f64;
            let r = 0.2 + 0.1 * i as f64;
            queries.push(Point::new(1.0 + r * t.cos(), -2.0 + r * t.sin()));
        }
        for q in queries {
            let (got, want) = (
                distance(q, center, axes, angle),
                sampled(q, center, axes, angle),
            );
            assert!((got - want).abs() < 1e-6, "{q:?}: {got} vs {want}");
        }
        // Axes given minor first describe the same ellipse turned by a right angle.
        let q = Point::new(0.3, 2.0);
        let swapped = distance(q, [0.0, 0.0], [1.0, 2.0], 0.0);
        let turned = distance(q, [0.0, 0.0], [2.0, 1.0], TAU / 4.0);
        assert!((swapped - turned).abs() < 1e-12);
    }
}
