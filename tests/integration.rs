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

/// The tiny preset, built once per test binary.
fn tiny_library() -> &'static Path {
    static LIB: std::sync::OnceLock<(tempfile::TempDir, PathBuf)> = std::sync::OnceLock::new();
    let (_, file) = LIB.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("tiny.sqlite");
        let preset = kinatlas::library::preset::Preset::named("tiny").unwrap();
        kinatlas::library::build::build(&preset, &file, &|_| {}).unwrap();
        (dir, file)
    });
    file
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

mod library {
    use std::path::{Path, PathBuf};
    use std::sync::OnceLock;

    use kinatlas::library::atlas::Atlas;
    use kinatlas::library::build::build;
    use kinatlas::library::index::linear_scan;
    use kinatlas::library::preset::Preset;
    use kinatlas::library::store::StoreError;
    use kinatlas::shape::descriptor::DescriptorKind;
    use kinatlas::Error;

    use super::kinatlas;

    fn build_tiny(out: &Path, threads: usize) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let preset = Preset::named("tiny").unwrap();
        pool.install(|| build(&preset, out, &|_| {})).unwrap();
    }

    /// One tiny library for the whole test binary.
    fn tiny() -> &'static Path {
        static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
        &DIR.get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let file = dir.path().join("tiny.sqlite");
            build_tiny(&file, 2);
            (dir, file)
        })
        .1
    }

    fn store_error(path: &Path) -> StoreError {
        match Atlas::open(path) {
            Err(Error::Store(e)) => *e,
            Err(e) => panic!("{}: expected a store error, got {e}", path.display()),
            Ok(_) => panic!("{} opened", path.display()),
        }
    }

    #[test]
    fn kd_tree_results_equal_a_linear_scan() {
        let atlas = Atlas::open(tiny()).unwrap();
        for kind in DescriptorKind::ALL {
            let vectors = atlas.vectors(kind).unwrap();
            let d = kinatlas::library::index::dims(kind);
            assert_eq!(vectors.len(), atlas.info().entries * d);
            // Queries: library vectors nudged off their points, so that ties are rare.
            for q in (0..atlas.info().entries).step_by(97) {
                let query: Vec<f32> = vectors[q * d..(q + 1) * d]
                    .iter()
                    .enumerate()
                    .map(|(i, v)| v + 0.01 * ((q * 7 + i * 3) % 11) as f32 / 11.0)
                    .collect();
                for k in [1, 5, 10, 50] {
                    let fast = atlas.nearest(kind, &query, k).unwrap();
                    let slow = linear_scan(kind, &vectors, &query, k);
                    let fd: Vec<f32> = fast.iter().map(|n| n.distance).collect();
                    let sd: Vec<f32> = slow.iter().map(|n| n.distance).collect();
                    for (a, b) in fd.iter().zip(&sd) {
                        assert!(
                            (a - b).abs() <= 1e-5 * b.max(1.0),
                            "{kind} k={k}: {fd:?} vs {sd:?}"
                        );
                    }
                    // Ids agree wherever the distance is not tied with a neighbour's.
                    for (i, n) in slow.iter().enumerate() {
                        let tied = slow
                            .iter()
                            .enumerate()
                            .any(|(j, m)| j != i && (m.distance - n.distance).abs() < 1e-6)
                            || (i + 1 == k && slow.len() == k);
                        if !tied {
                            assert!(
                                fast.iter().any(|f| f.entry == n.entry),
                                "{kind} k={k}: entry {} missing",
                                n.entry
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn one_and_two_threads_build_identical_libraries() {
        let dir = tempfile::tempdir().unwrap();
        let (one, two) = (dir.path().join("one.sqlite"), dir.path().join("two.sqlite"));
        build_tiny(&one, 1);
        build_tiny(&two, 2);
        let (a, b) = (Atlas::open(&one).unwrap(), Atlas::open(&two).unwrap());
        assert_eq!(a.info().entries, b.info().entries);
        for kind in DescriptorKind::ALL {
            assert_eq!(
                a.vectors(kind).unwrap(),
                b.vectors(kind).unwrap(),
                "{kind} descriptors"
            );
            assert_eq!(
                a.tree_bytes(kind).unwrap(),
                b.tree_bytes(kind).unwrap(),
                "{kind} tree"
            );
        }
        for id in (0..a.info().entries as u32).step_by(101) {
            assert_eq!(a.entry(id).unwrap(), b.entry(id).unwrap());
        }
    }

    #[test]
    fn entries_regenerate_their_indexed_descriptors() {
        let atlas = Atlas::open(tiny()).unwrap();
        let info = atlas.info();
        let options = kinatlas::shape::descriptor::DescriptorOptions {
            samples: info.samples,
            harmonics: info.harmonics,
        };
        let all = atlas.vectors(DescriptorKind::Position).unwrap();
        let d = kinatlas::library::index::dims(DescriptorKind::Position);
        for family in &info.families {
            let id = family.first_entry + family.entries as u32 / 2;
            let entry = atlas.entry(id).unwrap();
            assert_eq!(entry.family.name(), family.name);
            let generated = kinatlas::library::family::Generated {
                params: entry.params.clone(),
                class: None,
                curve: entry.curve().unwrap(),
            };
            let v = kinatlas::library::build::index_vectors(&generated, &options).unwrap();
            let range = kinatlas::library::build::vector_range(DescriptorKind::Position);
            assert_eq!(
                &v[range],
                &all[id as usize * d..(id as usize + 1) * d],
                "{}",
                family.name
            );
        }
    }

    #[test]
    fn damaged_foreign_and_wrong_version_files_are_refused_clearly() {
        let dir = tempfile::tempdir().unwrap();
        let bytes = std::fs::read(tiny()).unwrap();
        let write = |name: &str, data: &[u8]| {
            let p = dir.path().join(name);
            std::fs::write(&p, data).unwrap();
            p
        };
        let truncated = write("truncated.sqlite", &bytes[..bytes.len() / 2]);
        assert!(matches!(
            store_error(&truncated),
            StoreError::Corrupt { .. }
        ));
        let text = write(
            "notes.sqlite",
            b"just some text, not a database at all........",
        );
        assert!(matches!(store_error(&text), StoreError::Foreign { .. }));
        let other = dir.path().join("other.sqlite");
        rusqlite::Connection::open(&other)
            .unwrap()
            .execute_batch("CREATE TABLE t (x); INSERT INTO t VALUES (1);")
            .unwrap();
        assert!(matches!(store_error(&other), StoreError::Foreign { .. }));
        let old = write("old.sqlite", &bytes);
        rusqlite::Connection::open(&old)
            .unwrap()
            .execute_batch("PRAGMA user_version = 99;")
            .unwrap();
        let e = store_error(&old);
        assert!(matches!(
            e,
            StoreError::IncompatibleVersion { found: 99, .. }
        ));
        assert!(e.to_string().contains("rebuild it with `kinatlas build`"));
        // Flip bytes inside the last page (part of a tree blob): the checksum catches it.
        let mut flipped = bytes.clone();
        let at = flipped.len() - 1000;
        for b in &mut flipped[at..at + 16] {
            *b ^= 0x5a;
        }
        let flipped = write("flipped.sqlite", &flipped);
        let atlas = Atlas::open(&flipped);
        let damaged = atlas.and_then(|a| a.load_indexes());
        assert!(
            matches!(damaged, Err(Error::Store(e)) if matches!(*e, StoreError::Corrupt { .. }))
        );
        assert!(matches!(
            store_error(&dir.path().join("absent.sqlite")),
            StoreError::Missing(_)
        ));
        let out = kinatlas(dir.path(), &["info", "--library", "truncated.sqlite"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("truncated.sqlite: the library is damaged (truncated"),
            "{stderr}"
        );
    }

    #[test]
    fn build_and_info_commands_report_families_and_counts() {
        let dir = tempfile::tempdir().unwrap();
        let out = kinatlas(
            dir.path(),
            &[
                "build",
                "--preset",
                "tiny",
                "--out",
                "t.sqlite",
                "--json",
                "--threads",
                "2",
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(summary["threads"], 2);
        let out = kinatlas(dir.path(), &["info", "--library", "t.sqlite", "--json"]);
        let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(info["entries"], summary["entries"]);
        let names: Vec<&str> = info["families"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["name"].as_str().unwrap())
            .collect();
        assert_eq!(
            names,
            [
                "circle",
                "arc",
                "line",
                "ellipse",
                "parabola",
                "hyperbola",
                "four-bar",
                "four-bar-portion"
            ]
        );
        assert_eq!(info["families"][6]["entries"], 6000);
        assert_eq!(info["families"][7]["entries"], 20000);
        assert_eq!(info["descriptors"][0]["dims"], 10);
        let text =
            String::from_utf8(kinatlas(dir.path(), &["info", "--library", "t.sqlite"]).stdout)
                .unwrap();
        assert!(
            text.contains("four-bar") && text.contains("format       v1"),
            "{text}"
        );
        let bad = kinatlas(
            dir.path(),
            &["build", "--preset", "huge", "--out", "h.sqlite"],
        );
        assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown preset `huge`"));
    }

    #[test]
    fn a_killed_build_leaves_the_previous_library_usable() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("lib.sqlite");
        std::fs::copy(tiny(), &file).unwrap();
        let before = Atlas::open(&file).unwrap().info().entries;
        // The default preset takes far longer than this test waits.
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_kinatlas"))
            .args(["build", "--preset", "default", "--out"])
            .arg(&file)
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let partial = kinatlas::library::store::StoreWriter::temp_path(&file);
        let start = std::time::Instant::now();
        while std::fs::metadata(&partial).map(|m| m.len()).unwrap_or(0) < 1 << 20 {
            assert!(
                start.elapsed().as_secs() < 60,
                "the build never started writing"
            );
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the build finished before it could be killed"
        );
        child.kill().unwrap();
        child.wait().unwrap();
        let atlas = Atlas::open(&file).unwrap();
        assert_eq!(atlas.info().entries, before);
        atlas.load_indexes().unwrap();
        // The next build replaces the leftover partial file.
        build_tiny(&file, 2);
        assert!(!partial.exists());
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

mod path_query {
    use std::path::{Path, PathBuf};
    use std::sync::OnceLock;

    use kinatlas::kinematics::linkage::{Branch, FourBar};
    use kinatlas::library::atlas::Atlas;
    use kinatlas::library::build::build;
    use kinatlas::library::preset::Preset;
    use kinatlas::query::mechanism::Mechanism;
    use kinatlas::query::{query_path, PathQueryOptions};
    use serde_json::Value;

    use super::{kinatlas, write};

    fn library(name: &str, preset: fn() -> Preset) -> PathBuf {
        static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
        let dir = DIR.get_or_init(|| tempfile::tempdir().unwrap());
        let file = dir.path().join(format!("{name}.sqlite"));
        if !file.exists() {
            build(&preset(), &file, &|_| {}).unwrap();
        }
        file
    }

    fn tiny() -> PathBuf {
        static ONCE: OnceLock<PathBuf> = OnceLock::new();
        ONCE.get_or_init(|| library("tiny", || Preset::named("tiny").unwrap()))
            .clone()
    }

    /// The tiny preset with 10,000 coupler curves and 30,000 portions.
    fn small() -> PathBuf {
        static ONCE: OnceLock<PathBuf> = OnceLock::new();
        ONCE.get_or_init(|| {
            library("small", || {
                let mut p = Preset::named("tiny").unwrap();
                p.four_bar.as_mut().unwrap().curves = 10_000;
                p.four_bar_portions.as_mut().unwrap().curves = 30_000;
                p
            })
        })
        .clone()
    }

    /// Whether `m` is physically the linkage `truth` (either pivot driving), within `tol`
    /// of the linkage's size: the same pivots with the same links, the same coupler
    /// triangle.
    fn is_linkage(m: &Mechanism, truth: &FourBar, tol: f64) -> bool {
        let Mechanism::FourBar { linkage: l, .. } = m else {
            return false;
        };
        let size = truth.ground_length().max(truth.coupler);
        let near = |a: f64, b: f64| (a - b).abs() <= tol * size;
        let same_point = |p: kinatlas::kinematics::geom::Point,
                          q: kinatlas::kinematics::geom::Point| {
            (p - q).norm() <= tol * size
        };
        let r = |u: f64, v: f64| u.hypot(v);
        let [tu, tv] = truth.coupler_point;
        let [u, v] = l.coupler_point;
        let direct = same_point(l.ground[0], truth.ground[0])
            && same_point(l.ground[1], truth.ground[1])
            && near(l.crank, truth.crank)
            && near(l.rocker, truth.rocker)
            && near(r(u, v), r(tu, tv))
            && near(r(u - l.coupler, v), r(tu - truth.coupler, tv));
        let swapped = same_point(l.ground[0], truth.ground[1])
            && same_point(l.ground[1], truth.ground[0])
            && near(l.crank, truth.rocker)
            && near(l.rocker, truth.crank)
            && near(r(u, v), r(tu - truth.coupler, tv))
            && near(r(u - l.coupler, v), r(tu, tv));
        near(l.coupler, truth.coupler) && (direct || swapped)
    }

    fn recovers(
        file: &Path,
        points: &[kinatlas::kinematics::geom::Point],
        closed: bool,
        truth: &FourBar,
    ) {
        let atlas = Atlas::open(file).unwrap();
        let options = PathQueryOptions {
            closed: Some(closed),
            ..PathQueryOptions::default()
        };
        let report = query_path(&atlas, points, &options).unwrap();
        let top = &report.results[0];
        assert!(top.fit_error < 1e-3, "fit {}", top.fit_error);
        let found = std::iter::once(&top.mechanism)
            .chain(&top.cognates)
            .any(|m| is_linkage(m, truth, 5e-3));
        assert!(found, "{:#?}", top);
    }

    fn table_6_2() -> FourBar {
        FourBar::from_reference(10.0, 14.0, 0.1745, 11.0, 6.0, 8.0, 10.0, 7.0, 0.6981).unwrap()
    }

    #[test]
    fn table_6_2_closed_path_returns_its_linkage_or_a_cognate() {
        let points = kinatlas::input::read_path(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv"),
        )
        .unwrap();
        recovers(&tiny(), &points, true, &table_6_2());
    }

    #[test]
    fn table_6_4_open_path_returns_its_linkage_or_a_cognate() {
        // One branch over the whole feasible input range (the reference's open example).
        let truth = FourBar::from_reference(-2.0, -3.0, 0.2, 3.0, 1.0, 2.0, 1.6, 0.5, 0.3).unwrap();
        let range = truth.input_ranges()[0];
        let points: Vec<_> = (0..100)
            .map(|i| {
                let phi = range.lo + (range.hi - range.lo) * i as f64 / 99.0;
                truth.position(phi, Branch::Minus).unwrap().coupler_point
            })
            .collect();
        recovers(&small(), &points, false, &truth);
    }

    fn query_json(dir: &Path, file: &str, text: &str) -> Value {
        write(dir, file, text);
        let lib = tiny();
        let out = kinatlas(
            dir,
            &[
                "query",
                "path",
                file,
                "--library",
                lib.to_str().unwrap(),
                "--json",
                "-k",
                "3",
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("stdout is JSON only")
    }

    fn csv(points: impl Iterator<Item = (f64, f64)>) -> String {
        std::iter::once("x,y\n".to_string())
            .chain(points.map(|(x, y)| format!("{x},{y}\n")))
            .collect()
    }

    #[test]
    fn a_circle_returns_a_crank_an_ellipse_a_trammel_a_segment_a_slider() {
        let dir = tempfile::tempdir().unwrap();
        let tau = std::f64::consts::TAU;
        let circle = csv((0..50).map(|i| {
            let t = tau * i as f64 / 50.0;
            (3.0 + 2.0 * t.cos(), -1.0 + 2.0 * t.sin())
        }));
        let doc = query_json(dir.path(), "circle.csv", &circle);
        let m = &doc["results"][0]["mechanism"];
        assert_eq!(m["type"], "crank", "{doc:#}");
        assert!(
            (m["center"][0].as_f64().unwrap() - 3.0).abs() < 1e-4
                && (m["center"][1].as_f64().unwrap() + 1.0).abs() < 1e-4
        );
        assert!((m["radius"].as_f64().unwrap() - 2.0).abs() < 1e-4);

        let ellipse = csv((0..60).map(|i| {
            let t = tau * i as f64 / 60.0;
            let (x, y) = (3.0 * t.cos(), 1.2 * t.sin());
            (
                1.0 + x * 0.5f64.cos() - y * 0.5f64.sin(),
                2.0 + x * 0.5f64.sin() + y * 0.5f64.cos(),
            )
        }));
        let doc = query_json(dir.path(), "ellipse.csv", &ellipse);
        let m = &doc["results"][0]["mechanism"];
        assert_eq!(m["type"], "trammel", "{doc:#}");
        let axes = [
            m["semi_axes"][0].as_f64().unwrap(),
            m["semi_axes"][1].as_f64().unwrap(),
        ];
        assert!(
            (axes[0] - 3.0).abs() < 1e-3 && (axes[1] - 1.2).abs() < 1e-3,
            "{axes:?}"
        );
        let angle = m["angle"].as_f64().unwrap();
        assert!(
            ((angle - 0.5).rem_euclid(std::f64::consts::PI))
                .min(std::f64::consts::PI - (angle - 0.5).rem_euclid(std::f64::consts::PI))
                < 1e-3
        );

        let segment = csv((0..30).map(|i| (1.0 + 0.1 * i as f64, 2.0 - 0.05 * i as f64)));
        let doc = query_json(dir.path(), "segment.csv", &segment);
        assert_eq!(doc["results"][0]["mechanism"]["type"], "slider");
        assert!(doc["note"].as_str().unwrap().contains("straight line"));
        assert_eq!(doc["results"].as_array().unwrap().len(), 1);
    }

    #[test]
    fn json_follows_the_contract() {
        let dir = tempfile::tempdir().unwrap();
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("library/examples/table6.2-closed.csv"),
        )
        .unwrap();
        let doc = query_json(dir.path(), "task.csv", &text);
        assert_eq!(doc["query"]["kind"], "path");
        assert_eq!(doc["query"]["points"], 100);
        assert_eq!(doc["query"]["closed"], true);
        assert_eq!(doc["descriptor"], "position");
        assert!(
            doc["library"]["entries"].as_u64().unwrap() > 0 && doc["elapsed_ms"].as_f64().is_some()
        );
        let r = &doc["results"][0];
        assert_eq!(r["rank"], 1);
        assert_eq!(r["family"], "four-bar");
        assert!(r["shape_error"].as_f64().is_some() && r["fit_error"].as_f64().unwrap() < 1e-3);
        let m = &r["mechanism"];
        assert_eq!(m["type"], "four-bar");
        for key in [
            "ground",
            "crank",
            "coupler",
            "rocker",
            "coupler_point",
            "grashof",
        ] {
            assert!(!m[key].is_null(), "{key}");
        }
        assert_eq!(r["cognates"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn bad_paths_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let lib = tiny();
        let cases = [
            (
                "same.csv",
                "1,1\n1,1\n1,1\n1,1\n1,1\n1,1\n",
                "all points are equal",
            ),
            ("few.csv", "0,0\n1,0\n1,1\n", "at least 5 points"),
            ("nan.csv", "0,0\n1,0\nNaN,1\n0,1\n0,2\n", "line 3"),
        ];
        for (name, text, expected) in cases {
            write(dir.path(), name, text);
            let out = kinatlas(
                dir.path(),
                &["query", "path", name, "--library", lib.to_str().unwrap()],
            );
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
            assert!(
                stderr.contains(expected) && !stderr.contains("panicked"),
                "{name}: {stderr}"
            );
        }
    }
}

mod library_synthesis {
    use std::path::{Path, PathBuf};

    use kinatlas::library::atlas::Atlas;
    use kinatlas::synth::{library_seeds, synthesize, Start, SynthOptions};

    use super::{kinatlas, synth_json, write};

    use super::tiny_library as tiny;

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
}

mod motion_query {
    use std::path::{Path, PathBuf};

    use serde_json::Value;

    use super::kinatlas;

    use super::tiny_library as tiny;

    fn example(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(name)
    }

    fn query(dir: &Path, args: &[&str]) -> Value {
        let library = tiny().to_str().unwrap();
        let mut all = vec!["query", "motion"];
        all.extend(args);
        all.extend(["--library", library, "--json"]);
        let out = kinatlas(dir, &all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stderr}");
        serde_json::from_slice(&out.stdout).expect("one JSON document")
    }

    fn xy(v: &Value) -> [f64; 2] {
        [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
    }

    /// The DESIGN constraint error, recomputed from the poses and the constraint alone.
    fn recomputed_error(poses: &[[f64; 3]], c: &Value) -> Option<f64> {
        let p = xy(&c["body_point"]);
        let at = |q: &[f64; 3]| {
            let (s, co) = q[2].sin_cos();
            [q[0] + co * p[0] - s * p[1], q[1] + s * p[0] + co * p[1]]
        };
        let origins: Vec<[f64; 2]> = poses.iter().map(|q| [q[0], q[1]]).collect();
        let n = origins.len() as f64;
        let mean = origins
            .iter()
            .fold([0.0, 0.0], |m, o| [m[0] + o[0] / n, m[1] + o[1] / n]);
        let scale = (origins
            .iter()
            .map(|o| (o[0] - mean[0]).powi(2) + (o[1] - mean[1]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let distance: Box<dyn Fn([f64; 2]) -> f64> = match c["family"].as_str()? {
            "circle" => {
                let (m, r) = (xy(&c["center"]), c["radius"].as_f64()?);
                Box::new(move |v| ((v[0] - m[0]).hypot(v[1] - m[1]) - r).abs())
            }
            "arc" => {
                let (m, r, a) = (xy(&c["center"]), c["radius"].as_f64()?, xy(&c["angles"]));
                Box::new(move |v| {
                    let t = (v[1] - m[1]).atan2(v[0] - m[0]);
                    if (t - a[0]).rem_euclid(std::f64::consts::TAU) <= a[1] - a[0] {
                        ((v[0] - m[0]).hypot(v[1] - m[1]) - r).abs()
                    } else {
                        a.iter()
                            .map(|e| (v[0] - m[0] - r * e.cos()).hypot(v[1] - m[1] - r * e.sin()))
                            .fold(f64::INFINITY, f64::min)
                    }
                })
            }
            "line" => {
                let (o, d) = (xy(&c["point"]), xy(&c["direction"]));
                Box::new(move |v| ((v[0] - o[0]) * d[1] - (v[1] - o[1]) * d[0]).abs())
            }
            "ellipse" => {
                // The nearest of many points along the ellipse.
                let (m, ab, g) = (xy(&c["center"]), xy(&c["semi_axes"]), c["angle"].as_f64()?);
                Box::new(move |v| {
                    (0..100_000)
                        .map(|i| {
                            let t = std::f64::consts::TAU * i as f64 / 100_000.0;
                            let (x, y) = (ab[0] * t.cos(), ab[1] * t.sin());
                            let e = [
                                m[0] + g.cos() * x - g.sin() * y,
                                m[1] + g.sin() * x + g.cos() * y,
                            ];
                            (v[0] - e[0]).hypot(v[1] - e[1])
                        })
                        .fold(f64::INFINITY, f64::min)
                })
            }
            _ => return None,
        };
        let sum: f64 = poses.iter().map(|q| distance(at(q)).powi(2)).sum();
        Some((sum / n).sqrt() / scale)
    }

    fn poses_of(file: &Path) -> Vec<[f64; 3]> {
        kinatlas::input::read_poses(file)
            .unwrap()
            .iter()
            .map(|p| [p.x, p.y, p.theta])
            .collect()
    }

    #[test]
    fn chapter_7_6_crank_rocker_gives_its_crank_and_rocker_pins() {
        let dir = tempfile::tempdir().unwrap();
        let file = example("library/examples/ch7.6-crank-rocker-motion.csv");
        let report = query(
            dir.path(),
            &[file.to_str().unwrap(), "--grid", "40", "-k", "5"],
        );
        assert_eq!(report["query"]["poses"], 100);
        assert_eq!(report["query"]["closed"], true);
        let best = &report["results"][0];
        assert_eq!(best["type"], "four-bar", "{best:#}");
        assert!(best["error"].as_f64().unwrap() < 1e-9, "{best:#}");
        let c = &best["constraints"];
        // The crank pin A (body origin) on a circle of radius 2.4 about A0, the rocker pin B
        // on an arc of radius 4.6 about B0.
        assert_eq!(c[0]["family"], "circle");
        assert_eq!(c[1]["family"], "arc");
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-6;
        assert!(
            close(xy(&c[0]["body_point"]), [0.0, 0.0]) && close(xy(&c[0]["center"]), [0.0, 0.0])
        );
        assert!(
            close(xy(&c[1]["body_point"]), [5.0, 0.0]) && close(xy(&c[1]["center"]), [3.8, 0.0])
        );
        assert!((c[0]["radius"].as_f64().unwrap() - 2.4).abs() < 1e-6);
        assert!((c[1]["radius"].as_f64().unwrap() - 4.6).abs() < 1e-6);
        let m = &best["mechanism"];
        assert!((m["crank"].as_f64().unwrap() - 2.4).abs() < 1e-6);
        assert!((m["coupler"].as_f64().unwrap() - 5.0).abs() < 1e-6);
        assert!((m["rocker"].as_f64().unwrap() - 4.6).abs() < 1e-6);
        assert_eq!(m["grashof"], "crank-rocker");
        let v = &best["verification"];
        assert_eq!(v["branch_changes"], 0);
        assert_eq!(v["unassembled"], 0);
        assert!(v["position_deviation"].as_f64().unwrap() < 1e-9);
        // Both methods agree on the circle point.
        let circle = report["identified"]
            .as_array()
            .unwrap()
            .iter()
            .find(|i| i["family"] == "circle")
            .unwrap();
        assert!(circle["agreement"].as_f64().unwrap() < 1e-6, "{circle:#}");
    }

    #[test]
    fn every_reported_error_is_what_the_poses_give() {
        let dir = tempfile::tempdir().unwrap();
        let file = example("library/examples/ch7.6-crank-rocker-motion.csv");
        let report = query(dir.path(), &[file.to_str().unwrap(), "--grid", "30"]);
        let poses = poses_of(&file);
        let mut checked = 0;
        for r in report["results"].as_array().unwrap() {
            for c in r["constraints"].as_array().unwrap() {
                let Some(e) = recomputed_error(&poses, c) else {
                    continue;
                };
                let reported = c["error"].as_f64().unwrap();
                assert!(
                    (e - reported).abs() <= 1e-6 * e.max(1e-3),
                    "{c:#}: recomputed {e}, reported {reported}"
                );
                checked += 1;
            }
        }
        assert!(checked >= 4, "{checked}");
    }

    /// The DESIGN error of a line constraint, recomputed from the poses and the constraint
    /// alone: RMS over the poses of the gap between the placed body line and its curve's
    /// nearest parallel tangent, over the RMS radius of the origin's path.
    fn recomputed_line_error(poses: &[[f64; 3]], c: &Value) -> f64 {
        let line: Vec<f64> = c["body_line"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let norm = line[0].hypot(line[1]);
        let gaps: Vec<f64> = poses
            .iter()
            .map(|q| {
                // Placed normal m = R(θ) n; offset l + m·d.
                let (s, co) = q[2].sin_cos();
                let m = [
                    (co * line[0] - s * line[1]) / norm,
                    (s * line[0] + co * line[1]) / norm,
                ];
                let offset = line[2] / norm + m[0] * q[0] + m[1] * q[1];
                let (centre, support) = match c["family"].as_str().unwrap() {
                    "point" => (xy(&c["point"]), 0.0),
                    "circle" => (xy(&c["center"]), c["radius"].as_f64().unwrap()),
                    "ellipse" => {
                        let (ab, g) = (xy(&c["semi_axes"]), c["angle"].as_f64().unwrap());
                        let (u, v) = (
                            m[0] * g.cos() + m[1] * g.sin(),
                            -m[0] * g.sin() + m[1] * g.cos(),
                        );
                        (xy(&c["center"]), (ab[0] * u).hypot(ab[1] * v))
                    }
                    other => panic!("unknown line family {other}"),
                };
                ((m[0] * centre[0] + m[1] * centre[1] - offset).abs() - support).abs()
            })
            .collect();
        let n = poses.len() as f64;
        let mean = poses
            .iter()
            .fold([0.0, 0.0], |a, q| [a[0] + q[0] / n, a[1] + q[1] / n]);
        let scale = (poses
            .iter()
            .map(|q| (q[0] - mean[0]).powi(2) + (q[1] - mean[1]).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        (gaps.iter().map(|g| g * g).sum::<f64>() / n).sqrt() / scale
    }

    #[test]
    fn chapter_10_6_lines_and_their_recomputed_errors() {
        let dir = tempfile::tempdir().unwrap();
        let file = example("library/examples/ch10.6-tangent-lines-motion.csv");
        let maps = dir.path().join("maps");
        let report = query(
            dir.path(),
            &[
                file.to_str().unwrap(),
                "--lines",
                "--grid",
                "40",
                "--maps",
                maps.to_str().unwrap(),
            ],
        );
        assert_eq!(report["query"]["poses"], 63);
        assert_eq!(report["query"]["closed"], true);
        let lines = report["lines"]["constraints"].as_array().unwrap();
        let scale = report["query"]["scale"].as_f64().unwrap();
        // The circle's line as its parallel through the centre (2, −3), 1.5 from the
        // chapter's line (−0.8090, 0.5878, 0).
        let top = &lines[0];
        assert_eq!(top["family"], "point", "{top:#}");
        let p = xy(&top["point"]);
        assert!((p[0] - 2.0).hypot(p[1] + 3.0) < 0.005 * scale, "{top:#}");
        let l = xy(&top["body_line"]);
        let offset = top["body_line"][2].as_f64().unwrap();
        assert!((l[0] * -0.8090 + l[1] * 0.5878).abs() > 0.9999, "{top:#}");
        assert!((offset.abs() - 1.5).abs() < 0.005 * scale, "{top:#}");
        assert_eq!(top["generator"]["type"], "swivel-block");
        // The moving x-axis on the chapter's ellipse.
        let ellipse = lines
            .iter()
            .find(|c| {
                c["family"] == "ellipse" && {
                    let b = xy(&c["body_line"]);
                    b[0].abs() < 0.005 && (b[1].abs() - 1.0).abs() < 0.005
                }
            })
            .unwrap_or_else(|| panic!("{lines:#?}"));
        let (c, ab) = (xy(&ellipse["center"]), xy(&ellipse["semi_axes"]));
        assert!(
            (c[0] + 1.5).hypot(c[1] - 1.0) < 0.005 * scale,
            "{ellipse:#}"
        );
        assert!(
            (ab[0] - 2.5).abs() < 0.0125 && (ab[1] - 1.5).abs() < 0.0075,
            "{ellipse:#}"
        );
        assert!(ellipse["rank"].as_u64().unwrap() <= 3, "{ellipse:#}");
        // Every reported line error is what the poses give.
        let poses = poses_of(&file);
        let found = report["lines"]["found"].as_array().unwrap();
        let all = lines.iter().chain(found.iter().map(|f| &f["constraint"]));
        let mut checked = 0;
        for c in all {
            let (e, reported) = (
                recomputed_line_error(&poses, c),
                c["error"].as_f64().unwrap(),
            );
            assert!(
                (e - reported).abs() <= 1e-6 * e.max(1e-3),
                "{c:#}: recomputed {e}, reported {reported}"
            );
            checked += 1;
        }
        assert!(checked >= 6, "{checked}");
        for family in ["point", "circle", "ellipse"] {
            let png = maps.join(format!("line-{family}-position.png"));
            assert_eq!(
                &std::fs::read(&png).unwrap()[1..4],
                b"PNG",
                "{}",
                png.display()
            );
        }
    }

    #[test]
    fn table_8_2_maps_and_best_points() {
        let dir = tempfile::tempdir().unwrap();
        let file = example("library/examples/table8.2-control-positions.csv");
        let maps = dir.path().join("maps");
        let report = query(
            dir.path(),
            &[
                file.to_str().unwrap(),
                "--bspline",
                "100",
                "--region=-6,-3,6,3",
                "--grid",
                "30",
                "--maps",
                maps.to_str().unwrap(),
            ],
        );
        assert_eq!(report["region"], serde_json::json!([-6.0, -3.0, 6.0, 3.0]));
        for family in ["circle", "line", "ellipse"] {
            let png = maps.join(format!("{family}-position.png"));
            let bytes = std::fs::read(&png).unwrap();
            assert_eq!(&bytes[1..4], b"PNG", "{}", png.display());
            let id = report["identified"]
                .as_array()
                .unwrap()
                .iter()
                .find(|i| i["family"] == family)
                .unwrap();
            let best = &id["least_squares"];
            assert!(best["error"].as_f64().unwrap().is_finite(), "{id:#}");
            assert!(id["map"]["alignment_error"].as_f64().unwrap().is_finite());
        }
        assert!(maps.join("best-points.png").exists());
    }

    #[test]
    fn bad_motion_input_is_a_clear_error() {
        let dir = tempfile::tempdir().unwrap();
        let still = super::write(dir.path(), "still.csv", "x,y,theta\n1,2,0\n1,2,0\n1,2,0\n");
        let out = kinatlas(
            dir.path(),
            &[
                "query",
                "motion",
                still.to_str().unwrap(),
                "--library",
                tiny().to_str().unwrap(),
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains("still.csv"),
            "{stderr}"
        );
        let file = example("library/examples/ch7.6-crank-rocker-motion.csv");
        let out = kinatlas(
            dir.path(),
            &[
                "query",
                "motion",
                file.to_str().unwrap(),
                "--region=0,0,1",
                "--library",
                tiny().to_str().unwrap(),
            ],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains("four numbers"),
            "{stderr}"
        );
    }
}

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

/// A document without what changes from run to run: timings and file paths.
fn without_run_details(doc: &mut serde_json::Value) {
    match doc {
        serde_json::Value::Object(map) => {
            for key in ["elapsed_ms", "query_us", "build_seconds", "file"] {
                map.remove(key);
            }
            map.values_mut().for_each(without_run_details);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(without_run_details),
        _ => {}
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
        without_run_details(&mut doc);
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
