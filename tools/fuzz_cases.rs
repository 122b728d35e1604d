//! Seeded structured fuzzing of everything a user hands kinatlas: task files (CSV and JSON,
//! paths and motions, from well-formed to hostile), option values, hulls, separations and
//! 6R syntheses, damaged libraries, shard sets and manifests, and HTTP requests to a live
//! server (bodies and headers).
//! Each case must end in a clear error or in an answer whose numbers are finite and whose
//! errors re-check; a panic, a non-finite number or a slow case is a failure. Shared by
//! `tools/fuzz.rs` (millions of cases) and the integration tests (a few thousand).
#![allow(dead_code)]

use std::net::SocketAddr;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use kinatlas::identify::constraint_error;
use kinatlas::input::{parse_path, parse_poses};
use kinatlas::library::build::build_shard_set;
use kinatlas::library::shard_set::write_manifest;
use kinatlas::library::verify::verify;
use kinatlas::manifold::{synthesize_6r, task_image_curve};
use kinatlas::mechanism::fit::fit_error;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{
    query_motion, query_path, task_motion, MotionQueryOptions, PathQueryOptions,
};
use kinatlas::report::describe::describe;
use kinatlas::shape::curve::Closure;
use kinatlas::task::convexity::{HullRequest, SeparationRequest};
use kinatlas::task::six_r::SixRRequest;
use kinatlas::task::Limits;
use kinatlas::{Atlas, DescriptorOptions, Error, Pose};

/// What a run found.
#[derive(Debug, Default)]
pub struct Tally {
    /// Cases run.
    pub cases: usize,
    /// Task files that parsed.
    pub parsed: usize,
    /// Paths described.
    pub described: usize,
    /// Queries answered (path and motion).
    pub answered: usize,
    /// Damaged libraries tried.
    pub libraries: usize,
    /// Hulls, separations and 6R syntheses tried.
    pub convexity: usize,
    /// Shard sets and manifests tried.
    pub shard_sets: usize,
    /// HTTP requests sent to the live server.
    pub requests: usize,
    /// Clear errors (the expected outcome of most cases).
    pub errors: usize,
    /// Failures: panics, non-finite numbers, errors that do not re-check.
    pub failures: Vec<String>,
    /// The slowest case and its time.
    pub slowest: (Duration, String),
}

/// Where and why the last panic happened (the hook keeps the default message quiet).
static LAST_PANIC: std::sync::Mutex<String> = std::sync::Mutex::new(String::new());

/// Longest a single case may take.
pub const SLOW: Duration = Duration::from_secs(60);

/// Runs the seeded cases numbered `cases` against `library` (a small, intact library: the
/// damaged ones are copies of it, written under `scratch`); `query_every` sets how often a
/// parsed task is also queried (queries cost milliseconds, parsing microseconds).
/// `progress` is called before every case with its number (a case is reproduced alone by
/// its number and the seed).
pub fn run(
    cases: std::ops::Range<usize>,
    seed: u64,
    library: &Path,
    scratch: &Path,
    query_every: usize,
    progress: &dyn Fn(usize, &Tally),
) -> Tally {
    let atlas = Atlas::open(library).expect("the fuzzing library opens");
    let bytes = small_library(scratch);
    let set = small_shard_set(scratch);
    let server = live_server(library);
    let mut tally = Tally::default();
    std::panic::set_hook(Box::new(|info| {
        *LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()) = info.to_string();
    }));
    for i in cases {
        progress(i, &tally);
        let mut rng = SplitMix64::stream(seed, i as u64);
        let kind = rng.next_u64() % 100;
        let query = query_every > 0 && (rng.next_u64() as usize).is_multiple_of(query_every);
        let (what, started) = (format!("case {i} (seed {seed})"), Instant::now());
        let outcome = catch_unwind(AssertUnwindSafe(|| match kind {
            0..=49 => path_case(&mut rng, &atlas, query, &mut tally),
            50..=74 => motion_case(&mut rng, &atlas, query, &mut tally),
            75..=78 => options_case(&mut rng, &mut tally),
            79..=82 => library_case(&mut rng, &bytes, scratch, query, &mut tally),
            83..=88 => convexity_case(&mut rng, query, &mut tally),
            89..=91 => shard_set_case(&mut rng, &set, scratch, query, &mut tally),
            _ => http_case(&mut rng, server, query, &mut tally),
        }));
        let took = started.elapsed();
        match outcome {
            Ok(Ok(())) => {}
            Ok(Err(problem)) => tally.failures.push(format!("{what}: {problem}")),
            Err(_) => {
                let panic = LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()).clone();
                tally.failures.push(format!("{what}: {panic}"));
            }
        }
        if took > tally.slowest.0 {
            tally.slowest = (took, what.clone());
        }
        if took > SLOW {
            tally.failures.push(format!("{what}: took {took:?}"));
        }
        tally.cases += 1;
    }
    let _ = std::panic::take_hook();
    tally
}

