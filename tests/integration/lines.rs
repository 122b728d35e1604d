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

#[test]
fn chapter_10_6_lines_and_their_recomputed_errors() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/ch10.6-tangent-lines-motion.csv");
    let maps = dir.path().join("maps");
    let report = query(
        dir.path(),
        &[
            file.to_str().unwrap(),
            "--lines",
            "--grid",
            "40",
            "--maps",
            maps.to_str().unwrap(),
        ],
    );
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
