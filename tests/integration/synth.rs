//! `kinatlas synth fourbar` and the library-seeded synthesis (chapter 6).

use std::path::{Path, PathBuf};

use kinatlas::library::atlas::Atlas;
use kinatlas::synth::{library_seeds, synthesize, Start, SynthOptions};

use crate::common::{ellipse_csv, kinatlas, tiny_library as tiny, write};

fn synth_json(dir: &Path, args: &[&str]) -> serde_json::Value {
    let out = kinatlas(dir, args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON only")
}

#[test]
fn synth_fourbar_recovers_the_shipped_closed_example() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv");
    let file = file.to_str().unwrap();
    let svg = dir.path().join("best.svg");
    let dxf = dir.path().join("best.dxf");
    let doc = synth_json(
        dir.path(),
        &[
            "synth",
            "fourbar",
            file,
            "-k",
            "2",
            "--json",
            "--svg",
            svg.to_str().unwrap(),
            "--dxf",
            dxf.to_str().unwrap(),
        ],
    );
    assert_eq!(doc["task"]["closure"]["closed"], true);
    assert_eq!(doc["task"]["input_range"], std::f64::consts::TAU);
    let results = doc["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    // The generator (crank 6 of Table 6.2) and its timing cognate, both exact.
    let generator = results
        .iter()
        .find(|r| (r["mechanism"]["crank"].as_f64().unwrap() - 6.0).abs() < 0.03)
        .expect("Table 6.2's linkage");
    let m = &generator["mechanism"];
    assert_eq!(m["type"], "four-bar");
    assert_eq!(m["grashof"], "crank-rocker");
    assert!((m["coupler"].as_f64().unwrap() - 8.0).abs() < 0.04);
    assert!((m["rocker"].as_f64().unwrap() - 10.0).abs() < 0.05);
    for r in results {
        assert!(r["structural_error"].as_f64().unwrap() < 1e-9);
        assert!(r["fit_error"].as_f64().unwrap() < 1e-4);
        assert_eq!(r["input_angle"]["range"], std::f64::consts::TAU);
    }
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let drawing = dxf::Drawing::load_file(&dxf).expect("a DXF file");
    for layer in ["crank", "coupler", "rocker", "coupler-curve"] {
        assert!(
            drawing.entities().any(|e| e.common.layer == layer),
            "{layer}"
        );
    }
}

#[test]
fn synth_fourbar_open_path_uses_the_given_range() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-open.csv");
    let range = format!("{}", 0.4 * std::f64::consts::TAU);
    let out = kinatlas(
        dir.path(),
        &[
            "synth",
            "fourbar",
            file.to_str().unwrap(),
            "--range",
            &range,
            "--method",
            "grid",
            "-k",
            "1",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("40 points, open (detected)"), "{text}");
    assert!(text.contains("method grid"), "{text}");
}

#[test]
fn synth_fourbar_refuses_what_it_cannot_do() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "ellipse.csv", &ellipse_csv(40, true));
    let cases: [(&[&str], &str); 3] = [
        (
            &["--method", "library", "--library", "missing.sqlite"],
            "no library there",
        ),
        (&["--harmonics", "1"], "harmonics must be between 2 and 20"),
        (&["--closed", "--range", "1.0"], "applies to open paths"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["synth", "fourbar", "ellipse.csv"];
        args.extend_from_slice(extra);
        let out = kinatlas(dir.path(), &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{extra:?}: {stderr}");
        assert!(stderr.contains(expected), "{extra:?}: {stderr}");
        assert!(!stderr.contains("panicked") && out.stdout.is_empty());
    }
}

fn closed_example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv")
}

#[test]
fn library_seeded_synthesis_recovers_table_6_2() {
    let points = kinatlas::input::read_path(&closed_example()).unwrap();
    let atlas = Atlas::open(tiny()).unwrap();
    let seeds = library_seeds(&atlas, &points, true, kinatlas::synth::LIBRARY_RESULTS).unwrap();
    assert!(
        !seeds.is_empty() && seeds.len() <= 48,
        "{} seeds",
        seeds.len()
    );
    let options = SynthOptions {
        closed: Some(true),
        start: Start::Seeds(seeds),
        ..SynthOptions::default()
    };
    let found = synthesize(&points, &options).unwrap();
    // (x0, y0, θ1, l1, l2, l3, l4, r, α) of Table 6.2.
    let truth = [10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981];
    let worst = found
        .results
        .iter()
        .map(|r| {
            let p = &r.parameters;
            [p.x0, p.y0, p.theta1, p.l1, p.l2, p.l3, p.l4, p.r, p.alpha]
                .iter()
                .zip(truth)
                .map(|(f, t)| (f - t).abs() / t.abs())
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min);
    eprintln!(
        "Table 6.2 (library seeds): worst relative error {worst:.2e}, I = {:.2e}, {:.0} ms",
        found.results[0].structural_error, found.elapsed_ms
    );
    assert!(worst < 5e-3, "worst relative error {worst}");
    assert!(found.results[0].structural_error < 1e-9);
}

#[test]
fn method_library_runs_from_the_cli_and_a_missing_library_is_clear() {
    let dir = tempfile::tempdir().unwrap();
    let example = closed_example();
    let lib = tiny().to_str().unwrap();
    let doc = synth_json(
        dir.path(),
        &[
            "synth",
            "fourbar",
            example.to_str().unwrap(),
            "--method",
            "library",
            "--library",
            lib,
            "-k",
            "2",
            "--json",
        ],
    );
    assert_eq!(doc["method"], "seeds");
    let results = doc["results"].as_array().unwrap();
    assert!(results
        .iter()
        .any(|r| (r["mechanism"]["crank"].as_f64().unwrap() - 6.0).abs() < 0.03));
    assert!(results[0]["structural_error"].as_f64().unwrap() < 1e-9);

    let out = kinatlas(
        dir.path(),
        &[
            "synth",
            "fourbar",
            example.to_str().unwrap(),
            "--method",
            "library",
            "--library",
            "nowhere.sqlite",
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("nowhere.sqlite: no library there"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked") && out.stdout.is_empty());

    // A straight path: the query answers with a slider, not a four-bar.
    let line: String = (0..40)
        .map(|i| format!("{},{}\n", i as f64 * 0.1, 0.5 * i as f64 * 0.1))
        .collect();
    write(dir.path(), "line.csv", &line);
    let out = kinatlas(
        dir.path(),
        &[
            "synth",
            "fourbar",
            "line.csv",
            "--open",
            "--method",
            "library",
            "--library",
            lib,
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("found no four-bar"), "{stderr}");
}
