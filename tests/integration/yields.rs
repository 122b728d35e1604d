//! Yield tables: shards built with one equal those built without; tables of another preset,
//! too short or disagreeing are refused.

use std::path::Path;

use kinatlas::library::build::{build_shard, build_shard_set, shard_file};
use kinatlas::library::file::LibraryFile;
use kinatlas::library::preset::Preset;
use kinatlas::library::shard::{Shard, ShardSpec};
use kinatlas::library::yields::{count_yields, YieldCount, YieldTable, YIELD_BLOCK};
use kinatlas::shape::descriptor::DescriptorKind;

use crate::common::kinatlas;

fn count(preset: &Preset, what: &str) -> YieldTable {
    count_yields(preset, &YieldCount::parse(what).unwrap(), &|_| {}).unwrap()
}

/// Every family of `preset` counted whole, merged.
fn whole_table(preset: &Preset) -> YieldTable {
    let tables = preset
        .families()
        .iter()
        .map(|f| count(preset, f.kind().name()))
        .collect();
    YieldTable::merge(preset, tables).unwrap()
}

fn tiny_table() -> &'static YieldTable {
    static TABLE: std::sync::OnceLock<YieldTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| whole_table(&Preset::named("tiny").unwrap()))
}

/// Two shard files hold the same entries, ids, parameters, vectors and families.
fn assert_same_shard(a: &Path, b: &Path) {
    let (a, b) = (LibraryFile::open(a).unwrap(), LibraryFile::open(b).unwrap());
    let (ia, ib) = (a.info(), b.info());
    assert_eq!(ia.shard, ib.shard);
    assert_eq!(ia.entries, ib.entries);
    let families = |i: &kinatlas::library::info::LibraryInfo| -> Vec<(String, usize, u32)> {
        i.families
            .iter()
            .map(|f| (f.name.clone(), f.entries, f.first_entry))
            .collect()
    };
    assert_eq!(families(ia), families(ib));
    for kind in DescriptorKind::ALL {
        assert_eq!(a.vectors(kind).unwrap(), b.vectors(kind).unwrap(), "{kind}");
        assert_eq!(
            a.family_vectors(kind).unwrap(),
            b.family_vectors(kind).unwrap(),
            "{kind} families"
        );
    }
    let part = ia.shard.clone().unwrap();
    let ids: Vec<u32> = (part.first..part.end).collect();
    assert_eq!(a.entries(&ids).unwrap(), b.entries(&ids).unwrap());
}

#[test]
fn shards_built_with_a_yield_table_equal_those_built_without() {
    let preset = Preset::named("tiny").unwrap();
    let table = tiny_table();
    // The sampled families span several blocks, so that 40 shards start inside them.
    let blocks = |name: &str| {
        table
            .runs
            .iter()
            .find(|r| r.family == name)
            .map_or(0, |r| r.entries.len())
    };
    assert!(blocks("four-bar") > 3 && blocks("four-bar-portion") > 1);
    let dir = tempfile::tempdir().unwrap();
    for n in [1u32, 3, 40] {
        let manifest = dir.path().join(format!("set-{n}.toml"));
        build_shard_set(&preset, n, &manifest, &|_| {}).unwrap();
        for i in 1..=n {
            let out = dir.path().join(format!("yields-{i}-of-{n}.sqlite"));
            let spec = ShardSpec::new(i, n).unwrap();
            let summary = build_shard(&preset, spec, Some(table), &out, &|_| {}).unwrap();
            assert_eq!(summary.shard.as_ref().map(|s| s.index), Some(i));
            assert_same_shard(&out, &shard_file(&manifest, i, n));
        }
    }
}

#[test]
fn partial_counts_merge_into_the_whole_count() {
    let preset = Preset::named("tiny").unwrap();
    let whole = tiny_table();
    let four_bar = whole.runs.iter().find(|r| r.family == "four-bar").unwrap();
    let blocks = four_bar.entries.len();
    // In any order, overlapping where they agree.
    let parts = vec![
        count(&preset, &format!("four-bar:2..{blocks}")),
        count(&preset, "four-bar:0..3"),
    ];
    let merged = YieldTable::merge(&preset, parts).unwrap();
    assert_eq!(merged.runs, vec![four_bar.clone()]);
    // The counted entries reach the target; the blocks before the last do not.
    let target = preset.four_bar.as_ref().unwrap().curves;
    let sum: usize = four_bar.entries.iter().sum();
    assert!(sum >= target && sum - four_bar.entries[blocks - 1] < target);
    // A table round-trips through its JSON.
    let again = YieldTable::from_json(&whole.to_json(), "t.json").unwrap();
    assert_eq!(&again, whole);
}