type Outcome = Result<(), String>;

/// Counts a kinatlas error as the clear refusal it must be: never an internal one.
fn refused(e: &Error, tally: &mut Tally) -> Outcome {
    tally.errors += 1;
    let message = e.to_string();
    if message.is_empty() || message.contains("panicked") {
        return Err(format!("unclear error: {message:?}"));
    }
    Ok(())
}

/// A number as a user might type it, from ordinary to hostile.
fn number(rng: &mut SplitMix64) -> String {
    let magnitude = [
        1e-300, 1e-60, 1e-12, 1e-3, 1.0, 10.0, 1e3, 1e12, 1e49, 1e60, 1e300,
    ];
    match rng.next_u64() % 40 {
        0 => "NaN".into(),
        1 => "inf".into(),
        2 => "-inf".into(),
        3 => String::new(),
        4 => "abc".into(),
        5 => "1e999".into(),
        6 => "0x10".into(),
        7 => "1,5".into(),
        8 => "0".into(),
        9 => "-0".into(),
        10..=14 => {
            let m = magnitude[(rng.next_u64() % magnitude.len() as u64) as usize];
            format!("{:e}", m * rng.range(-1.0, 1.0))
        }
        _ => format!("{}", rng.range(-10.0, 10.0)),
    }
}

/// Points on a smooth random closed or open curve, at a random scale and place.
fn curve_values(rng: &mut SplitMix64, n: usize, width: usize) -> Vec<Vec<f64>> {
    let scales = [1e-45, 1e-12, 1e-3, 1.0, 1e3, 1e12, 1e45];
    let scale = scales[(rng.next_u64() % scales.len() as u64) as usize];
    let offset = [0.0, 1.0, 1e6, 1e12][(rng.next_u64() % 4) as usize] * scale;
    let (a, b, span) = (
        rng.range(0.2, 2.0),
        rng.range(0.2, 2.0),
        rng.range(0.5, 1.0),
    );
    let repeat = rng.next_u64().is_multiple_of(8);
    (0..n)
        .map(|i| {
            let k = if repeat { i / 2 } else { i };
            let t = std::f64::consts::TAU * span * k as f64 / n.max(1) as f64;
            let mut row = vec![
                offset + scale * (a * t.cos() + 0.3 * (2.0 * t).sin()),
                offset + scale * (b * t.sin()),
            ];
            if width == 3 {
                row.push(0.8 * t.sin() + rng.range(-1e-9, 1e-9));
            }
            row
        })
        .collect()
}

/// A task file's text: a valid CSV or JSON file of a random curve, then a few of its
/// fields replaced by hostile numbers, its rows cut or ragged, or its bytes flipped.
fn task_text(rng: &mut SplitMix64, width: usize) -> String {
    let n = [0, 2, 4, 5, 7, 12, 40, 40, 200, 200][(rng.next_u64() % 10) as usize];
    let rows = curve_values(rng, n, width);
    let mut fields: Vec<Vec<String>> = rows
        .iter()
        .map(|r| r.iter().map(|v| format!("{v}")).collect())
        .collect();
    let edits = if rng.next_u64().is_multiple_of(2) {
        1 + rng.next_u64() % 3
    } else {
        0
    };
    for _ in 0..edits {
        if let Some(row) = fields.get_mut((rng.next_u64() as usize) % n.max(1)) {
            let j = (rng.next_u64() as usize) % width;
            match rng.next_u64() % 4 {
                0 => row.push(number(rng)),
                1 => {
                    row.pop();
                }
                _ => {
                    if let Some(field) = row.get_mut(j) {
                        *field = number(rng);
                    }
                }
            }
        }
    }
    let json = rng.next_u64().is_multiple_of(3);
    let mut text = if json {
        let key = if width == 2 { "points" } else { "poses" };
        let items: Vec<String> = fields
            .iter()
            .map(|r| format!("[{}]", r.join(", ")))
            .collect();
        format!("{{\"{key}\": [{}]}}", items.join(", "))
    } else {
        let header = match (width, rng.next_u64() % 4) {
            (2, 0) => "x,y\n",
            (3, 0) => "x,y,theta\n",
            (3, 1) => "x,y,theta_deg\n",
            (_, 2) => "# a task\n",
            _ => "",
        };
        let body: Vec<String> = fields.iter().map(|r| r.join(",")).collect();
        format!("{header}{}\n", body.join("\n"))
    };
    if rng.next_u64().is_multiple_of(10) {
        text.insert(0, '\u{feff}');
    }
    if rng.next_u64().is_multiple_of(6) && !text.is_empty() {
        let mut bytes = text.into_bytes();
        for _ in 0..1 + rng.next_u64() % 3 {
            let at = (rng.next_u64() as usize) % bytes.len();
            bytes[at] = (rng.next_u64() % 128) as u8;
        }
        text = String::from_utf8_lossy(&bytes).into_owned();
    }
    text
}

