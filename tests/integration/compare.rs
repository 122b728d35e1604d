//! `kinatlas compare`.

use std::path::Path;

use crate::common::{kinatlas, without_keys, write};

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
    without_keys(&mut doc, &["elapsed_ms", "query_us"]);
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
    for protocol in ["pooled", "closure_aware"] {
        let by_noise = results[0][protocol]["top1_by_noise"].as_array().unwrap();
        assert_eq!(by_noise.len(), 5);
    }
    assert_eq!(a["cases"], 5 * 8);
    let svg = std::fs::read_to_string(dir.path().join("accuracy.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("cumulative-angle"));
    // Two accuracy lines and two confusion matrices per kind and harmonic count.
    assert_eq!(svg.matches(r#"class="accuracy""#).count(), 2 * 8);
    assert_eq!(svg.matches(r#"class="confusion""#).count(), 2 * 8);
    let dashed = r#"class="accuracy" data-protocol="closure-aware""#;
    assert_eq!(svg.matches(dashed).count(), 8);
}

#[test]
fn compare_reports_both_protocols_with_confusion_matrices_that_add_up() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--cases",
        "2",
        "--references",
        "8",
        "--harmonics",
        "5",
        "--noise",
        "0,2",
    ];
    let doc = compare_json(dir.path(), &args);
    let closed = ["circle", "ellipse", "four-bar"];
    for r in doc["results"].as_array().unwrap() {
        for protocol in ["pooled", "closure_aware"] {
            let p = &r[protocol];
            let confusion = &p["confusion"];
            let families: Vec<&str> = confusion["families"]
                .as_array()
                .unwrap()
                .iter()
                .map(|f| f.as_str().unwrap())
                .collect();
            assert_eq!(families.len(), 8);
            let counts = confusion["counts"].as_array().unwrap();
            let (mut hits, mut accuracies) = (0, Vec::new());
            for (i, row) in counts.iter().enumerate() {
                let row: Vec<u64> = row
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_u64().unwrap())
                    .collect();
                let total = row.iter().sum::<u64>() + confusion["unmatched"][i].as_u64().unwrap();
                assert_eq!(total, 2 * 2, "{protocol} {}", families[i]);
                hits += row[i];
                let accuracy = row[i] as f64 / total as f64;
                let reported = p["top1_by_family"][families[i]].as_f64().unwrap();
                assert!((accuracy - reported).abs() < 1e-12);
                accuracies.push(accuracy);
                if protocol == "closure_aware" {
                    for (j, count) in row.iter().enumerate() {
                        let same = closed.contains(&families[i]) == closed.contains(&families[j]);
                        assert!(same || *count == 0, "{} -> {}", families[i], families[j]);
                    }
                }
            }
            let top1 = p["top1"].as_f64().unwrap();
            assert!(
                (top1 - hits as f64 / 32.0).abs() < 1e-12,
                "{protocol} top-1"
            );
            let balanced = accuracies.iter().sum::<f64>() / 8.0;
            assert!((p["balanced_accuracy"].as_f64().unwrap() - balanced).abs() < 1e-12);
        }
    }
    let out = kinatlas(dir.path(), &[&["compare"][..], &args].concat());
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("closure-aware") && table.contains("balanced"),
        "{table}"
    );
    assert!(table.contains("largest confusions"), "{table}");
}

#[test]
fn compare_refuses_bad_lists_clearly() {
    let dir = tempfile::tempdir().unwrap();
    for (args, message) in [
        (&["--harmonics", "0"][..], "at least 1"),
        (&["--harmonics", "3,x"][..], "`x` in `3,x`"),
        (&["--noise=-1"][..], "between 0 and 100%"),
        (&["--cases", "0"][..], "--cases must be between 1 and 10000"),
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

/// `--interpolate` makes the maps' motion pass through the poses (chapter 9.7's reading of
/// Table 9.1): another motion than the one they control, so other maps; it excludes
/// `--bspline` and is bounded as the motion query's.
#[test]
fn compare_maps_read_the_poses_as_positions_to_interpolate() {
    let dir = tempfile::tempdir().unwrap();
    let table = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/table9.1-control-positions.csv"
    );
    let maps = |spline: &[&str]| {
        let mut args = vec![
            "--cases",
            "1",
            "--references",
            "5",
            "--harmonics",
            "3",
            "--maps",
            "maps",
            "--motion",
            table,
            "--grid",
            "6",
        ];
        args.extend_from_slice(spline);
        compare_json(dir.path(), &args)["maps"].clone()
    };
    let controlled = maps(&["--bspline", "60"]);
    let interpolated = maps(&["--interpolate", "60"]);
    assert_eq!(interpolated.as_array().unwrap().len(), 16);
    assert_ne!(controlled, interpolated);
    for (args, message) in [
        (
            vec!["--interpolate", "60", "--bspline", "60"],
            "cannot be used with",
        ),
        (vec!["--interpolate", "2"], "interpolate"),
    ] {
        let mut all = vec![
            "compare", "--cases", "1", "--maps", "maps", "--motion", table,
        ];
        all.extend_from_slice(&args);
        let out = kinatlas(dir.path(), &all);
        assert!(!out.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}
