//! `kinatlas hull` and `kinatlas separation` (chapter 4): the JSON read back with an
//! independent parser and its numbers recomputed here from the poses alone.

use std::path::Path;

use serde_json::Value;

use crate::common::{kinatlas, write};

/// The unit image point `G` of a pose for the characteristic length `r` (eqs. 2.4,
/// 2.12–2.13), written out independently of the library.
fn image(pose: [f64; 3], r: f64) -> [f64; 4] {
    let [x, y, theta] = pose;
    let (s, c) = (theta / 2.0).sin_cos();
    let f = [
        (x * c + y * s) / (2.0 * r),
        (-x * s + y * c) / (2.0 * r),
        s,
        c,
    ];
    let w = 2.0 * r / (x * x + y * y + 4.0 * r * r).sqrt();
    f.map(|v| v * w)
}

/// `arccos |G_a · G_b|`.
fn distance(a: [f64; 4], b: [f64; 4]) -> f64 {
    let dot: f64 = a.iter().zip(&b).map(|(p, q)| p * q).sum();
    dot.abs().min(1.0).acos()
}

fn run_json(dir: &Path, args: &[&str]) -> Value {
    let out = kinatlas(dir, args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON document")
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

const GRIPPER: &str = "x,y,theta_deg\n0,0,0\n2,2.5,30\n4.5,2.5,75\n6,0,120\n";

#[test]
fn separation_json_is_honest_and_converges() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gripper.csv", GRIPPER);
    let doc = run_json(
        dir.path(),
        &[
            "separation",
            "gripper.csv",
            "--obstacle",
            "4,2.6,0.3",
            "--json",
        ],
    );
    let r = doc["length"].as_f64().unwrap();
    assert_eq!(r, 6.0, "the farthest control position from the origin");
    let pose: [f64; 3] = numbers(&doc["nearest"]["pose"]).try_into().unwrap();
    let d = doc["distance"].as_f64().unwrap();
    // The distance is the nearest pose's, recomputed from the JSON alone.
    let recomputed = distance(image(pose, r), image([4.0, 2.6, 0.3], r));
    assert!((recomputed - d).abs() < 1e-12, "{recomputed} vs {d}");
    let t = doc["nearest"]["t"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&t));
    // The estimates rise to the distance, within the default tolerance.
    let levels = numbers(&doc["levels"]);
    assert!(
        levels.windows(2).all(|w| w[1] >= w[0] - 1e-15),
        "{levels:?}"
    );
    let last = levels[levels.len() - 1];
    assert!(last <= d && d - last <= 1e-4 * d, "{last} {d}");
    assert_eq!(numbers(&doc["pieces"]).len(), levels.len());
    // The dense-sampling check finds nothing better than the subdivision's bound.
    let sampled = doc["sampled"]["distance"].as_f64().unwrap();
    assert!(
        sampled >= last && (sampled - d).abs() <= 1e-3 * d,
        "{sampled} {d}"
    );

    let fixed = run_json(
        dir.path(),
        &[
            "separation",
            "gripper.csv",
            "--obstacle",
            "4,2.6,0.3",
            "--levels",
            "3",
            "--json",
        ],
    );
    assert_eq!(numbers(&fixed["levels"]).len(), 4);
    assert!(fixed["distance"].as_f64().unwrap() >= d - 1e-15);
    // Chapter 4.4's degree-six motion settles after a few levels (the reference: four);
    // this one is within 1e-3 after five.
    assert!((levels[5] - d).abs() <= 1e-3 * d, "{levels:?}");
}

