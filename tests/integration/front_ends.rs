//! One question, one answer: every case of `tests/data/front-ends.json` asked through the
//! command line and through the HTTP API (the task read by the engine's reader over
//! `/api/task/read`) gives the same document; the Python package's tests ask the same
//! table. A bad option is refused by both in the same words, each naming it its own way.

use std::path::Path;

use serde_json::{json, Value};

use crate::common::{kinatlas, tiny_library, without_keys};
use crate::serve::Served;

/// What differs between two runs of one question.
const VOLATILE: [&str; 2] = ["elapsed_ms", "seconds"];

fn table() -> Value {
    let text = include_str!("../data/front-ends.json");
    serde_json::from_str(text).expect("the table is JSON")
}

fn example(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("library/examples")
        .join(name)
}

/// The API route and task key of a command.
fn route(task: &str) -> (&'static str, &'static str) {
    match task {
        "query path" => ("/api/query/path", "path"),
        "query motion" => ("/api/query/motion", "motion"),
        "describe" => ("/api/describe", "path"),
        "synth fourbar" => ("/api/synth/fourbar", "path"),
        other => panic!("no route for {other}"),
    }
}

/// The command line's flags for request options: `k` is `-k`, other keys `--key` with `-`
/// for `_`; `true` is the bare flag, a list is comma-separated.
fn flags(options: &Value) -> Vec<String> {
    let mut args = Vec::new();
    for (key, value) in options.as_object().expect("options are an object") {
        let flag = if key.len() == 1 {
            format!("-{key}")
        } else {
            format!("--{}", key.replace('_', "-"))
        };
        let text = match value {
            Value::Bool(true) => {
                args.push(flag);
                continue;
            }
            Value::Array(items) => items
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(","),
            Value::String(s) => s.clone(),
            v => v.to_string(),
        };
        if key.len() == 1 {
            args.extend([flag, text]);
        } else {
            args.push(format!("{flag}={text}"));
        }
    }
    args
}

