//! `kinatlas query motion` on real-world tasks: precision poses (Burmester) and noisy poses.

use std::f64::consts::TAU;

use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::linkage::{Branch, FourBar};
use kinatlas::numeric::rng::SplitMix64;
use serde_json::Value;

use crate::common::write;
use crate::motion::{example, query, xy};

/// The chapter 7.6 crank-rocker (`A0 = (0, 0)`, `B0 = (3.8, 0)`, crank 2.4, coupler 5,
/// rocker 4.6): its coupler frame (origin at `A`, x toward `B`, so the pins are the body
/// points (0, 0) and (5, 0)) at the crank angles `angles`, as CSV.
fn crank_rocker_csv(angles: &[f64]) -> String {
    let linkage = FourBar::new(
        [Point::new(0.0, 0.0), Point::new(3.8, 0.0)],
        2.4,
        5.0,
        4.6,
        [0.0, 0.0],
    )
    .unwrap();
    let mut s = String::from("x,y,theta\n");
    for &a in angles {
        let at = linkage.position(a, Branch::Minus).unwrap();
        let ab = at.b - at.a;
        s += &format!("{},{},{}\n", at.a.x, at.a.y, ab.y.atan2(ab.x));
    }
    s
}

fn close(a: [f64; 2], b: [f64; 2], tol: f64) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= tol
}

fn undetermined(r: &Value) -> bool {
    r["undetermined"].as_bool().unwrap_or(false)
}

#[test]
fn five_precision_poses_give_the_four_bar_whose_pivots_are_known() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "five.csv",
        &crank_rocker_csv(&[0.2, 0.9, 1.7, 2.6, 3.5]),
    );
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--grid", "30", "-k", "40"],
    );
    assert_eq!(report["query"]["closed"], false, "precision poses are open");
    // Both pins are Burmester points, each with its pivot.
    let points = report["burmester"]["points"].as_array().unwrap();
    for (pin, pivot) in [([0.0, 0.0], [0.0, 0.0]), ([5.0, 0.0], [3.8, 0.0])] {
        assert!(
            points
                .iter()
                .any(|c| close(xy(&c["body_point"]), pin, 1e-6)
                    && close(xy(&c["center"]), pivot, 1e-6)),
            "{pin:?} not among {points:#?}"
        );
    }
    let results = report["results"].as_array().unwrap();
    // The top result is exact through the poses and free of order defects; no undetermined
    // mechanism ranks above a determined one.
    let top = &results[0];
    assert!(
        matches!(top["type"].as_str(), Some("four-bar" | "slider-crank")),
        "{top:#}"
    );
    assert!(
        !undetermined(top) && top["error"].as_f64().unwrap() < 1e-9,
        "{top:#}"
    );
    assert_eq!(top["defects"]["order_defect"], false, "{top:#}");
    assert!(results
        .windows(2)
        .all(|w| !undetermined(&w[0]) || undetermined(&w[1])));
    // Five poses determine circles and lines but not ellipses: any geared 2R is marked.
    for r in results {
        if r["type"] == "geared-2r" {
            assert!(undetermined(r), "{r:#}");
        }
    }
    // The generating four-bar is among the results, exact, in order, on one branch.
    let own = results
        .iter()
        .find(|r| {
            r["type"] == "four-bar" && {
                let g = &r["mechanism"]["ground"];
                let (a, b) = (xy(&g[0]), xy(&g[1]));
                (close(a, [0.0, 0.0], 1e-6) && close(b, [3.8, 0.0], 1e-6))
                    || (close(b, [0.0, 0.0], 1e-6) && close(a, [3.8, 0.0], 1e-6))
            }
        })
        .unwrap_or_else(|| panic!("no generating four-bar in {results:#?}"));
    let d = &own["defects"];
    assert_eq!(d["order_defect"], false, "{own:#}");
    assert_eq!(d["branch_defect"], false, "{own:#}");
    let [lo, hi] = [
        d["transmission_deg"][0].as_f64().unwrap(),
        d["transmission_deg"][1].as_f64().unwrap(),
    ];
    assert!(0.0 < lo && lo <= hi && hi < 180.0, "{d:#}");
}

