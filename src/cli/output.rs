//! What every command prints: one JSON document with `--json`, else its table.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use kinatlas::library::mechanism::Mechanism;
use kinatlas::report::dxf::mechanism_dxf;
use serde::Serialize;

/// Writes `doc` as one pretty JSON document and a newline when `json`, else `table()`.
pub fn print(
    out: &mut impl Write,
    json: bool,
    doc: &impl Serialize,
    table: impl FnOnce() -> String,
) -> Result<()> {
    if json {
        serde_json::to_writer_pretty(&mut *out, doc)?;
        writeln!(out)?;
    } else {
        write!(out, "{}", table())?;
    }
    Ok(())
}

/// Writes `mechanism`'s DXF drawing to `file` (`--dxf`); an error naming the file when
/// there is no mechanism or it cannot be drawn.
pub fn write_dxf(file: &Path, mechanism: Option<&Mechanism>) -> Result<()> {
    let write = || -> Result<()> {
        let mechanism = mechanism.context("there is no mechanism to draw")?;
        std::fs::write(file, mechanism_dxf(mechanism)?)?;
        Ok(())
    };
    write().with_context(|| format!("cannot write {}", file.display()))
}

/// `Some(false)` for `--open`, `Some(true)` for `--closed`, `None` to detect it.
pub fn closure_flag(open: bool, closed: bool) -> Option<bool> {
    match (open, closed) {
        (true, _) => Some(false),
        (_, true) => Some(true),
        _ => None,
    }
}

/// A comma-separated list of numbers, e.g. `3,5,8`.
pub fn parse_list<T: std::str::FromStr>(text: &str, what: &str) -> Result<Vec<T>> {
    text.split(',')
        .map(|t| {
            t.trim().parse().map_err(|_| {
                anyhow::anyhow!(
                    "{what}: `{t}` is not a number (expected a list such as {text:?} without it)"
                )
            })
        })
        .collect()
}

/// `--region X0,Y0,X1,Y1` as an array.
pub fn region(values: &[f64]) -> Result<[f64; 4]> {
    match values {
        &[x0, y0, x1, y1] => Ok([x0, y0, x1, y1]),
        r => anyhow::bail!("--region takes four numbers X0,Y0,X1,Y1, got {}", r.len()),
    }
}
