//! The explorer's analysis view, projects, links, exports and task editing in a real headless
//! Chromium (the harness of [`crate::browser`]).

use serde_json::{json, Value};
use thirtyfour::prelude::*;

use crate::browser::{
    browser_test, curve, distance_to_polyline, example, screenshots, upload_table_6_2, App,
};

/// Runs `body` (an async function body, `return` giving its value) in the page and waits
/// for its promise.
async fn run_async(app: &App, body: &str) -> WebDriverResult<Value> {
    let script = format!(
        "const done = arguments[arguments.length - 1];
         (async () => {{ {body} }})().then(done, (e) => done({{ failed: String(e) }}));"
    );
    let v = app
        .driver
        .execute_async(&script, Vec::new())
        .await?
        .json()
        .clone();
    if let Some(e) = v.get("failed") {
        panic!("the page's script failed: {e}");
    }
    Ok(v)
}

/// Pauses the path page's animation at frame `i`.
async fn show_frame(app: &App, i: usize) -> WebDriverResult<()> {
    app.js(&format!(
        "const p = document.querySelector('#play'); if (p.dataset.playing === 'true') p.click();
         const s = document.querySelector('#input-slider'); s.value = '{i}'; s.dispatchEvent(new Event('input'));"
    ))
    .await?;
    Ok(())
}

/// The analysis panel's cursor: its sample, the sample's traced point, and the drawn coupler
/// point (world coordinates).
async fn cursor(app: &App) -> WebDriverResult<Value> {
    app.js(
        "const a = document.querySelector('#path-analysis').dataset;
         const p = document.querySelector('#coupler-point').dataset;
         const c = document.querySelector('#path-chart-speed .cursor');
         return { sample: Number(a.sample), frame: Number(a.frame), x: Number(a.x), y: Number(a.y),
                  px: Number(p.x), py: Number(p.y), pframe: Number(p.frame),
                  line: Number(c.getAttribute('x1')),
                  charts: [...document.querySelectorAll('#path-analysis-charts .cursor')].map((l) => Number(l.dataset.sample)) };",
    )
    .await
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {v} is not a number"))
}

/// Sets the analysis inputs of the path page and waits for the engine's new analysis.
async fn analyse(app: &App, fy: &str, tolerance: &str) -> WebDriverResult<()> {
    app.js(&format!(
        "document.querySelector('#path-analysis-fy').value = '{fy}';
         document.querySelector('#path-analysis-tolerance').value = '{tolerance}';
         document.querySelector('#path-analysis-run').click();"
    ))
    .await?;
    app.wait_for(
        "document.querySelector('#path-analysis[data-ready]') && document.querySelector('#path-chart-torque') && document.querySelector('#path-tolerance-band path')",
        "the analysis with a load and a tolerance",
    )
    .await?;
    Ok(())
}

