//! The designer edits an answer in real Chromium: a fixed pivot dragged with the mouse, the
//! curve and fit re-simulated by the engine, undone and redone from the keyboard, and the
//! edited four-bar refined from where it is; the downloads give the edited mechanism; the
//! Synthesis page's design is edited the same way (the harness of [`crate::browser`]).

use std::io::Cursor;
use std::time::Duration;

use serde_json::{json, Value};
use thirtyfour::prelude::*;

use crate::browser::{browser_test, curve, example, upload_table_6_2, App};

/// The edit panel `panel`'s figures: its shown linkage, its fit and how many edits it recorded.
async fn panel_state(app: &App, panel: &str) -> WebDriverResult<(Value, f64, usize)> {
    let v = app
        .js(&format!(
            "const d = document.querySelector('{panel}').dataset; return [d.linkage, d.fit, d.edits];"
        ))
        .await?;
    let linkage: Value = serde_json::from_str(v[0].as_str().unwrap_or("null")).expect("linkage");
    let fit: f64 = v[1].as_str().unwrap_or("").parse().expect("a fit");
    let edits: usize = v[2].as_str().unwrap_or("").parse().expect("an edit count");
    Ok((linkage, fit, edits))
}

/// The Path page's edit panel's figures.
async fn edit_state(app: &App) -> WebDriverResult<(Value, f64, usize)> {
    panel_state(app, "#path-edit").await
}

/// Waits for the panel `panel` to have recorded `edits` edits and to have nothing in flight.
async fn panel_settled(app: &App, panel: &str, edits: usize, what: &str) -> WebDriverResult<()> {
    app.wait_for(
        &format!(
            "(() => {{ const d = document.querySelector('{panel}').dataset; return d.edits === '{edits}' && d.state === 'idle'; }})()"
        ),
        what,
    )
    .await?;
    // An answer still drawing (a frame) finishes before the figures are read.
    tokio::time::sleep(Duration::from_millis(100)).await;
    Ok(())
}

async fn settled(app: &App, edits: usize, what: &str) -> WebDriverResult<()> {
    panel_settled(app, "#path-edit", edits, what).await
}

/// Drags the element `css` selects 40 px to the right with the mouse, in four steps.
async fn drag_right(app: &App, css: &str) -> WebDriverResult<()> {
    let pivot = app.find(css).await?;
    let mut drag = app
        .driver
        .action_chain_with_delay(None, Some(Duration::from_millis(30)))
        .click_and_hold_element(&pivot);
    for _ in 0..4 {
        drag = drag.move_by_offset(10, 0);
    }
    drag.release().perform().await
}

