//! The built `kinatlas` binary, run in a temporary directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn kinatlas(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kinatlas"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn ellipse_csv(n: usize, closed_gap: bool) -> String {
    let mut s = String::from("x,y\n");
    let count = if closed_gap { n } else { n * 3 / 5 };
    for i in 0..count {
        let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        s.push_str(&format!("{},{}\n", 3.0 + 2.0 * t.cos(), -1.0 + t.sin()));
    }
    s
}

#[test]
fn describe_prints_one_json_document_with_four_descriptors() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "ellipse.csv", &ellipse_csv(80, true));
    let out = kinatlas(dir.path(), &["describe", "ellipse.csv", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON only");
    assert_eq!(doc["closure"]["closed"], true);
    assert_eq!(doc["closure"]["detected"], true);
    let names: Vec<&str> = doc["descriptors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "position",
            "centroid-distance",
            "curvature",
            "cumulative-angle"
        ]
    );
}

#[test]
fn describe_detects_an_open_path_and_reports_it() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "arc.csv", &ellipse_csv(80, false));
    let out = kinatlas(dir.path(), &["describe", "arc.csv"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("48 points, open (detected)"), "{text}");
    assert!(text.contains("(double traced)"));
    let forced = kinatlas(dir.path(), &["describe", "arc.csv", "--closed"]);
    assert!(String::from_utf8(forced.stdout)
        .unwrap()
        .contains("closed (given)"));
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "nan.csv",
            "x,y\n0,0\n1,0\n1,NaN\n0,1\n0,2\n",
            "nan.csv, line 4: y is NaN",
        ),
        ("few.csv", "0,0\n1,0\n1,1\n", "at least 5 points"),
        (
            "same.csv",
            "2,2\n2,2\n2,2\n2,2\n2,2\n2,2\n",
            "all points are equal",
        ),
        (
            "cols.csv",
            "1,2,3\n4,5,6\n",
            "line 1: expected 2 columns, found 3",
        ),
        ("header.csv", "u,v\n1,2\n", "has no column `x`"),
    ];
    for (name, text, expected) in cases {
        write(dir.path(), name, text);
        let out = kinatlas(dir.path(), &["describe", name]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert!(out.stdout.is_empty(), "{name}");
    }
    let out = kinatlas(dir.path(), &["describe", "missing.csv"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.csv: cannot read"));
}

/// The shipped example paths are the coupler curves their README says: regenerate and
/// compare (`KINATLAS_BLESS=1` rewrites them).
#[test]
fn example_paths_are_the_linkages_they_claim() {
    use kinatlas::linkage::{Branch, FourBar};
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    // Table 6.2's crank-rocker (assembly branch Minus reproduces Table 6.1), 100 points
    // over one crank turn, and the 40% of it from input angle 0.
    let m = FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap();
    let point = |phi: f64| m.position(phi, Branch::Minus).unwrap().coupler_point;
    let tau = std::f64::consts::TAU;
    let closed: Vec<_> = (0..100).map(|i| point(tau * i as f64 / 100.0)).collect();
    let open: Vec<_> = (0..40)
        .map(|i| point(0.4 * tau * i as f64 / 39.0))
        .collect();
    for (name, points) in [("table6.2-closed.csv", closed), ("table6.2-open.csv", open)] {
        let mut text = String::from("x,y\n");
        for p in &points {
            text.push_str(&format!("{:.9},{:.9}\n", p.x, p.y));
        }
        let file = examples.join(name);
        if std::env::var_os("KINATLAS_BLESS").is_some() {
            std::fs::write(&file, &text).unwrap();
        }
        let stored = std::fs::read_to_string(&file).unwrap();
        assert_eq!(stored, text, "{name} differs from its generator");
    }
}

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
        (&["--method", "library"], "needs a library"),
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
