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
