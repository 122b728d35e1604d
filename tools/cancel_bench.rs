//! Cancellation under load: `kinatlas serve` with a 2 s timeout, 4 clients sending the most
//! expensive motion bodies the server's limits allow (20,000 B-spline samples, a 200 x 200
//! map) while 4 others send path queries. Prints the path queries' latency (p50, p99)
//! against an idle server's in the same run, how the expensive requests were answered, and
//! the peak resident memory of the process (server and clients: VmHWM).
//!
//! `cargo run --release --example cancel_bench [-- --library FILE --seconds S]`
//! (without `--library`, the tiny preset is built in a temporary directory).

mod common;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::Parser;
use common::{noisy_path, quantile};
use kinatlas::library::atlas::Atlas;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::serve::serve;
use kinatlas::task::Limits;
use serde_json::json;

/// Cancellation under load.
#[derive(Parser)]
struct Args {
    /// The library served [default: the tiny preset, built for the run].
    #[arg(long, value_name = "FILE")]
    library: Option<PathBuf>,
    /// How long the loaded phase lasts, seconds.
    #[arg(long, default_value_t = 30)]
    seconds: u64,
    /// Path queries of the idle phase, per client.
    #[arg(long, default_value_t = 50)]
    requests: usize,
}

/// Status and milliseconds of one `POST url` of `body`.
fn post(agent: &ureq::Agent, url: &str, body: &str) -> anyhow::Result<(u16, f64)> {
    let t = Instant::now();
    let mut response = agent
        .post(url)
        .header("content-type", "application/json")
        .send(body)?;
    let _ = response.body_mut().read_to_string()?;
    Ok((response.status().as_u16(), t.elapsed().as_secs_f64() * 1e3))
}

/// The peak resident memory of this process, MiB (Linux's VmHWM).
fn peak_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn report(label: &str, ms: &mut [f64]) -> f64 {
    let p99 = quantile(ms, 0.99);
    println!(
        "{label:<30} {:>5} requests  p50 {:>7.1} ms  p99 {:>7.1} ms  max {:>7.1} ms",
        ms.len(),
        quantile(ms, 0.5),
        p99,
        quantile(ms, 1.0)
    );
    p99
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let built = tempfile::tempdir()?;
    let file = match &args.library {
        Some(file) => file.clone(),
        None => {
            let file = built.path().join("tiny.sqlite");
            let preset = kinatlas::library::preset::Preset::named("tiny")?;
            kinatlas::library::build::build(&preset, &file, &|_| {})?;
            file
        }
    };
    let atlas = Atlas::open(&file)?;
    println!(
        "library {} ({} entries), {} cores",
        file.display(),
        atlas.info().entries,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let limits = Limits {
        timeout: Duration::from_secs(2),
        ..Limits::server()
    };
    let (tx, rx) = std::sync::mpsc::channel::<SocketAddr>();
    let addr: SocketAddr = "127.0.0.1:0".parse()?;
    std::thread::spawn(move || {
        let _ = serve(atlas, addr, limits, |a| {
            let _ = tx.send(a);
        });
    });
    let base = format!("http://{}", rx.recv()?);
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .build()
        .into();
    let path_url = format!("{base}/api/query/path");
    let motion_url = format!("{base}/api/query/motion");

    let mut rng = SplitMix64::new(5);
    let paths: Vec<String> = (0..args.requests)
        .map(|i| {
            let points = noisy_path(&mut rng, i % 2 == 0);
            json!({"points": points.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>()}).to_string()
        })
        .collect();
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("library/examples");
    let poses = kinatlas::input::read_poses(&examples.join("ch7.6-crank-rocker-motion.csv"))?;
    let server = Limits::server();
    let expensive: String = json!({
        "poses": poses.iter().map(|p| [p.x, p.y, p.theta]).collect::<Vec<_>>(),
        "options": {"bspline": server.max_points, "grid": server.max_grid, "maps": true},
    })
    .to_string();

    let path_clients = |stop: &AtomicBool, once: bool| -> anyhow::Result<Vec<f64>> {
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..4)
                .map(|c| {
                    let (agent, url, paths) = (&agent, &path_url, &paths);
                    scope.spawn(move || -> anyhow::Result<Vec<f64>> {
                        let mut ms = Vec::new();
                        let mut i = c;
                        let done =
                            |n: usize| stop.load(Ordering::Relaxed) || (once && n == paths.len());
                        while !done(ms.len()) {
                            let (status, t) = post(agent, url, &paths[i % paths.len()])?;
                            anyhow::ensure!(status == 200, "a path query was answered {status}");
                            ms.push(t);
                            i += 1;
                        }
                        Ok(ms)
                    })
                })
                .collect();
            let mut all = Vec::new();
            for h in handles {
                all.extend(
                    h.join()
                        .map_err(|_| anyhow::anyhow!("a client panicked"))??,
                );
            }
            Ok(all)
        })
    };
    post(&agent, &path_url, &paths[0])?; // warm-up
    let never = AtomicBool::new(false);
    let idle_p99 = report("path, 4 clients, idle", &mut path_clients(&never, true)?);
    let idle_peak = peak_mib();

    let stop = AtomicBool::new(false);
    let (mut loaded, answers) = std::thread::scope(|scope| -> anyhow::Result<_> {
        let heavy: Vec<_> = (0..4)
            .map(|_| {
                let (agent, url, body, stop) = (&agent, &motion_url, &expensive, &stop);
                scope.spawn(move || -> anyhow::Result<Vec<(u16, f64)>> {
                    let mut answers = Vec::new();
                    while !stop.load(Ordering::Relaxed) {
                        answers.push(post(agent, url, body)?);
                    }
                    Ok(answers)
                })
            })
            .collect();
        std::thread::sleep(Duration::from_millis(500));
        let timer = scope.spawn(|| {
            std::thread::sleep(Duration::from_secs(args.seconds));
            stop.store(true, Ordering::Relaxed);
        });
        let loaded = path_clients(&stop, false);
        let _ = timer.join();
        let mut answers = Vec::new();
        for h in heavy {
            answers.extend(
                h.join()
                    .map_err(|_| anyhow::anyhow!("a client panicked"))??,
            );
        }
        Ok((loaded?, answers))
    })?;
    let loaded_p99 = report("path, 4 clients, 4 expensive", &mut loaded);
    let mut statuses: Vec<u16> = answers.iter().map(|a| a.0).collect();
    statuses.sort_unstable();
    statuses.dedup();
    let mut heavy_ms: Vec<f64> = answers.iter().map(|a| a.1).collect();
    report(&format!("expensive motion {statuses:?}"), &mut heavy_ms);
    println!("loaded p99 / idle p99: {:.2}", loaded_p99 / idle_p99);
    println!(
        "peak resident memory: {:.0} MiB idle, {:.0} MiB loaded",
        idle_peak.unwrap_or(f64::NAN),
        peak_mib().unwrap_or(f64::NAN)
    );
    Ok(())
}
