//! `kinatlas query path`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use kinatlas::kinematics::geom::Point;
use kinatlas::kinematics::linkage::{Branch, FourBar};
use kinatlas::library::atlas::Atlas;
use kinatlas::library::build::build;
use kinatlas::library::mechanism::Mechanism;
use kinatlas::library::preset::Preset;
use kinatlas::mechanism::fit::fit_error;
use kinatlas::query::{query_path, PathQueryOptions};
use serde_json::Value;

use crate::common::{kinatlas, tiny_library, write};

fn library(name: &str, preset: fn() -> Preset) -> PathBuf {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    let dir = DIR.get_or_init(|| tempfile::tempdir().unwrap());
    let file = dir.path().join(format!("{name}.sqlite"));
    if !file.exists() {
        build(&preset(), &file, &|_| {}).unwrap();
    }
    file
}

fn tiny() -> PathBuf {
    tiny_library().to_path_buf()
}

/// The tiny preset with 10,000 coupler curves and 30,000 portions.
fn small() -> PathBuf {
    static ONCE: OnceLock<PathBuf> = OnceLock::new();
    ONCE.get_or_init(|| {
        library("small", || {
            let mut p = Preset::named("tiny").unwrap();
            p.four_bar.as_mut().unwrap().curves = 10_000;
            p.four_bar_portions.as_mut().unwrap().curves = 30_000;
            p
        })
    })
    .clone()
}

/// Whether `m` is physically the linkage `truth` (either pivot driving), within `tol`
/// of the linkage's size: the same pivots with the same links, the same coupler
/// triangle.
fn is_linkage(m: &Mechanism, truth: &FourBar, tol: f64) -> bool {
    let Mechanism::FourBar { linkage: l, .. } = m else {
        return false;
    };
    let size = truth.ground_length().max(truth.coupler);
    let near = |a: f64, b: f64| (a - b).abs() <= tol * size;
    let same_point = |p: kinatlas::kinematics::geom::Point,
                      q: kinatlas::kinematics::geom::Point| {
        (p - q).norm() <= tol * size
    };
    let r = |u: f64, v: f64| u.hypot(v);
    let [tu, tv] = truth.coupler_point;
    let [u, v] = l.coupler_point;
    let direct = same_point(l.ground[0], truth.ground[0])
        && same_point(l.ground[1], truth.ground[1])
        && near(l.crank, truth.crank)
        && near(l.rocker, truth.rocker)
        && near(r(u, v), r(tu, tv))
        && near(r(u - l.coupler, v), r(tu - truth.coupler, tv));
    let swapped = same_point(l.ground[0], truth.ground[1])
        && same_point(l.ground[1], truth.ground[0])
        && near(l.crank, truth.rocker)
        && near(l.rocker, truth.crank)
        && near(r(u, v), r(tu - truth.coupler, tv))
        && near(r(u - l.coupler, v), r(tu, tv));
    near(l.coupler, truth.coupler) && (direct || swapped)
}

fn recovers(
    file: &Path,
    points: &[kinatlas::kinematics::geom::Point],
    closed: bool,
    truth: &FourBar,
) {
    let atlas = Atlas::open(file).unwrap();
    let options = PathQueryOptions {
        closed: Some(closed),
        ..PathQueryOptions::default()
    };
    let report = query_path(&atlas, points, &options).unwrap();
    let top = &report.results[0];
    assert!(top.fit_error < 1e-3, "fit {}", top.fit_error);
    let found = std::iter::once(&top.mechanism)
        .chain(&top.cognates)
        .any(|m| is_linkage(m, truth, 5e-3));
    assert!(found, "{:#?}", top);
}

fn table_6_2() -> FourBar {
    FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap()
}

#[test]
fn table_6_2_closed_path_returns_its_linkage_or_a_cognate() {
    let points = kinatlas::input::read_path(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv"),
    )
    .unwrap();
    recovers(&tiny(), &points, true, &table_6_2());
}