/// JSON paths of the numbers a report could not write (serde writes a non-finite number as
/// `null`); `optional` names the keys whose `null` means "absent".
fn nulls(doc: &serde_json::Value, at: &str, optional: &[&str], out: &mut Vec<String>) {
    match doc {
        serde_json::Value::Null => out.push(at.to_string()),
        serde_json::Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                nulls(v, &format!("{at}[{i}]"), optional, out);
            }
        }
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                if !(v.is_null() && optional.contains(&k.as_str())) {
                    nulls(v, &format!("{at}.{k}"), optional, out);
                }
            }
        }
        _ => {}
    }
}

fn finite(doc: &impl serde::Serialize, optional: &[&str]) -> Outcome {
    let value = serde_json::to_value(doc).map_err(|e| format!("unserializable answer: {e}"))?;
    let mut found = Vec::new();
    nulls(&value, "", optional, &mut found);
    match found.first() {
        None => Ok(()),
        Some(first) => Err(format!(
            "{} non-finite numbers, first at {first}",
            found.len()
        )),
    }
}

fn path_case(rng: &mut SplitMix64, atlas: &Atlas, query: bool, tally: &mut Tally) -> Outcome {
    let text = task_text(rng, 2);
    let points = match parse_path(&text, Path::new("fuzz.csv")) {
        Ok(p) => p,
        Err(e) => return refused(&e, tally),
    };
    tally.parsed += 1;
    let closure = Closure::of(
        &points,
        [None, Some(true), Some(false)][(rng.next_u64() % 3) as usize],
    );
    let options = DescriptorOptions {
        samples: [256, 8, 7, 64, 1 << 21][(rng.next_u64() % 5) as usize],
        harmonics: [8, 0, 3, 200][(rng.next_u64() % 4) as usize],
    };
    match describe(&points, closure, &options) {
        Ok(d) => {
            tally.described += 1;
            finite(&d, &[])?;
        }
        Err(e) => refused(&e, tally)?,
    }
    if !query {
        return Ok(());
    }
    let options = PathQueryOptions {
        closed: Some(closure.closed),
        results: [5, 1, 0, 2000][(rng.next_u64() % 4) as usize],
        ..Default::default()
    };
    match query_path(atlas, &points, &options) {
        Ok(report) => {
            tally.answered += 1;
            finite(&report, &[])?;
            for r in &report.results {
                let again = fit_error(&points, &r.mechanism);
                if (again - r.fit_error).abs() > 1e-6 * (1.0 + again) {
                    return Err(format!(
                        "rank {} fit error {} re-checks as {again}",
                        r.rank, r.fit_error
                    ));
                }
            }
            Ok(())
        }
        Err(e) => refused(&e, tally),
    }
}

fn motion_case(rng: &mut SplitMix64, atlas: &Atlas, query: bool, tally: &mut Tally) -> Outcome {
    let text = task_text(rng, 3);
    let poses = match parse_poses(&text, Path::new("fuzz.csv")) {
        Ok(p) => p,
        Err(e) => return refused(&e, tally),
    };
    tally.parsed += 1;
    let bspline =
        [None, None, Some(2), Some(3), Some(40), Some(1 << 40)][(rng.next_u64() % 6) as usize];
    let closed = [None, Some(true), Some(false)][(rng.next_u64() % 3) as usize];
    let motion = match task_motion(poses, closed, bspline) {
        Ok(m) => m,
        Err(e) => return refused(&e, tally),
    };
    if !query {
        return Ok(());
    }
    let options = MotionQueryOptions {
        grid: [6, 1, 10][(rng.next_u64() % 3) as usize],
        results: 3,
        ..Default::default()
    };
    match query_motion(atlas, &motion, &options) {
        Ok(report) => {
            tally.answered += 1;
            finite(&report, &["map", "refined", "least_squares", "agreement"])?;
            let found = report
                .identified
                .iter()
                .flat_map(|i| [&i.refined, &i.least_squares]);
            for c in found.flatten() {
                let again = constraint_error(&motion, c);
                if (again - c.error).abs() > 1e-6 * (1.0 + again) {
                    return Err(format!(
                        "a constraint error {} re-checks as {again}",
                        c.error
                    ));
                }
            }
            Ok(())
        }
        Err(e) => refused(&e, tally),
    }
}

