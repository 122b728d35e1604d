//! `kinatlas query motion`, the line constraints of `--lines` apart.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::common::{kinatlas, tiny_library as tiny};

pub(crate) fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
}

pub(crate) fn query(dir: &Path, args: &[&str]) -> Value {
    let library = tiny().to_str().unwrap();
    let mut all = vec!["query", "motion"];
    all.extend(args);
    all.extend(["--library", library, "--json"]);
    let out = kinatlas(dir, &all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    serde_json::from_slice(&out.stdout).expect("one JSON document")
}

pub(crate) fn xy(v: &Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

/// The DESIGN constraint error, recomputed from the poses and the constraint alone.
fn recomputed_error(poses: &[[f64; 3]], c: &Value) -> Option<f64> {
    let p = xy(&c["body_point"]);
    let at = |q: &[f64; 3]| {
        let (s, co) = q[2].sin_cos();
        [q[0] + co * p[0] - s * p[1], q[1] + s * p[0] + co * p[1]]
    };
    let origins: Vec<[f64; 2]> = poses.iter().map(|q| [q[0], q[1]]).collect();
    let n = origins.len() as f64;
    let mean = origins
        .iter()
        .fold([0.0, 0.0], |m, o| [m[0] + o[0] / n, m[1] + o[1] / n]);
    let scale = (origins
        .iter()
        .map(|o| (o[0] - mean[0]).powi(2) + (o[1] - mean[1]).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let distance: Box<dyn Fn([f64; 2]) -> f64> = match c["family"].as_str()? {
        "circle" => {
            let (m, r) = (xy(&c["center"]), c["radius"].as_f64()?);
            Box::new(move |v| ((v[0] - m[0]).hypot(v[1] - m[1]) - r).abs())
        }
        "arc" => {
            let (m, r, a) = (xy(&c["center"]), c["radius"].as_f64()?, xy(&c["angles"]));
            Box::new(move |v| {
                let t = (v[1] - m[1]).atan2(v[0] - m[0]);
                if (t - a[0]).rem_euclid(std::f64::consts::TAU) <= a[1] - a[0] {
                    ((v[0] - m[0]).hypot(v[1] - m[1]) - r).abs()
                } else {
                    a.iter()
                        .map(|e| (v[0] - m[0] - r * e.cos()).hypot(v[1] - m[1] - r * e.sin()))
                        .fold(f64::INFINITY, f64::min)
                }
            })
        }
        "line" => {
            let (o, d) = (xy(&c["point"]), xy(&c["direction"]));
            Box::new(move |v| ((v[0] - o[0]) * d[1] - (v[1] - o[1]) * d[0]).abs())
        }
        "ellipse" => {
            // The nearest of many points along the ellipse.
            let (m, ab, g) = (xy(&c["center"]), xy(&c["semi_axes"]), c["angle"].as_f64()?);
            Box::new(move |v| {
                (0..100_000)
                    .map(|i| {
                        let t = std::f64::consts::TAU * i as f64 / 100_000.0;
                        let (x, y) = (ab[0] * t.cos(), ab[1] * t.sin());
                        let e = [
                            m[0] + g.cos() * x - g.sin() * y,
                            m[1] + g.sin() * x + g.cos() * y,
                        ];
                        (v[0] - e[0]).hypot(v[1] - e[1])
                    })
                    .fold(f64::INFINITY, f64::min)
            })
        }
        _ => return None,
    };
    let sum: f64 = poses.iter().map(|q| distance(at(q)).powi(2)).sum();
    Some((sum / n).sqrt() / scale)
}

pub(crate) fn poses_of(file: &Path) -> Vec<[f64; 3]> {
    kinatlas::input::read_poses(file)
        .unwrap()
        .iter()
        .map(|p| [p.x, p.y, p.theta])
        .collect()
}

#[test]
fn chapter_7_6_crank_rocker_gives_its_crank_and_rocker_pins() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/ch7.6-crank-rocker-motion.csv");
    let report = query(
        dir.path(),
        &[file.to_str().unwrap(), "--grid", "40", "-k", "5"],
    );
    assert_eq!(report["query"]["poses"], 100);
    assert_eq!(report["query"]["closed"], true);
    let best = &report["results"][0];
    assert_eq!(best["type"], "four-bar", "{best:#}");
    assert!(best["error"].as_f64().unwrap() < 1e-9, "{best:#}");
    let c = &best["constraints"];
    // The crank pin A (body origin) on a circle of radius 2.4 about A0, the rocker pin B
    // on an arc of radius 4.6 about B0.
    assert_eq!(c[0]["family"], "circle");
    assert_eq!(c[1]["family"], "arc");
    let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-6;
    assert!(close(xy(&c[0]["body_point"]), [0.0, 0.0]) && close(xy(&c[0]["center"]), [0.0, 0.0]));
    assert!(close(xy(&c[1]["body_point"]), [5.0, 0.0]) && close(xy(&c[1]["center"]), [3.8, 0.0]));
    assert!((c[0]["radius"].as_f64().unwrap() - 2.4).abs() < 1e-6);
    assert!((c[1]["radius"].as_f64().unwrap() - 4.6).abs() < 1e-6);
    let m = &best["mechanism"];
    assert!((m["crank"].as_f64().unwrap() - 2.4).abs() < 1e-6);
    assert!((m["coupler"].as_f64().unwrap() - 5.0).abs() < 1e-6);
    assert!((m["rocker"].as_f64().unwrap() - 4.6).abs() < 1e-6);
    assert_eq!(m["grashof"], "crank-rocker");
    let v = &best["verification"];
    assert_eq!(v["branch_changes"], 0);
    assert_eq!(v["unassembled"], 0);
    assert!(v["position_deviation"].as_f64().unwrap() < 1e-9);
    // Both methods agree on the circle point.
    let circle = report["identified"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["family"] == "circle")
        .unwrap();
    assert!(circle["agreement"].as_f64().unwrap() < 1e-6, "{circle:#}");
}

#[test]
fn every_reported_error_is_what_the_poses_give() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/ch7.6-crank-rocker-motion.csv");
    let report = query(dir.path(), &[file.to_str().unwrap(), "--grid", "30"]);
    let poses = poses_of(&file);
    let mut checked = 0;
    for r in report["results"].as_array().unwrap() {
        for c in r["constraints"].as_array().unwrap() {
            let Some(e) = recomputed_error(&poses, c) else {
                continue;
            };
            let reported = c["error"].as_f64().unwrap();
            assert!(
                (e - reported).abs() <= 1e-6 * e.max(1e-3),
                "{c:#}: recomputed {e}, reported {reported}"
            );
            checked += 1;
        }
    }
    assert!(checked >= 4, "{checked}");
}

#[test]
fn table_8_2_maps_and_best_points() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/table8.2-control-positions.csv");
    let maps = dir.path().join("maps");
    let report = query(
        dir.path(),
        &[
            file.to_str().unwrap(),
            "--bspline",
            "100",
            "--region=-6,-3,6,3",
            "--grid",
            "30",
            "--maps",
            maps.to_str().unwrap(),
        ],
    );
    assert_eq!(report["region"], serde_json::json!([-6.0, -3.0, 6.0, 3.0]));
    for family in ["circle", "line", "ellipse"] {
        let png = maps.join(format!("{family}-position.png"));
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{}", png.display());
        let id = report["identified"]
            .as_array()
            .unwrap()
            .iter()
            .find(|i| i["family"] == family)
            .unwrap();
        let best = &id["least_squares"];
        assert!(best["error"].as_f64().unwrap().is_finite(), "{id:#}");
        assert!(id["map"]["alignment_error"].as_f64().unwrap().is_finite());
    }
    assert!(maps.join("best-points.png").exists());
}

/// The best circle constraint of a Table 9.1 motion, the results built on it, and the first
/// result.
fn table_9_1(dir: &Path, how: &str) -> (f64, Vec<Value>, Value) {
    let file = example("library/examples/table9.1-control-positions.csv");
    let report = query(
        dir,
        &[
            file.to_str().unwrap(),
            how,
            "100",
            "--region=-6,-3,6,3",
            "--grid",
            "100",
            "-k",
            "30",
        ],
    );
    assert_eq!(report["query"]["poses"], 100);
    let circle = report["identified"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["family"] == "circle")
        .expect("a circle constraint")["least_squares"]["error"]
        .as_f64()
        .unwrap();
    let on_circle = report["results"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| (r["error"].as_f64().unwrap() - circle).abs() <= 1e-12 * circle)
        .cloned()
        .collect();
    (circle, on_circle, report["results"][0].clone())
}

/// Chapter 9.7 gives Table 9.1 as positions to interpolate: the B-spline motion through
/// them (`--interpolate`) fits its best circle at 2.74e-3 where the motion they control
/// (`--bspline`) fits at 3.31e-3, and the mechanisms on that circle assemble at more poses
/// (on the tiny library 2 unassembled poses over them against 6; on the default library
/// none against 9). The first answer, a crank on a circle fitted with the rest of its
/// mechanism to the poses, passes and assembles at every pose.
#[test]
fn table_9_1_as_positions_to_interpolate() {
    let dir = tempfile::tempdir().unwrap();
    let unassembled = |built: &[Value]| -> u64 {
        built
            .iter()
            .map(|r| r["verification"]["unassembled"].as_u64().unwrap())
            .sum()
    };
    let (controlled, as_controls, _) = table_9_1(dir.path(), "--bspline");
    assert!((controlled - 3.31e-3).abs() < 0.01e-3, "{controlled}");
    let (interpolated, built, first) = table_9_1(dir.path(), "--interpolate");
    assert!((interpolated - 2.74e-3).abs() < 0.01e-3, "{interpolated}");
    assert!(!built.is_empty(), "no mechanism on the best circle");
    // On this noisy-looking task the mechanisms are fitted to the poses before they are
    // ranked, their circles with them: the first answer's crank is no longer the best
    // circle of the separate fits, but it follows every pose.
    let families: Vec<&Value> = first["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| &c["family"])
        .collect();
    assert!(
        first["passed"] == true
            && first["verification"]["unassembled"] == 0
            && families.contains(&&Value::from("circle")),
        "{first:#?}"
    );
    assert!(
        unassembled(&built) < unassembled(&as_controls),
        "{} unassembled poses through the positions, {} as control positions",
        unassembled(&built),
        unassembled(&as_controls)
    );
}

/// The poses are control positions or positions to interpolate, not both.
#[test]
fn bspline_and_interpolate_exclude_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let file = example("library/examples/table9.1-control-positions.csv");
    let args = [
        file.to_str().unwrap(),
        "--bspline",
        "50",
        "--interpolate",
        "50",
    ];
    let mut all = vec!["query", "motion"];
    all.extend(args);
    all.extend(["--library", tiny().to_str().unwrap()]);
    let out = kinatlas(dir.path(), &all);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("--interpolate") && stderr.contains("--bspline"),
        "{stderr}"
    );
}