#[test]
fn table_6_4_open_path_returns_its_linkage_or_a_cognate() {
    // One branch over the whole feasible input range (the reference's open example).
    let truth = FourBar::from_reference(-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3).unwrap();
    let range = truth.input_ranges()[0];
    let points: Vec<_> = (0..100)
        .map(|i| {
            let phi = range.lo + (range.hi - range.lo) * i as f64 / 99.0;
            truth.position(phi, Branch::Minus).unwrap().coupler_point
        })
        .collect();
    recovers(&small(), &points, false, &truth);
}

fn query_json(dir: &Path, file: &str, text: &str) -> Value {
    write(dir, file, text);
    let lib = tiny();
    let out = kinatlas(
        dir,
        &[
            "query",
            "path",
            file,
            "--library",
            lib.to_str().unwrap(),
            "--json",
            "-k",
            "3",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON only")
}

fn csv(points: impl Iterator<Item = (f64, f64)>) -> String {
    std::iter::once("x,y\n".to_string())
        .chain(points.map(|(x, y)| format!("{x},{y}\n")))
        .collect()
}

#[test]
fn a_circle_returns_a_crank_an_ellipse_a_trammel_a_segment_a_slider() {
    let dir = tempfile::tempdir().unwrap();
    let tau = std::f64::consts::TAU;
    let circle = csv((0..50).map(|i| {
        let t = tau * i as f64 / 50.0;
        (3.0 + 2.0 * t.cos(), -1.0 + 2.0 * t.sin())
    }));
    let doc = query_json(dir.path(), "circle.csv", &circle);
    let m = &doc["results"][0]["mechanism"];
    assert_eq!(m["type"], "crank", "{doc:#}");
    assert!(
        (m["center"][0].as_f64().unwrap() - 3.0).abs() < 1e-4
            && (m["center"][1].as_f64().unwrap() + 1.0).abs() < 1e-4
    );
    assert!((m["radius"].as_f64().unwrap() - 2.0).abs() < 1e-4);

    let ellipse = csv((0..60).map(|i| {
        let t = tau * i as f64 / 60.0;
        let (x, y) = (3.0 * t.cos(), 1.2 * t.sin());
        (
            1.0 + x * 0.5f64.cos() - y * 0.5f64.sin(),
            2.0 + x * 0.5f64.sin() + y * 0.5f64.cos(),
        )
    }));
    let doc = query_json(dir.path(), "ellipse.csv", &ellipse);
    let m = &doc["results"][0]["mechanism"];
    assert_eq!(m["type"], "trammel", "{doc:#}");
    let axes = [
        m["semi_axes"][0].as_f64().unwrap(),
        m["semi_axes"][1].as_f64().unwrap(),
    ];
    assert!(
        (axes[0] - 3.0).abs() < 1e-3 && (axes[1] - 1.2).abs() < 1e-3,
        "{axes:?}"
    );
    let angle = m["angle"].as_f64().unwrap();
    assert!(
        ((angle - 0.5).rem_euclid(std::f64::consts::PI))
            .min(std::f64::consts::PI - (angle - 0.5).rem_euclid(std::f64::consts::PI))
            < 1e-3
    );

    let segment = csv((0..30).map(|i| (1.0 + 0.1 * i as f64, 2.0 - 0.05 * i as f64)));
    let doc = query_json(dir.path(), "segment.csv", &segment);
    assert_eq!(doc["results"][0]["mechanism"]["type"], "slider");
    assert!(doc["note"].as_str().unwrap().contains("straight line"));
    assert_eq!(doc["results"].as_array().unwrap().len(), 1);
}

#[test]
fn json_follows_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv"),
    )
    .unwrap();
    let doc = query_json(dir.path(), "task.csv", &text);
    assert_eq!(doc["query"]["kind"], "path");
    assert_eq!(doc["query"]["points"], 100);
    assert_eq!(doc["query"]["closed"], true);
    assert_eq!(doc["descriptor"], "position");
    assert!(
        doc["library"]["entries"].as_u64().unwrap() > 0 && doc["elapsed_ms"].as_f64().is_some()
    );
    let r = &doc["results"][0];
    assert_eq!(r["rank"], 1);
    assert_eq!(r["family"], "four-bar");
    assert!(r["shape_error"].as_f64().is_some() && r["fit_error"].as_f64().unwrap() < 1e-3);
    let m = &r["mechanism"];
    assert_eq!(m["type"], "four-bar");
    for key in [
        "ground",
        "crank",
        "coupler",
        "rocker",
        "coupler_point",
        "grashof",
    ] {
        assert!(!m[key].is_null(), "{key}");
    }
    assert_eq!(r["cognates"].as_array().unwrap().len(), 2);
}