#[test]
fn foreign_short_and_disagreeing_tables_are_refused() {
    let preset = Preset::named("tiny").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.sqlite");
    let spec = ShardSpec::new(4, 4).unwrap();
    let shard = |table: &YieldTable| {
        build_shard(&preset, spec, Some(table), &out, &|_| {})
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    // Another preset's (the default's circle costs one candidate).
    let default = Preset::named("default").unwrap();
    let foreign = count(&default, "circle");
    let err = shard(&foreign);
    assert!(
        err.contains("is for preset default") && err.contains("not tiny"),
        "{err}"
    );
    assert!(YieldTable::merge(&preset, vec![tiny_table().clone(), foreign]).is_err());
    // Too short: shard 4 of 4 starts among the portions, which are not counted.
    let mut short = tiny_table().clone();
    short.runs.retain(|r| r.family != "four-bar-portion");
    let err = shard(&short);
    assert!(
        err.contains("does not reach entry")
            && err.contains("four-bar-portion blocks 0..0")
            && err.contains("count blocks 0.. too"),
        "{err}"
    );
    // A family counted only in part.
    let mut part = tiny_table().clone();
    if let Some(r) = part.runs.iter_mut().find(|r| r.family == "four-bar") {
        r.entries.truncate(2);
    }
    let err = shard(&part);
    assert!(
        err.contains("four-bar family") && err.contains("count blocks 2.. too"),
        "{err}"
    );
    // Blocks counted twice with different yields.
    let mut wrong = count(&preset, "four-bar:0..2");
    wrong.runs[0].entries[1] += 1;
    let err = YieldTable::merge(&preset, vec![count(&preset, "four-bar:1..3"), wrong])
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
    assert!(err.contains("disagree on four-bar blocks 1..2"), "{err}");
    assert!(!out.exists());
}

#[test]
fn bad_counts_are_clear_errors() {
    let preset = Preset::named("tiny").unwrap();
    for bad in ["four-bar:", "four-bar:1", "four-bar:a..2", "four-bar:-1..2"] {
        let err = YieldCount::parse(bad).err().map(|e| e.to_string());
        assert!(
            err.as_deref()
                .is_some_and(|e| e.contains("expected FAMILY or FAMILY:FIRST..END")),
            "{bad}: {err:?}"
        );
    }
    for (bad, says) in [
        ("four-bar:3..3", "FIRST < END"),
        ("circle:0..2", "<= 1 (the family's blocks of 1024"),
        ("four-bar:0..99999999", "FIRST < END <= 4194304"),
        ("gears", "no family `gears`: its families are circle, arc"),
    ] {
        let what = YieldCount::parse(bad).unwrap();
        let err = count_yields(&preset, &what, &|_| {})
            .err()
            .unwrap()
            .to_string();
        assert!(err.contains(says), "{bad}: {err}");
    }
    assert_eq!(YIELD_BLOCK, 1024);
}

#[test]
fn the_command_line_counts_yields_and_builds_a_shard_with_them() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = kinatlas(dir.path(), args);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        (out.status.success(), text)
    };
    let families = [
        "circle",
        "arc",
        "line",
        "ellipse",
        "parabola",
        "hyperbola",
        "four-bar:0..3",
    ];
    let mut args = vec!["build", "--preset", "tiny", "--out", "a.json"];
    for f in families {
        args.extend(["--count-yields", f]);
    }
    let (ok, text) = run(&args);
    assert!(
        ok && text.contains("four-bar") && text.contains("blocks 0..3"),
        "{text}"
    );
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--count-yields",
        "circle:0..5",
        "--out",
        "b.json",
    ]);
    assert!(!ok && text.contains("FIRST < END <="), "{text}");
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--count-yields",
        "four-bar",
        "--count-yields",
        "four-bar-portion:0..1",
        "--out",
        "b.json",
        "--json",
    ]);
    assert!(ok && text.contains("\"end_block\": 1"), "{text}");
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--shard",
        "2/4",
        "--yields",
        "a.json",
        "--yields",
        "b.json",
        "--out",
        "s2.sqlite",
    ]);
    assert!(ok && text.contains("shard 2 of 4"), "{text}");
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--shard",
        "2/4",
        "--out",
        "plain.sqlite",
    ]);
    assert!(ok, "{text}");
    assert_same_shard(
        &dir.path().join("s2.sqlite"),
        &dir.path().join("plain.sqlite"),
    );
    // With one block of portions counted, shard 4 cannot start; nor can garbage be read.
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--shard",
        "4/4",
        "--yields",
        "a.json",
        "--yields",
        "b.json",
        "--out",
        "s4.sqlite",
    ]);
    assert!(
        !ok && text.contains("four-bar-portion blocks 0..1") && text.contains("blocks 1.. too"),
        "{text}"
    );
    std::fs::write(dir.path().join("bad.json"), "{\"format\": 3}").unwrap();
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--shard",
        "1/4",
        "--yields",
        "bad.json",
        "--out",
        "s1.sqlite",
    ]);
    assert!(
        !ok && text.contains("bad.json") && text.contains("not a kinatlas yield table"),
        "{text}"
    );
    let (ok, text) = run(&["build", "--preset", "tiny", "--count-yields", "circle"]);
    assert!(!ok && text.contains("--count-yields needs --out"), "{text}");
    // `all` counts every family whole: enough for any shard.
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--count-yields",
        "all",
        "--out",
        "all.json",
    ]);
    assert!(
        ok && text.contains("four-bar-portion") && text.contains("hyperbola"),
        "{text}"
    );
    let (ok, text) = run(&[
        "build",
        "--preset",
        "tiny",
        "--shard",
        "4/4",
        "--yields",
        "all.json",
        "--out",
        "s4.sqlite",
    ]);
    assert!(ok && text.contains("shard 4 of 4"), "{text}");
    let (ok, text) = run(&[
        "build", "--preset", "tiny", "--yields", "a.json", "--out", "x",
    ]);
    assert!(!ok && text.contains("--shard"), "{text}");
}
