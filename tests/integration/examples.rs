//! The shipped examples: the linkages they claim, and their recorded answers.

use std::path::Path;

use crate::common::{kinatlas, tiny_library, without_keys};

/// The shipped example paths are the coupler curves their README says: regenerate and
/// compare (`KINATLAS_BLESS=1` rewrites them).
#[test]
fn example_paths_are_the_linkages_they_claim() {
    use kinatlas::kinematics::linkage::{Branch, FourBar};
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
    // Table 6.4's triple rocker as chapter 6.3.2 states its open path: the input angle at
    // steps of 0.01 over its whole feasible range, from the toggle at one end to the last
    // step before the other, on the branch (Minus) that reproduces Table 6.3.
    let m64 = FourBar::from_reference(-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3).unwrap();
    let range = m64.input_ranges()[0];
    let steps = (range.width() / 0.01).floor() as usize;
    let table_6_4: Vec<_> = (0..=steps)
        .map(|i| {
            let phi = (range.lo + 0.01 * i as f64).min(range.hi);
            m64.position(phi, Branch::Minus).unwrap().coupler_point
        })
        .collect();
    for (name, points) in [
        ("table6.2-closed.csv", closed),
        ("table6.2-open.csv", open),
        ("table6.4-open.csv", table_6_4),
    ] {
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

/// Every shipped example's `--json` answer on the tiny library, against the answer recorded
/// in `tests/golden/` (timings and paths aside): a restructuring or speed-up must not change
/// a single number. `KINATLAS_BLESS=1` records them anew.
#[test]
fn example_answers_match_the_recorded_ones() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let library = tiny_library().to_str().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let example = |name: &str| examples.join(name).to_str().unwrap().to_string();
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "info",
            vec!["info".into(), "--library".into(), library.clone()],
        ),
        (
            "describe-table6.2-closed",
            vec!["describe".into(), example("table6.2-closed.csv")],
        ),
        (
            "path-table6.2-closed",
            vec![
                "query".into(),
                "path".into(),
                example("table6.2-closed.csv"),
            ],
        ),
        (
            "path-table6.2-open",
            vec!["query".into(), "path".into(), example("table6.2-open.csv")],
        ),
        (
            "motion-ch7.6",
            vec![
                "query".into(),
                "motion".into(),
                example("ch7.6-crank-rocker-motion.csv"),
                "--grid".into(),
                "40".into(),
            ],
        ),
        (
            "motion-table8.2",
            vec![
                "query".into(),
                "motion".into(),
                example("table8.2-control-positions.csv"),
                "--bspline".into(),
                "100".into(),
                "--region=-6,-3,6,3".into(),
                "--grid".into(),
                "40".into(),
            ],
        ),
        (
            "motion-ch10.6-lines",
            vec![
                "query".into(),
                "motion".into(),
                example("ch10.6-tangent-lines-motion.csv"),
                "--lines".into(),
                "--grid".into(),
                "30".into(),
            ],
        ),
        (
            "synth-table6.2-closed",
            vec![
                "synth".into(),
                "fourbar".into(),
                example("table6.2-closed.csv"),
            ],
        ),
        (
            "separation-ch4.4-gripper",
            vec![
                "separation".into(),
                example("ch4.4-bezier-gripper.csv"),
                "--obstacle".into(),
                "4,2.6,0.3".into(),
            ],
        ),
        (
            "hull-table8.2",
            vec!["hull".into(), example("table8.2-control-positions.csv")],
        ),
        (
            "compare",
            vec![
                "compare".into(),
                "--cases".into(),
                "1".into(),
                "--references".into(),
                "10".into(),
                "--harmonics".into(),
                "3".into(),
            ],
        ),
    ];
    let bless = std::env::var_os("KINATLAS_BLESS").is_some();
    let mut changed = Vec::new();
    for (name, mut args) in cases {
        if args[0] == "query" {
            args.extend(["--library".into(), library.clone()]);
        }
        args.push("--json".into());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = kinatlas(dir.path(), &args);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut doc: serde_json::Value =
            serde_json::from_slice(&out.stdout).expect("stdout is JSON only");
        if name.starts_with("motion-") {
            verified_first(name, &doc);
        }
        without_keys(
            &mut doc,
            &["elapsed_ms", "query_us", "build_seconds", "file"],
        );
        // Keys in sorted order, as recorded, whether or not serde_json preserves their order.
        doc.sort_all_objects();
        // Compared as text: the shortest round-trip form of every number, exactly.
        let text = serde_json::to_string_pretty(&doc).unwrap() + "\n";
        let file = golden.join(format!("{name}.json"));
        if bless {
            std::fs::create_dir_all(&golden).unwrap();
            std::fs::write(&file, text).unwrap();
            continue;
        }
        let recorded =
            std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        if let Some((line, (a, b))) = (1..)
            .zip(text.lines().zip(recorded.lines()))
            .find(|(_, (a, b))| a != b)
        {
            changed.push(format!("{name} line {line}: {a:?} (recorded {b:?})"));
        } else if text.lines().count() != recorded.lines().count() {
            changed.push(format!("{name}: a different number of lines"));
        }
    }
    assert!(
        changed.is_empty(),
        "answers differ from tests/golden/ for {changed:?}"
    );
}