/// Option values straight from hostile integers: each must be refused or accepted by its
/// documented range, never overflow.
fn options_case(rng: &mut SplitMix64, tally: &mut Tally) -> Outcome {
    let hostile = [
        0usize,
        1,
        2,
        3,
        7,
        8,
        1000,
        1001,
        1 << 20,
        (1 << 20) + 1,
        1 << 40,
        usize::MAX,
    ];
    let mut pick = || hostile[(rng.next_u64() % hostile.len() as u64) as usize];
    let checks = [
        PathQueryOptions {
            results: pick(),
            candidates: pick(),
            refined: pick(),
            ..Default::default()
        }
        .validate(),
        MotionQueryOptions {
            grid: pick(),
            results: pick(),
            region: Some([-1.0, -1.0, 1.0, f64::MAX]),
            ..Default::default()
        }
        .validate(),
        DescriptorOptions {
            samples: pick(),
            harmonics: pick(),
        }
        .validate(),
    ];
    for check in checks {
        match check {
            Ok(()) => {}
            Err(e @ (Error::InvalidOption(_) | Error::Option { .. })) => refused(&e, tally)?,
            Err(e) => return Err(format!("an option check failed oddly: {e}")),
        }
    }
    Ok(())
}

/// Every family, few curves: the library damaged copies are made of (small, so that
/// writing one per case stays cheap).
const SMALL_PRESET: &str = "name = \"fuzz\"\ndescription = \"damaged-library cases\"\n\
    [descriptors]\nsamples = 256\nharmonics = 5\n[circle]\n[line]\n\
    [arc]\ncentral_angle_deg = { from = 15.0, to = 345.0, count = 4 }\n\
    [ellipse]\naxis_ratio = { from = 0.1, to = 0.9, count = 4 }\n\
    [four_bar]\ncurves = 300\nmax_link_ratio = 5.0\ncoupler_region = [-1.0, -1.5, 2.0, 1.5]\n\
    sampling = \"halton\"\n";

/// The bytes of a library of [`SMALL_PRESET`], built under `scratch`.
fn small_library(scratch: &Path) -> Vec<u8> {
    let file = scratch.join("small.sqlite");
    let preset = kinatlas::Preset::from_toml(SMALL_PRESET, "fuzz").expect("the preset parses");
    kinatlas::library::build::build(&preset, &file, &|_| {}).expect("the small library builds");
    std::fs::read(&file).expect("the small library reads")
}

/// A copy of the library with a few bytes flipped (or its rows edited): opening and
/// querying it must refuse it clearly or answer finitely, never panic.
fn library_case(
    rng: &mut SplitMix64,
    intact: &[u8],
    scratch: &Path,
    query: bool,
    tally: &mut Tally,
) -> Outcome {
    tally.libraries += 1;
    let file: PathBuf = scratch.join("damaged.sqlite");
    let mut bytes = intact.to_vec();
    let flips = 1 + rng.next_u64() % 8;
    for _ in 0..flips {
        // Half the flips land in the first pages: the header, schema and meta.
        let limit = if rng.next_u64().is_multiple_of(2) {
            65_536 * 4
        } else {
            bytes.len()
        };
        let at = (rng.next_u64() as usize) % limit.min(bytes.len());
        bytes[at] ^= 1 << (rng.next_u64() % 8);
    }
    std::fs::write(&file, &bytes).map_err(|e| format!("scratch: {e}"))?;
    let atlas = match Atlas::open(&file) {
        Ok(a) => a,
        Err(e) => return refused(&e, tally),
    };
    if !query {
        return Ok(());
    }
    let points: Vec<kinatlas::Point> = (0..40)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 40.0;
            kinatlas::Point::new(3.0 * t.cos(), 2.0 * t.sin() + 0.4 * (2.0 * t).cos())
        })
        .collect();
    match query_path(&atlas, &points, &PathQueryOptions::default()) {
        Ok(report) => {
            tally.answered += 1;
            finite(&report, &[])
        }
        Err(e) => refused(&e, tally),
    }
}

/// A number for a JSON request, from ordinary to hostile (JSON has no NaN: a non-finite
/// value becomes `null`).
fn json_number(rng: &mut SplitMix64) -> serde_json::Value {
    let values = [
        0.0, -0.0, 1e-300, 1e-12, 0.5, 1.0, -1.0, 3.5, 7.0, 1e3, 1e12, 1e50, 1e60, 1e300, -1e300,
    ];
    serde_json::json!(values[(rng.next_u64() % values.len() as u64) as usize])
}

