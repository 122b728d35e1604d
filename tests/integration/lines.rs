//! `kinatlas query motion --lines`: line constraints (chapter 10), their errors recomputed
//! from the poses alone.

use serde_json::Value;

use crate::motion::{example, poses_of, query, xy};

/// The DESIGN error of a line constraint, recomputed from the poses and the constraint
/// alone: RMS over the poses of the gap between the placed body line and its curve's
/// nearest parallel tangent, over the RMS radius of the origin's path.
fn recomputed_line_error(poses: &[[f64; 3]], c: &Value) -> f64 {
    let line: Vec<f64> = c["body_line"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let norm = line[0].hypot(line[1]);
    let gaps: Vec<f64> = poses
        .iter()
        .map(|q| {
            // Placed normal m = R(θ) n; offset l + m·d.
            let (s, co) = q[2].sin_cos();
            let m = [
                (co * line[0] - s * line[1]) / norm,
                (s * line[0] + co * line[1]) / norm,
            ];
            let offset = line[2] / norm + m[0] * q[0] + m[1] * q[1];
            let (centre, support) = match c["family"].as_str().unwrap() {
                "point" => (xy(&c["point"]), 0.0),
                "circle" => (xy(&c["center"]), c["radius"].as_f64().unwrap()),
                "ellipse" => {
                    let (ab, g) = (xy(&c["semi_axes"]), c["angle"].as_f64().unwrap());
                    let (u, v) = (
                        m[0] * g.cos() + m[1] * g.sin(),
                        -m[0] * g.sin() + m[1] * g.cos(),
                    );
                    (xy(&c["center"]), (ab[0] * u).hypot(ab[1] * v))
                }
                "hyperbola" => {
                    let (ab, g) = (xy(&c["semi_axes"]), c["angle"].as_f64().unwrap());
                    let (u, v) = (
                        m[0] * g.cos() + m[1] * g.sin(),
                        -m[0] * g.sin() + m[1] * g.cos(),
                    );
                    let centre = xy(&c["center"]);
                    let h2 = (ab[0] * u).powi(2) - (ab[1] * v).powi(2);
                    let o = offset - (m[0] * centre[0] + m[1] * centre[1]);
                    if h2 < 0.0 {
                        return (o * o - h2).sqrt();
                    }
                    (centre, h2.sqrt())
                }
                "parabola" => {
                    // One tangent per normal: m·V − f (m·u)² / (m·v), v along the axis.
                    let (vx, g) = (xy(&c["vertex"]), c["angle"].as_f64().unwrap());
                    let f = c["focal_length"].as_f64().unwrap();
                    let (across, along) = (
                        -m[0] * g.sin() + m[1] * g.cos(),
                        m[0] * g.cos() + m[1] * g.sin(),
                    );
                    let tangent = m[0] * vx[0] + m[1] * vx[1] - f * across * across / along;
                    return (offset - tangent).abs();
                }
                other => panic!("unknown line family {other}"),
            };
            ((m[0] * centre[0] + m[1] * centre[1] - offset).abs() - support).abs()
        })
        .collect();
    let n = poses.len() as f64;
    let mean = poses
        .iter()
        .fold([0.0, 0.0], |a, q| [a[0] + q[0] / n, a[1] + q[1] / n]);
    let scale = (poses
        .iter()
        .map(|q| (q[0] - mean[0]).powi(2) + (q[1] - mean[1]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (gaps.iter().map(|g| g * g).sum::<f64>() / n).sqrt() / scale
}

/// The shipped chapter 10.6 motion queried with `--lines` on a `grid` lattice, its maps
/// written: the folder, the report and the maps' folder.
fn ch10_6_with_maps(grid: &str) -> (tempfile::TempDir, Value, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/ch10.6-tangent-lines-motion.csv");
    let maps = dir.path().join("maps");
    let report = query(
        dir.path(),
        &[
            file.to_str().unwrap(),
            "--lines",
            "--grid",
            grid,
            "--maps",
            maps.to_str().unwrap(),
        ],
    );
    (dir, report, maps)
}

/// Chapter 10.6's exact lines are one pencil: every body line through the meeting point
/// of the moving x-axis (tangent to the ellipse) and the swivel's line, (−1.8541, 0); it is
/// named once, with the members each method found, the x-axis among them.
#[test]
fn chapter_10_6_lines_name_their_pencil() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/ch10.6-tangent-lines-motion.csv");
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--lines", "--grid", "40"],
    );
    let scale = report["query"]["scale"].as_f64().unwrap();
    let pencil = &report["lines"]["pencil"];
    let base = xy(&pencil["base_point"]);
    // x cos β + y sin β = 1.5 for the swivel's line (−0.8090, 0.5878), with y = 0.
    let expected = [-1.5 / 0.8090, 0.0];
    assert!(
        (base[0] - expected[0]).hypot(base[1]) < 1e-3,
        "{base:?} vs {expected:?}: {pencil:#}"
    );
    let constraints = report["lines"]["constraints"].as_array().unwrap();
    let members = pencil["members"].as_array().unwrap();
    let ranks: Vec<u64> = members
        .iter()
        .map(|m| m["rank"].as_u64().unwrap())
        .collect();
    // Every exact constraint is a member, and every member passes through the base point.
    for c in constraints {
        let rank = c["rank"].as_u64().unwrap();
        let through = {
            let l = &c["body_line"];
            let [a, b, d] = [0, 1, 2].map(|i| l[i].as_f64().unwrap());
            (a * base[0] + b * base[1] - d).abs() / a.hypot(b)
        };
        if c["error"].as_f64().unwrap() <= 1e-8 {
            assert!(
                ranks.contains(&rank),
                "rank {rank} is exact but not a member: {pencil:#}"
            );
            assert!(
                through < 1e-6 * scale,
                "rank {rank} misses the base point by {through}"
            );
        } else {
            assert!(
                !ranks.contains(&rank),
                "rank {rank} is not exact: {pencil:#}"
            );
        }
    }
    assert!(members.len() >= 3, "{pencil:#}");
    assert!(members.iter().any(|m| m["family"] == "point"), "{pencil:#}");
    // The explicit (and implicit) members, as the members' own methods say.
    for (method, key) in [("explicit", "explicit"), ("implicit", "implicit")] {
        let listed: Vec<u64> = pencil[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r.as_u64().unwrap())
            .collect();
        let by_methods: Vec<u64> = members
            .iter()
            .filter(|m| m["methods"].as_array().unwrap().iter().any(|x| x == method))
            .map(|m| m["rank"].as_u64().unwrap())
            .collect();
        assert_eq!(listed, by_methods, "{method}: {pencil:#}");
    }
    assert!(
        !pencil["explicit"].as_array().unwrap().is_empty(),
        "{pencil:#}"
    );
    // The chapter's own line, the moving x-axis, is a member.
    assert_eq!(pencil["task_line"]["member"], true, "{pencil:#}");
    let [from, to] = [0, 1].map(|i| pencil["normal_angles"][i].as_f64().unwrap());
    assert!(
        (0.0..std::f64::consts::PI).contains(&from)
            && to >= from
            && to - from < std::f64::consts::PI
    );
}

#[test]
fn chapter_10_6_lines_and_their_recomputed_errors() {
    let file = example("library/examples/ch10.6-tangent-lines-motion.csv");
    let (_dir, report, maps) = ch10_6_with_maps("40");
    assert_eq!(report["query"]["poses"], 63);
    assert_eq!(report["query"]["closed"], true);
    let lines = report["lines"]["constraints"].as_array().unwrap();
    let scale = report["query"]["scale"].as_f64().unwrap();
    // The circle's line as its parallel through the centre (2, −3), 1.5 from the
    // chapter's line (−0.8090, 0.5878, 0).
    let top = &lines[0];
    assert_eq!(top["family"], "point", "{top:#}");
    let p = xy(&top["point"]);
    assert!((p[0] - 2.0).hypot(p[1] + 3.0) < 0.005 * scale, "{top:#}");
    let l = xy(&top["body_line"]);
    let offset = top["body_line"][2].as_f64().unwrap();
    assert!((l[0] * -0.8090 + l[1] * 0.5878).abs() > 0.9999, "{top:#}");
    assert!((offset.abs() - 1.5).abs() < 0.005 * scale, "{top:#}");
    assert_eq!(top["generator"]["type"], "swivel-block");
    // The moving x-axis on the chapter's ellipse.
    let ellipse = lines
        .iter()
        .find(|c| {
            c["family"] == "ellipse" && {
                let b = xy(&c["body_line"]);
                b[0].abs() < 0.005 && (b[1].abs() - 1.0).abs() < 0.005
            }
        })
        .unwrap_or_else(|| panic!("{lines:#?}"));
    let (c, ab) = (xy(&ellipse["center"]), xy(&ellipse["semi_axes"]));
    assert!(
        (c[0] + 1.5).hypot(c[1] - 1.0) < 0.005 * scale,
        "{ellipse:#}"
    );
    assert!(
        (ab[0] - 2.5).abs() < 0.0125 && (ab[1] - 1.5).abs() < 0.0075,
        "{ellipse:#}"
    );
    assert!(ellipse["rank"].as_u64().unwrap() <= 3, "{ellipse:#}");
    // Every reported line error is what the poses give.
    let poses = poses_of(&file);
    let found = report["lines"]["found"].as_array().unwrap();
    let all = lines.iter().chain(found.iter().map(|f| &f["constraint"]));
    let mut checked = 0;
    for c in all {
        let (e, reported) = (
            recomputed_line_error(&poses, c),
            c["error"].as_f64().unwrap(),
        );
        assert!(
            (e - reported).abs() <= 1e-6 * e.max(1e-3),
            "{c:#}: recomputed {e}, reported {reported}"
        );
        checked += 1;
    }
    assert!(checked >= 6, "{checked}");
    for family in ["point", "circle", "ellipse"] {
        let png = maps.join(format!("line-{family}-position.png"));
        assert_eq!(
            &std::fs::read(&png).unwrap()[1..4],
            b"PNG",
            "{}",
            png.display()
        );
    }
}

#[test]
fn chapter_10_6_line_mechanism_picture() {
    let (_dir, report, maps) = ch10_6_with_maps("12");
    assert_eq!(report["results"][0]["type"], "conic-generator-swivel");
    // A valid RGB PNG of the promised size, far from blank: white background, the task's
    // grey, the body's light blue, the fixed ellipse's orange and the mechanism's dark blue.
    let png = std::fs::File::open(maps.join("line-mechanism.png")).unwrap();
    let mut reader = png::Decoder::new(std::io::BufReader::new(png))
        .read_info()
        .unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    assert_eq!((info.width, info.height), (960, 820));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let rgb: Vec<&[u8]> = pixels[..info.buffer_size()].chunks(3).collect();
    let inked = rgb.iter().filter(|p| **p != [255, 255, 255]).count();
    assert!(
        inked * 50 > rgb.len(),
        "{inked} of {} pixels drawn",
        rgb.len()
    );
    for colour in [[110, 110, 110], [160, 188, 228], [213, 94, 0], [0, 82, 155]] {
        let n = rgb.iter().filter(|p| **p == colour).count();
        assert!(n > 300, "{colour:?}: {n} pixels");
    }
}

/// The body pose a `conic-generator-swivel` takes near the task pose `q`, computed from its
/// JSON alone: the generator's crank pin where the perpendicular from the focus meets the
/// placed tangent line (moved onto the crank circle), the tangent through the pin
/// perpendicular to the guide from the focus, the body turned to lie along it in the
/// orientation nearest the task, and slid along it until its swivel line passes through the
/// swivel's pivot.
fn conic_swivel_pose(m: &Value, q: &[f64; 3]) -> [f64; 3] {
    let g = &m["generator"];
    let (c, r, f) = (
        xy(&g["crank_pivot"]),
        g["crank"].as_f64().unwrap(),
        xy(&g["focus"]),
    );
    let line = |v: &Value| {
        let l: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let norm = l[0].hypot(l[1]);
        (l[1].atan2(l[0]), l[2] / norm)
    };
    let ((be, le), (bs, ls)) = (line(&m["tangent_line"]), line(&m["swivel_line"]));
    let pivot = xy(&m["swivel"]);
    // The task's placed tangent line, normal angle be + theta.
    let ge = be + q[2];
    let n = [ge.cos(), ge.sin()];
    let offset = le + n[0] * q[0] + n[1] * q[1];
    let off_f = n[0] * f[0] + n[1] * f[1] - offset;
    let foot = [f[0] - n[0] * off_f, f[1] - n[1] * off_f];
    let phi = (foot[1] - c[1]).atan2(foot[0] - c[0]);
    let a = [c[0] + r * phi.cos(), c[1] + r * phi.sin()];
    let w = [a[0] - f[0], a[1] - f[1]];
    let wn = w[0].hypot(w[1]);
    let held = [w[0] / wn, w[1] / wn];
    let o = held[0] * a[0] + held[1] * a[1];
    let mut best = [0.0; 3];
    let mut nearest = f64::INFINITY;
    for sigma in [1.0, -1.0] {
        let theta0 = (sigma * held[1]).atan2(sigma * held[0]) - be;
        let turn = (theta0 - q[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let theta = q[2] + turn;
        if turn.abs() >= nearest {
            continue;
        }
        nearest = turn.abs();
        let (me, ms) = (
            [(be + theta).cos(), (be + theta).sin()],
            [(bs + theta).cos(), (bs + theta).sin()],
        );
        let (r0, r1) = (sigma * o - le, ms[0] * pivot[0] + ms[1] * pivot[1] - ls);
        let det = me[0] * ms[1] - me[1] * ms[0];
        best = [
            (r0 * ms[1] - r1 * me[1]) / det,
            (me[0] * r1 - ms[0] * r0) / det,
            theta,
        ];
    }
    best
}

#[test]
fn chapter_10_6_ends_with_its_conic_generator_and_swivel_block() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/ch10.6-tangent-lines-motion.csv");
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--lines", "--grid", "40"],
    );
    let best = &report["results"][0];
    assert_eq!(best["type"], "conic-generator-swivel", "{best:#}");
    let m = &best["mechanism"];
    // The chapter's mechanism: the moving x-axis held by the crank of the 2.5 x 1.5 ellipse
    // (the semi-major axis about its centre, the guide through its focus), the circle's
    // line sliding through a block at the circle's centre.
    let g = &m["generator"];
    assert_eq!(g["type"], "conic-generator");
    let (c, f) = (xy(&g["crank_pivot"]), xy(&g["focus"]));
    assert!((c[0] + 1.5).hypot(c[1] - 1.0) < 1e-9, "{m:#}");
    assert!((g["crank"].as_f64().unwrap() - 2.5).abs() < 1e-9, "{m:#}");
    let f0 = [-1.5 + 3f64.sqrt(), 2.0];
    assert!((f[0] - f0[0]).hypot(f[1] - f0[1]) < 1e-9, "{m:#}");
    let s = xy(&m["swivel"]);
    assert!((s[0] - 2.0).hypot(s[1] + 3.0) < 1e-9, "{m:#}");
    let t = xy(&m["tangent_line"]);
    assert!(
        t[0].abs() < 1e-9 && (t[1].abs() - 1.0).abs() < 1e-9,
        "{m:#}"
    );
    let v = &best["verification"];
    assert!(v["position_deviation"].as_f64().unwrap() < 1e-9, "{v:#}");
    assert!(v["orientation_deviation"].as_f64().unwrap() < 1e-9, "{v:#}");
    assert_eq!(v["unassembled"], 0);
    assert_eq!(v["branch_changes"], 0);
    // Re-simulated from the JSON alone, it takes the body through every task pose.
    let poses = poses_of(&file);
    let mut worst = 0.0f64;
    for q in &poses {
        let at = conic_swivel_pose(m, q);
        worst = worst
            .max((at[0] - q[0]).hypot(at[1] - q[1]))
            .max((at[2] - q[2]).abs());
    }
    assert!(worst < 1e-9, "re-simulated deviation {worst}");
    // Its constraints are the line constraints, with their recomputed errors.
    for c in best["constraints"].as_array().unwrap() {
        assert!(c.get("body_line").is_some(), "{c:#}");
        let e = recomputed_line_error(&poses, c);
        assert!(e < 1e-9, "{c:#}: {e}");
    }
}

/// Writes `motion` as a CSV task file.
fn write_motion(
    dir: &std::path::Path,
    name: &str,
    motion: &kinatlas::kinematics::motion::Motion,
) -> std::path::PathBuf {
    let mut text = String::from("x,y,theta\n");
    for p in motion.poses() {
        text.push_str(&format!("{:.17e},{:.17e},{:.17e}\n", p.x, p.y, p.theta));
    }
    let file = dir.join(name);
    std::fs::write(&file, text).unwrap();
    file
}

/// Seeded motions of each new line mechanism come back as that mechanism, with the
/// generating dimensions and exact re-assembly.
#[test]
fn generated_line_mechanisms_are_recovered() {
    use kinatlas::kinematics::geom::{Line, Point, Pose};
    use kinatlas::lines::synthetic::{crank_and_tangent, rebased, slider_and_swivel, tangent_pair};
    use kinatlas::lines::TangentCurve;
    use kinatlas::numeric::rng::SplitMix64;
    let dir = tempfile::tempdir().unwrap();
    let mut rng = SplitMix64::new(1017);
    let close = |a: [f64; 2], b: [f64; 2], tol: f64| (a[0] - b[0]).hypot(a[1] - b[1]) < tol;

    // Two line constraints: a line on an ellipse and one through a point, in a random body
    // frame.
    let ellipse = TangentCurve::Ellipse {
        center: [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)],
        semi_axes: [rng.range(2.0, 2.5), rng.range(1.0, 1.5)],
        angle: rng.range(0.0, 3.0),
    };
    let pivot = [rng.range(2.5, 3.5), rng.range(-3.5, -2.5)];
    let motion = tangent_pair(
        &ellipse,
        rng.range(1.9, 2.4),
        &TangentCurve::Point { point: pivot },
        72,
    )
    .unwrap();
    let frame = Pose::new(
        rng.range(-0.3, 0.3),
        rng.range(-0.3, 0.3),
        rng.range(-1.0, 1.0),
    );
    let motion = rebased(&motion, &frame).unwrap();
    let file = write_motion(dir.path(), "two-lines.csv", &motion);
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--lines", "--grid", "30"],
    );
    let best = &report["results"][0];
    assert_eq!(best["type"], "conic-generator-swivel", "{best:#}");
    let m = &best["mechanism"];
    assert!(close(xy(&m["swivel"]), pivot, 1e-6), "{m:#}");
    let v = best["verification"]["position_deviation"].as_f64().unwrap();
    assert!(v < 1e-6, "{best:#}");
    let poses = poses_of(&file);
    for q in &poses {
        let at = conic_swivel_pose(m, q);
        assert!((at[0] - q[0]).hypot(at[1] - q[1]) < 1e-6, "{q:?} {at:?}");
    }

    // A crank pin and a line on an ellipse.
    let (centre, crank) = (
        [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)],
        rng.range(0.8, 1.2),
    );
    let ellipse = TangentCurve::Ellipse {
        center: [rng.range(2.8, 3.2), rng.range(0.3, 0.7)],
        semi_axes: [rng.range(1.1, 1.3), rng.range(0.4, 0.6)],
        angle: rng.range(0.2, 0.6),
    };
    let line = Line::new(rng.range(1.0, 1.4), rng.range(0.1, 0.4));
    let motion = crank_and_tangent(
        Point::new(centre[0], centre[1]),
        crank,
        Point::origin(),
        line,
        &ellipse,
        1.0,
        80,
    )
    .unwrap();
    let file = write_motion(dir.path(), "crank-conic.csv", &motion);
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--lines", "--grid", "30"],
    );
    let found = report["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["type"] == "crank-conic-generator")
        .unwrap_or_else(|| panic!("{:#}", report["results"]));
    assert_eq!(found["rank"], 1, "{:#}", report["results"]);
    let m = &found["mechanism"];
    assert!(close(xy(&m["crank_pivot"]), centre, 1e-6), "{m:#}");
    assert!((m["crank"].as_f64().unwrap() - crank).abs() < 1e-6, "{m:#}");
    let TangentCurve::Ellipse { center, .. } = ellipse else {
        unreachable!()
    };
    assert!(
        close(xy(&m["generator"]["crank_pivot"]), center, 1e-3),
        "{m:#}"
    );
    let v = &found["verification"];
    assert!(v["position_deviation"].as_f64().unwrap() < 1e-3, "{v:#}");
    assert_eq!(v["branch_changes"], 0, "{v:#}");

    // A slider pin and a line through a pivot.
    let pivot = Point::new(rng.range(0.5, 1.5), rng.range(2.5, 3.5));
    let line = Line::new(rng.range(0.5, 0.9), rng.range(0.1, 0.5));
    let (start, direction) = (
        Point::new(rng.range(-1.5, -0.5), rng.range(0.0, 1.0)),
        nalgebra::Vector2::new(0.8, 0.6),
    );
    let motion =
        slider_and_swivel(start, direction, 2.0, Point::origin(), line, pivot, 60).unwrap();
    let file = write_motion(dir.path(), "slider-swivel.csv", &motion);
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--lines", "--grid", "30"],
    );
    let best = &report["results"][0];
    assert_eq!(best["type"], "slider-swivel", "{:#}", report["results"]);
    let m = &best["mechanism"];
    assert!(close(xy(&m["swivel"]), [pivot.x, pivot.y], 1e-6), "{m:#}");
    let d = xy(&m["slider_direction"]);
    assert!((d[0] * 0.6 - d[1] * 0.8).abs() < 1e-6, "{m:#}");
    let v = &best["verification"];
    assert!(v["position_deviation"].as_f64().unwrap() < 1e-6, "{v:#}");
}