/// Regression: the default characteristic length came from the control positions and the
/// obstacle, so an obstacle far away stretched the length and read nearer ((85, 0, 0): 0.463)
/// than the first pose turned by π (0.685). It comes from the motion alone now, and says so.
#[test]
fn separations_from_different_obstacles_share_one_metric() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gripper.csv", GRIPPER);
    let far = [85.0, 0.0, 0.0];
    let turned = [0.0, 0.0, std::f64::consts::PI];
    let separate = |obstacle: [f64; 3], extra: &[&str]| {
        let text = format!("{},{},{}", obstacle[0], obstacle[1], obstacle[2]);
        let mut args = vec!["separation", "gripper.csv", "--obstacle", &text, "--json"];
        args.extend(extra);
        run_json(dir.path(), &args)
    };
    let (a, b) = (separate(far, &[]), separate(turned, &[]));
    for (doc, obstacle) in [(&a, far), (&b, turned)] {
        assert_eq!(doc["length"], 6.0, "the farthest control position: {doc:#}");
        assert_eq!(doc["length_from"], "control-positions");
        // Each distance is the one of the same metric, recomputed from the JSON alone.
        let pose: [f64; 3] = numbers(&doc["nearest"]["pose"]).try_into().unwrap();
        let d = doc["distance"].as_f64().unwrap();
        let recomputed = distance(image(pose, 6.0), image(obstacle, 6.0));
        assert!((recomputed - d).abs() < 1e-12, "{recomputed} vs {d}");
        // The same as asking for that length.
        let given = separate(obstacle, &["--length", "6"]);
        assert_eq!(given["length_from"], "given");
        assert_eq!(given["distance"], doc["distance"]);
    }
    let (da, db) = (
        a["distance"].as_f64().unwrap(),
        b["distance"].as_f64().unwrap(),
    );
    assert!(
        da > 1.1 && db < da,
        "85 units away is farther than on the path turned: {da} vs {db}"
    );
}

#[test]
fn separation_of_an_interpolated_motion() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gripper.csv", GRIPPER);
    // The obstacle is the third position: the motion passes through it.
    let doc = run_json(
        dir.path(),
        &[
            "separation",
            "gripper.csv",
            "--obstacle",
            &format!("4.5,2.5,{}", 75f64.to_radians()),
            "--interpolate",
            "200",
            "--open",
            "--json",
        ],
    );
    assert_eq!(doc["length_from"], "positions");
    assert_eq!(doc["length"], 6.0);
    assert!(doc["distance"].as_f64().unwrap() < 1e-6, "{doc:#}");
    let t = doc["nearest"]["t"].as_f64().unwrap();
    assert!(
        (t - 2.0).abs() < 1e-3,
        "the knot of the third position: {t}"
    );
}

