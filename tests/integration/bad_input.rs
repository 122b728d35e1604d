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

/// Runs `args` and returns (exit code, stderr), checking that nothing panicked and that
/// stdout stayed empty.
fn refused(dir: &std::path::Path, args: &[&str]) -> (Option<i32>, String) {
    let out = kinatlas(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}");
    (out.status.code(), stderr)
}

#[test]
fn out_of_range_options_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "path.csv",
        &crate::common::ellipse_csv(40, true),
    );
    write(
        dir.path(),
        "motion.csv",
        "x,y,theta\n0,0,0\n1,0,0.1\n2,1,0.3\n",
    );
    // The library named does not exist: each refusal must come before it is needed.
    let cases: [(&[&str], &str); 9] = [
        (
            &["query", "path", "path.csv", "-k", "0"],
            "-k must be between 1 and 1000",
        ),
        (
            &["query", "path", "path.csv", "-k", "99999999999"],
            "between 1 and 1000",
        ),
        (
            &["query", "path", "path.csv", "-k", "-1"],
            "invalid value '-1'",
        ),
        (
            &["query", "motion", "motion.csv", "--grid", "1"],
            "--grid must be between 2",
        ),
        (
            &["query", "motion", "motion.csv", "--bspline", "2"],
            "--bspline must be between 3",
        ),
        (
            &[
                "query",
                "motion",
                "motion.csv",
                "--bspline",
                "4611686018427387904",
            ],
            "100000",
        ),
        (
            &["describe", "path.csv", "--samples", "4611686018427387904"],
            "samples must be between",
        ),
        (
            &[
                "build",
                "--preset",
                "tiny",
                "--out",
                "x.sqlite",
                "--threads",
                "5000",
            ],
            "--threads must be between 1 and 1024",
        ),
        (
            &["compare", "--cases", "10000000000"],
            "--cases must be between 1 and 10000",
        ),
    ];
    for (args, expected) in cases {
        let mut all = args.to_vec();
        if matches!(args[0], "query") {
            all.extend(["--library", "missing.sqlite"]);
        }
        let (code, stderr) = refused(dir.path(), &all);
        assert!(matches!(code, Some(1 | 2)), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
    }
    assert!(!dir.path().join("x.sqlite").exists());
}

#[test]
fn hostile_task_files_are_refused_or_answered_sanely() {
    let dir = tempfile::tempdir().unwrap();
    let library = crate::common::tiny_library().to_str().unwrap().to_string();
    let circle = |s: f64, o: f64| -> String {
        let mut t = String::from("x,y\n");
        for i in 0..40 {
            let a = std::f64::consts::TAU * i as f64 / 40.0;
            t.push_str(&format!(
                "{},{}\n",
                o + s * 3.0 * a.cos(),
                o + s * 2.0 * a.sin()
            ));
        }
        t
    };
    let refusals = [
        (
            "ragged.csv",
            "x,y\n0,0\n1,0\n2,1,5\n1,2\n0,1\n".to_string(),
            "line 4: 3 fields, but the header has 2",
        ),
        (
            "huge.csv",
            circle(1e154, 0.0),
            "coordinates are at most 1e50 in magnitude",
        ),
        (
            "flat.csv",
            circle(0.01, 1e12),
            "all points are equal (they lie within",
        ),
        (
            "typo.csv",
            "0,zero\n1,0\n2,1\n1,2\n0,1\n".to_string(),
            "line 1: `zero` is not a number",
        ),
    ];
    for (name, text, expected) in refusals {
        write(dir.path(), name, &text);
        let (code, stderr) = refused(dir.path(), &["query", "path", name, "--library", &library]);
        assert_eq!(code, Some(1), "{name}: {stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
    }
    let (_, stderr) = refused(dir.path(), &["describe", "-"]);
    assert!(stderr.contains("<stdin>"), "{stderr}");

    // Answered: a byte-order mark, every point repeated (still closed), far from the origin.
    let doubled: String = circle(1.0, 0.0)
        .lines()
        .flat_map(|l| [l, l])
        .skip(1)
        .map(|l| format!("{l}\n"))
        .collect();
    let answered = [
        (
            "bom.json",
            "\u{feff}{\"points\": [[0,0],[1,0],[2,1],[1,2],[0,1]]}".to_string(),
        ),
        ("doubled.csv", doubled),
        ("far.csv", circle(1.0, 1e12)),
    ];
    for (name, text) in answered {
        write(dir.path(), name, &text);
        let out = kinatlas(
            dir.path(),
            &["query", "path", name, "--json", "--library", &library],
        );
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(!doc["results"].as_array().unwrap().is_empty(), "{name}");
        if name != "bom.json" {
            assert_eq!(doc["query"]["closed"], true, "{name}");
            assert!(
                doc["results"][0]["fit_error"].as_f64().unwrap() < 1e-3,
                "{name}"
            );
        }
    }
}

#[test]
fn a_motion_that_only_turns_is_refused_by_the_motion_query() {
    let dir = tempfile::tempdir().unwrap();
    let library = crate::common::tiny_library().to_str().unwrap().to_string();
    write(
        dir.path(),
        "turn.csv",
        "x,y,theta\n5,5,0\n5,5,1\n5,5,2\n5,5,2.5\n5,5,1.5\n",
    );
    let (code, stderr) = refused(
        dir.path(),
        &[
            "query",
            "motion",
            "turn.csv",
            "--bspline",
            "40",
            "--library",
            &library,
        ],
    );
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("the moving-frame origin moves only"),
        "{stderr}"
    );
}