#[test]
fn bad_paths_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let lib = tiny();
    let cases = [
        (
            "same.csv",
            "1,1\n1,1\n1,1\n1,1\n1,1\n1,1\n",
            "all points are equal",
        ),
        ("few.csv", "0,0\n1,0\n1,1\n", "at least 5 points"),
        ("nan.csv", "0,0\n1,0\nNaN,1\n0,1\n0,2\n", "line 3"),
    ];
    for (name, text, expected) in cases {
        write(dir.path(), name, text);
        let out = kinatlas(
            dir.path(),
            &["query", "path", name, "--library", lib.to_str().unwrap()],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(
            stderr.contains(expected) && !stderr.contains("panicked"),
            "{name}: {stderr}"
        );
    }
}

#[test]
fn dxf_draws_the_best_result_for_cad() {
    let dir = tempfile::tempdir().unwrap();
    let task = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv");
    let lib = tiny();
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "path",
            task.to_str().unwrap(),
            "--library",
            lib.to_str().unwrap(),
            "--dxf",
            "out.dxf",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let drawing = dxf::Drawing::load_file(dir.path().join("out.dxf")).expect("a DXF file");
    let layers: Vec<&str> = drawing
        .entities()
        .map(|e| e.common.layer.as_str())
        .collect();
    for layer in ["ground", "crank", "coupler", "rocker", "coupler-curve"] {
        assert!(layers.contains(&layer), "{layer}: {layers:?}");
    }
    let circles = drawing
        .entities()
        .filter(|e| matches!(e.specific, dxf::entities::EntityType::Circle(_)))
        .count();
    assert!(circles >= 5, "{circles} holes");
    // The task's points, each where the task file puts it, on layer `task`.
    let task_points: Vec<kinatlas::Point> = drawing
        .entities()
        .filter_map(|e| match &e.specific {
            dxf::entities::EntityType::ModelPoint(p) if e.common.layer == "task" => {
                Some(kinatlas::Point::new(p.location.x, p.location.y))
            }
            _ => None,
        })
        .collect();
    let points = kinatlas::input::read_path(&task).unwrap();
    assert_eq!(task_points, points);

    // A file that cannot be written is named in the error.
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "path",
            task.to_str().unwrap(),
            "--library",
            lib.to_str().unwrap(),
            "--dxf",
            "missing/out.dxf",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("cannot write missing/out.dxf"), "{stderr}");
}

#[test]
fn answers_are_the_same_from_1e_minus_45_to_1e45() {
    let atlas = Atlas::open(&tiny()).unwrap();
    let errors = |scale: f64| -> Vec<f64> {
        let points: Vec<kinatlas::Point> = (0..40)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 40.0;
                let (x, y) = (3.0 + 3.0 * t.cos(), 2.0 * t.sin() + 0.5 * (2.0 * t).sin());
                kinatlas::Point::new(scale * x, scale * y)
            })
            .collect();
        let report = query_path(&atlas, &points, &PathQueryOptions::default()).unwrap();
        report.results.iter().map(|r| r.fit_error).collect()
    };
    // The best answers are the same; lower ranks, refined less, may differ by a little.
    let unit = errors(1.0);
    for scale in [1e-45, 1e-12, 1e12, 1e45] {
        let scaled = errors(scale);
        assert_eq!(scaled.len(), unit.len(), "{scale}");
        assert!(scaled.iter().all(|e| e.is_finite()), "{scale}: {scaled:?}");
        for (a, b) in scaled.iter().zip(&unit).take(2) {
            assert!((a - b).abs() <= 1e-4 * b.max(1e-9), "{scale}: {a} vs {b}");
        }
    }
}