#[test]
fn the_analysis_charts_follow_the_animation_and_the_band_surrounds_the_curve() {
    browser_test("analysis", async |app| {
        upload_table_6_2(app).await?;
        app.wait_for(
            "document.querySelector('#path-analysis[data-ready]')",
            "the analysis of rank 1",
        )
        .await?;
        // Without a load there is no torque chart; speed, acceleration and transmission are.
        for id in [
            "#path-chart-speed",
            "#path-chart-acceleration",
            "#path-chart-transmission",
        ] {
            let d = app.attr(&format!("{id} path.series"), "d").await?;
            assert!(
                d.as_deref().is_some_and(|d| d.matches('L').count() > 100),
                "{id} has no line: {d:?}"
            );
        }
        assert!(app.attr("#path-chart-torque", "id").await?.is_none());
        analyse(app, "-10", "0.001").await?;
        app.step("analysed");

        // The cursor is at the analysis sample of the frame shown, on every chart.
        let mut seen = Vec::new();
        for frame in [10, 70] {
            show_frame(app, frame).await?;
            let c = cursor(app).await?;
            assert_eq!(f(&c, "frame") as usize, frame, "{c}");
            assert_eq!(f(&c, "pframe") as usize, frame, "{c}");
            let charts: Vec<f64> = serde_json::from_value(c["charts"].clone()).unwrap_or_default();
            assert_eq!(charts.len(), 4, "{c}");
            assert!(charts.iter().all(|&s| s == f(&c, "sample")), "{c}");
            // 360 samples against 120 frames: the sample's point is the drawn one's neighbour.
            let gap = (f(&c, "x") - f(&c, "px")).hypot(f(&c, "y") - f(&c, "py"));
            assert!(
                gap < 0.25,
                "cursor sample {c} is {gap} from the drawn coupler point"
            );
            seen.push((f(&c, "sample"), f(&c, "line")));
        }
        assert!(seen[0].0 != seen[1].0 && seen[0].1 != seen[1].1, "{seen:?}");
        // Playing moves it.
        app.find("#play").await?.click().await?;
        let before = f(&cursor(app).await?, "sample");
        app.wait_for(
            &format!(
                "Number(document.querySelector('#path-analysis').dataset.sample) !== {before}"
            ),
            "the cursor to move with the animation",
        )
        .await?;
        show_frame(app, 0).await?;

        // The band: two edges around the whole curve, as wide as the engine's worst case.
        let band = app
            .js("const g = document.querySelector('#path-tolerance-band');
                 return { widen: Number(g.dataset.widen), max: Number(g.dataset.max),
                          edges: [...g.querySelectorAll('polyline.band-edge')].map((e) => e.getAttribute('points')) };")
            .await?;
        let widen = f(&band, "widen");
        assert!(widen >= 1.0 && f(&band, "max") > 0.0, "{band}");
        let edges: Vec<String> = serde_json::from_value(band["edges"].clone()).unwrap_or_default();
        assert_eq!(edges.len(), 2, "{band}");
        let drawn = curve(app, "#coupler-curve").await?;
        let mut far = 0.0f64;
        for e in &edges {
            let pts = crate::browser::svg_points(e);
            assert!(pts.len() > 300, "an edge of {} points", pts.len());
            for p in pts {
                far = far.max(distance_to_polyline(p, &drawn));
            }
        }
        // Drawn at least 3 px wide (widened if need be), and hugging the curve.
        assert!(
            far > 2.0 && far < 40.0,
            "the band reaches {far} px from the curve"
        );

        // The most sensitive dimension is named, and heads the table.
        let named = app
            .attr("#path-analysis-sensitive", "data-most-sensitive")
            .await?
            .unwrap_or_default();
        let first = app
            .attr("#path-analysis-sensitive tbody tr", "data-dimension")
            .await?;
        assert!(!named.is_empty());
        assert_eq!(first.as_deref(), Some(named.as_str()));
        let strong = app.find(".most-sensitive").await?.text().await?;
        assert_eq!(strong, named);

        // The guide's picture of the analysis view: the drawing with its band, the charts.
        app.driver.set_window_rect(0, 0, 1440, 2200).await?;
        app.js("window.scrollTo(0, 0);").await?;
        let work = app.find("#page-path .work").await?;
        let shot = work
            .screenshot(&screenshots().join("explorer-analysis.png"))
            .await;
        app.driver.set_window_rect(0, 0, 1440, 1000).await?;
        shot
    });
}

/// What the path page shows: the task points, the selected row, the drawn curve and the
/// analysis inputs.
async fn path_view(app: &App) -> WebDriverResult<Value> {
    app.js(
        "return { points: [...document.querySelectorAll('#path-canvas-task circle')].map((c) => [Number(c.dataset.x), Number(c.dataset.y)]),
                  selected: document.querySelector('#path-results tr.selected') && document.querySelector('#path-results tr.selected').dataset.index,
                  curve: document.querySelector('#coupler-curve') && document.querySelector('#coupler-curve').getAttribute('points'),
                  k: document.querySelector('#path-k').value,
                  tolerance: document.querySelector('#path-analysis-tolerance').value,
                  band: Boolean(document.querySelector('#path-tolerance-band path')) };",
    )
    .await
}

async fn wait_restored(app: &App, what: &str) -> WebDriverResult<()> {
    app.wait_for(
        &format!("document.body.dataset.restored === '{what}' && document.querySelector('#path-results tr.selected') && document.querySelector('#path-analysis[data-ready]') && document.querySelector('#path-tolerance-band path')"),
        "the restored view",
    )
    .await?;
    Ok(())
}