#[test]
fn bad_motion_input_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let still = crate::common::write(dir.path(), "still.csv", "x,y,theta\n1,2,0\n1,2,0\n1,2,0\n");
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "motion",
            still.to_str().unwrap(),
            "--library",
            tiny().to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("still.csv"),
        "{stderr}"
    );
    let file = example("library/examples/ch7.6-crank-rocker-motion.csv");
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "motion",
            file.to_str().unwrap(),
            "--region=0,0,1",
            "--library",
            tiny().to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("four numbers"),
        "{stderr}"
    );
}

#[test]
fn design_bounds_hold_for_every_mechanism() {
    let dir = tempfile::tempdir().unwrap();
    let motion = example("library/examples/ch7.6-crank-rocker-motion.csv");
    let motion = motion.to_str().unwrap();
    let dist = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
    // The links and fixed pivots read back from the JSON alone.
    let links_and_pivots = |r: &Value| -> (Vec<f64>, Vec<[f64; 2]>) {
        let r = &r["mechanism"];
        match r["type"].as_str().unwrap() {
            "four-bar" => {
                let g = [xy(&r["ground"][0]), xy(&r["ground"][1])];
                let l = |k: &str| r[k].as_f64().unwrap();
                (
                    vec![dist(g[0], g[1]), l("crank"), l("coupler"), l("rocker")],
                    g.to_vec(),
                )
            }
            "slider-crank" => (
                vec![r["crank"].as_f64().unwrap(), r["coupler"].as_f64().unwrap()],
                vec![xy(&r["crank_pivot"])],
            ),
            other => panic!("type {other} was not asked for"),
        }
    };
    let ratio = |links: &[f64]| {
        links.iter().cloned().fold(0.0, f64::max) / links.iter().cloned().fold(f64::MAX, f64::min)
    };
    let free = query(dir.path(), &[motion, "-k", "10"]);
    let free = free["results"].as_array().unwrap();
    assert!(
        free.iter().any(|r| r["type"] == "six-bar"),
        "the bounds below exclude something"
    );
    let bounded = query(
        dir.path(),
        &[
            motion,
            "-k",
            "10",
            "--types",
            "four-bar,slider-crank",
            "--max-link-ratio",
            "3",
            "--pivots-in",
            "-1,-1,5,1",
        ],
    );
    let results = bounded["results"].as_array().unwrap();
    assert!(results.iter().any(|r| r["type"] == "four-bar"), "{bounded}");
    for r in results {
        let (links, pivots) = links_and_pivots(r);
        assert!(ratio(&links) <= 3.0 + 1e-9, "{r}");
        for p in pivots {
            assert!(
                (-1.0..=5.0).contains(&p[0]) && (-1.0..=1.0).contains(&p[1]),
                "{r}"
            );
        }
        assert!((ratio(&links) - r["design"]["link_ratio"].as_f64().unwrap()).abs() < 1e-9);
    }
}

