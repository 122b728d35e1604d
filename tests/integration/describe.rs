//! `kinatlas describe`.

use crate::common::{ellipse_csv, kinatlas, write};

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