/// Seeded motions whose moving x-axis rolls on a hyperbola or a parabola while another body
/// line passes through a fixed point: the general dual conic names the conic, its
/// parameters and error are what the poses give, and the two lines make a
/// conic-generator-swivel that re-assembles the task.
#[test]
fn hyperbola_and_parabola_lines_are_identified_and_assembled() {
    use kinatlas::lines::synthetic::tangent_pair;
    use kinatlas::lines::TangentCurve;
    use kinatlas::numeric::rng::SplitMix64;
    let dir = tempfile::tempdir().unwrap();
    let mut rng = SplitMix64::new(2026);
    let cases = [
        (
            "hyperbola",
            TangentCurve::Hyperbola {
                center: [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)],
                semi_axes: [rng.range(2.5, 3.0), rng.range(1.2, 1.6)],
                angle: rng.range(0.0, 0.5),
            },
        ),
        (
            "parabola",
            TangentCurve::Parabola {
                vertex: [rng.range(-0.5, 0.5), rng.range(-0.5, 0.5)],
                angle: rng.range(1.2, 1.9),
                focal_length: rng.range(0.5, 0.8),
            },
        ),
    ];
    for (family, conic) in cases {
        let pivot = [rng.range(3.5, 4.5), rng.range(-3.5, -2.5)];
        let motion = tangent_pair(&conic, 2.0, &TangentCurve::Point { point: pivot }, 72).unwrap();
        let file = write_motion(dir.path(), &format!("{family}.csv"), &motion);
        let report = query(
            dir.path(),
            &[file.to_str().unwrap(), "--lines", "--grid", "30"],
        );
        let poses = poses_of(&file);
        let lines = report["lines"]["constraints"].as_array().unwrap();
        let found = lines
            .iter()
            .find(|c| c["family"] == family)
            .unwrap_or_else(|| panic!("{family}: {lines:#?}"));
        let e = found["error"].as_f64().unwrap();
        assert!(e < 1e-9, "{found:#}");
        assert!(
            (recomputed_line_error(&poses, found) - e).abs() < 1e-9,
            "{found:#}"
        );
        let best = &report["results"][0];
        assert_eq!(best["type"], "conic-generator-swivel", "{family}: {best:#}");
        let s = xy(&best["mechanism"]["swivel"]);
        assert!((s[0] - pivot[0]).hypot(s[1] - pivot[1]) < 1e-6, "{best:#}");
        let v = best["verification"]["position_deviation"].as_f64().unwrap();
        assert!(v < 1e-6, "{family}: {best:#}");
    }
}