/// Runs `args` within 20 s, expecting exit 1 with `expected` in the message and nothing on
/// standard output; returns the message.
fn refused_at_once(dir: &std::path::Path, args: &[&str], expected: &str) -> String {
    let out = crate::common::kinatlas_within(dir, args, 20);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(stderr.contains(expected), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(out.stdout.is_empty(), "{args:?}");
    stderr
}

#[test]
fn outputs_that_are_not_new_or_of_their_kind_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    crate::common::mkfifo(&d.join("fifo"));
    let victim = write(d, "victim.csv", &crate::common::ellipse_csv(40, true));
    let before = std::fs::read(&victim).unwrap();
    std::os::unix::fs::symlink(&victim, d.join("link.sqlite")).unwrap();
    std::fs::create_dir(d.join("folder")).unwrap();
    let notes = write(d, "notes.txt", "not to be lost\n");
    std::os::unix::fs::symlink(&notes, d.join("picture.svg")).unwrap();
    let library = crate::common::tiny_library().to_str().unwrap().to_string();
    // Every kind of output, over a FIFO (which would block an open), a symbolic link, a
    // folder and a file of another kind.
    let cases: [(&[&str], &str, &str); 13] = [
        (
            &["build", "--preset", "tiny", "--out"],
            "fifo",
            "it is a FIFO",
        ),
        (
            &["build", "--preset", "tiny", "--out"],
            "link.sqlite",
            "it is a symbolic link (to ",
        ),
        (
            &["build", "--preset", "tiny", "--out"],
            "folder",
            "it is a directory",
        ),
        (
            &["build", "--preset", "tiny", "--out"],
            "victim.csv",
            "not a kinatlas library",
        ),
        (
            &["build", "--preset", "tiny", "--shard", "1/2", "--out"],
            "link.sqlite",
            "symbolic link",
        ),
        (
            &["build", "--preset", "tiny", "--shards", "2", "--out"],
            "victim.csv",
            "not a shard-set manifest",
        ),
        (
            &["build", "--preset", "tiny", "--shards", "2", "--out"],
            "fifo",
            "it is a FIFO",
        ),
        (
            &[
                "build",
                "--preset",
                "tiny",
                "--count-yields",
                "all",
                "--out",
            ],
            "victim.csv",
            "not a yield table",
        ),
        (
            &[
                "build",
                "--preset",
                "tiny",
                "--count-yields",
                "all",
                "--out",
            ],
            "link.sqlite",
            "symbolic link",
        ),
        (
            &[
                "query",
                "path",
                "victim.csv",
                "--library",
                &library,
                "--svg",
            ],
            "picture.svg",
            "symbolic link (to ",
        ),
        (
            &[
                "query",
                "path",
                "victim.csv",
                "--library",
                &library,
                "--svg",
            ],
            "link.sqlite",
            "it is victim.csv, one of the command's inputs",
        ),
        (
            &[
                "query",
                "path",
                "victim.csv",
                "--library",
                &library,
                "--dxf",
            ],
            "fifo",
            "it is a FIFO",
        ),
        (
            &[
                "query",
                "path",
                "victim.csv",
                "--library",
                &library,
                "--svg",
            ],
            "victim.csv",
            "one of the command's inputs",
        ),
    ];
    for (args, out, expected) in cases {
        let mut all = args.to_vec();
        all.push(out);
        let stderr = refused_at_once(d, &all, expected);
        assert!(
            stderr.contains(&format!("refusing to write {out}")),
            "{all:?}: {stderr}"
        );
    }
    // A drawing does not replace a library, even the one queried.
    refused_at_once(
        d,
        &[
            "query",
            "path",
            "victim.csv",
            "--library",
            &library,
            "--svg",
            &library,
        ],
        "one of the command's inputs",
    );
    // Nothing was written, through the link or beside the outputs.
    assert_eq!(std::fs::read(&victim).unwrap(), before);
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "not to be lost\n");
    assert!(std::fs::symlink_metadata(d.join("link.sqlite"))
        .unwrap()
        .file_type()
        .is_symlink());
    let mut names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "fifo",
            "folder",
            "link.sqlite",
            "notes.txt",
            "picture.svg",
            "victim.csv"
        ]
    );
    assert_eq!(std::fs::read_dir(d.join("folder")).unwrap().count(), 0);
    // Picture folders: a file or a FIFO is refused before the query.
    refused_at_once(
        d,
        &["synth", "6r", "victim.csv", "--plot", "fifo"],
        "not a folder",
    );
}