#[test]
fn dxf_draws_the_best_revolute_result_from_its_linkage() {
    let dir = tempfile::tempdir().unwrap();
    let task = example("library/examples/ch7.6-crank-rocker-motion.csv");
    let task = task.to_str().unwrap();
    let answer = query(dir.path(), &[task, "--grid", "24", "--dxf", "best.dxf"]);
    let best = answer["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["mechanism"].get("linkage").is_some())
        .expect("a revolute result");
    let joints: Vec<[f64; 2]> = best["mechanism"]["linkage"]["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(xy)
        .collect();
    let drawing = dxf::Drawing::load_file(dir.path().join("best.dxf")).expect("a DXF file");
    let holes: Vec<[f64; 2]> = drawing
        .entities()
        .filter_map(|e| match &e.specific {
            dxf::entities::EntityType::Circle(c) => Some([c.center.x, c.center.y]),
            _ => None,
        })
        .collect();
    // Every joint of its linkage is a hole of the drawing, and the drawing has no others.
    let near = |a: &[f64; 2], b: &[f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9;
    assert!(joints.iter().all(|j| holes.iter().any(|h| near(h, j))));
    assert!(holes.iter().all(|h| joints.iter().any(|j| near(h, j))));
    // An output that is the task itself is refused before any work, the task kept.
    let before = std::fs::read(task).unwrap();
    let library = tiny().to_str().unwrap();
    let out = kinatlas(
        dir.path(),
        &["query", "motion", task, "--library", library, "--dxf", task],
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read(task).unwrap(), before);
}