#[test]
fn a_saved_project_loaded_after_a_reload_and_its_link_restore_the_same_view() {
    browser_test("project", async |app| {
        upload_table_6_2(app).await?;
        app.js("document.querySelector('#path-k').value = '4';")
            .await?;
        app.find("#path-run").await?.click().await?;
        app.wait_for(
            "document.querySelectorAll('#path-results tbody tr').length === 4 && document.querySelector('#path-analysis[data-ready]')",
            "four results",
        )
        .await?;
        app.find("#path-results tr[data-index=\"2\"]")
            .await?
            .click()
            .await?;
        app.wait_for(
            "document.querySelector('#path-results tr.selected[data-index=\"2\"]') && document.querySelector('#path-analysis[data-ready]')",
            "rank 3 selected",
        )
        .await?;
        analyse(app, "-10", "0.002").await?;
        let before = path_view(app).await?;
        assert_eq!(before["points"].as_array().map(Vec::len), Some(100));
        assert_eq!(before["selected"], json!("2"));

        // Saved: one JSON file, read back by an independent parser.
        let text = run_async(
            app,
            "const a = document.querySelector('#project-save');
             a.dispatchEvent(new Event('focus'));
             while (!a.dataset.ready) await new Promise((r) => setTimeout(r, 50));
             return await (await fetch(a.href)).text();",
        )
        .await?;
        let text = text.as_str().unwrap_or_default().to_string();
        let doc: Value = serde_json::from_str(&text).expect("the project is JSON");
        assert_eq!(doc["format"], "kinatlas-project");
        assert_eq!(doc["version"], 1);
        assert_eq!(doc["page"], "path");
        assert_eq!(doc["task"]["points"], before["points"]);
        assert_eq!(doc["answer"], json!({"index": 2, "cognate": 0}));
        assert_eq!(doc["options"]["path-k"], "4");
        assert_eq!(doc["analysis"]["tolerance"], "0.002");
        let dir = tempfile::tempdir().expect("a temporary directory");
        let file = dir.path().join("table6.2-project.json");
        std::fs::write(&file, &text).expect("the project written");

        // A fresh page knows nothing of it; loading the file restores the view.
        app.driver.refresh().await?;
        app.open("path").await?;
        let blank = path_view(app).await?;
        assert_eq!(blank["points"].as_array().map(Vec::len), Some(0));
        app.find("#project-file")
            .await?
            .send_keys(file.to_string_lossy())
            .await?;
        wait_restored(app, "table6.2-project.json").await?;
        let loaded = path_view(app).await?;
        assert_eq!(loaded, before, "the loaded project's view");
        app.step("project loaded");

        // The link restores it too, from the address alone.
        app.find("#project-link").await?.click().await?;
        let url = app
            .js("return document.querySelector('#project-url').value;")
            .await?
            .as_str()
            .unwrap_or_default()
            .to_string();
        assert!(url.contains("?view=") && url.ends_with("#path"), "{url}");
        app.open("library").await?;
        app.driver.goto(&url).await?;
        app.wait_for("document.body.dataset.ready === 'true'", "the app to load")
            .await?;
        wait_restored(app, "link").await?;
        let linked = path_view(app).await?;
        assert_eq!(linked, before, "the link's view");

        // A file that is not a project is refused by name.
        let bad = dir.path().join("not-a-project.json");
        std::fs::write(&bad, "{\"points\": []}").expect("written");
        app.find("#project-file")
            .await?
            .send_keys(bad.to_string_lossy())
            .await?;
        app.wait_for("!document.querySelector('#message').hidden", "the error")
            .await?;
        let message = app.message().await?.unwrap_or_default();
        assert!(
            message.contains("not-a-project.json") && message.contains("not a kinatlas project"),
            "{message}"
        );
        app.find("#message-close").await?.click().await?;
        Ok(())
    });
}

