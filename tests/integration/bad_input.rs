//! Bad task files and options: clear errors naming the problem, never a panic.

use crate::common::{kinatlas, write};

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