/// A count for a JSON request, from ordinary to hostile.
fn json_count(rng: &mut SplitMix64) -> serde_json::Value {
    let counts: [serde_json::Value; 11] = [
        0.into(),
        1.into(),
        2.into(),
        3.into(),
        5.into(),
        12.into(),
        64.into(),
        1000.into(),
        (1u64 << 40).into(),
        u64::MAX.into(),
        (-1).into(),
    ];
    counts[(rng.next_u64() % counts.len() as u64) as usize].clone()
}

/// Parses a random task file's poses; `None` (counted) when it is refused.
fn fuzz_poses(rng: &mut SplitMix64, tally: &mut Tally) -> Result<Option<Vec<Pose>>, String> {
    match parse_poses(&task_text(rng, 3), Path::new("fuzz.csv")) {
        Ok(p) => {
            tally.parsed += 1;
            Ok(Some(p))
        }
        Err(e) => refused(&e, tally).map(|()| None),
    }
}

/// Requests of a kind from hostile JSON options: refused clearly, or accepted.
fn request<R: serde::de::DeserializeOwned + serde::Serialize + Default>(
    options: serde_json::Value,
    tally: &mut Tally,
) -> Result<Option<R>, String> {
    match kinatlas::task::options::<R>(Some(&options)) {
        Ok(r) => Ok(Some(r)),
        Err(e) => refused(&e, tally).map(|()| None),
    }
}

/// A hull, a separation or a 6R synthesis of a random motion with hostile options.
fn convexity_case(rng: &mut SplitMix64, query: bool, tally: &mut Tally) -> Outcome {
    tally.convexity += 1;
    let Some(poses) = fuzz_poses(rng, tally)? else {
        return Ok(());
    };
    let maybe = |rng: &mut SplitMix64, v: serde_json::Value| {
        if rng.next_u64().is_multiple_of(2) {
            v
        } else {
            serde_json::Value::Null
        }
    };
    match rng.next_u64() % 3 {
        0 => {
            let method = ["auto", "naive", "quickhull", "bogus"][(rng.next_u64() % 4) as usize];
            let length = json_number(rng);
            let options = serde_json::json!({ "method": method, "length": maybe(rng, length) });
            let Some(r) = request::<HullRequest>(options, tally)? else {
                return Ok(());
            };
            match r.hull(&poses) {
                Ok(hull) => finite(&hull, &[]),
                Err(e) => refused(&e, tally),
            }
        }
        1 => {
            let arity = [3, 3, 3, 2, 4][(rng.next_u64() % 5) as usize];
            let obstacle: Vec<_> = (0..arity).map(|_| json_number(rng)).collect();
            let (bspline, levels, length) = (json_count(rng), json_count(rng), json_number(rng));
            let tolerance = [1e-4, 1e-2, 0.0, -1.0, 1e-300][(rng.next_u64() % 5) as usize];
            let options = serde_json::json!({
                "obstacle": obstacle,
                "bezier": rng.next_u64().is_multiple_of(2),
                "bspline": maybe(rng, bspline),
                "open": rng.next_u64().is_multiple_of(2),
                "levels": maybe(rng, levels),
                "tolerance": tolerance,
                "length": maybe(rng, length),
            });
            let Some(r) = request::<SeparationRequest>(options, tally)? else {
                return Ok(());
            };
            let found = r
                .obstacle()
                .and_then(|o| Ok((r.motion(&poses)?, o)))
                .and_then(|(m, o)| r.separation(&m, &o));
            match found {
                Ok(found) => finite(&found, &[]),
                Err(e) => refused(&e, tally),
            }
        }
        _ => {
            let (bspline, grid, k) = (json_count(rng), json_count(rng), json_count(rng));
            let check: Vec<Vec<_>> = (0..rng.next_u64() % 2)
                .map(|_| {
                    (0..[6, 6, 5][(rng.next_u64() % 3) as usize])
                        .map(|_| json_number(rng))
                        .collect()
                })
                .collect();
            let options = serde_json::json!({
                "bspline": maybe(rng, bspline),
                // The synthesis costs its grid squared: large grids only now and then.
                "grid": if query { grid } else { 3.into() },
                "k": k,
                "clearance": json_number(rng),
                "check": check,
            });
            let Some(r) = request::<SixRRequest>(options, tally)? else {
                return Ok(());
            };
            let report = r
                .options(&Limits::cli())
                .and_then(|o| Ok((o, r.checked_chains()?)))
                .and_then(|(o, checked)| {
                    let curve = task_image_curve(poses, None, r.bspline)?;
                    synthesize_6r(&curve, &o, &checked)
                });
            match report {
                Ok(report) => finite(&report, &["spread"]),
                Err(e) => refused(&e, tally),
            }
        }
    }
}

