//! The designer edits an answer in real Chromium: a fixed pivot dragged with the mouse, the
//! curve and fit re-simulated by the engine, undone and redone from the keyboard, and the
//! edited four-bar refined from where it is (the harness of [`crate::browser`]).

use std::time::Duration;

use serde_json::{json, Value};
use thirtyfour::prelude::*;

use crate::browser::{browser_test, curve, example, upload_table_6_2, App};

/// The edit panel's figures: its shown linkage, its fit and how many edits it recorded.
async fn edit_state(app: &App) -> WebDriverResult<(Value, f64, usize)> {
    let v = app
        .js("const d = document.querySelector('#path-edit').dataset; return [d.linkage, d.fit, d.edits];")
        .await?;
    let linkage: Value = serde_json::from_str(v[0].as_str().unwrap_or("null")).expect("linkage");
    let fit: f64 = v[1].as_str().unwrap_or("").parse().expect("a fit");
    let edits: usize = v[2].as_str().unwrap_or("").parse().expect("an edit count");
    Ok((linkage, fit, edits))
}

/// Waits for the panel to have recorded `edits` edits and to have nothing in flight.
async fn settled(app: &App, edits: usize, what: &str) -> WebDriverResult<()> {
    app.wait_for(
        &format!(
            "(() => {{ const d = document.querySelector('#path-edit').dataset; return d.edits === '{edits}' && d.state === 'idle'; }})()"
        ),
        what,
    )
    .await?;
    // An answer still drawing (a frame) finishes before the figures are read.
    tokio::time::sleep(Duration::from_millis(100)).await;
    Ok(())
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
        let pivot = app.find("#path-canvas [data-joint=\"B0\"]").await?;
        let mut drag = app
            .driver
            .action_chain_with_delay(None, Some(Duration::from_millis(30)))
            .click_and_hold_element(&pivot);
        for _ in 0..4 {
            drag = drag.move_by_offset(10, 0);
        }
        drag.release().perform().await?;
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