/// `kinatlas TASK FILE FLAGS --json`: the document, or the error message.
fn cli(task: &str, file: &Path, options: &Value) -> Result<Value, String> {
    let mut args: Vec<String> = task.split(' ').map(String::from).collect();
    args.push(file.display().to_string());
    args.extend(flags(options));
    args.push("--json".into());
    if task.starts_with("query") {
        args.extend(["--library".into(), tiny_library().display().to_string()]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = kinatlas(Path::new(env!("CARGO_MANIFEST_DIR")), &args);
    if out.status.success() {
        Ok(serde_json::from_slice(&out.stdout).expect("--json prints JSON"))
    } else {
        Err(String::from_utf8_lossy(&out.stderr).to_string())
    }
}

/// The same question over HTTP: the file read by `/api/task/read`, then asked.
fn http(served: &Served, task: &str, file: &Path, options: &Value) -> Result<Value, String> {
    let (route, kind) = route(task);
    let text = std::fs::read_to_string(file).unwrap();
    let name = file.file_name().unwrap().to_str().unwrap();
    let (status, read) = served.post(
        "/api/task/read",
        &json!({"text": text, "name": name, "kind": kind}),
    );
    assert_eq!(status, 200, "{name}: {read}");
    let key = if kind == "path" { "points" } else { "poses" };
    let (status, doc) = served.post(route, &json!({key: read[key], "options": options}));
    match status {
        200 => Ok(doc),
        _ => Err(doc["error"].as_str().unwrap_or_default().to_string()),
    }
}

#[test]
fn every_example_gets_one_answer_from_the_cli_and_the_api() {
    let served = Served::start(tiny_library(), &[]);
    let table = table();
    for case in table["cases"].as_array().unwrap() {
        let task = case["task"].as_str().unwrap();
        let file = example(case["example"].as_str().unwrap());
        let options = &case["options"];
        let what = format!("{task} {} {options}", file.display());
        match (
            cli(task, &file, options),
            http(&served, task, &file, options),
        ) {
            (Ok(mut a), Ok(mut b)) => {
                without_keys(&mut a, &VOLATILE);
                without_keys(&mut b, &VOLATILE);
                assert!(a == b, "{what}: the CLI and the API answer differently");
            }
            (Err(a), Err(b)) => assert!(
                a.contains(b.trim_start_matches("invalid option: ")),
                "{what}: refused differently:\n CLI: {a}\n API: {b}"
            ),
            (a, b) => panic!("{what}: one answers, the other refuses:\n CLI: {a:?}\n API: {b:?}"),
        }
    }
}

#[test]
fn the_theta_deg_examples_read_as_radians_through_the_api() {
    let served = Served::start(tiny_library(), &[]);
    for name in ["ch5-table5.2-positions.csv", "ch4.4-bezier-gripper.csv"] {
        let text = std::fs::read_to_string(example(name)).unwrap();
        let (status, read) = served.post(
            "/api/task/read",
            &json!({"text": text, "name": name, "kind": "motion"}),
        );
        assert_eq!(status, 200, "{read}");
        let poses = kinatlas::input::read_poses(&example(name)).unwrap();
        let given = read["poses"].as_array().unwrap();
        assert_eq!(given.len(), poses.len());
        for (p, q) in poses.iter().zip(given) {
            let theta = q[2].as_f64().unwrap();
            assert!(
                (p.theta - theta).abs() < 1e-15,
                "{name}: {theta} vs {}",
                p.theta
            );
        }
        // The file says degrees: a pose of 30 degrees is 0.5236 rad, not 30.
        assert!(given.iter().all(|q| q[2].as_f64().unwrap().abs() < 7.0));
    }
}

#[test]
fn a_bad_option_is_refused_in_the_same_words_naming_it_each_way() {
    let served = Served::start(tiny_library(), &[]);
    let table = table();
    for case in table["errors"].as_array().unwrap() {
        let task = case["task"].as_str().unwrap();
        let key = case["option"].as_str().unwrap();
        let says = case["says"].as_str().unwrap();
        let options = json!({ key: case["value"] });
        let file = example(if task == "query motion" {
            "ch7.6-crank-rocker-motion.csv"
        } else {
            "table6.2-closed.csv"
        });
        let flag = if key.len() == 1 {
            format!("-{key}")
        } else {
            format!("--{}", key.replace('_', "-"))
        };
        let by_cli = cli(task, &file, &options).expect_err(&format!("{task} {options}"));
        assert!(by_cli.contains(says), "CLI, {options}: {by_cli}");
        assert!(
            by_cli.contains(&flag),
            "CLI, {options}, names {flag}: {by_cli}"
        );
        let by_api = http(&served, task, &file, &options).expect_err(&format!("{options}"));
        assert!(by_api.contains(says), "API, {options}: {by_api}");
        assert!(
            by_api.contains(&format!("{key} ")) && !by_api.contains("--"),
            "API, {options}, names `{key}` and no flag: {by_api}"
        );
    }
}

#[test]
fn the_explorer_draws_the_motion_the_engine_samples() {
    let served = Served::start(tiny_library(), &[]);
    let file = example("table8.2-control-positions.csv");
    let controls = kinatlas::input::read_poses(&file).unwrap();
    let rows: Vec<[f64; 3]> = controls.iter().map(|p| [p.x, p.y, p.theta]).collect();
    let (status, doc) = served.post(
        "/api/motion/point",
        &json!({"poses": rows, "point": [0, 0], "options": {"bspline": 40}}),
    );
    assert_eq!(status, 200, "{doc}");
    let motion = kinatlas::query::task_motion(controls, None, Some(40)).unwrap();
    let drawn: Vec<[f64; 3]> = serde_json::from_value(doc["poses"].clone()).unwrap();
    assert_eq!(drawn.len(), 40);
    for (p, q) in motion.poses().iter().zip(&drawn) {
        assert_eq!([p.x, p.y, p.theta], *q);
    }
}
