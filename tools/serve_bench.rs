//! Warm API latency of `kinatlas serve` on the default library: path queries from 1 and 8
//! concurrent clients (p50, p99), and motion queries.
//!
//! `cargo run --release --example serve_bench [-- --library FILE --requests N]`

mod common;

use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use common::{noisy_path, quantile, serve_in_background};
use kinatlas::library::atlas::default_library_path;
use kinatlas::numeric::rng::SplitMix64;
use serde_json::{json, Value};

/// Milliseconds of each `POST route` of `bodies`, all answered 200.
fn timed(agent: &ureq::Agent, url: &str, bodies: &[Value]) -> anyhow::Result<Vec<f64>> {
    bodies
        .iter()
        .map(|body| {
            let t = Instant::now();
            let mut response = agent
                .post(url)
                .header("content-type", "application/json")
                .send(body.to_string())?;
            let text = response.body_mut().read_to_string()?;
            anyhow::ensure!(response.status() == 200, "{url}: {text}");
            Ok(t.elapsed().as_secs_f64() * 1e3)
        })
        .collect()
}

fn report(label: &str, ms: &mut [f64]) {
    println!(
        "{label:<28} {:>4} requests  p50 {:>7.1} ms  p99 {:>7.1} ms  max {:>7.1} ms",
        ms.len(),
        quantile(ms, 0.5),
        quantile(ms, 0.99),
        quantile(ms, 1.0)
    );
}

/// Warm API latency of `kinatlas serve`.
#[derive(Parser)]
struct Args {
    /// The library served [default: the default library].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// Path and motion tasks sent.
    #[arg(long, default_value_t = 40)]
    requests: usize,
}

fn main() -> anyhow::Result<()> {
    let Args { library, requests } = Args::parse();
    let file = library.unwrap_or_else(default_library_path);
    let base = serve_in_background(&file)?;
    let agent: ureq::Agent = ureq::Agent::config_builder().build().into();

    let mut rng = SplitMix64::new(5);
    let paths: Vec<Value> = (0..requests)
        .map(|i| {
            let points = noisy_path(&mut rng, i % 2 == 0);
            json!({"points": points.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>()})
        })
        .collect();
    let path_url = format!("{base}/api/query/path");
    timed(&agent, &path_url, &paths[..2])?; // warm-up
    report("path, 1 client", &mut timed(&agent, &path_url, &paths)?);
    {
        let clients = 8;
        let t = Instant::now();
        let mut all: Vec<f64> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..clients)
                .map(|_| scope.spawn(|| timed(&agent, &path_url, &paths)))
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().map_err(|_| anyhow::anyhow!("a client panicked"))?)
                .collect::<anyhow::Result<Vec<Vec<f64>>>>()
        })?
        .concat();
        report(&format!("path, {clients} clients"), &mut all);
        println!(
            "{:<28} {:.1} queries/s",
            "",
            all.len() as f64 / t.elapsed().as_secs_f64()
        );
    }
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    let poses = |name: &str| -> anyhow::Result<Value> {
        let poses = kinatlas::input::read_poses(&examples.join(name))?;
        Ok(json!(poses
            .iter()
            .map(|p| [p.x, p.y, p.theta])
            .collect::<Vec<_>>()))
    };
    let motion_url = format!("{base}/api/query/motion");
    let ch76 = json!({"poses": poses("ch7.6-crank-rocker-motion.csv")?});
    report(
        "motion ch7.6, 1 client",
        &mut timed(&agent, &motion_url, &vec![ch76; 5])?,
    );
    let t82 =
        json!({"poses": poses("table8.2-control-positions.csv")?, "options": {"bspline": 100}});
    report(
        "motion table8.2, 1 client",
        &mut timed(&agent, &motion_url, &vec![t82; 3])?,
    );
    Ok(())
}
