//! Seeded structured fuzzing of everything a user hands kinatlas: task files (CSV and JSON,
//! paths and motions, from well-formed to hostile), option values, and damaged libraries.
//! Each case must end in a clear error or in an answer whose numbers are finite and whose
//! errors re-check; a panic, a non-finite number or a slow case is a failure. Shared by
//! `tools/fuzz.rs` (millions of cases) and the integration tests (a few thousand).
#![allow(dead_code)]

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use kinatlas::identify::constraint_error;
use kinatlas::input::{parse_path, parse_poses};
use kinatlas::mechanism::fit::fit_error;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::query::{
    query_motion, query_path, task_motion, MotionQueryOptions, PathQueryOptions,
};
use kinatlas::report::describe::describe;
use kinatlas::shape::curve::Closure;
use kinatlas::{Atlas, DescriptorOptions, Error};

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

/// Runs `cases` seeded cases against `library` (a small, intact library: the damaged ones
/// are copies of it, written under `scratch`); `query_every` sets how often a parsed task is
/// also queried (queries cost milliseconds, parsing microseconds).
pub fn run(
    cases: usize,
    seed: u64,
    library: &Path,
    scratch: &Path,
    query_every: usize,
    progress: &dyn Fn(&Tally),
) -> Tally {
    let atlas = Atlas::open(library).expect("the fuzzing library opens");
    let bytes = small_library(scratch);
    let mut tally = Tally::default();
    std::panic::set_hook(Box::new(|info| {
        *LAST_PANIC.lock().unwrap_or_else(|e| e.into_inner()) = info.to_string();
    }));
    for i in 0..cases {
        let mut rng = SplitMix64::stream(seed, i as u64);
        let kind = rng.next_u64() % 100;
        let query = query_every > 0 && (rng.next_u64() as usize).is_multiple_of(query_every);
        let (what, started) = (format!("case {i} (seed {seed})"), Instant::now());
        let outcome = catch_unwind(AssertUnwindSafe(|| match kind {
            0..=59 => path_case(&mut rng, &atlas, query, &mut tally),
            60..=89 => motion_case(&mut rng, &atlas, query, &mut tally),
            90..=94 => options_case(&mut rng, &mut tally),
            _ => library_case(&mut rng, &bytes, scratch, query, &mut tally),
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
        if i % 10_000 == 0 {
            progress(&tally);
        }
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
