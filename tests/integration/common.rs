//! What every integration test shares: the built binary, the tiny library, task files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the built `kinatlas` binary in `dir`.
pub fn kinatlas(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_kinatlas"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The tiny preset, built once per test binary.
pub fn tiny_library() -> &'static Path {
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

/// The tiny preset with `curves` curves of each six-bar family beside its four-bars.
pub fn tiny_six_bar_preset(curves: usize) -> kinatlas::library::preset::Preset {
    let (_, tiny) = kinatlas::library::preset::SHIPPED[0];
    let sections = format!(
        "
[stephenson_iii]
curves = {curves}
max_link_ratio = 5.0
coupler_region = [-1.0, -1.5, 2.0, 1.5]
anchor_region = [-1.5, -2.0, 2.5, 2.0]
point_region = [-0.5, -1.0, 1.5, 1.0]
min_transmission_deg = 20.0

[watt_i]
curves = {curves}
max_link_ratio = 5.0
coupler_region = [-1.0, -1.5, 2.0, 1.5]
anchor_region = [0.0, -1.5, 1.5, 1.5]
point_region = [-0.5, -1.0, 1.5, 1.0]
min_transmission_deg = 20.0
"
    );
    kinatlas::library::preset::Preset::from_toml(&format!("{tiny}{sections}"), "six.toml").unwrap()
}

/// [`tiny_six_bar_preset`] with 1,500 curves of each family, built once: the tiny preset
/// itself holds none, so that its answers (the recorded ones) are four-bars' and simpler.
pub fn tiny_six_bar_library() -> &'static Path {
    static LIB: std::sync::OnceLock<(tempfile::TempDir, PathBuf)> = std::sync::OnceLock::new();
    let (_, file) = LIB.get_or_init(|| {
        let preset = tiny_six_bar_preset(1500);
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("tiny-six.sqlite");
        kinatlas::library::build::build(&preset, &file, &|_| {}).unwrap();
        (dir, file)
    });
    file
}

/// Writes `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// An ellipse's points as CSV: the whole loop, or (`closed_gap` false) three fifths of it.
pub fn ellipse_csv(n: usize, closed_gap: bool) -> String {
    let mut s = String::from("x,y\n");
    let count = if closed_gap { n } else { n * 3 / 5 };
    for i in 0..count {
        let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
        s.push_str(&format!("{},{}\n", 3.0 + 2.0 * t.cos(), -1.0 + t.sin()));
    }
    s
}

/// `doc` without the given keys at any depth (what changes from run to run: timings, paths).
pub fn without_keys(doc: &mut serde_json::Value, keys: &[&str]) {
    match doc {
        serde_json::Value::Object(map) => {
            for key in keys {
                map.remove(*key);
            }
            map.values_mut().for_each(|v| without_keys(v, keys));
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(|v| without_keys(v, keys)),
        _ => {}
    }
}

/// Runs the built `kinatlas` binary in `dir` like [`kinatlas`], but fails the test (and
/// kills the process) when it has not ended within `seconds`: a refusal must not block.
pub fn kinatlas_within(dir: &Path, args: &[&str], seconds: u64) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kinatlas"))
        .current_dir(dir)
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
    while child.try_wait().expect("the binary runs").is_none() {
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} still running after {seconds} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().expect("the binary runs")
}

/// A private FIFO at `path` (made with `mkfifo`).
pub fn mkfifo(path: &Path) {
    let made = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(made.success(), "mkfifo {}", path.display());
}