#[test]
fn four_precision_poses_give_a_centre_point_curve_through_the_known_pivots() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(
        dir.path(),
        "four.csv",
        &crank_rocker_csv(&[0.3, 1.1, 2.0, 3.2]),
    );
    let maps = dir.path().join("maps");
    let report = query(
        dir.path(),
        &[
            file.to_str().unwrap(),
            "--grid",
            "30",
            "--maps",
            maps.to_str().unwrap(),
        ],
    );
    let scale = report["query"]["scale"].as_f64().unwrap();
    let b = &report["burmester"];
    assert_eq!(b["poses"], 4);
    // Distance from q to the sampled branches, as polylines.
    let nearest = |curve: &str, field: &str, q: [f64; 2]| {
        let mut best = f64::INFINITY;
        for branch in b[curve].as_array().unwrap() {
            let points: Vec<[f64; 2]> = branch[field].as_array().unwrap().iter().map(xy).collect();
            for w in points.windows(2) {
                let (a, d) = (w[0], [w[1][0] - w[0][0], w[1][1] - w[0][1]]);
                let len2 = d[0] * d[0] + d[1] * d[1];
                let t = if len2 > 0.0 {
                    (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                best = best.min((a[0] + t * d[0] - q[0]).hypot(a[1] + t * d[1] - q[1]));
            }
        }
        best
    };
    for pivot in [[0.0, 0.0], [3.8, 0.0]] {
        let d = nearest("center_point_curve", "centers", pivot);
        assert!(d < 0.005 * scale, "pivot {pivot:?}: {d}");
    }
    for pin in [[0.0, 0.0], [5.0, 0.0]] {
        let d = nearest("circle_point_curve", "circle_points", pin);
        assert!(d < 0.005 * scale, "pin {pin:?}: {d}");
    }
    let png = std::fs::read(maps.join("burmester.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn a_noisy_slider_crank_ranks_as_a_slider_crank() {
    // Crank 1 about the origin, coupler 3, slider on the x-axis, 100 poses over a turn with
    // Gaussian noise of 0.3% of the crank on the origin and 0.003 rad on the angle.
    let mut rng = SplitMix64::new(15);
    let mut s = String::from("x,y,theta\n");
    for i in 0..100 {
        let phi = TAU * i as f64 / 100.0;
        let a = Point::new(phi.cos(), phi.sin());
        let b = Point::new(a.x + (9.0 - a.y * a.y).sqrt(), 0.0);
        let theta = (b.y - a.y).atan2(b.x - a.x);
        s += &format!(
            "{},{},{}\n",
            a.x + 0.003 * rng.normal(),
            a.y + 0.003 * rng.normal(),
            theta + 0.003 * rng.normal()
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "noisy.csv", &s);
    let report = query(dir.path(), &[file.to_str().unwrap(), "--grid", "40"]);
    let top = &report["results"][0];
    assert_eq!(top["type"], "slider-crank", "{top:#}");
    let m = &top["mechanism"];
    assert!(close(xy(&m["crank_pivot"]), [0.0, 0.0], 0.03), "{m:#}");
    // The slider line is the x-axis, to the noise.
    let (p, d) = (xy(&m["slider_point"]), xy(&m["slider_direction"]));
    assert!(
        d[1].abs() < 0.01 && (p[1] - d[1] / d[0] * p[0]).abs() < 0.03,
        "{m:#}"
    );
    let noise = report["noise"].as_f64().unwrap();
    assert!(noise > 0.0005 && noise < 0.02, "{noise}");
    // The reported spread is the pivot's uncertainty: positive, and the crank pivot within
    // three of it.
    let spread = top["spread"]["crank_pivot"].as_f64().unwrap();
    let off = xy(&m["crank_pivot"])[0].hypot(xy(&m["crank_pivot"])[1]);
    assert!(spread > 0.0 && off <= 3.0 * spread, "{off} {spread}");
}

#[test]
fn an_open_motion_whose_rocker_swings_little_gives_its_four_bar() {
    // 40% of a crank-rocker's cycle whose rocker swings little: the arc map's valley of
    // near-arcs is long and flat, and the rocker pin is one of many grid minima.
    let file = example("tests/data/partial-four-bar.csv");
    let dir = tempfile::tempdir().unwrap();
    let report = query(dir.path(), &[file.to_str().unwrap(), "--open"]);
    let top = &report["results"][0];
    assert_eq!(top["type"], "four-bar", "{top:#}");
    assert!(top["error"].as_f64().unwrap() < 1e-9, "{top:#}");
    let ground = [
        xy(&top["mechanism"]["ground"][0]),
        xy(&top["mechanism"]["ground"][1]),
    ];
    let pivots = [
        [-2.699392244582677, 0.7688583714317119],
        [-2.57170224186217, -0.22295575591536165],
    ];
    let s = report["query"]["scale"].as_f64().unwrap();
    let on = |g: [f64; 2]| pivots.iter().any(|p| close(g, *p, 0.005 * s));
    assert!(
        on(ground[0]) && on(ground[1]),
        "{ground:?} against {pivots:?}"
    );
}

#[test]
fn a_noisy_elliptical_trammel_ranks_as_a_trammel() {
    // Sliders A on the line y = -0.2 and B on the line x = 0.5, |A B| = 2, so the centre is
    // (0.5, -0.2): the midpoint M of A B turns on the unit circle about it at angle ψ while
    // the body turns by π − ψ. The frame origin is the body point (0.3, 0.4) from M (x-axis
    // toward B), 100 poses over a turn with Gaussian noise of 0.3% of the motion size on the
    // origin and 0.003 rad on the angle. Every point of the body's moving centrode (the
    // unit circle about M) is a line point: the query must find two of them.
    let center = [0.5, -0.2];
    let mut rng = SplitMix64::new(15);
    let mut s = String::from("x,y,theta\n");
    for i in 0..100 {
        let psi = TAU * i as f64 / 100.0;
        let theta = std::f64::consts::PI - psi;
        let (sn, cs) = theta.sin_cos();
        let x = center[0] + psi.cos() + 0.3 * cs - 0.4 * sn;
        let y = center[1] + psi.sin() + 0.3 * sn + 0.4 * cs;
        s += &format!(
            "{},{},{}\n",
            x + 0.0034 * rng.normal(),
            y + 0.0034 * rng.normal(),
            theta + 0.003 * rng.normal()
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "noisy-trammel.csv", &s);
    let report = query(dir.path(), &[file.to_str().unwrap(), "--grid", "40"]);
    let top = &report["results"][0];
    assert_eq!(top["type"], "elliptical-trammel", "{report:#}");
    // The two slider lines meet at the centre, to the noise (3% of the motion size).
    let m = &top["mechanism"];
    let (a, b) = (xy(&m["slider_points"][0]), xy(&m["slider_points"][1]));
    let (u, v) = (
        xy(&m["slider_directions"][0]),
        xy(&m["slider_directions"][1]),
    );
    let cross = |p: [f64; 2], q: [f64; 2]| p[0] * q[1] - p[1] * q[0];
    let t = cross([b[0] - a[0], b[1] - a[1]], v) / cross(u, v);
    let meet = [a[0] + t * u[0], a[1] + t * u[1]];
    let scale = report["query"]["scale"].as_f64().unwrap();
    assert!(close(meet, center, 0.03 * scale), "{meet:?} {m:#}");
    // Both lines are fits to the noise: the constraint errors are of its size.
    for c in top["constraints"].as_array().unwrap() {
        assert_eq!(c["family"], "line", "{c:#}");
        assert!(c["error"].as_f64().unwrap() < 0.01, "{c:#}");
    }
}

/// 40% open portions (100 poses) of seeded random crank-rockers' coupler motions, in random
/// body frames: the query identifies both pins' exact arcs or circles, whatever the map's
/// minima, so the exact four-bar on the generating pivots is among the mechanisms, its
/// error at the numerical floor and its verification exact.
#[test]
fn partial_crank_rocker_motions_assemble_their_exact_four_bar() {
    use kinatlas::kinematics::geom::Pose;
    use kinatlas::kinematics::linkage::Grashof;
    let mut rng = SplitMix64::new(33);
    let dir = tempfile::tempdir().unwrap();
    let mut cases = 0;
    while cases < 6 {
        let mut len = || 4f64.powf(rng.range(-1.0, 1.0));
        let (l2, l3, l4) = (len(), len(), len());
        let ground = [Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
        let Ok(linkage) = FourBar::new(ground, l2, l3, l4, [0.0, 0.0]) else {
            continue;
        };
        if linkage.grashof() != Grashof::CrankRocker {
            continue;
        }
        let branch = if rng.uniform() < 0.5 {
            Branch::Plus
        } else {
            Branch::Minus
        };
        let start = rng.range(0.0, TAU);
        let body = Pose::new(
            l3 * rng.range(-0.5, 1.5),
            l3 * rng.range(-1.0, 1.0),
            rng.range(0.0, TAU),
        );
        let place = Pose::new(
            rng.range(-5.0, 5.0),
            rng.range(-5.0, 5.0),
            rng.range(0.0, TAU),
        );
        let poses: Vec<Pose> = (0..100)
            .map(|i| {
                let at = linkage
                    .position(start + 0.4 * TAU * i as f64 / 99.0, branch)
                    .unwrap();
                let ab = at.b - at.a;
                place.compose(&Pose::new(at.a.x, at.a.y, ab.y.atan2(ab.x)).compose(&body))
            })
            .collect();
        // The size constraint errors are divided by: the frame origin's RMS radius.
        let n = poses.len() as f64;
        let (mx, my) = (
            poses.iter().map(|p| p.x).sum::<f64>() / n,
            poses.iter().map(|p| p.y).sum::<f64>() / n,
        );
        let scale = (poses
            .iter()
            .map(|p| (p.x - mx).powi(2) + (p.y - my).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        // Both pins inside the default region (half-side 3 motion sizes).
        let inv = body.inverse();
        let pins = [Point::origin(), Point::new(l3, 0.0)].map(|q| inv.apply(q));
        if pins.iter().any(|q| q.x.abs().max(q.y.abs()) > 3.0 * scale) {
            continue;
        }
        cases += 1;
        let pivots = ground.map(|g| place.apply(g));
        let mut csv = String::from("x,y,theta\n");
        for p in &poses {
            csv += &format!("{},{},{}\n", p.x, p.y, p.theta);
        }
        let file = write(dir.path(), &format!("partial-{cases}.csv"), &csv);
        let report = query(
            dir.path(),
            &[file.to_str().unwrap(), "--open", "--grid", "30", "-k", "40"],
        );
        let s = report["query"]["scale"].as_f64().unwrap();
        let tol = 1e-6 * s;
        let exact = report["results"].as_array().unwrap().iter().find(|r| {
            let m = &r["mechanism"];
            if r["type"] != "four-bar" {
                return false;
            }
            let g = [xy(&m["ground"][0]), xy(&m["ground"][1])];
            let [a, b] = pivots.map(|p| [p.x, p.y]);
            (close(g[0], a, tol) && close(g[1], b, tol))
                || (close(g[0], b, tol) && close(g[1], a, tol))
        });
        let Some(exact) = exact else {
            panic!("case {cases}: no four-bar on the pivots {pivots:?}: {report:#}");
        };
        assert!(
            exact["error"].as_f64().unwrap() < 1e-9,
            "case {cases}: {exact:#}"
        );
        let v = &exact["verification"];
        assert!(
            v["position_deviation"].as_f64().unwrap() < 1e-6
                && v["unassembled"] == 0
                && v["branch_changes"] == 0,
            "case {cases}: {exact:#}"
        );
        for c in exact["constraints"].as_array().unwrap() {
            let p = xy(&c["body_point"]);
            assert!(
                pins.iter().any(|q| close(p, [q.x, q.y], tol)),
                "case {cases}: {c:#} against pins {pins:?}"
            );
        }
    }
}

#[test]
fn a_partial_motion_whose_rocker_pin_no_map_minimum_finds_gives_its_four_bar() {
    // 40% of a random crank-rocker's cycle (100 poses, open) on which, with the default
    // library's error map, the crank pin's arc was found but no map minimum led to the
    // rocker pin's, so a six-bar of error 3.6e-3 ranked first: the closed-form dyads, which
    // need no map, find both pins whatever the library.
    let file = example("tests/data/partial-four-bar-six-bar-first.csv");
    let dir = tempfile::tempdir().unwrap();
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--open", "--grid", "40"],
    );
    let top = &report["results"][0];
    assert_eq!(top["type"], "four-bar", "{top:#}");
    assert!(top["error"].as_f64().unwrap() < 1e-9, "{top:#}");
    let ground = [
        xy(&top["mechanism"]["ground"][0]),
        xy(&top["mechanism"]["ground"][1]),
    ];
    let pivots = [
        [-0.657041298824657, -4.0621154863755145],
        [0.34293374429885914, -4.0550505638619905],
    ];
    let s = report["query"]["scale"].as_f64().unwrap();
    let on = |g: [f64; 2]| pivots.iter().any(|p| close(g, *p, 1e-6 * s));
    assert!(
        on(ground[0]) && on(ground[1]),
        "{ground:?} against {pivots:?}"
    );
}