#[test]
fn yield_tables_that_are_fifos_or_too_large_are_refused_unread() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    crate::common::mkfifo(&d.join("fifo.json"));
    // Sparse: 64 MiB and one byte, no disk used.
    let big = std::fs::File::create(d.join("big.json")).unwrap();
    big.set_len(kinatlas::library::yields::MAX_YIELD_TABLE_BYTES + 1)
        .unwrap();
    let build = |yields: &str| -> Vec<String> {
        [
            "build", "--preset", "tiny", "--shard", "1/2", "--out", "s.sqlite", "--yields", yields,
        ]
        .map(String::from)
        .to_vec()
    };
    let args = build("fifo.json");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    refused_at_once(
        d,
        &args,
        "fifo.json: the yield table is a FIFO (named pipe), not a regular file",
    );
    let args = build("big.json");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    refused_at_once(
        d,
        &args,
        "big.json: 67108865 bytes; a yield table is at most 67108864 bytes",
    );
    assert!(!d.join("s.sqlite").exists());
}

#[test]
fn shards_write_refuses_more_than_4096_files_before_opening_any() {
    let dir = tempfile::tempdir().unwrap();
    // None of them exists: the count must be refused first.
    let names: Vec<String> = (0..4097).map(|i| format!("s{i}.sqlite")).collect();
    let mut args = vec!["shards", "write", "--out", "set.toml"];
    args.extend(names.iter().map(String::as_str));
    let stderr = refused_at_once(
        dir.path(),
        &args,
        "4097 shard files given; a set has 1 to 4096",
    );
    assert!(!stderr.contains("no library there"), "{stderr}");
    assert!(!dir.path().join("set.toml").exists());
}