#[test]
fn the_drawing_exports_as_png_and_as_an_animated_svg() {
    browser_test("exports", async |app| {
        upload_table_6_2(app).await?;
        let png = run_async(
            app,
            "const a = document.querySelector('#export-png');
             a.dispatchEvent(new Event('focus'));
             while (!a.dataset.ready) await new Promise((r) => setTimeout(r, 50));
             const bytes = new Uint8Array(await (await fetch(a.href)).arrayBuffer());
             return { magic: Array.from(bytes.slice(0, 8)), size: bytes.length };",
        )
        .await?;
        assert_eq!(
            png["magic"],
            json!([137, 80, 78, 71, 13, 10, 26, 10]),
            "{png}"
        );
        assert!(f(&png, "size") > 5000.0, "{png}");
        let svg = run_async(
            app,
            "const a = document.querySelector('#export-svg');
             a.dispatchEvent(new Event('focus'));
             while (!a.dataset.ready) await new Promise((r) => setTimeout(r, 50));
             const text = await (await fetch(a.href)).text();
             const doc = new DOMParser().parseFromString(text, 'image/svg+xml');
             const frames = [...doc.querySelectorAll('[data-layer=\"mech\"] > g.frame')];
             return { text, error: doc.querySelector('parsererror') ? doc.querySelector('parsererror').textContent : null,
                      frames: frames.length,
                      animated: frames.filter((g) => g.querySelector(':scope > animate[attributeName=\"visibility\"][repeatCount=\"indefinite\"]')).length,
                      points: frames.map((g) => g.querySelector('.coupler-point') && Number(g.querySelector('.coupler-point').getAttribute('data-x'))),
                      ids: new Set([...doc.querySelectorAll('[id]')].map((e) => e.id)).size === doc.querySelectorAll('[id]').length,
                      slider: Number(document.querySelector('#input-slider').max) + 1 };",
        )
        .await?;
        assert!(svg["error"].is_null(), "{}", svg["error"]);
        assert_eq!(
            svg["ids"],
            json!(true),
            "every id in the animated SVG is unique"
        );
        let n = f(&svg, "frames");
        assert_eq!(n, f(&svg, "slider"), "one frame group per animation frame");
        assert_eq!(f(&svg, "animated"), n);
        let points: Vec<Option<f64>> =
            serde_json::from_value(svg["points"].clone()).unwrap_or_default();
        assert!(points.iter().all(Option::is_some));
        let distinct = points.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(
            distinct as f64 > 0.9 * n,
            "the frames move: {distinct} changes"
        );
        let text = svg["text"].as_str().unwrap_or_default();
        assert!(
            text.starts_with("<?xml") || text.starts_with("<svg"),
            "{}",
            &text[..80.min(text.len())]
        );
        assert!(text.contains("calcMode=\"discrete\""));
        Ok(())
    });
}

/// The screen offset of task point `i` from the canvas's centre (what the mouse moves by).
async fn offset_of(app: &App, i: usize) -> WebDriverResult<(i64, i64)> {
    let v = app
        .js(&format!(
            "const c = document.querySelector('#path-canvas').getBoundingClientRect();
             const p = document.querySelector('#path-canvas-task circle[data-index=\"{i}\"]').getBoundingClientRect();
             return [p.x + p.width / 2 - (c.x + c.width / 2), p.y + p.height / 2 - (c.y + c.height / 2)];"
        ))
        .await?;
    Ok((
        v[0].as_f64().unwrap_or_default().round() as i64,
        v[1].as_f64().unwrap_or_default().round() as i64,
    ))
}

async fn task_points(app: &App) -> WebDriverResult<Vec<(f64, f64)>> {
    let v = app
        .js("return [...document.querySelectorAll('#path-canvas-task circle')].map((c) => [Number(c.dataset.x), Number(c.dataset.y)]);")
        .await?;
    Ok(serde_json::from_value(v).unwrap_or_default())
}