/// The transmission angle range of a four-bar over its whole circuit, traced here apart
/// from the query's own code: the angle at `B` between `B -> A` and `B -> B0`.
fn transmission_over_circuit(l: &FourBar, circuit: usize) -> [f64; 2] {
    let c = l.circuit(circuit, 720).unwrap();
    let mut range = [f64::MAX, f64::MIN];
    for (phi, branch) in c.input_angles.iter().zip(&c.branches) {
        let p = l.position(*phi, *branch).unwrap();
        let (u, v) = (p.a - p.b, l.ground[1] - p.b);
        let mu = (u.dot(&v) / (u.norm() * v.norm())).acos().to_degrees();
        range = [range[0].min(mu), range[1].max(mu)];
    }
    range
}

#[test]
fn design_bounds_hold_for_every_result() {
    let dir = tempfile::tempdir().unwrap();
    let example =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv");
    let lib = tiny();
    let run = |extra: &[&str]| -> Value {
        let mut args = vec![
            "query",
            "path",
            example.to_str().unwrap(),
            "--library",
            lib.to_str().unwrap(),
            "--json",
        ];
        args.extend(extra);
        let out = kinatlas(dir.path(), &args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (ratio, mu_min, box_) = (2.2, 35.0, [5.0, 8.0, 25.0, 25.0]);
    let violates = |r: &Value| -> Vec<String> {
        let m: Mechanism = serde_json::from_value(r["mechanism"].clone()).unwrap();
        let m = m.validated().unwrap();
        let mut broken = Vec::new();
        let inside = |p: kinatlas::Point| {
            (box_[0]..=box_[2]).contains(&p.x) && (box_[1]..=box_[3]).contains(&p.y)
        };
        match &m {
            Mechanism::FourBar {
                linkage: l,
                circuit,
                ..
            } => {
                let links = [l.ground_length(), l.crank, l.coupler, l.rocker];
                let (lo, hi) = links
                    .iter()
                    .fold((f64::MAX, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
                if hi / lo > ratio + 1e-9 {
                    broken.push(format!("link ratio {}", hi / lo));
                }
                let [a, b] = transmission_over_circuit(l, *circuit);
                if a < mu_min - 0.5 || b > 180.0 - mu_min + 0.5 {
                    broken.push(format!("transmission [{a}, {b}]"));
                }
                if !l.ground.iter().all(|p| inside(*p)) {
                    broken.push("pivots".into());
                }
            }
            Mechanism::Trammel {
                center, semi_axes, ..
            } => {
                if semi_axes[0] / semi_axes[1] > ratio + 1e-9 {
                    broken.push("trammel ratio".into());
                }
                if !inside(kinatlas::Point::new(center[0], center[1])) {
                    broken.push("pivots".into());
                }
            }
            other => broken.push(format!("type {}", other.type_name())),
        }
        broken
    };
    // Unbounded, the answers break the bounds; bounded, none does.
    let free = run(&[]);
    assert!(free["results"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| !violates(r).is_empty()));
    let bounded = run(&[
        "--max-link-ratio",
        "2.2",
        "--min-transmission",
        "35",
        "--pivots-in",
        "5,8,25,25",
        "--types",
        "four-bar,trammel",
    ]);
    let results = bounded["results"].as_array().unwrap();
    assert!(!results.is_empty(), "{bounded}");
    for r in results {
        assert_eq!(violates(r), Vec::<String>::new(), "{r}");
        assert!(r["design"]["pivots"].is_array());
    }
    // The best bounded four-bar still traces the path.
    assert!(
        results[0]["fit_error"].as_f64().unwrap() < 0.02,
        "{bounded}"
    );
    // A Grashof class asked for is the class answered.
    let doubles = run(&[
        "--grashof",
        "double-crank,double-rocker",
        "--types",
        "four-bar",
    ]);
    for r in doubles["results"].as_array().unwrap() {
        let g = r["mechanism"]["grashof"].as_str().unwrap();
        assert!(g == "double-crank" || g == "double-rocker", "{r}");
    }
}

#[test]
fn bad_design_bounds_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let example =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv");
    let lib = tiny();
    for (args, expected) in [
        (vec!["--max-link-ratio", "0.5"], "--max-link-ratio"),
        (vec!["--pivots-in", "1,2,3"], "--pivots-in"),
        (vec!["--pivots-in", "3,0,1,1"], "--pivots-in"),
        (vec!["--min-transmission", "100"], "--min-transmission"),
        (vec!["--grashof", "crank-slider"], "--grashof"),
        (vec!["--types", "six-bar"], "--types"),
    ] {
        let mut all = vec![
            "query",
            "path",
            example.to_str().unwrap(),
            "--library",
            lib.to_str().unwrap(),
        ];
        all.extend(&args);
        let out = kinatlas(dir.path(), &all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(expected),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// Points of `truth`'s circuit 0 at arc-length fractions `at` of the loop (from its first
/// sample), with Gaussian noise of `noise` times their RMS radius (seeded splitmix64 and
/// Box–Muller).
fn uneven_points(truth: &FourBar, at: &[f64], noise: f64, seed: u64) -> Vec<Point> {
    let circuit = &truth.circuits(4096)[0];
    let loop_points = &circuit.points;
    let n = loop_points.len();
    let mut cumulative = vec![0.0];
    for i in 0..n {
        cumulative.push(cumulative[i] + (loop_points[(i + 1) % n] - loop_points[i]).norm());
    }
    let points: Vec<Point> = at
        .iter()
        .map(|f| {
            let arc = f.rem_euclid(1.0) * cumulative[n];
            let i = cumulative.partition_point(|&c| c <= arc).clamp(1, n) - 1;
            let t = (arc - cumulative[i]) / (cumulative[i + 1] - cumulative[i]);
            loop_points[i] + (loop_points[(i + 1) % n] - loop_points[i]) * t
        })
        .collect();
    let mut state = seed;
    let mut uniform = || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let sigma = noise * kinatlas::shape::curve::rms_radius(&points);
    points
        .iter()
        .map(|p| {
            let (u, v) = (uniform().max(1e-300), uniform());
            let r = sigma * (-2.0 * u.ln()).sqrt();
            let a = std::f64::consts::TAU * v;
            Point::new(p.x + r * a.cos(), p.y + r * a.sin())
        })
        .collect()
}

#[test]
fn sparse_uneven_points_fit_as_well_as_their_own_four_bar() {
    // Fifteen points of the Table 6.2 coupler loop with gaps from 1% to 19% of it, from 20
    // starts, and fifteen over a fifth of the loop from 4, each with 0.2% noise: the top
    // answer should fit them about as well as the linkage that traced them (the issue's
    // 1.5 times its own fit). The tiny library's 6,000 curves leave some of these loops'
    // shapes uncovered: at least 17 of the 20 loops (described by their polygon, 14 were),
    // and every fifth.
    let truth = table_6_2();
    let own = Mechanism::FourBar {
        grashof: truth.grashof(),
        linkage: truth,
        circuit: 0,
    };
    let loop_at = [
        0.0, 0.01, 0.05, 0.06, 0.19, 0.25, 0.27, 0.40, 0.43, 0.52, 0.71, 0.74, 0.78, 0.86, 0.90,
    ];
    let fifth: Vec<f64> = [
        0.0, 0.04, 0.05, 0.15, 0.2, 0.22, 0.36, 0.5, 0.52, 0.55, 0.7, 0.85, 0.88, 0.95, 1.0,
    ]
    .iter()
    .map(|f| 0.2 * f)
    .collect();
    let atlas = Atlas::open(&tiny()).unwrap();
    let misses = |at: &[f64], closed: bool, starts: &[(f64, u64)]| -> Vec<String> {
        let options = PathQueryOptions {
            closed: Some(closed),
            ..PathQueryOptions::default()
        };
        starts
            .iter()
            .filter_map(|&(start, seed)| {
                let at: Vec<f64> = at.iter().map(|f| f + start).collect();
                let points = uneven_points(&truth, &at, 0.002, seed);
                let report = query_path(&atlas, &points, &options).unwrap();
                let best = report.results[0].fit_error;
                let floor = fit_error(&points, &own);
                (best > 1.5 * floor).then(|| {
                    format!("from {start}: top fit {best}, the generating linkage's {floor}")
                })
            })
            .collect()
    };
    let starts: Vec<(f64, u64)> = (0..20).map(|k| (0.05 * k as f64, k + 1)).collect();
    let missed = misses(&loop_at, true, &starts);
    assert!(missed.len() <= 3, "loops: {missed:#?}");
    let starts: Vec<(f64, u64)> = (0..4).map(|k| (0.25 * k as f64, 5 * k + 1)).collect();
    let missed = misses(&fifth, false, &starts);
    assert!(missed.is_empty(), "fifths: {missed:#?}");
}

#[path = "../../tools/resimulate.rs"]
mod resimulate;

/// The default preset's library: `KINATLAS_LIBRARY` when it names one built from the
/// shipped default preset, else one built here.
fn default_library() -> PathBuf {
    let shipped = serde_json::to_value(Preset::named("default").unwrap()).unwrap();
    if let Some(file) = std::env::var_os("KINATLAS_LIBRARY").map(PathBuf::from) {
        if Atlas::open(&file).is_ok_and(|a| a.info().preset == shipped) {
            return file;
        }
    }
    library("default", || Preset::named("default").unwrap())
}

/// Chapter 6.3.2's open path, Table 6.4's triple rocker over its whole input range from
/// toggle to toggle, is traced by the top answer (its linkage or a cognate) to 0.1% of the
/// path's size, measured on the answer re-simulated from its JSON.
#[test]
fn table_6_4_open_path_is_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let library = default_library();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.4-open.csv");
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "path",
            file.to_str().unwrap(),
            "--open",
            "--json",
            "--library",
            library.to_str().unwrap(),
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let points: Vec<Point> = std::fs::read_to_string(&file)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            Point::new(x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    let top = &report["results"][0];
    let fit = resimulate::resimulated_fit(&points, &top["mechanism"]);
    assert!(fit <= 1e-3, "top {top}: re-simulated fit {fit}");
    assert_eq!(top["mechanism"]["type"], "four-bar");
}

/// Closed paths traced by six-bars of the library's own families (entries of the tiny
/// preset with six-bars, moved to a random frame and scale, noise-free, 100 points from a random start)
/// are answered by a six-bar within 0.3% of the path's size; its curve is the answer's own.
#[test]
fn a_six_bar_path_is_answered_by_a_six_bar() {
    use kinatlas::library::family::six_bar_of;
    use kinatlas::numeric::rng::SplitMix64;
    use kinatlas::shape::curve::Curve;
    use num_complex::Complex64;
    use std::f64::consts::TAU;

    let atlas = Atlas::open(crate::common::tiny_six_bar_library()).unwrap();
    let mut rng = SplitMix64::new(34);
    for family in ["stephenson-iii", "watt-i"] {
        let info = atlas
            .info()
            .families
            .iter()
            .find(|f| f.name == family)
            .unwrap_or_else(|| panic!("the tiny library holds {family}"))
            .clone();
        assert!(info.entries > 100, "{family}: {} entries", info.entries);
        for case in 0..3 {
            let id = info.first_entry + (rng.next_u64() % info.entries as u64) as u32;
            let entry = atlas.entries(&[id]).pop().unwrap();
            let six_bar = six_bar_of(entry.family.six_bar().unwrap(), &entry.params).unwrap();
            let s = Complex64::from_polar(10f64.powf(rng.range(-1.0, 1.0)), rng.range(0.0, TAU));
            let c = Complex64::new(rng.range(-10.0, 10.0), rng.range(-10.0, 10.0));
            let moved = six_bar.transformed(s, c).unwrap();
            let loop_points = moved.circuit(4096).unwrap().points;
            let start = (rng.next_u64() % 4096) as usize;
            let shifted: Vec<Point> = (0..4096).map(|i| loop_points[(start + i) % 4096]).collect();
            let points = Curve::closed(shifted)
                .unwrap()
                .resample(100)
                .unwrap()
                .points()
                .to_vec();
            let options = PathQueryOptions {
                closed: Some(true),
                ..PathQueryOptions::default()
            };
            let report = query_path(&atlas, &points, &options).unwrap();
            let top = &report.results[0];
            assert!(
                top.mechanism.six_bar_kind().is_some(),
                "{family} case {case} (entry {id}): top is a {} of fit {}",
                top.mechanism.type_name(),
                top.fit_error
            );
            assert!(
                top.fit_error <= 3e-3,
                "{family} case {case} (entry {id}): fit {}",
                top.fit_error
            );
            assert!((fit_error(&points, &top.mechanism) - top.fit_error).abs() < 1e-12);
            assert_eq!(top.criterion.dimensions, 15);
        }
    }
}

/// A six-bar answer read back (as `analyze`, the server's routes and the DXF export read
/// one): a sound one is accepted as it is; a dimension that is not positive, a dyad that
/// cannot close over the turn, a missing field or an unknown side are clear errors naming
/// what is wrong.
#[test]
fn bad_six_bar_answers_read_back_are_clear_errors() {
    let sound = serde_json::json!({
        "type": "stephenson-iii",
        "four_bar": {"ground": [[0.0, 0.0], [1.0, 0.0]], "crank": 0.3, "coupler": 1.0,
                     "rocker": 0.9, "coupler_point": [0.5, 0.4]},
        "branch": "plus", "anchor": [0.4, 1.6], "link_c": 1.4, "link_e": 1.2,
        "side": "left", "point": [0.5, 0.2],
        "linkage": {"ignored": true}
    });
    let read = |doc: &Value| -> Result<Mechanism, String> {
        serde_json::from_value::<Mechanism>(doc.clone())
            .map_err(|e| e.to_string())?
            .validated()
            .map_err(|e| e.to_string())
    };
    let m = read(&sound).expect("a sound Stephenson III");
    assert_eq!(m.type_name(), "stephenson-iii");
    assert!(m.curve(64).is_some());
    let with = |key: &str, value: Value| {
        let mut doc = sound.clone();
        doc[key] = value;
        doc
    };
    let cases = [
        (with("link_c", serde_json::json!(-1.0)), "link_c"),
        (with("link_e", serde_json::json!(0.01)), "does not assemble"),
        (with("side", serde_json::json!("middle")), "middle"),
    ];
    for (doc, expected) in cases {
        let message = read(&doc).expect_err(expected);
        assert!(message.contains(expected), "{expected}: {message}");
    }
    let mut missing = sound.clone();
    missing.as_object_mut().unwrap().remove("link_e");
    let message = read(&missing).unwrap_err();
    assert!(message.contains("link_e"), "{message}");
}