#[test]
fn a_closed_standard_output_is_an_error_and_a_closed_pipe_is_not() {
    let dir = tempfile::tempdir().unwrap();
    write(
        dir.path(),
        "path.csv",
        &crate::common::ellipse_csv(40, true),
    );
    let bin = env!("CARGO_BIN_EXE_kinatlas");
    let shell = |script: &str| {
        std::process::Command::new("sh")
            .current_dir(dir.path())
            .args(["-c", script, "sh", bin])
            .output()
            .unwrap()
    };
    let closed = shell(r#""$1" describe path.csv >&-"#);
    let stderr = String::from_utf8_lossy(&closed.stderr);
    assert_eq!(closed.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("standard output is closed"), "{stderr}");
    // The answer is written whole to a file, and a reader that stops early (`head`) ends
    // the writer quietly, as for any command line tool.
    let written = shell(r#""$1" describe path.csv --json > out.json"#);
    assert!(written.status.success());
    let doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out.json")).unwrap()).unwrap();
    assert!(doc.is_object());
    let piped = shell(
        r#""$1" describe path.csv --samples 65536 --harmonics 32000 | head -c 1; echo " $?""#,
    );
    assert!(piped.status.success());
    assert!(
        piped.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&piped.stderr)
    );
}

/// Options that were ignored, misread or blamed on the wrong thing: each refused with a
/// message naming the option or the file and what is wrong, every echoed value capped.
#[test]
fn misleading_messages_name_the_real_problem() {
    let dir = tempfile::tempdir().unwrap();
    let gripper = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/ch4.4-bezier-gripper.csv"
    );
    let six_r = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/ch5-table5.2-positions.csv"
    );
    write(
        dir.path(),
        "dup.csv",
        "x,x,y\n0,0,0\n1,1,0\n2,2,1\n1,1,2\n0,0,1\n",
    );
    let array = format!("[{}]", vec!["[0, 0]"; 200_000].join(", "));
    write(dir.path(), "array.json", &array);
    let bezier: String = std::iter::once("x,y,theta\n".to_string())
        .chain((0..1100).map(|i| {
            format!(
                "{},{},{}\n",
                i as f64 * 0.01,
                (i % 7) as f64 * 0.1,
                i as f64 * 1e-3
            )
        }))
        .collect();
    write(dir.path(), "long-bezier.csv", &bezier);
    let huge = format!("1{}", "0".repeat(300));
    let obstacle = format!("{huge},0,0");
    let check = format!("{huge},1,1,30,1,1");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["compare", "--motion", gripper],
            "--maps <DIR>",
        ),
        (vec!["compare", "--grid", "20"], "--maps <DIR>"),
        (vec!["compare", "--map-harmonics", "2"], "--maps <DIR>"),
        (
            vec!["describe", "dup.csv"],
            "dup.csv, line 1: the header names column `x` twice (fields 1 and 2)",
        ),
        (
            vec!["describe", "array.json"],
            "array.json: the file is a JSON array; a task in JSON is an object {\"points\": [[x, y], ...]}",
        ),
        (
            vec!["separation", gripper, "--obstacle", &obstacle],
            "--obstacle takes finite numbers X,Y,THETA of magnitude at most 1e50",
        ),
        (
            vec!["separation", gripper, "--obstacle", "1,0,0", "--length", &huge],
            "--length must be a characteristic length from 1e-50 to 1e50",
        ),
        (
            vec!["separation", gripper, "--obstacle", "1,0,0", "--length", "-1"],
            "--length must be a characteristic length from 1e-50 to 1e50, got -1",
        ),
        (
            vec!["separation", gripper, "--obstacle", "-1,-2,-0.5", "--levels", "-1"],
            "invalid value '-1' for '--levels <N>'",
        ),
        (
            vec!["separation", gripper, "--obstacle", "1,0,0", "--bspline", "100000000000"],
            "--bspline must be between 3 and 100000, got 100000000000",
        ),
        (
            vec!["separation", gripper, "--obstacle", "1,0,0", "--bspline", "4611686018427387904"],
            "--bspline must be between 3 and 100000",
        ),
        (
            vec!["separation", "long-bezier.csv", "--obstacle", "1,0,0"],
            "1100 control positions; a Bézier motion takes at most 16",
        ),
        (vec!["hull", gripper, "--length", &huge], "--length must be a characteristic length"),
        (
            vec!["synth", "6r", six_r, "--check", &check],
            "--check takes finite numbers of magnitude at most 1e50",
        ),
    ];
    for (args, expected) in cases {
        let (code, stderr) = refused(dir.path(), &args);
        assert!(matches!(code, Some(1 | 2)), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        // Echoed values are capped: no line carries the 300-digit number or the array.
        assert!(stderr.lines().all(|l| l.len() < 400), "{args:?}: {stderr}");
        if args[1] != "long-bezier.csv" {
            assert!(
                !stderr.contains("not the control positions"),
                "{args:?}: {stderr}"
            );
        }
    }
    // A negative obstacle is a value, not a flag, and is answered.
    let out = kinatlas(
        dir.path(),
        &["separation", gripper, "--obstacle", "-1,-2,-0.5"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A long field in a task file is quoted capped, not whole.
#[test]
fn echoed_fields_are_capped() {
    let dir = tempfile::tempdir().unwrap();
    let long = "z".repeat(100_000);
    write(
        dir.path(),
        "long.csv",
        &format!("x,y\n0,0\n1,{long}\n2,1\n1,2\n0,1\n"),
    );
    let (code, stderr) = refused(dir.path(), &["describe", "long.csv"]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("long.csv, line 3: column y: `zzz"),
        "{stderr}"
    );
    assert!(stderr.contains("z…` is not a number"), "{stderr}");
    assert!(stderr.len() < 400, "{}", stderr.len());
    write(dir.path(), "header.csv", &format!("{long},y\n0,0\n"));
    let (_, stderr) = refused(dir.path(), &["describe", "header.csv"]);
    assert!(
        stderr.contains("has no column `x`") && stderr.len() < 400,
        "{stderr}"
    );
}

/// A motion query of many poses works on at most 1,000 of them, so its time does not grow
/// with the poses (100,000 took 254 s at `--grid 10` before).
#[test]
fn a_long_motion_query_works_on_a_bounded_subset() {
    let dir = tempfile::tempdir().unwrap();
    let library = crate::common::tiny_library().to_str().unwrap().to_string();
    let table = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/table8.2-control-positions.csv"
    );
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "motion",
            table,
            "--bspline",
            "5000",
            "--grid",
            "10",
            "--json",
            "--library",
            &library,
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["query"]["poses"], 5000);
    assert_eq!(doc["query"]["identified_on"], 1000);
    let notes = doc["notes"].as_array().unwrap();
    assert!(
        notes.iter().any(|n| n
            .as_str()
            .unwrap()
            .contains("5000 poses: the constraints were identified")),
        "{notes:?}"
    );
    assert!(!doc["results"].as_array().unwrap().is_empty());
}