#[test]
fn separation_of_a_bspline_motion_with_its_picture() {
    let dir = tempfile::tempdir().unwrap();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    let file = examples.join("table8.2-control-positions.csv");
    let file = file.to_str().unwrap();
    let doc = run_json(
        dir.path(),
        &[
            "separation",
            file,
            "--bspline",
            "4000",
            "--obstacle",
            "1.5,-1.0,0.8",
            "--json",
            "--plot",
            "sep.png",
        ],
    );
    let d = doc["distance"].as_f64().unwrap();
    let sampled = &doc["sampled"];
    assert_eq!(sampled["samples"], 4000);
    assert!((sampled["distance"].as_f64().unwrap() - d).abs() <= 1e-3 * d);
    let t = doc["nearest"]["t"].as_f64().unwrap();
    assert!((0.0..=16.0).contains(&t), "periodic over 16 spans: {t}");
    let png = std::fs::read(dir.path().join("sep.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    assert!(png.len() > 20_000);
    // The table names the distance and each level.
    let out = kinatlas(
        dir.path(),
        &[
            "separation",
            file,
            "--bspline",
            "400",
            "--obstacle",
            "1.5,-1.0,0.8",
        ],
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("distance "), "{text}");
    assert!(text.contains("level  estimate"));
}

/// A set of poses and convex combinations of their image points mapped back to poses:
/// the combinations are never extreme, and both algorithms say so.
#[test]
fn hull_lists_the_extreme_displacements() {
    let dir = tempfile::tempdir().unwrap();
    let r = 2.0;
    let corners = [
        [0.0, 0.0, 0.0],
        [2.0, 0.5, 0.4],
        [1.0, 2.0, -0.3],
        [-1.0, 1.0, 0.9],
        [0.5, -1.5, 0.6],
        [1.5, 1.0, 1.2],
    ];
    let g: Vec<[f64; 4]> = corners.iter().map(|&p| image(p, r)).collect();
    let mut csv = String::from("x,y,theta\n");
    for p in &corners {
        csv.push_str(&format!("{},{},{}\n", p[0], p[1], p[2]));
    }
    for k in 0..8 {
        let w: Vec<f64> = (0..g.len())
            .map(|i| 1.0 + ((i * 7 + k * 3) % 5) as f64)
            .collect();
        let z: Vec<f64> = (0..4)
            .map(|j| g.iter().zip(&w).map(|(gi, wi)| gi[j] * wi).sum())
            .collect();
        // Back to a pose (eq. 2.3 with the translation part times R).
        let (z1, z2, z3, z4) = (z[0] * r, z[1] * r, z[2], z[3]);
        let n = z3 * z3 + z4 * z4;
        let x = 2.0 * (z1 * z4 - z2 * z3) / n;
        let y = 2.0 * (z1 * z3 + z2 * z4) / n;
        let theta = (2.0 * z3 * z4).atan2(z4 * z4 - z3 * z3);
        csv.push_str(&format!("{x},{y},{theta}\n"));
    }
    write(dir.path(), "poses.csv", &csv);
    let mut found = Vec::new();
    for method in ["naive", "quickhull"] {
        let doc = run_json(
            dir.path(),
            &[
                "hull",
                "poses.csv",
                "--length",
                "2",
                "--method",
                method,
                "--json",
            ],
        );
        assert_eq!(doc["method"], method);
        assert_eq!(doc["poses"], 14);
        assert_eq!(doc["dimension"], 3);
        let extreme: Vec<u64> = doc["extreme"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["index"].as_u64().unwrap())
            .collect();
        assert!(extreme.iter().all(|&i| i < 6), "{method}: {extreme:?}");
        assert_eq!(
            extreme.len() + doc["interior"].as_array().unwrap().len(),
            14
        );
        found.push(extreme);
    }
    assert_eq!(found[0], found[1]);

    // Pure translations: a plane of the image space, the square's corners extreme.
    write(
        dir.path(),
        "square.csv",
        "x,y,theta\n0,0,0.2\n1,0,0.2\n1,1,0.2\n0,1,0.2\n0.5,0.5,0.2\n",
    );
    let doc = run_json(dir.path(), &["hull", "square.csv", "--json"]);
    assert_eq!(doc["dimension"], 2);
    assert_eq!(doc["extreme"].as_array().unwrap().len(), 4);
    assert_eq!(numbers(&doc["interior"]), vec![4.0]);
}

#[test]
fn convexity_commands_refuse_bad_input_clearly() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "gripper.csv", GRIPPER);
    write(dir.path(), "nan.csv", "x,y,theta\n0,0,0\n1,NaN,0\n2,0,1\n");
    write(
        dir.path(),
        "turning.csv",
        "x,y,theta\n0,0,0\n1,0,2\n2,0,4\n3,0,6\n4,0,8\n",
    );
    let many: String = (0..41)
        .map(|i| format!("{i},0,{}\n", 0.01 * i as f64))
        .collect();
    write(dir.path(), "many.csv", &format!("x,y,theta\n{many}"));
    let cases: [(&[&str], &str); 10] = [
        (
            &["separation", "gripper.csv", "--obstacle", "1,2"],
            "--obstacle takes three numbers",
        ),
        (
            &["separation", "gripper.csv", "--obstacle", "1,2,0", "--open"],
            "--open is for a B-spline motion",
        ),
        (
            &[
                "separation",
                "gripper.csv",
                "--obstacle",
                "1,2,0",
                "--bspline",
                "50",
                "--interpolate",
                "50",
            ],
            "cannot be used with",
        ),
        (
            &[
                "separation",
                "gripper.csv",
                "--obstacle",
                "1,2,0",
                "--levels",
                "99",
            ],
            "--levels must be between 0 and 30, got 99",
        ),
        (
            &[
                "separation",
                "gripper.csv",
                "--obstacle",
                "1,2,0",
                "--tolerance",
                "0",
            ],
            "tolerance must be finite and positive",
        ),
        (
            &[
                "separation",
                "gripper.csv",
                "--obstacle",
                "1,2,0",
                "--length",
                "-1",
            ],
            "characteristic length",
        ),
        (
            &["separation", "nan.csv", "--obstacle", "1,2,0"],
            "nan.csv, line 3",
        ),
        (
            &["separation", "turning.csv", "--obstacle", "1,2,0"],
            "full turn",
        ),
        (&["hull", "nan.csv"], "nan.csv, line 3"),
        (
            &["hull", "many.csv", "--method", "naive"],
            "at most 40 displacements",
        ),
    ];
    for (args, expected) in cases {
        let out = kinatlas(dir.path(), args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}
