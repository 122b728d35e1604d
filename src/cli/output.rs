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