#[test]
fn task_editing_moves_deletes_and_inserts_points_and_undo_restores_them() {
    browser_test("task-editing", async |app| {
        app.open("path").await?;
        app.find("#path-file")
            .await?
            .send_keys(example("table6.2-open.csv"))
            .await?;
        app.wait_for(
            "document.querySelector('#path-results tr[data-rank=\"1\"]') && document.querySelector('#path-analysis[data-ready]')",
            "the open path answered",
        )
        .await?;
        let original = task_points(app).await?;
        let n = original.len();
        assert!(n > 30);
        let canvas = app.find("#path-canvas").await?;
        let mouse = || {
            app.driver
                .action_chain_with_delay(None, Some(std::time::Duration::from_millis(15)))
        };
        app.find("#path-canvas-edit").await?.click().await?;
        assert_eq!(
            app.attr("#path-canvas-edit", "aria-pressed")
                .await?
                .as_deref(),
            Some("true")
        );

        // Move: drag point 10.
        let (x, y) = offset_of(app, 10).await?;
        mouse()
            .move_to_element_with_offset(&canvas, x, y)
            .click_and_hold()
            .move_to_element_with_offset(&canvas, x + 20, y - 15)
            .move_to_element_with_offset(&canvas, x + 40, y - 30)
            .release()
            .perform()
            .await?;
        let moved = task_points(app).await?;
        assert_eq!(moved.len(), n);
        assert!(
            moved[10].0 > original[10].0 && moved[10].1 > original[10].1,
            "{:?} → {:?}",
            original[10],
            moved[10]
        );
        assert_eq!(&moved[..10], &original[..10]);
        assert_eq!(&moved[11..], &original[11..]);
        // The task changed: the answers are gone.
        app.wait_for(
            "document.querySelector('#path-results tr.empty') && document.querySelector('#path-analysis').hidden",
            "the answer dropped",
        )
        .await?;
        app.find("#path-canvas-undo").await?.click().await?;
        assert_eq!(task_points(app).await?, original, "undo of the move");

        // Delete: select point 20, delete it.
        let (x, y) = offset_of(app, 20).await?;
        mouse()
            .move_to_element_with_offset(&canvas, x, y)
            .click()
            .perform()
            .await?;
        assert_eq!(
            app.attr("#path-canvas-task circle.selected", "data-index")
                .await?
                .as_deref(),
            Some("20")
        );
        app.find("#path-canvas-delete").await?.click().await?;
        let deleted = task_points(app).await?;
        assert_eq!(deleted.len(), n - 1);
        assert_eq!(deleted[20], original[21]);
        assert_eq!(
            app.find("#path-count").await?.text().await?,
            format!("{} points", n - 1)
        );
        app.find("#path-canvas-undo").await?.click().await?;
        assert_eq!(task_points(app).await?, original, "undo of the delete");

        // Insert: a double click beside the segment 30–31 puts a point between them.
        let (ax, ay) = offset_of(app, 30).await?;
        let (bx, by) = offset_of(app, 31).await?;
        mouse()
            .move_to_element_with_offset(&canvas, (ax + bx) / 2, (ay + by) / 2 + 1)
            .double_click()
            .perform()
            .await?;
        let inserted = task_points(app).await?;
        assert_eq!(inserted.len(), n + 1);
        let p = inserted[31];
        let (a, b) = (original[30], original[31]);
        let lo = (a.0.min(b.0), a.1.min(b.1));
        let hi = (a.0.max(b.0), a.1.max(b.1));
        let span = (b.0 - a.0).hypot(b.1 - a.1);
        assert!(
            p.0 > lo.0 - span && p.0 < hi.0 + span && p.1 > lo.1 - span && p.1 < hi.1 + span,
            "{p:?} is not between {a:?} and {b:?}"
        );
        assert_eq!(&inserted[..31], &original[..31]);
        assert_eq!(&inserted[32..], &original[31..]);
        app.find("#path-canvas-undo").await?.click().await?;
        assert_eq!(task_points(app).await?, original, "undo of the insert");

        // Snap: a dragged point lands on the grid.
        app.find("#path-canvas-snap").await?.click().await?;
        let (x, y) = offset_of(app, 5).await?;
        mouse()
            .move_to_element_with_offset(&canvas, x, y)
            .click_and_hold()
            .move_to_element_with_offset(&canvas, x + 17, y + 9)
            .move_to_element_with_offset(&canvas, x + 33, y + 21)
            .release()
            .perform()
            .await?;
        let snapped = task_points(app).await?[5];
        let labels = app
            .js("return [...document.querySelectorAll('#path-canvas .grid text')].map((t) => t.textContent);")
            .await?;
        let steps: Vec<f64> = serde_json::from_value::<Vec<String>>(labels)
            .unwrap_or_default()
            .iter()
            .filter_map(|t| t.replace('−', "-").parse().ok())
            .collect();
        let step = (steps[1] - steps[0]).abs();
        for c in [snapped.0, snapped.1] {
            let k = c / step;
            assert!(
                (k - k.round()).abs() < 1e-6,
                "{c} is not on the grid of step {step}"
            );
        }
        app.find("#path-canvas-undo").await?.click().await?;
        assert_eq!(
            task_points(app).await?,
            original,
            "undo of the snapped move"
        );

        // Pan: a drag on empty canvas moves the view, not the task.
        let before = offset_of(app, 0).await?;
        mouse()
            .move_to_element_with_offset(&canvas, 400, -200)
            .click_and_hold()
            .move_to_element_with_offset(&canvas, 380, -190)
            .move_to_element_with_offset(&canvas, 340, -170)
            .release()
            .perform()
            .await?;
        let after = offset_of(app, 0).await?;
        assert!(
            ((after.0 - before.0) + 60).abs() <= 2 && ((after.1 - before.1) - 30).abs() <= 2,
            "{before:?} → {after:?}"
        );
        assert_eq!(task_points(app).await?, original, "a pan keeps the task");
        Ok(())
    });
}

