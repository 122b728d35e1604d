//! `kinatlas analyze`: any answer's mechanism read alike, its documented JSON read back, the
//! plot drawn, every bad input refused with its file and key named, and `/api/analyze`
//! answering the CLI's document.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::common::{kinatlas, mkfifo, tiny_library, write};
use crate::serve::Served;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/crank-rocker-mechanism.json")
}

fn analyzed(dir: &Path, args: &[&str]) -> Value {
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
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn a_mechanism_an_answer_and_its_bare_linkage_are_analysed_alike() {
    let dir = tempfile::tempdir().unwrap();
    let file = example();
    let file = file.to_str().unwrap();
    let options = [
        "--json",
        "--load",
        "0,-10",
        "--tolerance",
        "0.01",
        "--samples",
        "90",
    ];
    let mut args = vec!["analyze", file];
    args.extend(options);
    let doc = analyzed(dir.path(), &args);
    let mechanism: Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    write(
        dir.path(),
        "answer.json",
        &json!({"results": [{"mechanism": {"type": "crank", "center": [0, 0], "radius": 1}},
                            {"mechanism": mechanism}]})
        .to_string(),
    );
    write(dir.path(), "bare.json", &doc["linkage"].to_string());
    let mut second = vec!["analyze", "answer.json", "--result", "2"];
    second.extend(options);
    let mut bare = vec!["analyze", "bare.json"];
    bare.extend(options);
    assert_eq!(analyzed(dir.path(), &second), doc);
    assert_eq!(analyzed(dir.path(), &bare), doc);

    // The documented fields, read back.
    assert_eq!(doc["full_rotation"], true);
    let n = doc["input_angles"].as_array().unwrap().len();
    assert_eq!(n, 90);
    for key in ["points", "velocity", "acceleration"] {
        assert_eq!(doc[key].as_array().unwrap().len(), n, "{key}");
    }
    let speeds: Vec<f64> = doc["velocity"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| numbers(v)[0].hypot(numbers(v)[1]))
        .collect();
    let peak = doc["summary"]["peak_speed"]["value"].as_f64().unwrap();
    assert_eq!(speeds.iter().fold(0.0f64, |m, &s| m.max(s)), peak);
    // The table 6.2 crank-rocker: crank A0 A is 6, so A moves at 6 ω.
    assert!((doc["omega"].as_f64().unwrap() - std::f64::consts::TAU).abs() < 1e-12);
    let statics = &doc["statics"];
    assert_eq!(numbers(&statics["load"]), [0.0, -10.0]);
    // Ground reactions hold the load: they sum to (0, 10) at every sample.
    for sample in statics["ground_reactions"].as_array().unwrap() {
        let (mut x, mut y) = (0.0, 0.0);
        for r in sample.as_array().unwrap() {
            x += r[0].as_f64().unwrap();
            y += r[1].as_f64().unwrap();
        }
        assert!(x.abs() < 1e-9 && (y - 10.0).abs() < 1e-9, "{x}, {y}");
    }
    let band = &doc["tolerance"];
    assert_eq!(band["deviation"], 0.01);
    assert_eq!(band["dimensions"].as_array().unwrap().len(), 4 + 5);
    assert_eq!(band["most_sensitive"], band["dimensions"][0]["name"]);
    let worst = band["worst"].as_array().unwrap();
    let rms = band["rms"].as_array().unwrap();
    for (w, r) in worst.iter().zip(rms) {
        let (w, r) = (w.as_f64().unwrap(), r.as_f64().unwrap());
        assert!(r <= w && r > 0.0, "{r} vs {w}");
    }
    let loops = doc["transmission"].as_array().unwrap();
    assert_eq!(loops.len(), 1, "the coupler point's dyad is no loop");
    assert_eq!(loops[0]["joint"], 3);
}

#[test]
fn the_summary_names_the_peaks_and_the_plot_is_an_svg() {
    let dir = tempfile::tempdir().unwrap();
    let file = example();
    let out = kinatlas(
        dir.path(),
        &[
            "analyze",
            file.to_str().unwrap(),
            "--load",
            "0,-10",
            "--tolerance",
            "0.01",
            "--plot",
            "analysis.svg",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for expected in [
        "peak speed",
        "peak acceleration",
        "transmission at joint 3",
        "peak input torque",
        "most sensitive dimension: ",
    ] {
        assert!(text.contains(expected), "{expected} in {text}");
    }
    let svg = std::fs::read_to_string(dir.path().join("analysis.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("input torque") && svg.contains("tolerance band"));
    assert!(
        svg.matches("<polyline").count() >= 6,
        "four charts, the curve, the band"
    );
}

#[test]
fn a_task_in_the_document_is_timed() {
    let dir = tempfile::tempdir().unwrap();
    let mechanism: Value =
        serde_json::from_str(&std::fs::read_to_string(example()).unwrap()).unwrap();
    let task = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv"),
    )
    .unwrap();
    let points: Vec<Value> = task
        .lines()
        .filter_map(|l| {
            let mut it = l.split(',').map(|x| x.trim().parse::<f64>());
            Some(json!([it.next()?.ok()?, it.next()?.ok()?]))
        })
        .collect();
    write(
        dir.path(),
        "project.json",
        &json!({"mechanism": mechanism, "points": points}).to_string(),
    );
    let doc = analyzed(dir.path(), &["analyze", "project.json", "--json"]);
    let timing = doc["timing"].as_array().unwrap();
    assert_eq!(timing.len(), points.len());
    // The task is this mechanism's own curve: every point is on the circuit.
    for t in timing {
        assert!(t["distance"].as_f64().unwrap() < 1e-3, "{t}");
    }
}

#[test]
fn bad_input_is_refused_with_the_file_and_the_key_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = example();
    let file = file.to_str().unwrap();
    write(d, "not-json.json", "{\"type\": ");
    write(
        d,
        "slider.json",
        r#"{"type": "slider", "point": [0, 0], "direction": [1, 0], "extent": [-1, 1]}"#,
    );
    write(
        d,
        "bad-linkage.json",
        r#"{"joints": [[0, 0], [4, 0], [1, 0.3], [3, 3]], "fixed": [0, 1], "crank": [0, 2], "dyads": [[3, 2, 7]], "point": 3}"#,
    );
    write(d, "nothing.json", r#"{"answer": 1}"#);
    write(d, "empty.json", r#"{"results": []}"#);
    let mechanism = std::fs::read_to_string(file).unwrap();
    write(
        d,
        "one.json",
        &format!(r#"{{"results": [{{"mechanism": {mechanism}}}]}}"#),
    );
    mkfifo(&d.join("fifo.json"));
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["not-json.json"], "not-json.json: not a JSON document"),
        (vec!["slider.json"], "a slider is no linkage"),
        (vec!["bad-linkage.json"], "dyad 0 is solved from joint 7"),
        (vec!["nothing.json"], "no mechanism found"),
        (vec!["empty.json"], "no results to analyse"),
        (vec!["fifo.json"], "not a regular file"),
        (
            vec![file, "--result", "2"],
            "chooses among an answer's `results`",
        ),
        (
            vec!["one.json", "--result", "2"],
            "result must be between 1 and 1",
        ),
        (
            vec![file, "--samples", "5"],
            "samples must be between 8 and 16384",
        ),
        (vec![file, "--speed", "0"], "speed must be a nonzero number"),
        (vec![file, "--load", "1,2,3"], "takes two numbers FX,FY"),
        (
            vec![file, "--load", "1,inf"],
            "load must be two finite numbers",
        ),
        (
            vec![file, "--tolerance", "1"],
            "tolerance must be above 0 and at most 0.1 of the shortest link",
        ),
        (
            vec![file, "--tolerance", "-0.01"],
            "tolerance must be above 0",
        ),
        (vec![file, "--plot", file], "one of the command's inputs"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["analyze"];
        args.extend(&extra);
        let out = kinatlas(d, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} succeeded");
        assert!(stderr.contains(expected), "{extra:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
    }
}

#[test]
fn the_api_answers_the_cli_document() {
    let dir = tempfile::tempdir().unwrap();
    let file = example();
    let cli = analyzed(
        dir.path(),
        &[
            "analyze",
            file.to_str().unwrap(),
            "--json",
            "--load",
            "1,2",
            "--samples",
            "60",
        ],
    );
    let mechanism: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let server = Served::start(tiny_library(), &[]);
    let (status, doc) = server.post(
        "/api/analyze",
        &json!({"mechanism": mechanism, "options": {"load": [1, 2], "samples": 60}}),
    );
    assert_eq!(status, 200, "{doc}");
    assert_eq!(doc, cli);
    let (status, doc) = server.post(
        "/api/analyze",
        &json!({"mechanism": mechanism, "options": {"tolerance": 5}}),
    );
    assert_eq!(status, 400);
    assert!(
        doc["error"]
            .as_str()
            .unwrap()
            .contains("tolerance must be above 0"),
        "{doc}"
    );
    let (status, doc) = server.post("/api/analyze", &json!({"options": {}}));
    assert_eq!(status, 400);
    assert!(
        doc["error"].as_str().unwrap().contains("no \"mechanism\""),
        "{doc}"
    );
}