/// A shard set of [`SMALL_PRESET`] built under `scratch`: its manifest's text and each
/// shard's name and bytes.
pub struct SmallSet {
    manifest: String,
    shards: Vec<(String, Vec<u8>)>,
}

fn small_shard_set(scratch: &Path) -> SmallSet {
    let dir = scratch.join("set");
    std::fs::create_dir_all(&dir).expect("the set's folder");
    let preset = kinatlas::Preset::from_toml(SMALL_PRESET, "fuzz").expect("the preset parses");
    let manifest = dir.join("set.toml");
    let built = build_shard_set(&preset, 3, &manifest, &|_| {}).expect("the small set builds");
    SmallSet {
        manifest: std::fs::read_to_string(&manifest).expect("the manifest reads"),
        shards: built
            .shards
            .iter()
            .map(|s| {
                let name = s
                    .file
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned();
                (name, std::fs::read(&s.file).expect("a shard reads"))
            })
            .collect(),
    }
}

/// A copy of the shard set, its shards dropped, swapped or damaged and its manifest edited,
/// then opened, queried, verified or listed anew: each refused clearly or answered finitely;
/// an input shard is never overwritten.
fn shard_set_case(
    rng: &mut SplitMix64,
    set: &SmallSet,
    scratch: &Path,
    query: bool,
    tally: &mut Tally,
) -> Outcome {
    tally.shard_sets += 1;
    let dir = scratch.join("case-set");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| format!("scratch: {e}"))?;
    let n = set.shards.len();
    let mut files = Vec::new();
    for (i, (name, bytes)) in set.shards.iter().enumerate() {
        let mut bytes = bytes.clone();
        match rng.next_u64() % 12 {
            0 => continue,
            1 => bytes = set.shards[(i + 1) % n].1.clone(),
            2 | 3 => {
                for _ in 0..1 + rng.next_u64() % 4 {
                    let at = (rng.next_u64() as usize) % bytes.len();
                    bytes[at] ^= 1 << (rng.next_u64() % 8);
                }
            }
            _ => {}
        }
        let file = dir.join(name);
        std::fs::write(&file, &bytes).map_err(|e| format!("scratch: {e}"))?;
        files.push(file);
    }
    let mut manifest = set.manifest.clone();
    match rng.next_u64() % 10 {
        0 => manifest = manifest.replace("preset = \"fuzz\"", "preset = \"bogus\""),
        1 => manifest = manifest.replace(".sqlite\"", ".sqlite\", \"/etc/passwd\""),
        2 => manifest = manifest.replace(".sqlite\"", ".sqlite\", \"set.toml\""),
        3 => manifest = manifest.replace(".sqlite\"", ".sqlite\", \"missing.sqlite\""),
        4 => manifest = manifest.replace("shard-1", "shard-2"),
        5 => manifest.push_str("\nextra = 1\n"),
        6 => {
            let mut bytes = manifest.into_bytes();
            let at = (rng.next_u64() as usize) % bytes.len();
            bytes[at] = (rng.next_u64() % 128) as u8;
            manifest = String::from_utf8_lossy(&bytes).into_owned();
        }
        _ => {}
    }
    let path = dir.join("set.toml");
    std::fs::write(&path, &manifest).map_err(|e| format!("scratch: {e}"))?;
    match rng.next_u64() % 3 {
        0 => match Atlas::open(&path) {
            Ok(atlas) if query => {
                match query_path(&atlas, &ellipse(), &PathQueryOptions::default()) {
                    Ok(report) => {
                        tally.answered += 1;
                        finite(&report, &[])
                    }
                    Err(e) => refused(&e, tally),
                }
            }
            Ok(_) => Ok(()),
            Err(e) => refused(&e, tally),
        },
        1 => {
            // Listed anew, now and then over one of its own inputs.
            let out = match files.first() {
                Some(first) if rng.next_u64().is_multiple_of(4) => first.clone(),
                _ => dir.join("out.toml"),
            };
            let before = std::fs::read(&out).ok();
            match write_manifest(&out, &files) {
                Ok(_) if before.is_some() => Err(format!(
                    "shards write replaced its own input {}",
                    out.display()
                )),
                Ok(_) => Ok(()),
                Err(e) => {
                    if before.is_some() && std::fs::read(&out).ok() != before {
                        return Err(format!("a refused write changed {}", out.display()));
                    }
                    refused(&e, tally)
                }
            }
        }
        _ => {
            let target = match files.first() {
                Some(first) if rng.next_u64().is_multiple_of(2) => first.clone(),
                _ => path,
            };
            match verify(&target, 3, rng.next_u64()) {
                Ok(report) => finite(&report, &[]),
                Err(e) => refused(&e, tally),
            }
        }
    }
}