#[test]
fn poses_typed_by_hand_are_read_by_the_task_layer_in_degrees() {
    browser_test("hand-poses", async |app| {
        app.open("motion").await?;
        let area = app.find("#motion-hand-poses").await?;
        area.send_keys("0, 0, 0\n1 0.2 10\n2;0.6;20\n3, 1.2, 30\n4, 2, 40\n4.8, 3, 50\n")
            .await?;
        app.find("#motion-hand-use").await?.click().await?;
        app.wait_for(
            "document.querySelectorAll('#motion-canvas [data-pose]').length === 6 && document.querySelector('#motion-maps canvas')",
            "the typed poses answered",
        )
        .await?;
        let count = app.find("#motion-count").await?.text().await?;
        assert_eq!(count, "6 poses · poses typed by hand");
        let v = app
            .js("return [...document.querySelectorAll('#motion-canvas [data-pose]')].map((p) => [Number(p.dataset.x), Number(p.dataset.y), Number(p.dataset.theta)]);")
            .await?;
        let poses: Vec<(f64, f64, f64)> = serde_json::from_value(v).unwrap_or_default();
        assert_eq!(poses[2].0, 2.0);
        assert_eq!(poses[2].1, 0.6);
        assert!(
            (poses[2].2 - 20f64.to_radians()).abs() < 1e-12,
            "{:?}",
            poses[2]
        );
        assert!(
            (poses[5].2 - 50f64.to_radians()).abs() < 1e-12,
            "{:?}",
            poses[5]
        );
        Ok(())
    });
}

/// Whether two JSON documents are equal, their numbers compared as f64 (JavaScript writes
/// 60.0 as 60).
fn same_numbers(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same_numbers(p, q))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_numbers(v, w)))
        }
        _ => a == b,
    }
}

/// The Motion page's analysis cursor and where the frame shown puts the body and its joints.
async fn motion_cursor(app: &App) -> WebDriverResult<Value> {
    app.js(
        "const a = document.querySelector('#motion-analysis').dataset;
         const b = document.querySelector('#motion-body').dataset;
         const near = [[Number(b.x), Number(b.y)], ...[...document.querySelectorAll('#motion-canvas [data-layer=\"mech\"] [data-joint]')].map((e) => [Number(e.dataset.x), Number(e.dataset.y)])];
         return { sample: Number(a.sample), frame: Number(a.frame), x: Number(a.x), y: Number(a.y), body: Number(b.frame), near,
                  charts: [...document.querySelectorAll('#motion-analysis-charts .cursor')].map((l) => Number(l.dataset.sample)) };",
    )
    .await
}

