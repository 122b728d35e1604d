//! `kinatlas serve`: the JSON API and the web app on a local port.

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Args;
use kinatlas::serve::serve;
use kinatlas::task::Limits;

use super::library::open_library;

#[derive(Args)]
#[command(allow_negative_numbers = true)]
pub struct ServeArgs {
    /// Library file [default: $KINATLAS_LIBRARY or the default library path, built on first use].
    #[arg(long)]
    library: Option<PathBuf>,
    /// Address to listen on; port 0 picks a free port. Anything but a loopback address
    /// serves the network without authentication.
    #[arg(long, default_value = "127.0.0.1:7878")]
    addr: SocketAddr,
    /// Open the app in the default web browser.
    #[arg(long)]
    open: bool,
    /// Longest a request may compute, seconds (longer: answered 503).
    #[arg(long, value_name = "S", default_value_t = Limits::server().timeout.as_secs(),
          value_parser = clap::value_parser!(u64).range(1..=3600))]
    timeout: u64,
    /// Most points or poses in a task (and B-spline samples); larger tasks are answered 413.
    #[arg(long, value_name = "N", default_value_t = Limits::server().max_points,
          value_parser = parse_max_points)]
    max_points: usize,
}

fn parse_max_points(text: &str) -> std::result::Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if (5..=10_000_000).contains(&n) => Ok(n),
        _ => Err(format!(
            "must be a whole number between 5 and 10000000, got `{}`",
            kinatlas::error::echo(text)
        )),
    }
}

pub fn run(args: &ServeArgs, out: &mut impl Write) -> Result<()> {
    let mut atlas = open_library(&args.library)?;
    // `/api/info` says whether the library is verified: read once, at start.
    atlas.check_verified();
    if !args.addr.ip().is_loopback() {
        eprintln!(
            "kinatlas: warning: serving {} to the network without authentication",
            args.addr
        );
    }
    let limits = Limits {
        timeout: Duration::from_secs(args.timeout),
        max_points: args.max_points,
        ..Limits::server()
    };
    let mut announced = Ok(());
    serve(atlas, args.addr, limits, |addr| {
        let url = format!("http://{addr}/");
        announced =
            writeln!(out, "kinatlas: serving {url} (Ctrl-C stops)").and_then(|()| out.flush());
        if args.open {
            let _ = std::process::Command::new("xdg-open").arg(&url).spawn();
        }
    })
    .with_context(|| format!("cannot serve on {}", args.addr))?;
    Ok(announced?)
}
