//! `kinatlas compare`.

use std::path::Path;

use crate::common::{kinatlas, write};

fn compare_json(dir: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = vec!["compare", "--json"];
    all.extend_from_slice(args);
    let out = kinatlas(dir, &all);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON only")
}

/// The document without its timings.
fn without_timings(mut doc: serde_json::Value) -> serde_json::Value {
    doc["elapsed_ms"] = serde_json::Value::Null;
    for r in doc["results"].as_array_mut().unwrap() {
        r["query_us"] = serde_json::Value::Null;
    }
    doc
}

#[test]
fn compare_gives_the_same_numbers_for_the_same_seed() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--cases",
        "1",
        "--references",
        "10",
        "--harmonics",
        "3,5",
        "--seed",
        "11",
        "--plot",
        "accuracy.svg",
    ];
    let a = compare_json(dir.path(), &args);
    let b = compare_json(dir.path(), &args);
    assert_eq!(without_timings(a.clone()), without_timings(b));
    let results = a["results"].as_array().unwrap();
    assert_eq!(results.len(), 2 * 4);
    assert_eq!(results[0]["descriptor"], "position");
    assert_eq!(results[0]["top1_by_noise"].as_array().unwrap().len(), 5);
    assert_eq!(a["cases"], 5 * 8);
    let svg = std::fs::read_to_string(dir.path().join("accuracy.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("cumulative-angle"));
}

#[test]
fn compare_refuses_bad_lists_clearly() {
    let dir = tempfile::tempdir().unwrap();
    for (args, message) in [
        (&["--harmonics", "0"][..], "at least 1"),
        (&["--harmonics", "3,x"][..], "not a number"),
        (&["--noise=-1"][..], "non-negative"),
        (&["--cases", "0"][..], "at least one case"),
    ] {
        let mut all = vec!["compare"];
        all.extend_from_slice(args);
        let out = kinatlas(dir.path(), &all);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn compare_draws_the_descriptor_maps_of_a_motion() {
    let dir = tempfile::tempdir().unwrap();
    // A crank: every body point circles the origin.
    let mut motion = String::from("x,y,theta\n");
    for i in 0..8 {
        motion.push_str(&format!("0,0,{}\n", std::f64::consts::TAU * i as f64 / 8.0));
    }
    write(dir.path(), "motion.csv", &motion);
    let doc = compare_json(
        dir.path(),
        &[
            "--cases",
            "1",
            "--references",
            "5",
            "--harmonics",
            "3",
            "--maps",
            "maps",
            "--motion",
            "motion.csv",
            "--grid",
            "8",
            "--bspline",
            "40",
        ],
    );
    assert!(dir.path().join("maps/descriptor-maps.png").exists());
    let maps = doc["maps"].as_array().unwrap();
    assert_eq!(maps.len(), 16);
    assert_eq!(maps[0]["constraint"], "circle");
    assert!(maps[0]["best"][1].as_f64().unwrap() < 1e-3);
}