/// Every motion result above a failing one passed its verification, each says whether it
/// did, and the ones that failed say why.
fn verified_first(name: &str, doc: &serde_json::Value) {
    let results = doc["results"].as_array().unwrap();
    assert!(!results.is_empty(), "{name}");
    let passed: Vec<bool> = results
        .iter()
        .map(|r| {
            r["passed"]
                .as_bool()
                .unwrap_or_else(|| panic!("{name}: {r:#}"))
        })
        .collect();
    assert!(
        passed.windows(2).all(|w| w[0] || !w[1]),
        "{name}: a failing result ranks above a passing one: {passed:?}"
    );
    for r in results {
        let failures = r["failures"].as_array().map_or(0, Vec::len);
        assert_eq!(failures == 0, r["passed"] == true, "{name}: {r:#}");
        assert_eq!(r["criterion"]["name"], "bic", "{name}: {r:#}");
    }
}

/// The path, motion and line examples answer over the tiny library split into 4 shards
/// exactly as over the single file (timings and library paths aside).
#[test]
fn example_answers_over_a_shard_set_equal_the_single_file() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    let example = |name: &str| examples.join(name).to_str().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let out = kinatlas(
        dir.path(),
        &[
            "build", "--preset", "tiny", "--shards", "4", "--out", "set.toml",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let single = tiny_library().to_str().unwrap().to_string();
    let cases: Vec<Vec<String>> = vec![
        vec!["path".into(), example("table6.2-closed.csv")],
        vec!["path".into(), example("table6.2-open.csv")],
        vec![
            "motion".into(),
            example("table8.2-control-positions.csv"),
            "--bspline".into(),
            "100".into(),
            "--region=-6,-3,6,3".into(),
            "--grid".into(),
            "40".into(),
        ],
        vec![
            "motion".into(),
            example("ch10.6-tangent-lines-motion.csv"),
            "--lines".into(),
            "--grid".into(),
            "30".into(),
        ],
    ];
    for case in cases {
        let answer = |library: &str| {
            let mut args = vec!["query".to_string()];
            args.extend(case.iter().cloned());
            args.extend(["--library".into(), library.into(), "--json".into()]);
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let out = kinatlas(dir.path(), &args);
            assert!(
                out.status.success(),
                "{case:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let mut doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            without_keys(&mut doc, &["elapsed_ms", "query_us", "file"]);
            doc
        };
        let (a, b) = (answer(&single), answer("set.toml"));
        assert!(
            a["results"].as_array().is_some_and(|r| !r.is_empty()),
            "{case:?}"
        );
        assert_eq!(a, b, "{case:?}");
    }
}
