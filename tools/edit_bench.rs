//! Edit-to-answer latency of the explorer's editing, through `kinatlas serve` on the default
//! library: the Table 6.2 path answered, then 200 scripted drags of its rank-1 four-bar
//! (each fixed pivot, moving joint and the traced point in turn, moved along a small
//! circle in steps), every step one `POST /api/linkage/frames` with the task — what the page
//! sends while a joint is dragged — timed from request to parsed answer (p50, p99; target
//! p50 ≤ 30 ms), and every answer's fit checked finite and its links verified.
//!
//! `cargo run --release --example edit_bench [-- --library FILE --drags N --steps N]`

mod common;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use common::{quantile, serve_in_background};
use kinatlas::library::atlas::default_library_path;
use serde_json::{json, Value};

/// Edit-to-answer latency of the explorer's editing.
#[derive(Parser)]
struct Args {
    /// The library served [default: the default library].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Scripted drags.
    #[arg(long, default_value_t = 200)]
    drags: usize,
    /// Re-simulations per drag (pointer moves answered).
    #[arg(long, default_value_t = 5)]
    steps: usize,
}

fn post(agent: &ureq::Agent, url: &str, body: &Value) -> anyhow::Result<Value> {
    let mut response = agent
        .post(url)
        .header("content-type", "application/json")
        .send(body.to_string())?;
    let text = response.body_mut().read_to_string()?;
    anyhow::ensure!(response.status() == 200, "{url}: {text}");
    Ok(serde_json::from_str(&text)?)
}

fn main() -> anyhow::Result<()> {
    let Args {
        library,
        drags,
        steps,
    } = Args::parse();
    let file = library.unwrap_or_else(default_library_path);
    let base = serve_in_background(&file)?;
    let agent: ureq::Agent = ureq::Agent::config_builder().build().into();

    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/library/examples/table6.2-closed.csv"
    );
    let text = std::fs::read_to_string(example)?;
    let task = post(
        &agent,
        &format!("{base}/api/task/read"),
        &json!({"text": text, "name": "table6.2-closed.csv", "kind": "path"}),
    )?;
    let points = task["points"].clone();
    let answer = post(
        &agent,
        &format!("{base}/api/query/path"),
        &json!({"points": points}),
    )?;
    let linkage = answer["results"][0]["mechanism"]["linkage"].clone();
    anyhow::ensure!(linkage.is_object(), "rank 1 has no linkage: {answer}");
    let joints: Vec<[f64; 2]> = serde_json::from_value(linkage["joints"].clone())?;
    let size = joints
        .iter()
        .flat_map(|p| joints.iter().map(move |q| (p[0] - q[0]).hypot(p[1] - q[1])))
        .fold(0.0, f64::max);
    println!(
        "rank 1: {} joints, fit {:.4} %",
        joints.len(),
        answer["results"][0]["fit_error"]
            .as_f64()
            .unwrap_or(f64::NAN)
            * 100.0
    );

    let url = format!("{base}/api/linkage/frames");
    // Warm the connection and the route.
    post(&agent, &url, &json!({"linkage": linkage, "points": points}))?;
    let mut ms = Vec::with_capacity(drags * steps);
    let mut refused = 0usize;
    for d in 0..drags {
        let joint = d % joints.len();
        let radius = 0.01 * size * (1 + d % 3) as f64;
        let start = (d as f64) * 0.7;
        for k in 1..=steps {
            let a = start + std::f64::consts::TAU * k as f64 / steps as f64;
            let mut edited = linkage.clone();
            edited["joints"][joint] = json!([
                joints[joint][0] + radius * a.cos(),
                joints[joint][1] + radius * a.sin()
            ]);
            let body = json!({"linkage": edited, "points": points, "frames": 120});
            let t = Instant::now();
            let mut response = agent
                .post(&url)
                .header("content-type", "application/json")
                .send(body.to_string())?;
            let text = response.body_mut().read_to_string()?;
            let status = response.status();
            let doc: Value = serde_json::from_str(&text)?;
            ms.push(t.elapsed().as_secs_f64() * 1e3);
            if status != 200 {
                // An edit past a toggle is refused, as the page shows it.
                refused += 1;
                continue;
            }
            anyhow::ensure!(
                doc["fit_error"].as_f64().is_some_and(f64::is_finite),
                "no fit: {text}"
            );
            anyhow::ensure!(
                doc["verification"]["verified"] == true,
                "not verified: {text}"
            );
        }
    }
    let p50 = quantile(&mut ms, 0.5);
    println!(
        "{drags} drags x {steps} steps: {} re-simulations ({refused} refused), edit-to-answer p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms; target p50 <= 30 ms {}",
        ms.len(),
        p50,
        quantile(&mut ms, 0.99),
        quantile(&mut ms, 1.0),
        if p50 <= 30.0 { "met" } else { "NOT met" }
    );
    Ok(())
}