/// 40 points of a smooth closed curve.
fn ellipse() -> Vec<kinatlas::Point> {
    (0..40)
        .map(|i| {
            let t = std::f64::consts::TAU * i as f64 / 40.0;
            kinatlas::Point::new(3.0 * t.cos(), 2.0 * t.sin() + 0.4 * (2.0 * t).cos())
        })
        .collect()
}

/// A `kinatlas serve` of `library` on a free local port, started once per process.
fn live_server(library: &Path) -> SocketAddr {
    static SERVER: std::sync::OnceLock<SocketAddr> = std::sync::OnceLock::new();
    *SERVER.get_or_init(|| {
        let atlas = Atlas::open(library).expect("the served library opens");
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let limits = Limits {
                timeout: Duration::from_secs(30),
                ..Limits::server()
            };
            let addr = SocketAddr::from(([127, 0, 0, 1], 0));
            let _ = kinatlas::serve::serve(atlas, addr, limits, |a| {
                let _ = tx.send(a);
            });
        });
        rx.recv_timeout(Duration::from_secs(120))
            .expect("the server starts")
    })
}

/// Routes the page and outside tools call, and some no server has.
const ROUTES: [&str; 16] = [
    "/api/query/path",
    "/api/query/motion",
    "/api/synth/fourbar",
    "/api/describe",
    "/api/compare",
    "/api/task/read",
    "/api/motion/point",
    "/api/motion/assemble",
    "/api/motion/frames",
    "/api/mechanism/frames",
    "/api/export/dxf",
    "/api/library",
    "/api/nope",
    "/",
    "/app/../../etc/passwd",
    "/app/app.js",
];

/// Routes whose valid requests answer in microseconds to milliseconds.
const CHEAP: [&str; 6] = [
    "/api/describe",
    "/api/task/read",
    "/api/motion/point",
    "/api/mechanism/frames",
    "/api/export/dxf",
    "/api/library",
];

/// A random JSON body for `route`: a valid request of a random task, then a few of its
/// values replaced by hostile ones, keys added, or its text cut or flipped.
fn http_body(rng: &mut SplitMix64, route: &str) -> Vec<u8> {
    use serde_json::{json, Value};
    let n = [3, 5, 12, 40, 200][(rng.next_u64() % 5) as usize];
    let rows = curve_values(rng, n, 3);
    let points: Vec<Value> = rows.iter().map(|r| json!([r[0], r[1]])).collect();
    let poses: Vec<Value> = rows.iter().map(|r| json!(r)).collect();
    let mechanism = json!({"type": "four_bar", "ground_pivot_a": [0.0, 0.0],
        "ground_pivot_b": [3.0, 0.0], "crank": 1.0, "coupler": 3.0, "rocker": 3.0,
        "point": [0.5, 1.0]});
    let mut body = match route {
        "/api/query/motion" => json!({"poses": poses, "options": {"grid": 4, "k": 3}}),
        "/api/motion/point" | "/api/motion/assemble" | "/api/motion/frames" => json!({
            "poses": poses, "point": [0.3, 0.2], "points": [[0.3, 0.2], [-0.4, 0.1]],
            "result": {"constraints": [{"kind": "line", "point": [0.0, 0.0], "direction": [1.0, 0.0]}]}}),
        "/api/task/read" => json!({"text": "x,y\n0,0\n1,0\n1,1\n0,1\n0.5,1.5\n", "name": "t.csv"}),
        "/api/mechanism/frames" | "/api/export/dxf" => json!({"mechanism": mechanism}),
        "/api/compare" => json!({"options": {"cases": 1, "references": 5}}),
        "/api/describe" => json!({"points": points, "options": {"samples": 64}}),
        _ => json!({"points": points, "options": {"k": 3}}),
    };
    let option_keys = [
        "k",
        "grid",
        "bspline",
        "samples",
        "harmonics",
        "frames",
        "cases",
        "references",
        "closed",
        "open",
        "descriptor",
        "region",
        "maps",
        "lines",
        "noise",
        "kmax",
        "range",
    ];
    for _ in 0..rng.next_u64() % 4 {
        let hostile = match rng.next_u64() % 7 {
            0 => json_count(rng),
            1 => json_number(rng),
            2 => json!("bogus"),
            3 => json!([
                json_number(rng),
                json_number(rng),
                json_number(rng),
                json_number(rng)
            ]),
            4 => json!(true),
            5 => json!({"deep": [[[[1]]]]}),
            _ => Value::Null,
        };
        let key = option_keys[(rng.next_u64() % option_keys.len() as u64) as usize];
        match rng.next_u64() % 4 {
            0 => body[key] = hostile,
            1 if body.get("points").is_some() => body["points"] = hostile,
            _ => {
                if !body.get("options").is_some_and(Value::is_object) {
                    body["options"] = json!({});
                }
                body["options"][key] = hostile;
            }
        }
    }
    let mut bytes = serde_json::to_vec(&body).unwrap_or_default();
    match rng.next_u64() % 12 {
        0 => bytes.truncate((rng.next_u64() as usize) % bytes.len().max(1)),
        1 => {
            let at = (rng.next_u64() as usize) % bytes.len().max(1);
            if let Some(b) = bytes.get_mut(at) {
                *b = rng.next_u64() as u8;
            }
        }
        2 => bytes = format!("[{}]", String::from_utf8_lossy(&bytes)).into_bytes(),
        3 => bytes = "[".repeat(10_000).into_bytes(),
        _ => {}
    }
    bytes
}

