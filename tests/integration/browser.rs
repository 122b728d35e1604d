//! The web app in a real headless Chromium driven through WebDriver: `kinatlas serve` on the
//! tiny library, Debian's `chromedriver` on a free port, one browser per test (one test at a
//! time). Without `/usr/bin/chromium` or `/usr/bin/chromedriver` the tests are skipped, unless
//! `KINATLAS_REQUIRE_BROWSER` is set (CI), when they fail. Screenshots of the key steps go to
//! `target/screenshots/`.

use std::io::Cursor;
use std::net::{TcpListener, TcpStream};
use std::os::unix::process::CommandExt;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use thirtyfour::prelude::*;

use crate::common::tiny_library;
use crate::serve::Served;

const CHROMIUM: &str = "/usr/bin/chromium";
const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// Collects the page's errors from before its first script runs: uncaught exceptions,
/// unhandled rejections, failed resource loads and `console.error` calls.
const ERROR_HOOK: &str = r#"
window.__errors = [];
window.addEventListener('error', (e) => {
  const t = e.target;
  const what = t && t !== window && (t.src || t.href) ? `failed to load ${t.src || t.href}` : `${e.message} at ${e.filename}:${e.lineno}`;
  window.__errors.push(what);
}, true);
window.addEventListener('unhandledrejection', (e) => window.__errors.push(`unhandled rejection: ${e.reason && e.reason.stack ? e.reason.stack : e.reason}`));
const consoleError = console.error.bind(console);
console.error = (...args) => { window.__errors.push(`console.error: ${args.join(' ')}`); consoleError(...args); };
"#;

/// One browser at a time: the machine's cores are shared with the other tests.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The server and the driver, stopped when dropped (the driver with its browser: it runs in
/// its own process group).
pub(crate) struct Processes {
    pub(crate) _server: Served,
    driver: Child,
    profile: tempfile::TempDir,
}

