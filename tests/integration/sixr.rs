//! `kinatlas synth 6r` (chapter 5): the JSON read back with an independent parser, every
//! chain re-checked here from its fixed pivot, links and body point alone on a denser
//! sampling of the motion than the synthesis used.

use std::path::Path;

use kinatlas::manifold::InterpolatingSpline;
use kinatlas::Pose;
use serde_json::Value;

use crate::common::{kinatlas, write};

fn example() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("library/examples/ch5-table5.2-positions.csv")
        .to_str()
        .unwrap()
        .to_string()
}

fn pair(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

/// The poses of the Table 5.2 motion at `n` evenly spaced parameters, and its positions.
fn table_5_2_poses(n: usize) -> (Vec<Pose>, Vec<Pose>) {
    let rows = [
        (2.0448, -0.1940, 0.0f64, 0.0),
        (1.9067, 1.5029, 30.0, 0.2),
        (-0.8894, 3.4852, -15.0, 0.5),
        (-0.7851, 3.2652, 15.0, 0.75),
        (-2.3005, 3.1448, 31.0, 1.0),
    ];
    let positions: Vec<Pose> = rows
        .iter()
        .map(|r| Pose::new(r.0, r.1, r.2.to_radians()))
        .collect();
    let u: Vec<f64> = rows.iter().map(|r| r.3).collect();
    let spline = InterpolatingSpline::new(&positions, &u).unwrap();
    let dense = (0..n)
        .map(|i| {
            spline
                .quaternion(i as f64 / (n - 1) as f64)
                .to_pose()
                .unwrap()
        })
        .collect();
    (dense, positions)
}

/// The distance from the fixed pivot to the end pivot at `pose`, computed from scratch.
fn reach(pose: &Pose, pivot: [f64; 2], body: [f64; 2]) -> f64 {
    let (s, c) = pose.theta.sin_cos();
    let x = pose.x + c * body[0] - s * body[1];
    let y = pose.y + s * body[0] + c * body[1];
    (x - pivot[0]).hypot(y - pivot[1])
}

#[test]
fn sixr_synthesis_on_table_5_2_contains_and_reaches_every_pose() {
    let dir = tempfile::tempdir().unwrap();
    let out = kinatlas(
        dir.path(),
        &["synth", "6r", &example(), "--json", "--plot", "plots"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    assert_eq!(doc["motion"]["source"], "interpolating B-spline");
    let results = doc["results"].as_array().unwrap();
    assert_eq!(results.len(), 3);
    let (dense, positions) = table_5_2_poses(2001);
    for result in results {
        assert_eq!(result["verified"], true);
        let chains = result["chains"].as_array().unwrap();
        assert_eq!(chains.len(), 2);
        for chain in chains {
            let pivot = pair(&chain["fixed_pivot"]);
            let body = pair(&chain["body_point"]);
            let [a, b] = pair(&chain["links"]);
            // The reference's parameters say the same thing.
            let r = &chain["reference"];
            let (h, alpha) = (r["h"].as_f64().unwrap(), r["alpha"].as_f64().unwrap());
            assert!((r["x"].as_f64().unwrap() - pivot[0]).abs() < 1e-12);
            assert!((r["y"].as_f64().unwrap() - pivot[1]).abs() < 1e-12);
            assert!((-h * alpha.cos() - body[0]).abs() < 1e-9);
            assert!((h * alpha.sin() - body[1]).abs() < 1e-9);
            assert!((r["a"].as_f64().unwrap() - a).abs() < 1e-12);
            assert!((r["b"].as_f64().unwrap() - b).abs() < 1e-12);
            assert!((r["alpha_deg"].as_f64().unwrap() - alpha.to_degrees()).abs() < 1e-9);
            // Every pose of a ten times denser sampling, and each given position, is
            // within the chain's reach, strictly: it gets there on one elbow branch.
            for pose in dense.iter().chain(&positions) {
                let d = reach(pose, pivot, body);
                assert!(
                    d > (a - b).abs() && d < a + b,
                    "{d} outside [{}, {}]",
                    (a - b).abs(),
                    a + b
                );
            }
            // The manifold reported is eq. 5.3 of these parameters.
            let m = &chain["manifold"];
            let sigma = pair(&m["sigma"]);
            let tau = pair(&m["tau"]);
            assert!((sigma[0] - (pivot[1] + h * alpha.sin()) / 2.0).abs() < 1e-9);
            assert!((tau[0] - (pivot[0] + h * alpha.cos()) / 2.0).abs() < 1e-9);
            assert!((m["r_max"].as_f64().unwrap() - (a + b) / 2.0).abs() < 1e-12);
        }
    }
    for name in ["6r-1-left.png", "6r-1-right.png", "6r-1-mechanism.png"] {
        let bytes = std::fs::read(dir.path().join("plots").join(name)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{name}");
    }
}

/// Table 5.3's chains: the right one and the left one with y = 0.7 contain the motion; the
/// left one as printed (y = 1.7) leaves it through its inner bound.
#[test]
fn sixr_check_reports_where_table_5_3_chains_leave() {
    let dir = tempfile::tempdir().unwrap();
    let out = kinatlas(
        dir.path(),
        &[
            "synth",
            "6r",
            &example(),
            "--json",
            "--check=-1.6,1.7,2.9682,122.6,5.5,0.3",
            "--check=-1.6,0.7,2.9682,122.6,5.5,0.3",
            "--check=-0.8,-0.22,0.8297,164.6,3.7,0.7",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    let checked = doc["checked"].as_array().unwrap();
    let contained: Vec<bool> = checked
        .iter()
        .map(|c| c["containment"]["contained"].as_bool().unwrap())
        .collect();
    assert_eq!(contained, [false, true, true]);
    let leaves = &checked[0]["containment"]["excursions"][0];
    assert_eq!(leaves["bound"], "inner");
    // Independently: the worst pose is inside the inner circle of the printed chain.
    let w = &leaves["worst_pose"];
    let pose = Pose::new(
        w[0].as_f64().unwrap(),
        w[1].as_f64().unwrap(),
        w[2].as_f64().unwrap(),
    );
    let body = [
        -2.9682 * 122.6f64.to_radians().cos(),
        2.9682 * 122.6f64.to_radians().sin(),
    ];
    let d = reach(&pose, [-1.6, 1.7], body);
    assert!(
        (5.2 - d - leaves["distance"].as_f64().unwrap()).abs() < 1e-9,
        "{d}"
    );
}

#[test]
fn sixr_bad_input_is_named() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "same-u.csv",
        "x,y,theta_deg,u\n0,0,0,0\n1,0,10,0.5\n2,1,20,0.5\n3,1,30,1\n",
    );
    let out = kinatlas(dir.path(), &["synth", "6r", "same-u.csv"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("same-u.csv") && err.contains("u = 0.5 of position 3"),
        "{err}"
    );
    write(
        dir.path(),
        "bad-u.csv",
        "x,y,theta,u\n0,0,0,0\n1,0,0.1,x\n2,1,0.2,1\n",
    );
    let out = kinatlas(dir.path(), &["synth", "6r", "bad-u.csv"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad-u.csv, line 3") && err.contains("column u"),
        "{err}"
    );
    let out = kinatlas(dir.path(), &["synth", "6r", &example(), "--check", "1,2,3"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("six numbers"),
        "{err}"
    );
    let out = kinatlas(dir.path(), &["synth", "6r", &example(), "--grid", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("--grid"), "{err}");
}
