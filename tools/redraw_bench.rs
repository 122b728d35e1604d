//! Edit-to-redraw latency of the explorer's editing in real headless Chromium, through
//! `kinatlas serve` on the default library: the Table 6.2 path uploaded on the Path page,
//! its rank-1 four-bar paused, then 200 scripted mouse drags (WebDriver pointer actions,
//! each fixed pivot, moving joint and the traced point in turn, out and back in steps).
//! The page marks every edit it draws: `kinatlas-edit` from the pointer move to the new
//! curve in the drawing, `kinatlas-edit-frame` to the next animation frame after it; their
//! p50, p99 and max are printed (target p50 <= 30 ms).
//!
//! `cargo run --release --example redraw_bench [-- --library FILE --drags N --steps N]`; needs
//! /usr/bin/chromium and /usr/bin/chromedriver.

mod common;

use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use clap::Parser;
use common::{quantile, serve_in_background};
use kinatlas::library::atlas::default_library_path;
use serde_json::Value;
use thirtyfour::prelude::*;

/// Edit-to-redraw latency of the explorer's editing, in the browser.
#[derive(Parser)]
struct Args {
    /// The library served [default: the default library].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Scripted drags.
    #[arg(long, default_value_t = 200)]
    drags: usize,
    /// Pointer moves per drag (half out, half back).
    #[arg(long, default_value_t = 6)]
    steps: usize,
}

/// The driver and its browser (its own process group), stopped when dropped.
struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{}", self.0.id())])
            .stderr(Stdio::null())
            .status();
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

async fn wait_for(driver: &WebDriver, condition: &str, what: &str) -> anyhow::Result<Value> {
    let started = Instant::now();
    loop {
        let v = driver
            .execute(format!("return ({condition}) || null;"), Vec::new())
            .await?
            .json()
            .clone();
        if !v.is_null() && v != Value::Bool(false) {
            return Ok(v);
        }
        anyhow::ensure!(
            started.elapsed() < Duration::from_secs(60),
            "timed out waiting for {what}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Every duration (ms) the page measured under `name`.
async fn measures(driver: &WebDriver, name: &str) -> anyhow::Result<Vec<f64>> {
    let v = driver
        .execute(
            "return performance.getEntriesByName(arguments[0], 'measure').map((e) => e.duration);",
            vec![serde_json::json!(name)],
        )
        .await?
        .json()
        .clone();
    Ok(serde_json::from_value(v)?)
}

fn report(name: &str, ms: &mut [f64]) -> f64 {
    if ms.is_empty() {
        println!("{name}: none measured");
        return f64::NAN;
    }
    let p50 = quantile(ms, 0.5);
    println!(
        "{name}: {} edits drawn, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        ms.len(),
        p50,
        quantile(ms, 0.99),
        quantile(ms, 1.0)
    );
    p50
}

fn main() -> anyhow::Result<()> {
    let Args {
        library,
        drags,
        steps,
    } = Args::parse();
    let file = library.unwrap_or_else(default_library_path);
    let url = format!("{}/#path", serve_in_background(&file)?);

    let port = TcpListener::bind("127.0.0.1:0")?.local_addr()?.port();
    let _driver = Driver(
        Command::new("/usr/bin/chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()?,
    );
    let waiting = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        anyhow::ensure!(
            waiting.elapsed() < Duration::from_secs(20),
            "chromedriver does not listen on {port}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let profile = tempfile::tempdir()?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    runtime.block_on(async {
        let mut caps = DesiredCapabilities::chrome();
        caps.set_binary("/usr/bin/chromium")?;
        let data_dir = format!("--user-data-dir={}", profile.path().display());
        for arg in [
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1440,1000",
            &data_dir,
        ] {
            caps.add_arg(arg)?;
        }
        let driver = WebDriver::new(format!("http://127.0.0.1:{port}"), caps).await?;
        let outcome = drive(&driver, &url, drags, steps).await;
        let _ = driver.quit().await;
        outcome
    })
}

async fn drive(driver: &WebDriver, url: &str, drags: usize, steps: usize) -> anyhow::Result<()> {
    driver.goto(url).await?;
    wait_for(driver, "document.body.dataset.ready === 'true'", "the app").await?;
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/table6.2-closed.csv"
    );
    driver
        .find(By::Css("#path-file"))
        .await?
        .send_keys(example)
        .await?;
    wait_for(
        driver,
        "!document.querySelector('#path-edit').hidden && document.querySelector('#path-edit').dataset.fit",
        "rank 1 drawn for editing",
    )
    .await?;
    let fit = driver
        .execute(
            "return document.querySelector('#path-edit').dataset.fit;",
            Vec::new(),
        )
        .await?
        .json()
        .clone();
    println!("rank 1 drawn, fit {fit}");
    driver
        .execute(
            "const p = document.querySelector('#play'); if (p.dataset.playing === 'true') p.click(); performance.clearMeasures();",
            Vec::new(),
        )
        .await?;
    let joints = ["A0", "B0", "A", "B", "P"];
    let started = Instant::now();
    for d in 0..drags {
        let name = joints[d % joints.len()];
        let css = if name == "P" {
            "#coupler-point".to_string()
        } else {
            format!("#path-canvas [data-joint=\"{name}\"]")
        };
        let element = driver.find(By::Css(&css)).await?;
        // Out and back along a direction that turns from drag to drag.
        let a = d as f64 * 0.9;
        let (dx, dy) = (
            (4.0 * a.cos()).round() as i64,
            (4.0 * a.sin()).round() as i64,
        );
        let mut chain = driver
            .action_chain_with_delay(None, Some(Duration::from_millis(20)))
            .click_and_hold_element(&element);
        for k in 0..steps {
            let s = if k < steps / 2 { 1 } else { -1 };
            chain = chain.move_by_offset(s * dx, s * dy);
        }
        chain.release().perform().await?;
        wait_for(
            driver,
            "document.querySelector('#path-edit').dataset.state !== 'computing'",
            "the drag answered",
        )
        .await?;
    }
    // The last edit's next animation frame.
    tokio::time::sleep(Duration::from_millis(100)).await;
    println!(
        "{drags} drags x {steps} pointer moves in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let p50 = report(
        "edit to curve drawn",
        &mut measures(driver, "kinatlas-edit").await?,
    );
    report(
        "edit to the next frame",
        &mut measures(driver, "kinatlas-edit-frame").await?,
    );
    println!(
        "target p50 <= 30 ms {}",
        if p50 <= 30.0 { "met" } else { "NOT met" }
    );
    Ok(())
}
