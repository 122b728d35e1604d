//! What every command prints: one JSON document with `--json`, else its table.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use kinatlas::kinematics::geom::Point;
use kinatlas::library::output::{
    check_folder, check_not_input, check_output, write_output, OutputKind,
};
use kinatlas::report::dxf::drawable_dxf;
use kinatlas::report::svg::Drawable;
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

/// Refuses, before any work, the file outputs `files` (those given) as files of `kind`
/// unless each is new or of that kind, and none is one of `inputs`
/// ([`kinatlas::library::output`]).
pub fn check_outputs(files: &[Option<&Path>], kind: OutputKind, inputs: &[&Path]) -> Result<()> {
    for file in files.iter().flatten() {
        check_not_input(file, inputs)?;
        check_output(file, kind)?;
    }
    Ok(())
}

/// Refuses, before any work, a folder output (`--maps`, `--plot DIR`) that is neither new
/// nor a folder.
pub fn check_folder_output(dir: Option<&Path>) -> Result<()> {
    Ok(dir.map(check_folder).transpose().map(|_| ())?)
}

/// Writes the drawing `text` to `file` (`--svg`, `--plot`) as every output is written.
pub fn write_drawing(file: &Path, text: &str) -> Result<()> {
    write_output(file, OutputKind::Drawing, text.as_bytes())
        .with_context(|| format!("cannot write {}", file.display()))
}

/// Writes the DXF drawing of `drawn` with the task's `points` to `file` (`--dxf`); an
/// error naming the file when there is nothing to draw or it cannot be drawn.
pub fn write_dxf(file: &Path, drawn: Option<Drawable>, points: &[Point]) -> Result<()> {
    let write = || -> Result<()> {
        let drawn = drawn.context("there is no mechanism to draw")?;
        let text = drawable_dxf(&drawn, points)?;
        write_output(file, OutputKind::Drawing, text.as_bytes())?;
        Ok(())
    };
    write().with_context(|| format!("cannot write {}", file.display()))
}
