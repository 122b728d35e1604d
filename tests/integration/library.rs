//! Building, opening and refusing libraries.

use std::path::Path;

use kinatlas::library::atlas::{reversed_position, Atlas, Directions};
use kinatlas::library::build::{build, build_shard, build_shard_set};
use kinatlas::library::file::LibraryFile;
use kinatlas::library::index::{linear_scan, Neighbour};
use kinatlas::library::preset::Preset;
use kinatlas::library::shard::ShardSpec;
use kinatlas::library::store::StoreError;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::shape::descriptor::DescriptorKind;
use kinatlas::Error;

use crate::common::{kinatlas, tiny_library as tiny};

fn build_tiny(out: &Path, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let preset = Preset::named("tiny").unwrap();
    pool.install(|| build(&preset, out, &|_| {})).unwrap();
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
    let (fa, fb) = (
        LibraryFile::open(&one).unwrap(),
        LibraryFile::open(&two).unwrap(),
    );
    assert_eq!(a.info().entries, b.info().entries);
    for kind in DescriptorKind::ALL {
        assert_eq!(
            a.vectors(kind).unwrap(),
            b.vectors(kind).unwrap(),
            "{kind} descriptors"
        );
        assert_eq!(
            fa.tree_bytes(kind).unwrap(),
            fb.tree_bytes(kind).unwrap(),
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
        let v = kinatlas::library::candidates::index_vectors(&generated, &options).unwrap();
        let range = kinatlas::library::candidates::vector_range(DescriptorKind::Position);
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
        .execute_batch("PRAGMA user_version = 1;")
        .unwrap();
    let e = store_error(&old);
    assert!(matches!(
        e,
        StoreError::IncompatibleVersion { found: 1, .. }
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
    assert!(matches!(damaged, Err(Error::Store(e)) if matches!(*e, StoreError::Corrupt { .. })));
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
        String::from_utf8(kinatlas(dir.path(), &["info", "--library", "t.sqlite"]).stdout).unwrap();
    assert!(
        text.contains("four-bar") && text.contains("format       v4"),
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
    while std::fs::metadata(&partial).map(|m| m.len()).unwrap_or(0) < 1 << 16 {
        assert!(
            start.elapsed().as_secs() < 120,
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

/// Two builds to one destination at once, killed at seeded random moments, 20 times: the
/// destination is always the old library or one complete new one, and a build that cannot
/// take the destination says so.
#[test]
fn concurrent_and_killed_builds_leave_the_old_library_or_one_complete_new_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("lib.sqlite");
    let mut preset = Preset::named("tiny").unwrap();
    preset.four_bar.as_mut().unwrap().curves = 3000;
    build(&preset, &file, &|_| {}).unwrap();
    let old = Atlas::open(&file).unwrap().info().entries;
    let new = Atlas::open(tiny()).unwrap().info().entries;
    assert_ne!(old, new);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut random = |below: u64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed % below
    };
    let (mut completed, mut refused) = (0, 0);
    for round in 0..20 {
        let start = || {
            std::process::Command::new(env!("CARGO_BIN_EXE_kinatlas"))
                .args(["build", "--preset", "tiny", "--threads", "1", "--out"])
                .arg(&file)
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let mut builds = [start(), start()];
        // Kill none, one or both, each after its own delay.
        let kills = random(4);
        for (i, b) in builds.iter_mut().enumerate() {
            if kills & (1 << i) != 0 {
                std::thread::sleep(std::time::Duration::from_millis(random(1500)));
                let _ = b.kill();
            }
        }
        for b in builds {
            let out = b.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(!stderr.contains("panicked"), "{stderr}");
            match out.status.code() {
                Some(0) => completed += 1,
                Some(1) if stderr.contains("another build is writing") => refused += 1,
                Some(code) => panic!("round {round}: exit {code}: {stderr}"),
                None => {} // killed
            }
        }
        let atlas = Atlas::open(&file).unwrap_or_else(|e| panic!("round {round}: {e}"));
        let entries = atlas.info().entries;
        assert!(
            entries == old || entries == new,
            "round {round}: {entries} entries"
        );
        atlas.load_indexes().unwrap();
    }
    assert!(
        completed > 0 && refused > 0,
        "{completed} completed, {refused} refused"
    );
    // A directory is refused before any work.
    let out = kinatlas(
        dir.path(),
        &[
            "build",
            "--preset",
            "tiny",
            "--out",
            dir.path().to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("is a directory"),
        "{stderr}"
    );
}

/// A copy of the tiny library with `sql` applied.
fn damaged(dir: &Path, sql: &str) -> std::path::PathBuf {
    let file = dir.join("damaged.sqlite");
    std::fs::copy(tiny(), &file).unwrap();
    let conn = rusqlite::Connection::open(&file).unwrap();
    conn.execute_batch(&format!("PRAGMA foreign_keys = OFF; {sql}"))
        .unwrap();
    file
}

#[test]
fn inconsistent_metadata_is_refused_on_open() {
    let dir = tempfile::tempdir().unwrap();
    for (sql, expected) in [
        (
            "UPDATE meta SET value = '0' WHERE key = 'harmonics'",
            "harmonics",
        ),
        (
            "UPDATE families SET entries = -5 WHERE id = 2",
            "entries is -5",
        ),
        (
            "UPDATE families SET entries = entries + 1 WHERE id = 0",
            "starts at entry",
        ),
        ("DROP TABLE classes", "classes"),
        ("DELETE FROM entries WHERE id > 26000", "does not hold"),
    ] {
        let file = damaged(dir.path(), sql);
        match store_error(&file) {
            StoreError::Corrupt { detail, .. } => {
                assert!(detail.contains(expected), "{sql}: {detail}")
            }
            e => panic!("{sql}: {e}"),
        }
    }
}

#[test]
fn verify_passes_an_intact_library_and_finds_edited_entries() {
    let dir = tempfile::tempdir().unwrap();
    let intact = dir.path().join("intact.sqlite");
    std::fs::copy(tiny(), &intact).unwrap();
    let info = |file: &Path| {
        let out = kinatlas(
            dir.path(),
            &["info", "--json", "--library", file.to_str().unwrap()],
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["verified"].clone()
    };
    assert_eq!(info(&intact), false);
    let out = kinatlas(
        dir.path(),
        &["verify", "--json", "--library", intact.to_str().unwrap()],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["ok"], true);
    assert!(report["sampled"].as_u64().unwrap() > 200);
    assert_eq!(info(&intact), true);

    // Parameters of a four-bar entry edited to another valid linkage: only verify sees it.
    let file = damaged(
        dir.path(),
        "UPDATE entries SET params = (SELECT params FROM entries WHERE id = 20001) WHERE id = 20000",
    );
    let file = file.to_str().unwrap();
    let sampled = kinatlas(
        dir.path(),
        &["verify", "--library", file, "--sample", "1000000"],
    );
    assert_eq!(sampled.status.code(), Some(1));
    let stdout = String::from_utf8_lossy(&sampled.stdout);
    assert!(
        stdout.contains("FAILED") && stdout.contains("entry 20000"),
        "{stdout}"
    );
    assert!(String::from_utf8_lossy(&sampled.stderr).contains("the library is damaged"));
}

/// The tiny preset as a 4-shard set, built once per test binary: its manifest.
fn tiny_set() -> &'static Path {
    static SET: std::sync::OnceLock<(tempfile::TempDir, std::path::PathBuf)> =
        std::sync::OnceLock::new();
    let (_, file) = SET.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("tiny-set.toml");
        let preset = Preset::named("tiny").unwrap();
        build_shard_set(&preset, 4, &file, &|_| {}).unwrap();
        (dir, file)
    });
    file
}

#[test]
fn shards_union_equals_the_single_build() {
    let (single, set) = (
        Atlas::open(tiny()).unwrap(),
        Atlas::open(tiny_set()).unwrap(),
    );
    assert_eq!(set.shards().len(), 4);
    assert_eq!(set.info().entries, single.info().entries);
    let families = |a: &Atlas| -> Vec<(String, usize, u32)> {
        a.info()
            .families
            .iter()
            .map(|f| (f.name.clone(), f.entries, f.first_entry))
            .collect()
    };
    assert_eq!(families(&set), families(&single));
    for kind in DescriptorKind::ALL {
        assert_eq!(
            set.vectors(kind).unwrap(),
            single.vectors(kind).unwrap(),
            "{kind}"
        );
        assert_eq!(
            set.family_vectors(kind).unwrap(),
            single.family_vectors(kind).unwrap(),
            "{kind} families"
        );
    }
    for id in 0..single.info().entries as u32 {
        assert_eq!(
            set.entry(id).unwrap(),
            single.entry(id).unwrap(),
            "entry {id}"
        );
    }
    let past = single.info().entries as u32;
    assert!(set.entry(past).is_err() && single.entry(past).is_err());
    // Fetched in one batch per shard, unknown ids left out, in the order asked.
    let ids: Vec<u32> = (0..past + 3).rev().step_by(97).collect();
    let batch = set.entries(&ids);
    let one_by_one: Vec<_> = ids.iter().filter_map(|&id| single.entry(id).ok()).collect();
    assert_eq!(batch, one_by_one);
    assert_eq!(batch.len(), ids.len() - 1);
    // The shards' ranges chain and each holds a quarter of the estimate.
    let mut next = 0;
    for s in set.shards() {
        let part = s.info().shard.clone().unwrap();
        assert_eq!(part.first, next);
        assert!(part.end > part.first);
        next = part.end;
    }
    assert_eq!(next as usize, single.info().entries);
}

#[test]
fn a_shard_built_alone_equals_that_shard_of_the_set() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("two.sqlite");
    let preset = Preset::named("tiny").unwrap();
    let summary = build_shard(&preset, ShardSpec::new(2, 4).unwrap(), None, &out, &|_| {}).unwrap();
    let alone = LibraryFile::open(&out).unwrap();
    let set = Atlas::open(tiny_set()).unwrap();
    let of_set = &set.shards()[1];
    assert_eq!(alone.info().shard, of_set.info().shard);
    assert_eq!(summary.shard, of_set.info().shard);
    for kind in DescriptorKind::ALL {
        assert_eq!(alone.vectors(kind).unwrap(), of_set.vectors(kind).unwrap());
    }
    // A lone shard is not a library: its set's manifest is.
    let err = Atlas::open(&out).err().unwrap().to_string();
    assert!(
        err.contains("shard 2 of 4") && err.contains("manifest"),
        "{err}"
    );
}

#[test]
fn nearest_and_candidates_over_the_set_equal_the_single_file() {
    let (single, set) = (
        Atlas::open(tiny()).unwrap(),
        Atlas::open(tiny_set()).unwrap(),
    );
    for kind in DescriptorKind::ALL {
        let vectors = single.vectors(kind).unwrap();
        let d = kinatlas::library::index::dims(kind);
        for q in (0..single.info().entries).step_by(389) {
            let query = &vectors[q * d..(q + 1) * d];
            for k in [1, 8, 40] {
                let a = single.nearest(kind, query, k).unwrap();
                assert_eq!(set.nearest(kind, query, k).unwrap(), a, "{kind} {q} {k}");
                assert_eq!(a, linear_scan(kind, &vectors, query, k), "{kind} {q} {k}");
                for directions in [Directions::Each, Directions::Nearer] {
                    assert_eq!(
                        set.candidates(kind, query, k, directions, 3, None).unwrap(),
                        single
                            .candidates(kind, query, k, directions, 3, None)
                            .unwrap()
                    );
                }
            }
        }
    }
}

#[test]
fn the_nearer_direction_is_the_scan_of_both_directions_merged() {
    let (single, set) = (
        Atlas::open(tiny()).unwrap(),
        Atlas::open(tiny_set()).unwrap(),
    );
    let kind = DescriptorKind::Position;
    let vectors = single.vectors(kind).unwrap();
    let (d, n) = (kinatlas::library::index::dims(kind), single.info().entries);
    let mut rng = SplitMix64::new(17);
    // Entries' own vectors, their reverses (the far direction given first) and perturbed
    // vectors.
    let mut queries: Vec<Vec<f32>> = Vec::new();
    for q in (0..n).step_by(211) {
        let v = vectors[q * d..(q + 1) * d].to_vec();
        let noisy = v
            .iter()
            .map(|x| x + rng.range(-0.05, 0.05) as f32)
            .collect();
        queries.extend([reversed_position(&v), noisy, v]);
    }
    for k in [1, 2, 9] {
        let expected: Vec<Vec<Neighbour>> = queries
            .iter()
            .map(|q| {
                // An entry among the merged first k is among the first k of its nearer way.
                let mut both = linear_scan(kind, &vectors, q, k);
                both.extend(linear_scan(kind, &vectors, &reversed_position(q), k));
                both.sort_by(|a, b| {
                    a.distance
                        .total_cmp(&b.distance)
                        .then(a.entry.cmp(&b.entry))
                });
                let mut seen = std::collections::HashSet::new();
                both.retain(|x| seen.insert(x.entry));
                both.truncate(k);
                both
            })
            .collect();
        assert_eq!(
            single.nearest_either_way(kind, &queries, k).unwrap(),
            expected,
            "k {k}"
        );
        assert_eq!(
            set.nearest_either_way(kind, &queries, k).unwrap(),
            expected,
            "k {k}"
        );
    }
}

#[test]
fn bad_shard_sets_are_clear_errors() {
    let set = tiny_set();
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(set).unwrap();
    let files: Vec<std::path::PathBuf> = (1..=4)
        .map(|i| set.with_file_name(format!("tiny-set.shard-{i}-of-4.sqlite")))
        .collect();
    let manifest = |name: &str, shards: &[&Path], preset: Option<&str>| {
        let list: Vec<String> = shards
            .iter()
            .map(|p| format!("{:?}", p.to_str().unwrap()))
            .collect();
        let mut body = text
            .lines()
            .filter(|l| !l.starts_with("shards"))
            .collect::<Vec<_>>()
            .join("\n");
        if let Some(p) = preset {
            body = body.replace("preset = \"tiny\"", &format!("preset = \"{p}\""));
        }
        let path = dir.path().join(name);
        std::fs::write(&path, format!("{body}\nshards = [{}]\n", list.join(", "))).unwrap();
        path
    };
    let error = |path: &Path| -> String {
        match Atlas::open(path) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{} opened", path.display()),
        }
    };
    let f: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
    // The manifest as written opens.
    assert!(Atlas::open(&manifest("ok.toml", &f, None)).is_ok());
    let missing = error(&manifest("missing.toml", &f[..3], None));
    assert!(missing.contains("shard 4 of 4 is missing"), "{missing}");
    let twice = error(&manifest("twice.toml", &[f[0], f[1], f[1], f[3]], None));
    assert!(twice.contains("listed twice"), "{twice}");
    // A copy of shard 2 under another name: two files that are both shard 2.
    let copy = dir.path().join("copy.sqlite");
    std::fs::copy(f[1], &copy).unwrap();
    let dup = error(&manifest("dup.toml", &[f[0], f[1], &copy, f[3]], None));
    assert!(
        dup.contains("are both shard 2 of 4") && dup.contains("copy.sqlite"),
        "{dup}"
    );
    let other = error(&manifest("other.toml", &f, Some("default")));
    assert!(
        other.contains("preset `tiny`") && other.contains("the manifest's is `default`"),
        "{other}"
    );
    let absent = dir.path().join("absent.sqlite");
    let gone = error(&manifest("gone.toml", &[f[0], f[1], f[2], &absent], None));
    assert!(
        gone.contains("absent.sqlite") && gone.contains("no library there"),
        "{gone}"
    );
    let garbage = dir.path().join("garbage.sqlite");
    std::fs::write(&garbage, "not a library at all").unwrap();
    let bad = error(&manifest(
        "garbage.toml",
        &[f[0], f[1], f[2], &garbage],
        None,
    ));
    assert!(
        bad.contains("garbage.sqlite") && bad.contains("not a kinatlas library"),
        "{bad}"
    );
    // Overlapping ranges: shards of 4 and of another split cannot mix, and a 2-shard set's
    // first half overlaps the 4-shard set's second shard.
    let half = dir.path().join("half.sqlite");
    build_shard(
        &Preset::named("tiny").unwrap(),
        ShardSpec::new(1, 2).unwrap(),
        None,
        &half,
        &|_| {},
    )
    .unwrap();
    let mixed = error(&manifest("mixed.toml", &[f[0], &half, f[2], f[3]], None));
    assert!(
        mixed.contains("half.sqlite") && mixed.contains("of 2"),
        "{mixed}"
    );
    let err = kinatlas::library::shard_set::combine(
        Path::new("x.toml"),
        None,
        &[
            LibraryFile::open(f[0]).unwrap().info(),
            &{
                let mut i = LibraryFile::open(f[1]).unwrap().info().clone();
                if let Some(s) = i.shard.as_mut() {
                    s.first -= 1;
                }
                i
            },
            LibraryFile::open(f[2]).unwrap().info(),
            LibraryFile::open(f[3]).unwrap().info(),
        ],
    )
    .err()
    .unwrap()
    .to_string();
    assert!(err.contains("overlaps"), "{err}");
    let broken = dir.path().join("broken.toml");
    std::fs::write(
        &broken,
        "format = \"kinatlas-shard-set-1\"\nshards = [1, 2\n",
    )
    .unwrap();
    let e = error(&broken);
    assert!(
        e.contains("broken.toml") && e.contains("not a shard-set manifest"),
        "{e}"
    );
}

#[test]
fn the_cli_builds_writes_and_opens_shard_sets() {
    let dir = tempfile::tempdir().unwrap();
    for (i, bad) in ["0/4", "5/4", "x", "1/5000"].iter().enumerate() {
        let out = kinatlas(
            dir.path(),
            &[
                "build",
                "--preset",
                "tiny",
                "--shard",
                bad,
                "--out",
                &format!("b{i}.sqlite"),
            ],
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("shard") && !err.contains("panicked"),
            "{err}"
        );
    }
    for i in 1..=2 {
        let spec = format!("{i}/2");
        let out = kinatlas(
            dir.path(),
            &[
                "build",
                "--preset",
                "tiny",
                "--shard",
                &spec,
                "--out",
                &format!("s{i}.sqlite"),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = kinatlas(
        dir.path(),
        &[
            "shards",
            "write",
            "--out",
            "set.toml",
            "s2.sqlite",
            "s1.sqlite",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("set.toml")).unwrap();
    assert!(
        text.contains("shards = [\"s1.sqlite\", \"s2.sqlite\"]"),
        "{text}"
    );
    let out = kinatlas(dir.path(), &["info", "--library", "set.toml", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let single = Atlas::open(tiny()).unwrap();
    assert_eq!(info["entries"].as_u64(), Some(single.info().entries as u64));
    assert_eq!(info["shards"].as_array().map(|a| a.len()), Some(2));
    let out = kinatlas(
        dir.path(),
        &["verify", "--library", "set.toml", "--sample", "20"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = kinatlas(
        dir.path(),
        &["shards", "write", "--out", "one.toml", "s1.sqlite"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("shard 2 of 2 is missing"),
        "{err}"
    );
}

/// The error opening `path` and loading every tree, as text.
fn open_error(path: &Path) -> String {
    match Atlas::open(path).and_then(|a| a.load_indexes().map(|_| a)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{} opened", path.display()),
    }
}

#[test]
fn trees_in_another_kinds_slot_are_refused_even_with_their_checksums() {
    let dir = tempfile::tempdir().unwrap();
    // Two kinds of one dimension swapped, each with its own checksum.
    let swapped = damaged(
        dir.path(),
        "CREATE TEMP TABLE t AS SELECT kind, tree, checksum FROM indexes WHERE scope = 'all';
         UPDATE indexes SET
           tree = (SELECT tree FROM t WHERE kind = 'curvature'),
           checksum = (SELECT checksum FROM t WHERE kind = 'curvature')
         WHERE kind = 'centroid-distance' AND scope = 'all';
         UPDATE indexes SET
           tree = (SELECT tree FROM t WHERE kind = 'centroid-distance'),
           checksum = (SELECT checksum FROM t WHERE kind = 'centroid-distance')
         WHERE kind = 'curvature' AND scope = 'all';",
    );
    let e = open_error(&swapped);
    assert!(
        e.contains("the centroid-distance index of `all` holds the curvature tree of `all`")
            && e.contains("the library is damaged"),
        "{e}"
    );
    // A tree of another dimension in the cumulative-angle slot, its row's dimension and
    // checksum made to match.
    let dims = damaged(
        dir.path(),
        "UPDATE indexes SET
           tree = (SELECT tree FROM indexes WHERE kind = 'position' AND scope = 'all'),
           checksum = (SELECT checksum FROM indexes WHERE kind = 'position' AND scope = 'all')
         WHERE kind = 'cumulative-angle' AND scope = 'all';",
    );
    let e = open_error(&dims);
    assert!(
        e.contains(
            "the cumulative-angle index of `all` holds the position tree of `all` (10 dimensions"
        ),
        "{e}"
    );
    // A family's own tree in the whole library's slot.
    let scope = damaged(
        dir.path(),
        "UPDATE indexes SET
           tree = (SELECT tree FROM indexes WHERE kind = 'position' AND scope = 'ellipse'),
           checksum = (SELECT checksum FROM indexes WHERE kind = 'position' AND scope = 'ellipse')
         WHERE kind = 'position' AND scope = 'all';",
    );
    let e = open_error(&scope);
    assert!(e.contains("holds the position tree of `ellipse`"), "{e}");
    // A query is refused, never answered from the wrong tree.
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "path",
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/library/examples/table6.2-closed.csv"
            ),
            "--library",
            scope.to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() == Some(1) && stderr.contains("holds the position tree of `ellipse`"),
        "{stderr}"
    );
}

/// The yield table of every family of `preset`, merged.
fn yields_of(preset: &Preset) -> kinatlas::library::yields::YieldTable {
    use kinatlas::library::yields::{count_yields, YieldCount, YieldTable};
    let tables = preset
        .families()
        .iter()
        .map(|f| {
            count_yields(
                preset,
                &YieldCount::parse(f.kind().name()).unwrap(),
                &|_| {},
            )
            .unwrap()
        })
        .collect();
    YieldTable::merge(preset, tables).unwrap()
}

#[test]
fn a_shard_built_from_a_doctored_yield_table_is_refused() {
    let preset = Preset::named("tiny").unwrap();
    let set = tiny_set();
    let files: Vec<std::path::PathBuf> = (1..=4)
        .map(|i| set.with_file_name(format!("tiny-set.shard-{i}-of-4.sqlite")))
        .collect();
    let mut table = yields_of(&preset);
    // One count changed, in a block before shard 4's first entry.
    let run = table
        .runs
        .iter_mut()
        .find(|r| r.family == "four-bar-portion")
        .unwrap();
    run.entries[0] += 1;
    let dir = tempfile::tempdir().unwrap();
    let doctored = dir.path().join("doctored-4.sqlite");
    build_shard(
        &preset,
        ShardSpec::new(4, 4).unwrap(),
        Some(&table),
        &doctored,
        &|_| {},
    )
    .unwrap();
    // Its entries are shifted: its first id holds another entry than the set's shard 4.
    let (good, bad) = (
        LibraryFile::open(&files[3]).unwrap(),
        LibraryFile::open(&doctored).unwrap(),
    );
    let first = good.info().shard.as_ref().unwrap().first;
    assert_ne!(
        good.entry(first).unwrap().params,
        bad.entry(first).unwrap().params
    );
    let listed = [
        files[0].clone(),
        files[1].clone(),
        files[2].clone(),
        doctored.clone(),
    ];
    let manifest = dir.path().join("doctored.toml");
    let e = kinatlas::library::shard_set::write_manifest(&manifest, &listed)
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(
        e.contains("doctored-4.sqlite") && e.contains("does not follow on from"),
        "{e}"
    );
    assert!(!manifest.exists());
    // The CLI refuses it; a manifest written by hand is refused on open and by `verify`.
    let args: Vec<&str> = ["shards", "write", "--out", "cli.toml"]
        .into_iter()
        .chain(listed.iter().map(|p| p.to_str().unwrap()))
        .collect();
    let out = kinatlas(dir.path(), &args);
    assert!(
        out.status.code() == Some(1)
            && String::from_utf8_lossy(&out.stderr).contains("does not follow on from"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(set)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with("shards"))
        .collect::<Vec<_>>()
        .join("\n");
    let list: Vec<String> = listed
        .iter()
        .map(|p| format!("{:?}", p.to_str().unwrap()))
        .collect();
    std::fs::write(
        &manifest,
        format!("{text}\nshards = [{}]\n", list.join(", ")),
    )
    .unwrap();
    assert!(open_error(&manifest).contains("does not follow on from"));
    let out = kinatlas(
        dir.path(),
        &[
            "verify",
            "--library",
            manifest.to_str().unwrap(),
            "--sample",
            "5",
        ],
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.code() == Some(1) && stdout.contains("does not follow on from"),
        "{stdout}"
    );
}

#[test]
fn a_manifest_of_an_unknown_preset_listing_a_whole_library_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("bogus.toml");
    std::fs::write(
        &manifest,
        format!(
            "format = \"kinatlas-shard-set-1\"\npreset = \"bogus\"\npreset_hash = \"00000000\"\n\
             shards = [{:?}]\n",
            tiny().to_str().unwrap()
        ),
    )
    .unwrap();
    let e = open_error(&manifest);
    assert!(e.contains("is a whole library, not a shard"), "{e}");
    let out = kinatlas(
        dir.path(),
        &[
            "verify",
            "--library",
            manifest.to_str().unwrap(),
            "--sample",
            "0",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
}

#[test]
fn zeroed_parameters_unverify_the_library_and_queries_say_it_looks_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("zeroed.sqlite");
    std::fs::copy(tiny(), &file).unwrap();
    let path = file.to_str().unwrap();
    let verified = || {
        let out = kinatlas(dir.path(), &["info", "--json", "--library", path]);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["verified"].clone()
    };
    assert!(kinatlas(dir.path(), &["verify", "--library", path])
        .status
        .success());
    assert_eq!(verified(), true);
    // Every four-bar's parameters zeroed in place, the file's size and times kept.
    let before = std::fs::metadata(&file).unwrap();
    let four_bar = LibraryFile::open(&file)
        .unwrap()
        .info()
        .families
        .iter()
        .find(|f| f.name == "four-bar")
        .map(|f| (f.first_entry, f.first_entry + f.entries as u32))
        .unwrap();
    rusqlite::Connection::open(&file)
        .unwrap()
        .execute(
            "UPDATE entries SET params = zeroblob(length(params)) WHERE id >= ?1 AND id < ?2",
            [four_bar.0, four_bar.1],
        )
        .unwrap();
    std::fs::File::options()
        .write(true)
        .open(&file)
        .unwrap()
        .set_times(
            std::fs::FileTimes::new()
                .set_modified(before.modified().unwrap())
                .set_accessed(before.accessed().unwrap()),
        )
        .unwrap();
    let after = std::fs::metadata(&file).unwrap();
    assert_eq!(
        (after.len(), after.modified().unwrap()),
        (before.len(), before.modified().unwrap())
    );
    assert_eq!(verified(), false);
    let example = |name: &str| format!("{}/library/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "path",
            &example("table6.2-closed.csv"),
            "--library",
            path,
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(report["damaged"].as_u64().unwrap_or(0) > 0, "{report}");
    let note = report["note"].as_str().unwrap_or_default();
    assert!(
        note.contains("the library looks damaged; run `kinatlas verify`"),
        "{note}"
    );
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "motion",
            &example("ch7.6-crank-rocker-motion.csv"),
            "--library",
            path,
            "--grid",
            "10",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(report["damaged"].as_u64().unwrap_or(0) > 0, "{report}");
    let notes = report["notes"].to_string();
    assert!(
        notes.contains("the library looks damaged; run `kinatlas verify`"),
        "{notes}"
    );
    // The intact library's answers count nothing damaged.
    let out = kinatlas(
        dir.path(),
        &[
            "query",
            "path",
            &example("table6.2-closed.csv"),
            "--library",
            tiny().to_str().unwrap(),
            "--json",
        ],
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(report.get("damaged").is_none(), "{report}");
}

#[test]
fn an_edited_grashof_class_fails_verify() {
    let dir = tempfile::tempdir().unwrap();
    let first = LibraryFile::open(tiny())
        .unwrap()
        .info()
        .families
        .iter()
        .find(|f| f.name == "four-bar")
        .unwrap()
        .first_entry;
    let file = damaged(
        dir.path(),
        &format!(
            "UPDATE entries SET class = (SELECT id FROM classes WHERE id != \
             (SELECT class FROM entries WHERE id = {first}) LIMIT 1) WHERE id = {first}"
        ),
    );
    let out = kinatlas(
        dir.path(),
        &[
            "verify",
            "--json",
            "--library",
            file.to_str().unwrap(),
            "--sample",
            "0",
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let check = |name: &str| {
        report["checks"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["name"] == name)
            .cloned()
            .unwrap()
    };
    assert_eq!(check("entries checksum")["ok"], false);
    let described = check("entries re-described");
    assert!(
        described["ok"] == false
            && described["detail"]
                .as_str()
                .unwrap()
                .contains(&format!("entry {first}: its class")),
        "{described}"
    );
}

#[test]
fn read_only_libraries_open_and_unreadable_ones_say_why() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("ro");
    std::fs::create_dir(&folder).unwrap();
    let file = folder.join("lib.sqlite");
    std::fs::copy(tiny(), &file).unwrap();
    let set = |p: &Path, mode: u32| {
        std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap()
    };
    set(&file, 0o444);
    set(&folder, 0o555);
    let atlas = Atlas::open(&file).unwrap();
    assert!(atlas.load_indexes().unwrap() > 4);
    let out = kinatlas(dir.path(), &["info", "--library", file.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // No read permission (a test run as root reads anyway).
    set(&file, 0o000);
    if std::fs::File::open(&file).is_err() {
        let e = open_error(&file);
        assert!(
            e.contains("cannot read the library: permission denied") && !e.contains("damaged"),
            "{e}"
        );
    }
    set(&file, 0o644);
    set(&folder, 0o755);
}

#[test]
fn a_journal_beside_a_library_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("lib.sqlite");
    std::fs::copy(tiny(), &file).unwrap();
    let journal = dir.path().join("lib.sqlite-journal");
    // A journal whose header was zeroed is no hot journal: SQLite would ignore it.
    std::fs::write(&journal, vec![0u8; 4096]).unwrap();
    assert!(Atlas::open(&file).is_ok());
    std::fs::write(&journal, b"garbage, not a journal at all".repeat(100)).unwrap();
    match Atlas::open(&file) {
        Err(Error::Store(e)) => {
            let text = e.to_string();
            assert!(
                matches!(*e, StoreError::Unreadable { .. })
                    && text.contains("lib.sqlite-journal")
                    && text.contains("rollback journal")
                    && !text.contains("damaged"),
                "{text}"
            );
        }
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("opened beside a hot journal"),
    }
}

#[test]
fn manifests_naming_what_is_not_a_shard_say_what_it_is() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = |name: &str, shard: &str| {
        let path = dir.path().join(name);
        std::fs::write(
            &path,
            format!(
                "format = \"kinatlas-shard-set-1\"\npreset = \"tiny\"\npreset_hash = \"00000000\"\n\
                 shards = [{shard:?}]\n"
            ),
        )
        .unwrap();
        path
    };
    let fifo = dir.path().join("fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let inner = manifest("inner.toml", "absent.sqlite");
    for (name, shard, expected) in [
        (
            "passwd.toml",
            "/etc/passwd",
            "/etc/passwd: not a kinatlas library (not an SQLite database)",
        ),
        ("fifo.toml", fifo.to_str().unwrap(), "not a regular file"),
        (
            "missing.toml",
            "absent.sqlite",
            "absent.sqlite: no library there",
        ),
        (
            "outer.toml",
            inner.to_str().unwrap(),
            "is a shard-set manifest itself",
        ),
    ] {
        let e = open_error(&manifest(name, shard));
        assert!(
            e.contains(expected) && !e.contains("damaged"),
            "{name}: {e}"
        );
    }
    // A FIFO named as the library itself is refused without being opened.
    let e = open_error(&fifo);
    assert!(e.contains("not a regular file"), "{e}");
    // A manifest past the 1 MiB limit is called too large.
    let big = dir.path().join("big.toml");
    let mut text = std::fs::read_to_string(&inner).unwrap();
    text.push_str(&"# padding\n".repeat(110_000));
    std::fs::write(&big, text).unwrap();
    let e = open_error(&big);
    assert!(
        e.contains("big.toml") && e.contains("a shard-set manifest is at most 1048576 bytes"),
        "{e}"
    );
}

/// The shard files of the tiny set, copied into `dir`.
fn copied_shards(dir: &Path) -> Vec<std::path::PathBuf> {
    let set = tiny_set();
    let manifest = kinatlas::library::shard_set::Manifest::read(set).unwrap();
    manifest
        .files(set)
        .iter()
        .map(|f| {
            let copy = dir.join(f.file_name().unwrap());
            std::fs::copy(f, &copy).unwrap();
            copy
        })
        .collect()
}

#[test]
fn shards_write_never_replaces_its_own_shard_or_what_a_link_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shards = copied_shards(d);
    let names: Vec<String> = shards
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let first = std::fs::read(&shards[0]).unwrap();
    let run = |out: &str| {
        let mut args = vec!["shards", "write", "--out", out];
        args.extend(names.iter().map(String::as_str));
        crate::common::kinatlas_within(d, &args, 60)
    };
    // Over one of its inputs, by its name and through a link to it.
    std::os::unix::fs::symlink(&shards[0], d.join("link.toml")).unwrap();
    crate::common::mkfifo(&d.join("fifo.toml"));
    for (out, expected) in [
        (names[0].as_str(), "one of the command's inputs"),
        ("link.toml", "one of the command's inputs"),
        ("fifo.toml", "it is a FIFO"),
    ] {
        let done = run(out);
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(1), "{out}: {stderr}");
        assert!(
            stderr.contains(&format!("refusing to write {out}")) && stderr.contains(expected),
            "{out}: {stderr}"
        );
    }
    assert_eq!(std::fs::read(&shards[0]).unwrap(), first);
    assert!(std::fs::symlink_metadata(d.join("link.toml"))
        .unwrap()
        .file_type()
        .is_symlink());
    // A manifest over a manifest is fine; over a library that is not an input, refused.
    assert!(run("set.toml").status.success());
    assert!(run("set.toml").status.success());
    std::fs::copy(tiny(), d.join("other.sqlite")).unwrap();
    let done = run("other.sqlite");
    assert!(
        String::from_utf8_lossy(&done.stderr).contains("not a shard-set manifest"),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    // A drawing does not replace a library either.
    let task = crate::common::write(d, "path.csv", &crate::common::ellipse_csv(40, true));
    let done = kinatlas(
        d,
        &[
            "query",
            "path",
            task.to_str().unwrap(),
            "--library",
            "set.toml",
            "--svg",
            "other.sqlite",
        ],
    );
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(
        !done.status.success() && stderr.contains("it is a kinatlas library or manifest"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(d.join("other.sqlite")).unwrap(),
        std::fs::read(tiny()).unwrap()
    );
}

#[test]
fn verify_never_writes_its_record_through_a_link_or_over_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let library = d.join("lib.sqlite");
    std::fs::copy(tiny(), &library).unwrap();
    let original = std::fs::read(&library).unwrap();
    let victim = crate::common::write(d, "victim.txt", "not a record\n");
    let record = kinatlas::library::store::record_path(&library);
    let verify = |lib: &str| kinatlas(d, &["verify", "--library", lib, "--sample", "5"]);
    // The record a link to another file: refused before any check, the file untouched.
    std::os::unix::fs::symlink(&victim, &record).unwrap();
    let done = verify("lib.sqlite");
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("refusing to write") && stderr.contains("lib.sqlite.verified"),
        "{stderr}"
    );
    assert!(done.stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "not a record\n");
    // The record the library itself (a hard link): refused, the library intact.
    std::fs::remove_file(&record).unwrap();
    std::fs::hard_link(&library, &record).unwrap();
    let done = verify("lib.sqlite");
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(stderr.contains("one of the command's inputs"), "{stderr}");
    std::fs::remove_file(&record).unwrap();
    assert_eq!(std::fs::read(&library).unwrap(), original);
    // A library reached through a link verifies, its record a new file beside the link.
    std::os::unix::fs::symlink(&library, d.join("link.sqlite")).unwrap();
    let done = verify("link.sqlite");
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let written = std::fs::symlink_metadata(d.join("link.sqlite.verified")).unwrap();
    assert!(written.file_type().is_file());
    assert_eq!(std::fs::read(&library).unwrap(), original);
    assert!(kinatlas::library::store::is_verified(
        &d.join("link.sqlite")
    ));
    assert!(!record.exists());
}

#[test]
fn library_writes_refuse_links_fifos_folders_and_other_kinds() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let preset = Preset::named("tiny").unwrap();
    let victim = crate::common::write(d, "victim.txt", "keep\n");
    std::os::unix::fs::symlink(&victim, d.join("link.sqlite")).unwrap();
    crate::common::mkfifo(&d.join("fifo.toml"));
    let refused = |r: kinatlas::Result<()>, expected: &str| match r {
        Err(e @ Error::Output { .. }) => {
            assert!(e.to_string().contains(expected), "{e}");
        }
        Err(e) => panic!("expected a refusal, got {e}"),
        Ok(()) => panic!("written"),
    };
    let start = std::time::Instant::now();
    refused(
        build(&preset, &d.join("link.sqlite"), &|_| {}).map(|_| ()),
        "symbolic link (to ",
    );
    refused(
        build(&preset, &victim, &|_| {}).map(|_| ()),
        "not a kinatlas library",
    );
    refused(
        build_shard_set(&preset, 2, &d.join("fifo.toml"), &|_| {}).map(|_| ()),
        "FIFO",
    );
    refused(
        build_shard_set(&preset, 2, &victim, &|_| {}).map(|_| ()),
        "not a shard-set manifest",
    );
    // Before any work: no entry was generated.
    assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    let manifest = kinatlas::library::shard_set::Manifest::read(tiny_set()).unwrap();
    refused(manifest.write(&victim), "not a shard-set manifest");
    refused(manifest.write(d), "is a directory");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep\n");
    let mut names: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names, ["fifo.toml", "link.sqlite", "victim.txt"]);
}

#[test]
fn a_manifest_too_large_is_refused_as_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = std::fs::read_to_string(tiny_set()).unwrap();
    text.push_str(&"#".repeat(2 << 20));
    let big = crate::common::write(dir.path(), "big.toml", &text);
    let e = Atlas::open(&big).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("big.toml") && e.contains("a shard-set manifest is at most 1048576 bytes"),
        "{e}"
    );
}

#[test]
fn a_verification_record_that_is_a_fifo_is_no_record_and_never_blocks_info() {
    let dir = tempfile::tempdir().unwrap();
    let library = dir.path().join("t.sqlite");
    std::fs::copy(tiny(), &library).unwrap();
    crate::common::mkfifo(&dir.path().join("t.sqlite.verified"));
    let out = crate::common::kinatlas_within(
        dir.path(),
        &["info", "--library", "t.sqlite", "--json"],
        20,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("\"verified\": false"),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn six_bar_families_are_stored_with_their_own_trees_and_verify() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("six.sqlite");
    let preset = crate::common::tiny_six_bar_preset(300);
    assert_eq!(preset.families().len(), 10);
    build(&preset, &file, &|_| {}).unwrap();
    let atlas = Atlas::open(&file).unwrap();
    let info = atlas.info().clone();
    let all = atlas.vectors(DescriptorKind::Position).unwrap();
    let d = kinatlas::library::index::dims(DescriptorKind::Position);
    for name in ["stephenson-iii", "watt-i"] {
        let family = info.families.iter().find(|f| f.name == name).unwrap();
        assert_eq!(family.entries, 300, "{name}");
        // Each family's own tree finds its own entries, the nearest to an entry being itself.
        let id = family.first_entry + 123;
        let entry = atlas.entry(id).unwrap();
        assert_eq!(entry.family.name(), name);
        let vector = &all[id as usize * d..(id as usize + 1) * d];
        let found = atlas
            .family_nearest(DescriptorKind::Position, name, vector, 3)
            .unwrap();
        assert_eq!(found[0].entry, id, "{name}");
        assert!(found.iter().all(|n| n.entry >= family.first_entry
            && n.entry < family.first_entry + family.entries as u32));
        // The entry is a six-bar whose crank turns fully with both loops away from toggles.
        let kind = entry.family.six_bar().unwrap();
        let six_bar = kinatlas::library::family::six_bar_of(kind, &entry.params).unwrap();
        assert!(six_bar.min_transmission_angle(512).unwrap() >= 19f64.to_radians());
        assert!(
            six_bar
                .to_linkage()
                .unwrap()
                .circuit(256)
                .unwrap()
                .full_rotation
        );
    }
    let report = kinatlas::library::verify::verify(&file, 2000, 1).unwrap();
    assert!(report.ok, "{:?}", report.checks);
}

/// A default library built from another preset than the shipped default (an older one) is
/// rebuilt once on use, and the old file stays whole until the new one is complete; a
/// library `$KINATLAS_LIBRARY` names is the user's own and is used as it is.
#[test]
fn an_outdated_default_library_is_rebuilt_and_a_named_one_is_kept() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let default = data.join(format!(
        "kinatlas/default-v{}.sqlite",
        kinatlas::library::store::FORMAT_VERSION
    ));
    std::fs::create_dir_all(default.parent().unwrap()).unwrap();
    std::fs::copy(tiny(), &default).unwrap();
    let old = std::fs::read(&default).unwrap();
    let task = dir.path().join("circle.csv");
    let mut text = String::from("x,y\n");
    for i in 0..40 {
        let a = std::f64::consts::TAU * i as f64 / 40.0;
        text.push_str(&format!("{},{}\n", a.cos(), a.sin()));
    }
    std::fs::write(&task, text).unwrap();
    let command = || {
        let mut c = Command::new(env!("CARGO_BIN_EXE_kinatlas"));
        c.args(["query", "path", task.to_str().unwrap(), "--json"])
            .env("XDG_DATA_HOME", &data)
            .env_remove("KINATLAS_LIBRARY")
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        c
    };
    // Named: answered from the tiny library, nothing rebuilt.
    let named = command()
        .env("KINATLAS_LIBRARY", &default)
        .output()
        .unwrap();
    assert!(
        named.status.success(),
        "{}",
        String::from_utf8_lossy(&named.stderr)
    );
    assert!(!String::from_utf8_lossy(&named.stderr).contains("rebuilding"));
    // The default path: the rebuild starts; stopped, it leaves the old file as it was.
    let mut child = command().spawn().unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        first.contains("older default preset; rebuilding"),
        "{first}"
    );
    assert!(first.contains(default.to_str().unwrap()), "{first}");
    assert_eq!(std::fs::read(&default).unwrap(), old);
}