#[test]
fn a_motion_answer_with_a_linkage_gets_the_analysis_view_following_its_poses() {
    browser_test("motion-analysis", async |app| {
        app.open("motion").await?;
        app.js(
            "window.__analyze = [];
             const fetch0 = window.fetch.bind(window);
             window.fetch = async (url, init) => {
               const r = await fetch0(url, init);
               if (String(url).endsWith('/api/analyze')) window.__analyze.push({ body: JSON.parse(init.body), answer: await r.clone().json() });
               return r;
             };",
        )
        .await?;
        let select = app.find("#motion-example").await?;
        thirtyfour::components::SelectElement::new(&select)
            .await?
            .select_by_value("ch7.6-crank-rocker-motion.csv")
            .await?;
        app.wait_for(
            "document.querySelector('#motion-results tr[data-type=\"four-bar\"]')",
            "a four-bar among the motion answers",
        )
        .await?;
        app.find("#motion-results tr[data-type=\"four-bar\"]")
            .await?
            .click()
            .await?;
        app.wait_for(
            "!document.querySelector('#motion-analysis').hidden && document.querySelector('#motion-analysis[data-ready]') && window.__analyze.length",
            "the four-bar's analysis",
        )
        .await?;
        app.step("motion analysis");
        // What the page analysed is the answer's mechanism with its linkage, as the engine
        // answers it.
        let call = app
            .js("return window.__analyze[window.__analyze.length - 1];")
            .await?;
        assert!(
            call["body"]["mechanism"]["linkage"].is_object(),
            "{}",
            call["body"]
        );
        let (status, engine) = app._processes._server.post("/api/analyze", &call["body"]);
        assert_eq!(status, 200, "{engine}");
        assert!(
            same_numbers(&engine, &call["answer"]),
            "the page's analysis is not the engine's"
        );
        let samples = app.attr("#motion-analysis", "data-samples").await?;
        assert_eq!(samples, Some(engine["samples"].to_string()));
        for id in [
            "#motion-chart-speed",
            "#motion-chart-acceleration",
            "#motion-chart-transmission",
        ] {
            let d = app.attr(&format!("{id} path.series"), "d").await?;
            assert!(
                d.as_deref().is_some_and(|d| d.matches('L').count() > 100),
                "{id} has no line: {d:?}"
            );
        }
        // The cursor follows the poses: at the sample whose traced point is where the frame
        // shown puts the body or one of its joints.
        app.js("const p = document.querySelector('#motion-play'); if (p.dataset.playing === 'true') p.click();")
            .await?;
        let n: usize = app
            .attr("#motion-slider", "max")
            .await?
            .and_then(|m| m.parse().ok())
            .expect("the slider's last frame");
        let xs: Vec<f64> = engine["points"]
            .as_array()
            .expect("points")
            .iter()
            .filter_map(|p| p[0].as_f64())
            .collect();
        let ys: Vec<f64> = engine["points"]
            .as_array()
            .expect("points")
            .iter()
            .filter_map(|p| p[1].as_f64())
            .collect();
        let span = |v: &[f64]| {
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        let size = span(&xs).hypot(span(&ys));
        let mut samples = Vec::new();
        for frame in [n / 6, n / 2, 5 * n / 6] {
            app.js(&format!(
                "const s = document.querySelector('#motion-slider'); s.value = '{frame}'; s.dispatchEvent(new Event('input'));"
            ))
            .await?;
            let c = motion_cursor(app).await?;
            assert_eq!(f(&c, "frame") as usize, frame, "{c}");
            assert_eq!(f(&c, "body") as usize, frame, "{c}");
            let charts: Vec<f64> = serde_json::from_value(c["charts"].clone()).unwrap_or_default();
            assert_eq!(charts.len(), 3, "{c}");
            assert!(charts.iter().all(|&s| s == f(&c, "sample")), "{c}");
            let near: Vec<(f64, f64)> =
                serde_json::from_value(c["near"].clone()).unwrap_or_default();
            let gap = near
                .iter()
                .map(|&(x, y)| (x - f(&c, "x")).hypot(y - f(&c, "y")))
                .fold(f64::INFINITY, f64::min);
            assert!(
                gap < 0.03 * size,
                "frame {frame}: the cursor's traced point is {gap} from the body (size {size}): {c}"
            );
            samples.push(f(&c, "sample"));
        }
        assert!(
            samples[0] != samples[1] && samples[1] != samples[2],
            "{samples:?}"
        );
        app.screenshot("analysis").await?;
        // A result without a linkage has none.
        app.find("#motion-results tr[data-type=\"geared-2r\"]")
            .await?
            .click()
            .await?;
        app.wait_for(
            "document.querySelector('#motion-mechanism[data-type=\"geared-2r\"]') && document.querySelector('#motion-analysis').hidden",
            "the geared 2R shown without an analysis",
        )
        .await?;
        Ok(())
    });
}