/// The text behind the download link `css` (a `blob:` URL), fetched in the page.
async fn download_text(app: &App, css: &str) -> WebDriverResult<String> {
    let href = app
        .wait_for(
            &format!("(document.querySelector('{css}').getAttribute('href') || '').startsWith('blob:') && document.querySelector('{css}').href"),
            css,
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
    Ok(text)
}

/// The centres of the DXF `text`'s circles on layer `layer`.
fn dxf_circles(text: &str, layer: &str) -> Vec<(f64, f64)> {
    let drawing = dxf::Drawing::load(&mut Cursor::new(text.as_bytes()))
        .unwrap_or_else(|e| panic!("the download is not DXF ({e}): {text:.200}"));
    drawing
        .entities()
        .filter(|e| e.common.layer == layer)
        .filter_map(|e| match &e.specific {
            dxf::entities::EntityType::Circle(c) => Some((c.center.x, c.center.y)),
            _ => None,
        })
        .collect()
}

fn joint_at(linkage: &Value, i: usize) -> (f64, f64) {
    let p = &linkage["joints"][i];
    (
        p[0].as_f64().expect("a joint's x"),
        p[1].as_f64().expect("a joint's y"),
    )
}

/// The Table 6.2 task as the engine reads it.
fn task_points(app: &App) -> Value {
    let text = std::fs::read_to_string(example("table6.2-closed.csv")).expect("the example");
    let (status, task) = app._processes._server.post(
        "/api/task/read",
        &json!({"text": text, "name": "table6.2-closed.csv", "kind": "path"}),
    );
    assert_eq!(status, 200, "{task}");
    task["points"].clone()
}

/// The engine's fit of `linkage` to `points`, asked of the route directly.
fn engine_fit(app: &App, linkage: &Value, points: &Value) -> f64 {
    let (status, answer) = app._processes._server.post(
        "/api/linkage/frames",
        &json!({"linkage": linkage, "points": points}),
    );
    assert_eq!(status, 200, "{answer}");
    answer["fit_error"].as_f64().expect("a fit")
}

async fn ctrl_z(app: &App, shift: bool) -> WebDriverResult<()> {
    let mut keys = app.driver.action_chain().key_down(Key::Control);
    if shift {
        keys = keys.key_down(Key::Shift);
    }
    keys = keys.send_keys("z");
    if shift {
        keys = keys.key_up(Key::Shift);
    }
    keys.key_up(Key::Control).perform().await
}

#[test]
fn a_dragged_pivot_moves_the_curve_and_fit_undo_restores_it_and_refine_recovers() {
    browser_test("edit", async |app| {
        upload_table_6_2(app).await?;
        app.wait_for(
            "!document.querySelector('#path-edit').hidden && document.querySelector('#path-edit').dataset.fit",
            "the edit panel",
        )
        .await?;
        // Paused, so the pivot stays where it is grabbed.
        app.find("#play").await?.click().await?;
        let (answer, fit0, edits) = edit_state(app).await?;
        assert_eq!(edits, 0);
        let shown = app
            .attr_f64("#path-results tr[data-rank=\"1\"]", "data-fit")
            .await?;
        assert!(
            (fit0 - shown).abs() <= 1e-9 * shown,
            "the edit panel's fit {fit0} is the answer's {shown}"
        );
        let curve0 = curve(app, "#coupler-curve").await?;
        let points = task_points(app);

        // Drag the rocker's fixed pivot B0 by 40 px to the right, in steps.
        drag_right(app, "#path-canvas [data-joint=\"B0\"]").await?;
        settled(app, 1, "the drag re-simulated").await?;
        app.step("pivot dragged");
        let (dragged, fit1, _) = edit_state(app).await?;
        let moved =
            dragged["joints"][1][0].as_f64().unwrap() - answer["joints"][1][0].as_f64().unwrap();
        assert!(moved > 0.0, "B0 moved right by {moved}");
        assert!(
            fit1 > fit0,
            "moving a pivot off the best answer worsens its fit: {fit0} -> {fit1}"
        );
        let curve1 = curve(app, "#coupler-curve").await?;
        assert_ne!(curve1, curve0, "the curve is redrawn");
        // The fit shown is the engine's for the edited mechanism.
        let engine = engine_fit(app, &dragged, &points);
        assert!(
            (engine - fit1).abs() <= 1e-12 * engine,
            "shown {fit1}, engine {engine}"
        );
        let text = app
            .find("#path-edit [data-figure=\"fit\"]")
            .await?
            .text()
            .await?;
        assert!(text.ends_with('%'), "the fit shows {text:?}");
        app.screenshot("dragged").await?;

        // Ctrl+Z restores the answer, Ctrl+Shift+Z the edit.
        ctrl_z(app, false).await?;
        app.wait_for(
            &format!("Number(document.querySelector('#path-edit').dataset.fit) === {fit0:e}"),
            "undo",
        )
        .await?;
        let (undone, _, _) = edit_state(app).await?;
        assert_eq!(undone, answer);
        assert_eq!(curve(app, "#coupler-curve").await?, curve0);
        ctrl_z(app, true).await?;
        app.wait_for(
            &format!("Number(document.querySelector('#path-edit').dataset.fit) === {fit1:e}"),
            "redo",
        )
        .await?;
        assert_eq!(edit_state(app).await?.0, dragged);

        // Refined from the edit: no worse than the answer was before the drag.
        app.find("#path-edit-refine").await?.click().await?;
        settled(app, 2, "the refinement").await?;
        app.step("refined");
        let (refined, fit2, _) = edit_state(app).await?;
        assert!(
            fit2 < fit1,
            "the refinement improves the edit: {fit1} -> {fit2}"
        );
        // To the fit's resolution: two refinements to one optimum from different starts
        // stop within a step gaining 1e-7 of the squares, a few parts in a million apart.
        assert!(
            fit2 <= fit0 * (1.0 + 1e-5),
            "refined from the drag {fit2}, the answer before it {fit0}"
        );
        assert_eq!(engine_fit(app, &refined, &points), fit2);
        app.screenshot("refined").await?;
        // The refinement is an edit: undo returns to the drag.
        app.find("#path-edit-undo").await?.click().await?;
        app.wait_for(
            &format!("Number(document.querySelector('#path-edit').dataset.fit) === {fit1:e}"),
            "the refinement undone",
        )
        .await?;
        Ok(())
    });
}

#[test]
fn an_edited_answers_downloads_are_the_edited_mechanism_labelled_so() {
    browser_test("edit-downloads", async |app| {
        upload_table_6_2(app).await?;
        app.wait_for(
            "!document.querySelector('#path-edit').hidden && document.querySelector('#path-edit').dataset.fit",
            "the edit panel",
        )
        .await?;
        app.find("#play").await?.click().await?;
        let (answer, _, _) = edit_state(app).await?;
        assert_eq!(
            app.attr("#download-dxf", "data-edited").await?.as_deref(),
            Some("false")
        );
        let csv0 = download_text(app, "#download-csv").await?;
        drag_right(app, "#path-canvas [data-joint=\"B0\"]").await?;
        settled(app, 1, "the drag re-simulated").await?;
        let (dragged, fit, _) = edit_state(app).await?;
        let (b0, was) = (joint_at(&dragged, 1), joint_at(&answer, 1));
        assert!(b0.0 > was.0, "B0 moved right: {was:?} -> {b0:?}");
        // Every link says it gives the edit.
        for (css, name) in [
            ("#download-json", "kinatlas-path-edited.json"),
            ("#download-svg", "kinatlas-mechanism-edited.svg"),
            ("#download-csv", "coupler-curve-edited.csv"),
            ("#download-dxf", "kinatlas-mechanism-edited.dxf"),
        ] {
            assert_eq!(
                app.attr(css, "data-edited").await?.as_deref(),
                Some("true"),
                "{css}"
            );
            assert_eq!(
                app.attr(css, "download").await?.as_deref(),
                Some(name),
                "{css}"
            );
            let text = app.find(css).await?.text().await?;
            assert!(text.ends_with("(edited)"), "{css} reads {text:?}");
        }
        // The JSON is the edited mechanism with the engine's figures, and the answer it came from.
        let json: Value = serde_json::from_str(&download_text(app, "#download-json").await?)
            .expect("the JSON download parses");
        assert_eq!(json["edited"], json!(true));
        assert_eq!(json["mechanism"]["linkage"], dragged);
        assert_eq!(json["original"]["linkage"], answer);
        assert_eq!(json["fit_error"].as_f64(), Some(fit));
        // The curve is the edited one's.
        let csv = download_text(app, "#download-csv").await?;
        assert!(
            csv.starts_with("x,y\n") && csv.lines().count() > 100,
            "{csv:.100}"
        );
        assert_ne!(csv, csv0, "the curve download is the edited curve");
        // The DXF, asked of the engine for the edited linkage: its ground holes are at the
        // edited fixed pivots, B0 where it was dragged and not where it was.
        app.find("#download-dxf").await?.click().await?;
        let text = download_text(app, "#download-dxf").await?;
        let holes = dxf_circles(&text, "ground");
        // With the task's points, each where the engine reads it, on layer `task`.
        let drawing = dxf::Drawing::load(&mut Cursor::new(text.as_bytes())).expect("DXF");
        let drawn: Vec<(f64, f64)> = drawing
            .entities()
            .filter_map(|e| match &e.specific {
                dxf::entities::EntityType::ModelPoint(p) if e.common.layer == "task" => {
                    Some((p.location.x, p.location.y))
                }
                _ => None,
            })
            .collect();
        let task: Vec<(f64, f64)> = task_points(app)
            .as_array()
            .expect("points")
            .iter()
            .map(|p| (p[0].as_f64().expect("x"), p[1].as_f64().expect("y")))
            .collect();
        assert_eq!(drawn, task);
        assert_eq!(holes.len(), 2, "two fixed pivots: {holes:?}");
        let near = |p: (f64, f64), q: (f64, f64)| {
            (p.0 - q.0).hypot(p.1 - q.1) <= 1e-9 * (1.0 + q.0.hypot(q.1))
        };
        assert!(
            holes.iter().any(|&h| near(h, b0)),
            "no hole at the dragged B0 {b0:?}: {holes:?}"
        );
        assert!(
            !holes.iter().any(|&h| near(h, was)),
            "a hole where B0 was {was:?}: {holes:?}"
        );
        assert!(
            holes.iter().any(|&h| near(h, joint_at(&dragged, 0))),
            "no hole at A0: {holes:?}"
        );
        // Undone, the downloads are the answer's again.
        app.find("#path-edit-undo").await?.click().await?;
        app.wait_for(
            "document.querySelector('#download-dxf').dataset.edited === 'false'",
            "the downloads back to the answer",
        )
        .await?;
        assert_eq!(
            app.attr("#download-json", "download").await?.as_deref(),
            Some("kinatlas-path.json")
        );
        let json: Value = serde_json::from_str(&download_text(app, "#download-json").await?)
            .expect("the JSON download parses");
        assert!(json["results"].is_array(), "the answer's JSON again");
        Ok(())
    });
}

#[test]
fn a_synthesized_design_is_edited_its_fit_the_engines_and_undo_restores_it() {
    browser_test("synth-edit", async |app| {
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
        app.find("#synth-edit-start").await?.click().await?;
        app.wait_for(
            "!document.querySelector('#synth-edit').hidden && document.querySelector('#synth-edit').dataset.fit && document.querySelector('#synth-canvas [data-joint=\"B0\"]')",
            "the design drawn from its linkage for editing",
        )
        .await?;
        if app.attr("#synth-play", "data-playing").await?.as_deref() == Some("true") {
            app.find("#synth-play").await?.click().await?;
        }
        let (design, fit0, edits) = panel_state(app, "#synth-edit").await?;
        assert_eq!(edits, 0);
        let points = task_points(app);
        let engine0 = engine_fit(app, &design, &points);
        assert!(
            (engine0 - fit0).abs() <= 1e-12 * engine0,
            "shown {fit0}, engine {engine0}"
        );
        let curve0 = curve(app, "#synth-coupler-curve").await?;
        drag_right(app, "#synth-canvas [data-joint=\"B0\"]").await?;
        panel_settled(app, "#synth-edit", 1, "the drag re-simulated").await?;
        let (dragged, fit1, _) = panel_state(app, "#synth-edit").await?;
        assert!(
            joint_at(&dragged, 1).0 > joint_at(&design, 1).0,
            "B0 moved right"
        );
        assert_ne!(fit1, fit0, "the fit changes with the drag");
        assert_ne!(
            curve(app, "#synth-coupler-curve").await?,
            curve0,
            "the curve is redrawn"
        );
        let engine = engine_fit(app, &dragged, &points);
        assert!(
            (engine - fit1).abs() <= 1e-12 * engine,
            "shown {fit1}, engine {engine}"
        );
        app.screenshot("dragged").await?;
        app.find("#synth-edit-undo").await?.click().await?;
        app.wait_for(
            &format!("Number(document.querySelector('#synth-edit').dataset.fit) === {fit0:e}"),
            "undo",
        )
        .await?;
        assert_eq!(panel_state(app, "#synth-edit").await?.0, design);
        assert_eq!(curve(app, "#synth-coupler-curve").await?, curve0);
        Ok(())
    });
}