/// One HTTP request of hostile method, route, headers and body to the live server: the
/// answer must be a well-formed response, JSON under `/api/`, never an internal error.
fn http_case(rng: &mut SplitMix64, server: SocketAddr, query: bool, tally: &mut Tally) -> Outcome {
    use std::io::{Read, Write};
    tally.requests += 1;
    let route = if query {
        ROUTES[(rng.next_u64() % ROUTES.len() as u64) as usize]
    } else {
        CHEAP[(rng.next_u64() % CHEAP.len() as u64) as usize]
    };
    let method = [
        "POST", "POST", "POST", "POST", "GET", "PUT", "DELETE", "OPTIONS",
    ][(rng.next_u64() % 8) as usize];
    let method = if route == "/api/library" || route == "/" || route.starts_with("/app/") {
        ["GET", "GET", "POST"][(rng.next_u64() % 3) as usize]
    } else {
        method
    };
    let mut body = http_body(rng, route);
    if !query && route != "/api/task/read" && route != "/api/library" {
        // Queries cost milliseconds; most cases only need to reach the checks before them.
        body.truncate(body.len() / 2);
    }
    let port = server.port();
    let host = match rng.next_u64() % 10 {
        0 => "evil.example".to_string(),
        1 => format!("localhost:{port}"),
        _ => format!("127.0.0.1:{port}"),
    };
    let mut head = format!("{method} {route} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n");
    head += match rng.next_u64() % 10 {
        0 => "Content-Type: text/plain\r\n",
        1 => "",
        2 => "Content-Type: application/json; charset=utf-8\r\n",
        _ => "Content-Type: application/json\r\n",
    };
    head += &match rng.next_u64() % 10 {
        0 => "Origin: http://evil.example\r\n".to_string(),
        1 => "Origin: null\r\n".to_string(),
        2 => format!("Origin: http://127.0.0.1:{port}\r\n"),
        _ => String::new(),
    };
    head += &format!("Content-Length: {}\r\n\r\n", body.len());
    let mut stream =
        std::net::TcpStream::connect(server).map_err(|e| format!("cannot connect: {e}"))?;
    stream
        .set_read_timeout(Some(SLOW))
        .map_err(|e| format!("socket: {e}"))?;
    let mut request = head.into_bytes();
    request.extend_from_slice(&body);
    // The server may answer (413, 415) and close before it has read the whole body.
    let _ = stream.write_all(&request);
    let mut response = Vec::new();
    if let Err(e) = stream.read_to_end(&mut response) {
        if response.is_empty() {
            return Err(format!("{method} {route}: no answer: {e}"));
        }
    }
    let text = String::from_utf8_lossy(&response);
    let status: u16 = text
        .strip_prefix("HTTP/1.1 ")
        .and_then(|t| t.get(..3))
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("{method} {route}: not an HTTP answer: {:.80}", text))?;
    let content = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    if status >= 500 && !(status == 503 && content.contains("busy")) {
        return Err(format!("{method} {route}: {status} {content:.200}"));
    }
    if route.starts_with("/api/") && method != "OPTIONS" {
        serde_json::from_str::<serde_json::Value>(content).map_err(|e| {
            format!("{method} {route}: {status} with a body that is not JSON ({e}): {content:.80}")
        })?;
    }
    if status == 200 {
        tally.answered += 1;
    } else {
        tally.errors += 1;
    }
    Ok(())
}