impl Drop for Processes {
    fn drop(&mut self) {
        let group = format!("-{}", self.driver.id());
        let _ = Command::new("kill")
            .args(["-KILL", "--", &group])
            .stderr(Stdio::null())
            .status();
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

/// A page of the app in the browser.
pub(crate) struct App {
    pub(crate) driver: WebDriver,
    url: String,
    name: &'static str,
    started: Instant,
    pub(crate) _processes: Processes,
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

pub(crate) fn screenshots() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("the target directory")
        .join("screenshots");
    std::fs::create_dir_all(&dir).expect("target/screenshots");
    dir
}

pub(crate) fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("library/examples")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

impl App {
    async fn start(name: &'static str) -> App {
        let started = Instant::now();
        let server = Served::start(tiny_library(), &[]);
        let url = format!("{}/", server.url);
        let port = free_port();
        let driver_process = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .expect("chromedriver starts");
        let profile = tempfile::tempdir().expect("a browser profile directory");
        let processes = Processes {
            _server: server,
            driver: driver_process,
            profile,
        };
        let waiting = Instant::now();
        while TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(
                waiting.elapsed() < Duration::from_secs(20),
                "chromedriver does not listen on {port}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        let mut caps = DesiredCapabilities::chrome();
        caps.set_binary(CHROMIUM).expect("binary");
        let data_dir = format!("--user-data-dir={}", processes.profile.path().display());
        for arg in [
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1440,1000",
            &data_dir,
        ] {
            caps.add_arg(arg).expect("argument");
        }
        let driver = WebDriver::new(format!("http://127.0.0.1:{port}"), caps)
            .await
            .expect("a browser session");
        driver
            .cdp()
            .send_raw(
                "Page.addScriptToEvaluateOnNewDocument",
                json!({ "source": ERROR_HOOK }),
            )
            .await
            .expect("the error hook installs");
        let app = App {
            driver,
            url,
            name,
            started,
            _processes: processes,
        };
        app.step("browser ready");
        app
    }

    /// Opens page `page` of the app and waits for the library summary.
    pub(crate) async fn open(&self, page: &str) -> WebDriverResult<()> {
        self.driver.goto(format!("{}#{page}", self.url)).await?;
        self.wait_for("document.body.dataset.ready === 'true'", "the app to load")
            .await?;
        Ok(())
    }

    pub(crate) async fn js(&self, script: &str) -> WebDriverResult<Value> {
        Ok(self
            .driver
            .execute(script, Vec::new())
            .await?
            .json()
            .clone())
    }

    /// Waits (up to 30 s) for `condition` (a JS expression) to be truthy; its value.
    pub(crate) async fn wait_for(&self, condition: &str, what: &str) -> WebDriverResult<Value> {
        let started = Instant::now();
        let script = format!("return ({condition}) || null;");
        loop {
            let v = self.js(&script).await?;
            if !v.is_null() && v != Value::Bool(false) {
                return Ok(v);
            }
            if let Some(message) = self.message().await? {
                panic!("waiting for {what}, the page shows an error: {message}");
            }
            if started.elapsed() > Duration::from_secs(30) {
                panic!("timed out waiting for {what} (`{condition}`)");
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// The message box's text, if shown.
    pub(crate) async fn message(&self) -> WebDriverResult<Option<String>> {
        let v = self
            .js("const m = document.querySelector('#message'); return m && !m.hidden ? document.querySelector('#message-text').textContent : null;")
            .await?;
        Ok(v.as_str().map(str::to_string))
    }

    pub(crate) async fn find(&self, css: &str) -> WebDriverResult<WebElement> {
        self.driver.find(By::Css(css)).await
    }

    /// Attribute `name` of the element `css` selects, read in one script: the drawings are
    /// redrawn every frame, so a found element may be gone by the next command.
    pub(crate) async fn attr(&self, css: &str, name: &str) -> WebDriverResult<Option<String>> {
        let v = self
            .driver
            .execute(
                "const e = document.querySelector(arguments[0]); return e ? e.getAttribute(arguments[1]) : null;",
                vec![json!(css), json!(name)],
            )
            .await?;
        Ok(v.json().as_str().map(str::to_string))
    }

    pub(crate) async fn attr_f64(&self, css: &str, name: &str) -> WebDriverResult<f64> {
        let v = self.attr(css, name).await?.unwrap_or_default();
        Ok(v.parse()
            .unwrap_or_else(|_| panic!("{css} [{name}] is not a number: {v:?}")))
    }

    /// Notes how long the test has run when it reaches `step`.
    pub(crate) fn step(&self, step: &str) {
        eprintln!(
            "{}: {step} at {:.1} s",
            self.name,
            self.started.elapsed().as_secs_f64()
        );
    }

    /// A screenshot of the whole page (the window stretched to its height for the shot).
    pub(crate) async fn screenshot(&self, step: &str) -> WebDriverResult<()> {
        let file = screenshots().join(format!("{}-{step}.png", self.name));
        let height = self
            .js("window.scrollTo(0, 0); return document.documentElement.scrollHeight;")
            .await?
            .as_u64()
            .map_or(1000, |h| h.clamp(1000, 4000) as u32);
        self.driver.set_window_rect(0, 0, 1440, height).await?;
        let shot = self.driver.screenshot(&file).await;
        self.driver.set_window_rect(0, 0, 1440, 1000).await?;
        shot
    }

    async fn errors(&self) -> WebDriverResult<Vec<String>> {
        let v = self
            .js("return window.__errors || ['the error hook is missing'];")
            .await?;
        Ok(serde_json::from_value(v).unwrap_or_default())
    }
}

/// Runs `test` on a fresh browser and server; then the page must have logged no error and
/// shown no error message.
pub(crate) fn browser_test(
    name: &'static str,
    test: impl AsyncFnOnce(&App) -> WebDriverResult<()>,
) {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let missing: Vec<&str> = [CHROMIUM, CHROMEDRIVER]
        .into_iter()
        .filter(|p| !Path::new(p).exists())
        .collect();
    if !missing.is_empty() {
        if std::env::var_os("KINATLAS_REQUIRE_BROWSER").is_some() {
            panic!("KINATLAS_REQUIRE_BROWSER is set but {missing:?} is missing");
        }
        println!("skipped: no chromium ({} missing)", missing.join(", "));
        return;
    }
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("a runtime");
    let app = runtime.block_on(App::start(name));
    // A failed assertion must not skip the teardown: catch it, quit, then report it.
    let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| runtime.block_on(test(&app))));
    let (errors, message) = runtime.block_on(async {
        app.step("done");
        if !matches!(outcome, Ok(Ok(()))) {
            let _ = app.screenshot("failure").await;
        }
        (app.errors().await, app.message().await)
    });
    let App {
        driver, _processes, ..
    } = app;
    let _ = runtime.block_on(driver.quit());
    drop(_processes);
    match outcome {
        Err(panic) => std::panic::resume_unwind(panic),
        Ok(result) => result.expect("the browser test"),
    }
    let errors = errors.expect("the page's errors");
    assert!(errors.is_empty(), "the page logged errors: {errors:#?}");
    let message = message.expect("the message box");
    assert!(message.is_none(), "the page shows an error: {message:?}");
}

/// The points of an SVG `points` attribute.
pub(crate) fn svg_points(text: &str) -> Vec<(f64, f64)> {
    text.split_whitespace()
        .filter_map(|p| {
            let (x, y) = p.split_once(',')?;
            Some((x.parse().ok()?, y.parse().ok()?))
        })
        .collect()
}

/// Distance from `p` to the polyline `line`.
pub(crate) fn distance_to_polyline(p: (f64, f64), line: &[(f64, f64)]) -> f64 {
    line.windows(2)
        .map(|s| {
            let (a, b) = (s[0], s[1]);
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The coupler point's drawn position and the drawn curve, read in one script: while the
/// animation plays each frame redraws the point, so two reads would mix two frames.
async fn point_and_curve(app: &App) -> WebDriverResult<((f64, f64), Vec<(f64, f64)>)> {
    let v = app
        .js("const p = document.querySelector('#coupler-point'), c = document.querySelector('#coupler-curve'); return p && c ? [Number(p.getAttribute('cx')), Number(p.getAttribute('cy')), c.getAttribute('points')] : null;")
        .await?;
    let (Some(x), Some(y), Some(points)) = (v[0].as_f64(), v[1].as_f64(), v[2].as_str()) else {
        panic!("no coupler point and curve drawn: {v}");
    };
    Ok(((x, y), svg_points(points)))
}

async fn coupler_point(app: &App) -> WebDriverResult<(f64, f64)> {
    Ok(point_and_curve(app).await?.0)
}

/// The drawn body's frame and outline.
async fn body_pose(app: &App) -> WebDriverResult<Value> {
    app.js("const b = document.querySelector('#motion-body'); return b && [b.dataset.frame, b.getAttribute('points')];")
        .await
}

pub(crate) async fn curve(app: &App, css: &str) -> WebDriverResult<Vec<(f64, f64)>> {
    Ok(svg_points(
        &app.attr(css, "points").await?.unwrap_or_default(),
    ))
}

/// Uploads the Table 6.2 path: rank 1 fits it to well under 0.1 % and is drawn.
pub(crate) async fn upload_table_6_2(app: &App) -> WebDriverResult<()> {
    app.open("path").await?;
    app.step("app loaded");
    app.find("#path-file")
        .await?
        .send_keys(example("table6.2-closed.csv"))
        .await?;
    app.wait_for(
        "document.querySelector('#path-results tr[data-rank=\"1\"]') && document.querySelector('#coupler-point')",
        "rank 1 drawn",
    )
    .await?;
    app.step("rank 1 drawn");
    let fit = app
        .attr_f64("#path-results tr[data-rank=\"1\"]", "data-fit")
        .await?;
    assert!(fit * 100.0 < 0.1, "rank 1 fits to {} %", fit * 100.0);
    let shown = app
        .find("#path-results tr[data-rank=\"1\"] td.fit")
        .await?
        .text()
        .await?;
    assert!(shown.ends_with('%'), "the fit column shows {shown:?}");
    let closed = app.attr("#path-closure-info", "data-closed").await?;
    assert_eq!(closed.as_deref(), Some("true"));
    // The mechanism drawn: links, coupler plate, pivots, curve and the task's 100 points.
    for css in [
        "#link-crank",
        "#link-rocker",
        "#link-coupler",
        "#coupler-point",
        "#path-canvas [data-joint=\"A0\"]",
        "#path-canvas [data-joint=\"B0\"]",
    ] {
        app.find(css).await?;
    }
    assert!(curve(app, "#coupler-curve").await?.len() > 100);
    let task_points = app
        .driver
        .find_all(By::Css("#path-canvas-task circle"))
        .await?;
    assert_eq!(task_points.len(), 100);
    app.wait_for(
        "document.querySelector('#path-results tr[data-rank=\"1\"] td.transmission').textContent.includes('°')",
        "rank 1's transmission angle",
    )
    .await?;
    app.screenshot("result").await
}

#[test]
fn an_uploaded_path_is_answered_drawn_and_animated_along_its_curve() {
    browser_test("path", async |app| {
        upload_table_6_2(app).await?;
        // Playing: the frame advances by itself.
        let slider = app.find("#input-slider").await?;
        let first = app.attr("#input-slider", "data-frame").await?;
        tokio::time::sleep(Duration::from_millis(400)).await;
        let later = app.attr("#input-slider", "data-frame").await?;
        assert_ne!(later, first, "the animation runs");
        // Paused, the slider sets the input: the coupler point moves along the drawn curve.
        app.find("#play").await?.click().await?;
        let before = coupler_point(app).await?;
        let frame = app.attr("#input-slider", "data-frame").await?;
        slider.send_keys("\u{e014}".repeat(20)).await?;
        let after = coupler_point(app).await?;
        assert_ne!(app.attr("#input-slider", "data-frame").await?, frame);
        let moved = (after.0 - before.0).hypot(after.1 - before.1);
        assert!(moved > 5.0, "the coupler point moved {moved} px");
        let line = curve(app, "#coupler-curve").await?;
        for p in [before, after] {
            let off = distance_to_polyline(p, &line);
            assert!(off < 1.0, "the coupler point is {off} px off its curve");
        }
        app.screenshot("slider").await?;
        // A cognate traces the same curve with other links.
        let crank = app.attr("#link-crank", "x1").await?;
        app.find("#cognate-1").await?.click().await?;
        // Drawn, not only chosen: the button is active before its frames are answered.
        app.wait_for(
            "document.querySelector('#cognate-1.active') && document.querySelector('#cognates').dataset.shown === '1' && document.querySelector('#link-crank')",
            "cognate 1 drawn",
        )
        .await?;
        assert_ne!(app.attr("#link-crank", "x1").await?, crank);
        // Playing, and checked at several frames as it moves.
        for _ in 0..5 {
            let (p, line) = point_and_curve(app).await?;
            let off = distance_to_polyline(p, &line);
            assert!(off < 1.0, "the cognate's coupler point is {off} px off");
            tokio::time::sleep(Duration::from_millis(60)).await;
        }
        app.screenshot("cognate").await?;
        // Two choices in one go: the later one is drawn, the earlier one's frames dropped.
        app.js("document.querySelector('#cognate-2').click(); document.querySelector('#cognate-0').click();")
            .await?;
        app.wait_for(
            "document.querySelector('#cognates').dataset.shown === '0'",
            "the mechanism drawn again",
        )
        .await?;
        tokio::time::sleep(Duration::from_millis(300)).await;
        assert_eq!(
            app.attr("#cognates", "data-shown").await?.as_deref(),
            Some("0"),
            "the cognate chosen first is drawn over the one chosen last"
        );
        let (p, line) = point_and_curve(app).await?;
        let off = distance_to_polyline(p, &line);
        assert!(off < 1.0, "the coupler point is {off} px off");
        Ok(())
    });
}

#[test]
fn a_path_drawn_with_the_mouse_is_answered() {
    browser_test("draw", async |app| {
        app.open("path").await?;
        let canvas = app.find("#path-canvas").await?;
        // Clicks around an ellipse...
        let mouse = || {
            app.driver
                .action_chain_with_delay(None, Some(Duration::from_millis(10)))
        };
        let mut clicks = mouse();
        for i in 0..18 {
            let a = std::f64::consts::TAU * i as f64 / 18.0;
            let (x, y) = (260.0 * a.cos(), 130.0 * a.sin());
            clicks = clicks
                .move_to_element_with_offset(&canvas, x as i64, y as i64)
                .click();
        }
        clicks.perform().await?;
        let count = app.find("#path-count").await?.text().await?;
        assert_eq!(count, "18 points");
        app.find("#path-run").await?.click().await?;
        app.wait_for(
            "document.querySelector('#path-results tr[data-rank=\"1\"]') && document.querySelector('#coupler-point')",
            "an answer to the clicked path",
        )
        .await?;
        app.step("clicked path answered");
        app.screenshot("clicked").await?;
        // ...and a freehand stroke.
        app.find("#path-clear").await?.click().await?;
        let mut stroke = mouse()
            .move_to_element_with_offset(&canvas, -250, 0)
            .click_and_hold();
        for i in 1..=30 {
            let x = -250.0 + 500.0 * i as f64 / 30.0;
            let y = -120.0 * (std::f64::consts::PI * i as f64 / 30.0).sin();
            stroke = stroke.move_to_element_with_offset(&canvas, x as i64, y as i64);
        }
        stroke.release().perform().await?;
        let count = app.find("#path-count").await?.text().await?;
        let n: usize = count.split(' ').next().unwrap_or("0").parse().unwrap_or(0);
        assert!(n >= 20, "the stroke gave {count:?}");
        app.find("#path-run").await?.click().await?;
        app.wait_for(
            "document.querySelector('#path-results tr[data-rank=\"1\"]') && document.querySelector('#coupler-point')",
            "an answer to the stroke",
        )
        .await?;
        let closed = app.attr("#path-closure-info", "data-closed").await?;
        assert_eq!(closed.as_deref(), Some("false"));
        app.screenshot("stroke").await
    });
}

#[test]
fn the_motion_designer_inspects_a_map_point_and_assembles_two_pins() {
    browser_test("motion", async |app| {
        app.open("motion").await?;
        let select = app.find("#motion-example").await?;
        thirtyfour::components::SelectElement::new(&select)
            .await?
            .select_by_value("ch7.6-crank-rocker-motion.csv")
            .await?;
        app.wait_for("document.querySelector('#map-circle-best')", "the maps")
            .await?;
        app.step("maps shown");
        let maps = app
            .driver
            .find_all(By::Css("#motion-maps canvas.map"))
            .await?;
        assert!(maps.len() >= 5, "{} maps", maps.len());
        app.find("#map-circle").await?;
        // The circle map's best point: a circle constraint converges from it.
        app.find("#map-circle-best").await?.click().await?;
        app.wait_for(
            "document.querySelector('#point-constraints tr[data-family=\"circle\"]')",
            "the point's constraints",
        )
        .await?;
        let error = app
            .attr_f64(
                "#point-constraints tr[data-family=\"circle\"]",
                "data-error",
            )
            .await?;
        assert!(error < 1e-6, "the circle constraint's error is {error}");
        assert!(curve(app, "#point-trajectory").await?.len() > 50);
        let bars = app.driver.find_all(By::Css("#spectrum rect")).await?;
        assert_eq!(bars.len(), 17);
        app.step("point inspected");
        app.screenshot("point").await?;
        // Pins at the circle's and the arc's points: a four-bar, animated through the task.
        for (family, pin) in [("circle", 1), ("arc", 2)] {
            app.find(&format!(
                "#motion-identified button[data-family=\"{family}\"][data-pin=\"{pin}\"]"
            ))
            .await?
            .click()
            .await?;
        }
        app.wait_for(
            "document.querySelector('#motion-body[data-assembled=\"true\"]')",
            "the assembled mechanism",
        )
        .await?;
        let kind = app.attr("#motion-mechanism", "data-type").await?;
        assert_eq!(kind.as_deref(), Some("four-bar"));
        let unassembled = app
            .find("#verification dd[data-key=\"unassembled poses\"]")
            .await?
            .text()
            .await?;
        assert_eq!(unassembled, "0");
        let first = body_pose(app).await?;
        tokio::time::sleep(Duration::from_millis(500)).await;
        let later = body_pose(app).await?;
        assert_ne!(first[0], later[0], "the frame advances");
        assert_ne!(first[1], later[1], "the body moves");
        app.find("#motion-canvas [data-pin=\"2\"]").await?;
        app.step("pins assembled");
        app.screenshot("assembled").await?;
        // Each ranked mechanism shows its verdict: rank 1 of the chapter 7.6 motion passed.
        let verdict = app
            .find("#motion-results tr[data-rank=\"1\"] .verdict")
            .await?
            .text()
            .await?;
        assert_eq!(verdict, "passed");
        assert_eq!(
            app.attr("#motion-results tr[data-rank=\"1\"]", "data-passed")
                .await?
                .as_deref(),
            Some("true")
        );
        // A ranked mechanism of the query animates the same way.
        app.find("#motion-results tr[data-rank=\"1\"]")
            .await?
            .click()
            .await?;
        app.wait_for(
            "document.querySelector('#motion-mechanism[data-source=\"result\"]') && document.querySelector('#motion-body')",
            "rank 1 animated",
        )
        .await?;
        app.screenshot("rank1").await
    });
}

#[test]
fn the_dxf_download_is_the_selected_mechanisms_drawing() {
    browser_test("dxf", async |app| {
        upload_table_6_2(app).await?;
        app.find("#download-dxf").await?.click().await?;
        let href = app
            .wait_for(
                "(document.querySelector('#download-dxf').getAttribute('href') || '').startsWith('blob:') && document.querySelector('#download-dxf').href",
                "the DXF download",
            )
            .await?;
        let text = app
            .driver
            .execute_async(
                "const done = arguments[arguments.length - 1]; fetch(arguments[0]).then((r) => r.text()).then(done, (e) => done('failed: ' + e));",
                vec![href],
            )
            .await?
            .json()
            .as_str()
            .unwrap_or_default()
            .to_string();
        let drawing = dxf::Drawing::load(&mut Cursor::new(text.as_bytes()))
            .unwrap_or_else(|e| panic!("the download is not DXF ({e}): {:.200}", text));
        let layers: Vec<String> = drawing.layers().map(|l| l.name.clone()).collect();
        for layer in ["crank", "coupler", "rocker", "coupler-curve"] {
            assert!(
                layers.iter().any(|l| l == layer),
                "no layer {layer} in {layers:?}"
            );
        }
        let entities: Vec<_> = drawing.entities().collect();
        let circles = entities
            .iter()
            .filter(|e| matches!(e.specific, dxf::entities::EntityType::Circle(_)))
            .count();
        let polylines = entities
            .iter()
            .filter(|e| {
                matches!(
                    e.specific,
                    dxf::entities::EntityType::LwPolyline(_)
                        | dxf::entities::EntityType::Polyline(_)
                )
            })
            .count();
        assert!(circles > 0, "no pivot holes");
        assert!(polylines > 0, "no polyline");
        Ok(())
    });
}

#[test]
fn the_synthesis_and_library_pages_show_their_answers() {
    browser_test("synthesis", async |app| {
        app.open("synthesis").await?;
        app.find("#synth-file")
            .await?
            .send_keys(example("table6.2-closed.csv"))
            .await?;
        app.wait_for(
            "document.querySelector('#synth-results tr[data-rank=\"1\"]') && document.querySelector('#synth-coupler-point')",
            "the best design drawn",
        )
        .await?;
        let fit = app
            .attr_f64("#synth-results tr[data-rank=\"1\"]", "data-fit")
            .await?;
        assert!(fit < 1e-4, "the best design fits to {fit}");
        // Paused first: reading cx and cy of a moving point takes two frames.
        if app.attr("#synth-play", "data-playing").await?.as_deref() == Some("true") {
            app.find("#synth-play").await?.click().await?;
        }
        let line = curve(app, "#synth-coupler-curve").await?;
        let p = (
            app.attr_f64("#synth-coupler-point", "cx").await?,
            app.attr_f64("#synth-coupler-point", "cy").await?,
        );
        let off = distance_to_polyline(p, &line);
        assert!(off < 1.0, "the coupler point is {off} px off its curve");
        app.screenshot("design").await?;
        app.step("design drawn");
        // The library page: its families, and a two-case comparison drawn per descriptor.
        app.open("library").await?;
        let families = app
            .driver
            .find_all(By::Css("#library-families tbody tr"))
            .await?;
        assert_eq!(families.len(), 8);
        app.find("#compare-run").await?.click().await?;
        app.wait_for(
            "document.querySelectorAll('#compare-chart .series').length === 4",
            "the comparison chart",
        )
        .await?;
        for descriptor in [
            "position",
            "centroid-distance",
            "curvature",
            "cumulative-angle",
        ] {
            let points = app
                .attr(
                    &format!("#compare-chart .series[data-descriptor=\"{descriptor}\"] polyline"),
                    "points",
                )
                .await?
                .unwrap_or_default();
            assert_eq!(svg_points(&points).len(), 5, "{descriptor}'s line");
        }
        app.screenshot("library").await
    });
}

/// Records the bodies the page posts to `/api/motion/frames`, newest last.
const FRAMES_HOOK: &str = r#"
if (!window.__framesPosts) {
  window.__framesPosts = [];
  const fetch0 = window.fetch.bind(window);
  window.fetch = (url, init) => {
    if (String(url).endsWith('/api/motion/frames') && init && init.body) window.__framesPosts.push(JSON.parse(init.body));
    return fetch0(url, init);
  };
}
"#;

/// Selects the first ranked mechanism of type `kind`, then, at three of its frames, checks
/// that the joints the page drew are the engine's: the route's answer to the page's own
/// request, every joint at its world position to 1e-9 relative.
async fn drawn_joints_are_the_engines(app: &App, kind: &str) -> WebDriverResult<()> {
    let row = format!("#motion-results tr[data-type=\"{kind}\"]");
    let types = app
        .js("return [...document.querySelectorAll('#motion-results tr[data-type]')].map((r) => r.dataset.type);")
        .await?;
    let Some(found) = app.driver.find_all(By::Css(&row)).await?.into_iter().next() else {
        panic!("no {kind} among the answers {types}");
    };
    let posted = app.js("return window.__framesPosts.length;").await?;
    found.click().await?;
    app.wait_for(
        &format!(
            "window.__framesPosts.length > {posted} && document.querySelector('#motion-mechanism[data-type=\"{kind}\"]') && document.querySelector('#motion-body[data-assembled=\"true\"]')"
        ),
        &format!("the {kind} animated"),
    )
    .await?;
    let request = app
        .js("return window.__framesPosts[window.__framesPosts.length - 1];")
        .await?;
    assert_eq!(request["result"]["type"], kind);
    let (status, answer) = app._processes._server.post("/api/motion/frames", &request);
    assert_eq!(status, 200, "{answer}");
    assert_eq!(answer["type"], kind);
    let frames = answer["frames"].as_array().expect("frames");
    let assembled: Vec<usize> = (0..frames.len())
        .filter(|&i| !frames[i].is_null())
        .collect();
    assert!(
        assembled.len() >= 3,
        "{kind}: {} frames assemble",
        assembled.len()
    );
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    for i in [
        assembled[0],
        assembled[assembled.len() / 3],
        assembled[2 * assembled.len() / 3],
    ] {
        let drawn = app
            .js(&format!(
                "const s = document.querySelector('#motion-slider'); s.value = {i}; s.dispatchEvent(new Event('input'));
                 const b = document.querySelector('#motion-body');
                 return {{ frame: Number(b.dataset.frame), pose: [b.dataset.x, b.dataset.y, b.dataset.theta].map(Number),
                   joints: [...document.querySelectorAll('#motion-canvas [data-joint]')].map((e) => [e.dataset.joint, Number(e.dataset.x), Number(e.dataset.y)]) }};"
            ))
            .await?;
        assert_eq!(drawn["frame"], i);
        let frame = &frames[i];
        for k in 0..3 {
            let (got, want) = (
                drawn["pose"][k].as_f64().unwrap(),
                frame["pose"][k].as_f64().unwrap(),
            );
            assert!(
                close(got, want),
                "{kind} frame {i}: body pose {k} {got} against {want}"
            );
        }
        let drawn_joints = drawn["joints"].as_array().unwrap();
        let mut names: Vec<&str> = drawn_joints
            .iter()
            .map(|j| j[0].as_str().unwrap())
            .collect();
        names.sort_unstable();
        let mut wanted: Vec<&str> = frame["joints"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|j| j["kind"] != "origin")
            .map(|j| j["name"].as_str().unwrap())
            .collect();
        wanted.sort_unstable();
        assert_eq!(names, wanted, "{kind} frame {i}: the joints drawn");
        for j in frame["joints"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|j| j["kind"] != "origin")
        {
            let name = j["name"].as_str().unwrap();
            let d = drawn_joints.iter().find(|d| d[0] == name).unwrap();
            for k in 0..2 {
                let (got, want) = (d[k + 1].as_f64().unwrap(), j["at"][k].as_f64().unwrap());
                assert!(
                    close(got, want),
                    "{kind} frame {i}: {name}[{k}] drawn at {got}, the engine's {want}"
                );
            }
        }
    }
    app.step(&format!("{kind} drawn as answered"));
    app.screenshot(kind).await
}

/// The elliptical trammel's motion: `A` on the x-axis, `B` on the y-axis, `|A B| = 2`, the
/// body frame at `A` with its x-axis toward `B`.
fn trammel_motion_csv(dir: &Path) -> PathBuf {
    let mut text = String::from("x,y,theta\n");
    for i in 0..72 {
        let t = std::f64::consts::TAU * (i as f64 + 0.3) / 72.0;
        let (a, b) = ((2.0 * t.cos(), 0.0), (0.0, 2.0 * t.sin()));
        let theta = (b.1 - a.1).atan2(b.0 - a.0);
        text.push_str(&format!("{},{},{}\n", a.0, a.1, theta));
    }
    let file = dir.join("trammel-motion.csv");
    std::fs::write(&file, text).expect("the trammel motion");
    file
}

#[test]
fn the_motion_page_draws_the_joints_the_engine_answers() {
    browser_test("motion-joints", async |app| {
        app.open("motion").await?;
        app.js(FRAMES_HOOK).await?;
        let select = app.find("#motion-example").await?;
        thirtyfour::components::SelectElement::new(&select)
            .await?
            .select_by_value("ch7.6-crank-rocker-motion.csv")
            .await?;
        app.wait_for(
            "document.querySelector('#motion-results tr[data-rank=\"1\"]')",
            "the ch. 7.6 answers",
        )
        .await?;
        for kind in ["four-bar", "six-bar", "geared-2r"] {
            drawn_joints_are_the_engines(app, kind).await?;
        }
        let dir = tempfile::tempdir().expect("a temporary directory");
        let file = trammel_motion_csv(dir.path());
        app.find("#motion-file")
            .await?
            .send_keys(file.to_string_lossy())
            .await?;
        app.wait_for(
            "document.querySelector('#motion-summary').textContent.includes('· 72 poses') && document.querySelector('#motion-results tr[data-rank=\"1\"]')",
            "the trammel motion's answers",
        )
        .await?;
        drawn_joints_are_the_engines(app, "elliptical-trammel").await
    });
}

#[test]
fn the_theta_deg_examples_load_in_the_page_as_the_cli_reads_them() {
    browser_test("degrees", async |app| {
        app.open("motion").await?;
        for name in ["ch5-table5.2-positions.csv", "ch4.4-bezier-gripper.csv"] {
            let select = app.find("#motion-example").await?;
            thirtyfour::components::SelectElement::new(&select)
                .await?
                .select_by_value(name)
                .await?;
            let expected = kinatlas::input::read_poses(
                &Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("library/examples")
                    .join(name),
            )
            .expect("the example reads");
            let count = expected.len();
            app.wait_for(
                &format!(
                    "document.querySelectorAll('#motion-canvas polygon[data-pose]').length === {count} \
                     && document.querySelector('#motion-count').textContent.includes('{name}')"
                ),
                "the example's poses drawn",
            )
            .await?;
            let drawn = app
                .js(
                    "return Array.from(document.querySelectorAll('#motion-canvas polygon[data-pose]'))\
                     .map((e) => [+e.dataset.x, +e.dataset.y, +e.dataset.theta]);",
                )
                .await?;
            let drawn: Vec<[f64; 3]> = serde_json::from_value(drawn).expect("numbers");
            assert_eq!(drawn.len(), count, "{name}");
            for (p, q) in expected.iter().zip(&drawn) {
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
                assert!(
                    close(p.x, q[0]) && close(p.y, q[1]) && close(p.theta, q[2]),
                    "{name}: the page drew {q:?} where the CLI reads {p:?}"
                );
            }
            app.step(name);
        }
        app.screenshot("degrees").await
    });
}

/// Records every request the page makes and how it ended: `pending`, `answered` (with its
/// status), `aborted` or `failed`; the posted body's task size, grid and the body itself.
const REQUESTS_HOOK: &str = r#"
if (!window.__requests) {
  window.__requests = [];
  const fetch0 = window.fetch.bind(window);
  window.fetch = (url, init) => {
    const body = init && init.body ? JSON.parse(init.body) : null;
    const task = body && (body.points || body.poses);
    const r = { route: String(url), state: 'pending', size: task ? task.length : null, body };
    window.__requests.push(r);
    return fetch0(url, init).then(
      (response) => { r.state = 'answered'; r.status = response.status; return response; },
      (e) => { r.state = e && e.name === 'AbortError' ? 'aborted' : 'failed'; throw e; });
  };
}
"#;

/// Whether every request the page made has ended.
const ALL_SETTLED: &str = "window.__requests.every((r) => r.state !== 'pending')";

/// The states of the recorded requests to `route` (ending with it) of task size `size`.
async fn request_states(app: &App, route: &str, size: usize) -> WebDriverResult<Vec<String>> {
    let v = app
        .driver
        .execute(
            "return window.__requests.filter((r) => r.route.endsWith(arguments[0]) && r.size === arguments[1]).map((r) => r.state);",
            vec![json!(route), json!(size)],
        )
        .await?;
    Ok(serde_json::from_value(v.json().clone()).unwrap_or_default())
}

async fn pick_example(app: &App, select: &str, file: &str) -> WebDriverResult<()> {
    let select = app.find(select).await?;
    thirtyfour::components::SelectElement::new(&select)
        .await?
        .select_by_value(file)
        .await
}

/// Picks example `file` in `select` in one script (WebDriver's select takes longer than a
/// user's pick); the state, at that moment, of the first recorded request to `route`.
async fn pick_example_at_once(
    app: &App,
    select: &str,
    file: &str,
    route: &str,
) -> WebDriverResult<String> {
    let v = app
        .driver
        .execute(
            "const first = window.__requests.find((r) => r.route.endsWith(arguments[2]));
             const s = document.querySelector(arguments[0]); s.value = arguments[1];
             s.dispatchEvent(new Event('change'));
             return first ? first.state : 'not sent';",
            vec![json!(select), json!(file), json!(route)],
        )
        .await?;
    Ok(v.json().as_str().unwrap_or_default().to_string())
}

#[test]
fn a_big_paths_late_answer_does_not_overwrite_the_example_picked_after_it() {
    browser_test("stale-path", async |app| {
        app.open("path").await?;
        app.js(REQUESTS_HOOK).await?;
        // A 19,000-point path: its query takes a while (over a second on a debug build).
        let dir = tempfile::tempdir().expect("a temporary directory");
        let n = 19_000;
        let mut text = String::from("x,y\n");
        for i in 0..n {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let (x, y) = (3.0 + 2.0 * t.cos() + 0.3 * (3.0 * t).cos(), -1.0 + t.sin());
            text.push_str(&format!("{x},{y}\n"));
        }
        let big = dir.path().join("big-path.csv");
        std::fs::write(&big, text).expect("the big path");
        app.find("#path-file")
            .await?
            .send_keys(big.to_string_lossy())
            .await?;
        app.wait_for(
            "window.__requests.some((r) => r.route.endsWith('/api/query/path') && r.size === 19000)",
            "the big path's query sent",
        )
        .await?;
        app.step("big query sent");
        // The user picks an example while the big path is being answered.
        assert_eq!(
            pick_example_at_once(
                app,
                "#path-example",
                "table6.2-closed.csv",
                "/api/query/path"
            )
            .await?,
            "pending",
            "the example is picked while the big path is queried"
        );
        app.wait_for(
            &format!(
                "{ALL_SETTLED} && document.querySelector('#path-results').dataset.points === '100' \
                 && document.querySelector('#coupler-point')"
            ),
            "both requests settled and the example answered",
        )
        .await?;
        app.step("settled");
        // Long enough for a late answer to have been drawn, were it drawn.
        tokio::time::sleep(Duration::from_millis(500)).await;
        assert_eq!(
            request_states(app, "/api/query/path", n).await?,
            ["aborted"],
            "the big path's query is dropped when the example replaces it"
        );
        assert_eq!(
            request_states(app, "/api/query/path", 100).await?,
            ["answered"]
        );
        assert_eq!(
            app.attr("#path-results", "data-points").await?.as_deref(),
            Some("100"),
            "the answer shown is the example's"
        );
        assert_eq!(app.find("#path-count").await?.text().await?, "100 points");
        let task_points = app
            .driver
            .find_all(By::Css("#path-canvas-task circle"))
            .await?;
        assert_eq!(task_points.len(), 100, "the task drawn is the example's");
        let fit = app
            .attr_f64("#path-results tr[data-rank=\"1\"]", "data-fit")
            .await?;
        assert!(
            fit * 100.0 < 0.1,
            "rank 1 fits the example to {} %",
            fit * 100.0
        );
        assert_eq!(
            app.attr("#path-progress", "data-state").await?.as_deref(),
            Some("idle")
        );
        app.screenshot("example").await
    });
}

#[test]
fn two_motion_examples_picked_in_quick_succession_show_the_second_ones_poses_and_maps() {
    browser_test("stale-motion", async |app| {
        app.open("motion").await?;
        app.js(REQUESTS_HOOK).await?;
        // Table 9.1's B-spline motion is queried for about a second; Table 5.2's five poses
        // in a fraction of it: the first answer would arrive last.
        pick_example(app, "#motion-example", "table9.1-control-positions.csv").await?;
        let first = app
            .wait_for(
                "window.__requests.find((r) => r.route.endsWith('/api/query/motion'))",
                "the first example's query sent",
            )
            .await?;
        let second = "ch5-table5.2-positions.csv";
        assert_eq!(
            pick_example_at_once(app, "#motion-example", second, "/api/query/motion").await?,
            "pending",
            "the second example is picked while the first is queried"
        );
        let expected = kinatlas::input::read_poses(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("library/examples")
                .join(second),
        )
        .expect("the example reads");
        let count = expected.len();
        app.wait_for(
            &format!(
                "{ALL_SETTLED} && document.querySelector('#motion-maps').dataset.poses === '{count}' \
                 && document.querySelector('#map-circle')"
            ),
            "both queries settled and the second answered",
        )
        .await?;
        tokio::time::sleep(Duration::from_millis(500)).await;
        app.step("settled");
        let first_size = first["size"].as_u64().expect("the first task's size") as usize;
        assert_ne!(first_size, count);
        assert_eq!(
            request_states(app, "/api/query/motion", first_size).await?,
            ["aborted"],
            "the first example's query is dropped"
        );
        // The poses drawn are the second example's...
        let drawn = app
            .js(
                "return Array.from(document.querySelectorAll('#motion-canvas polygon[data-pose]'))\
                 .map((e) => [+e.dataset.x, +e.dataset.y, +e.dataset.theta]);",
            )
            .await?;
        let drawn: Vec<[f64; 3]> = serde_json::from_value(drawn).expect("numbers");
        assert_eq!(drawn.len(), count, "the poses drawn");
        for (p, q) in expected.iter().zip(&drawn) {
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + a.abs());
            assert!(
                close(p.x, q[0]) && close(p.y, q[1]) && close(p.theta, q[2]),
                "the page drew {q:?} where {second} has {p:?}"
            );
        }
        assert!(app
            .find("#motion-count")
            .await?
            .text()
            .await?
            .contains(second));
        // ...and so are the maps: the engine's answer to the second example's request.
        let request = app
            .js("return window.__requests.filter((r) => r.route.endsWith('/api/query/motion')).pop().body;")
            .await?;
        assert_eq!(request["poses"].as_array().map(Vec::len), Some(count));
        let (status, answer) = app._processes._server.post("/api/query/motion", &request);
        assert_eq!(status, 200, "{answer}");
        let region: Vec<f64> = app
            .attr("#motion-maps", "data-region")
            .await?
            .unwrap_or_default()
            .split(' ')
            .map(|x| x.parse().expect("a number"))
            .collect();
        let want: Vec<f64> =
            serde_json::from_value(answer["maps"]["region"].clone()).expect("a region");
        assert_eq!(region, want, "the maps' region");
        let summary = app.find("#motion-summary").await?.text().await?;
        assert!(summary.contains(&format!("· {count} poses")), "{summary}");
        app.screenshot("second").await
    });
}

#[test]
fn a_slow_query_shows_its_progress_and_cancel_returns_the_page_to_idle() {
    browser_test("cancel", async |app| {
        app.open("motion").await?;
        app.js(REQUESTS_HOOK).await?;
        // A 200 × 200 grid of error maps: seconds of work.
        let grid = app.find("#motion-grid").await?;
        grid.clear().await?;
        grid.send_keys("200").await?;
        pick_example(app, "#motion-example", "ch7.6-crank-rocker-motion.csv").await?;
        let line = "document.querySelector('#motion-progress')";
        let text = app
            .wait_for(
                &format!(
                    "{line}.dataset.state === 'working' && !{line}.hidden \
                     && {line}.querySelector('.progress-text').textContent"
                ),
                "the progress line",
            )
            .await?;
        app.step("working");
        let seconds = |text: &str| -> f64 {
            let tail = text.rsplit("… ").next().unwrap_or_default();
            tail.trim_end_matches(" s")
                .parse()
                .unwrap_or_else(|_| panic!("no elapsed seconds in {text:?}"))
        };
        let text = text.as_str().unwrap_or_default().to_string();
        assert!(
            text.starts_with("computing the 200 × 200 error maps"),
            "the progress line says {text:?}"
        );
        let before = seconds(&text);
        assert!(before >= 0.3, "shown after {before} s");
        tokio::time::sleep(Duration::from_millis(400)).await;
        let later = app
            .find("#motion-progress .progress-text")
            .await?
            .text()
            .await?;
        assert!(seconds(&later) > before, "{later:?} after {text:?}");
        let cancel = app.find("#motion-cancel").await?;
        assert!(cancel.is_displayed().await?, "the Cancel button is shown");
        app.screenshot("working").await?;
        cancel.click().await?;
        app.wait_for(
            &format!("{ALL_SETTLED} && {line}.dataset.state === 'idle'"),
            "the page idle again",
        )
        .await?;
        app.step("cancelled");
        assert_eq!(
            app.attr("#motion-progress", "data-note").await?.as_deref(),
            Some("cancelled")
        );
        assert_eq!(
            app.find("#motion-progress .progress-text")
                .await?
                .text()
                .await?,
            "cancelled"
        );
        assert!(!app.find("#motion-cancel").await?.is_displayed().await?);
        assert_eq!(
            request_states(app, "/api/query/motion", 100).await?,
            ["aborted"]
        );
        // Nothing of the cancelled query is drawn, and no error is shown (browser_test checks).
        tokio::time::sleep(Duration::from_millis(300)).await;
        let maps = app.driver.find_all(By::Css("#motion-maps canvas")).await?;
        assert!(maps.is_empty(), "{} maps drawn", maps.len());
        app.screenshot("cancelled").await
    });
}
