//! Task files (DESIGN input contract): CSV with an optional header — `x,y` for a path,
//! `x,y,theta` (or `theta_deg`) for a motion — or JSON `{"points": [[x, y], ...]}` /
//! `{"poses": [[x, y, theta], ...]}`. Every problem is reported with the file and line.

use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::{echo, Error, Result};
use crate::kinematics::geom::{Point, Pose};
use crate::limits::{
    resolves, task_size, MAX_COORDINATE, MAX_TASK_POINTS, MIN_MOTION_POSES, MIN_PATH_POINTS,
    MIN_RELATIVE_EXTENT,
};

/// Largest task file: room for [`MAX_TASK_POINTS`] rows with long numbers and comments.
pub const MAX_TASK_BYTES: u64 = 256 * MAX_TASK_POINTS as u64;

fn error(file: &Path, line: Option<usize>, problem: impl Into<String>) -> Error {
    Error::Input {
        file: display_name(file),
        line,
        problem: problem.into(),
    }
}

/// What a file that is not a regular file is, in words.
pub(crate) fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symbolic link"
    } else {
        "not a regular file"
    }
}

/// The bytes of `file`, a regular file (or a link to one) of at most `limit` bytes, named
/// `what` in messages ("yield table"): anything else (a FIFO, a device, a directory) is
/// refused without opening it, a larger file without reading it, and at most `limit` + 1
/// bytes are read whatever happens to the file meanwhile.
pub fn read_bounded(file: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(file)
        .map_err(|e| error(file, None, format!("cannot read the {what}: {e}")))?;
    if !meta.is_file() {
        return Err(error(
            file,
            None,
            format!("the {what} is {}, not a regular file", kind_of(&meta)),
        ));
    }
    let too_large = |size: String| {
        Error::TooLarge(format!(
            "{}: {size}; a {what} is at most {limit} bytes",
            file.display()
        ))
    };
    if meta.len() > limit {
        return Err(too_large(format!("{} bytes", meta.len())));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(file)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
        .map_err(|e| error(file, None, format!("cannot read the {what}: {e}")))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(format!("more than {limit} bytes")));
    }
    Ok(bytes)
}

fn read_text(file: &Path) -> Result<String> {
    // A regular file too large is refused unread; a pipe is read up to the limit.
    if let Ok(meta) = std::fs::metadata(file) {
        if meta.is_dir() {
            return Err(error(file, None, "cannot read: it is a directory"));
        }
        if meta.is_file() && meta.len() > MAX_TASK_BYTES {
            return Err(error(
                file,
                None,
                format!("larger than {MAX_TASK_BYTES} bytes, the largest task file accepted"),
            ));
        }
    }
    let mut bytes = Vec::new();
    let read = if file == Path::new("-") {
        std::io::stdin()
            .take(MAX_TASK_BYTES + 1)
            .read_to_end(&mut bytes)
    } else {
        std::fs::File::open(file).and_then(|f| f.take(MAX_TASK_BYTES + 1).read_to_end(&mut bytes))
    };
    read.map_err(|e| error(file, None, format!("cannot read: {e}")))?;
    if bytes.len() as u64 > MAX_TASK_BYTES {
        return Err(error(
            file,
            None,
            format!("larger than {MAX_TASK_BYTES} bytes, the largest task file accepted"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        error(file, Some(line), "not UTF-8 text")
    })
}

/// Reads a path (ordered points) from a CSV or JSON file (`-` reads standard input).
pub fn read_path(file: &Path) -> Result<Vec<Point>> {
    parse_path(&read_text(file)?, file)
}

/// Reads a motion (ordered poses) from a CSV or JSON file (`-` reads standard input).
pub fn read_poses(file: &Path) -> Result<Vec<Pose>> {
    parse_poses(&read_text(file)?, file)
}

/// Which task a file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskKind {
    /// Ordered points a mechanism's point traces.
    Path,
    /// Ordered poses a body follows.
    Motion,
}

impl std::str::FromStr for TaskKind {
    type Err = Error;
    fn from_str(text: &str) -> Result<Self> {
        match text {
            "path" => Ok(TaskKind::Path),
            "motion" => Ok(TaskKind::Motion),
            other => Err(Error::InvalidOption(format!(
                "a task is a `path` or a `motion`, got `{other}`"
            ))),
        }
    }
}

/// A task file's content: its points or its poses (angles in radians).
#[derive(Clone, Debug, PartialEq)]
pub enum TaskFile {
    /// A path's points.
    Path(Vec<Point>),
    /// A motion's poses.
    Motion(Vec<Pose>),
}

impl TaskFile {
    /// Points or poses held.
    pub fn len(&self) -> usize {
        match self {
            TaskFile::Path(p) => p.len(),
            TaskFile::Motion(p) => p.len(),
        }
    }

    /// Whether it holds nothing (a task read from a file never does).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Reads a task file of the given kind, or of the kind it holds (a motion when it reads as
/// poses: a third column or `theta`/`theta_deg`, a JSON `"poses"`; else a path).
pub fn read_task(file: &Path, kind: Option<TaskKind>) -> Result<TaskFile> {
    parse_task(&read_text(file)?, file, kind)
}

/// Parses a task of the given kind, or of the kind it holds ([`read_task`]).
pub fn parse_task(text: &str, file: &Path, kind: Option<TaskKind>) -> Result<TaskFile> {
    match kind {
        Some(TaskKind::Path) => parse_path(text, file).map(TaskFile::Path),
        Some(TaskKind::Motion) => parse_poses(text, file).map(TaskFile::Motion),
        None => match parse_poses(text, file) {
            Ok(poses) => Ok(TaskFile::Motion(poses)),
            Err(as_motion) => parse_path(text, file)
                .map(TaskFile::Path)
                .map_err(|as_path| {
                    let lower = text.to_ascii_lowercase();
                    if lower.contains("theta") || lower.contains("\"poses\"") {
                        as_motion
                    } else {
                        as_path
                    }
                }),
        },
    }
}

/// Parses a path; `file` names the source in errors.
pub fn parse_path(text: &str, file: &Path) -> Result<Vec<Point>> {
    let rows = parse_rows(text, file, Kind::Path)?;
    let points: Vec<Point> = rows
        .iter()
        .map(|r| Point::new(r.values[0], r.values[1]))
        .collect();
    let scatter = Scatter::of(points.iter().copied());
    if scatter.is_point() {
        return Err(error(
            file,
            None,
            format!(
                "all points are equal{}: there is no path to match",
                scatter.within()
            ),
        ));
    }
    Ok(points)
}

/// How far a task's points (or a motion's frame origins) spread against the magnitude of
/// their coordinates: degeneracy is judged relative to both, never by exact zero.
struct Scatter {
    /// Largest distance from the first point.
    extent: f64,
    /// Largest coordinate magnitude.
    magnitude: f64,
}

impl Scatter {
    fn of(points: impl Iterator<Item = Point> + Clone) -> Scatter {
        let first = points.clone().next().unwrap_or(Point::new(0.0, 0.0));
        let (extent, magnitude) = points.fold((0.0, 0.0), |(e, m): (f64, f64), p| {
            (e.max((p - first).norm()), m.max(p.x.abs()).max(p.y.abs()))
        });
        Scatter { extent, magnitude }
    }

    /// Whether the points are one point to the resolution of their coordinates.
    fn is_point(&self) -> bool {
        !resolves(self.extent, self.magnitude)
    }

    /// How close the points are when not exactly equal, for messages.
    fn within(&self) -> String {
        if self.extent == 0.0 {
            String::new()
        } else {
            format!(
                " (they lie within {:e} of each other, coordinates up to {:e})",
                self.extent, self.magnitude
            )
        }
    }
}

/// Parses a motion; `file` names the source in errors.
pub fn parse_poses(text: &str, file: &Path) -> Result<Vec<Pose>> {
    let rows = parse_rows(text, file, Kind::Motion)?;
    let poses: Vec<Pose> = rows
        .iter()
        .map(|r| Pose::new(r.values[0], r.values[1], r.values[2]))
        .collect();
    // A body that only turns about its frame origin is a motion (every other body point
    // circles); the queries that divide by the origin's travel refuse it themselves.
    let turns = poses
        .iter()
        .any(|p| (p.theta - poses[0].theta).abs() > MIN_RELATIVE_EXTENT);
    if !turns && Scatter::of(poses.iter().map(|p| Point::new(p.x, p.y))).is_point() {
        return Err(error(
            file,
            None,
            "the motion neither rotates nor translates: every pose is the same",
        ));
    }
    Ok(poses)
}

/// Reads a motion and, when the file gives them, the time parameter of each pose: a CSV
/// column `u` (with a header), or a JSON array `"u"` beside `"poses"`. Every data row then
/// needs a finite `u`.
pub fn read_timed_poses(file: &Path) -> Result<(Vec<Pose>, Option<Vec<f64>>)> {
    let text = read_text(file)?;
    let poses = parse_poses(&text, file)?;
    let times = parse_times(&text, file)?;
    if let Some(u) = &times {
        if u.len() != poses.len() {
            return Err(error(
                file,
                None,
                format!("{} poses but {} values of u", poses.len(), u.len()),
            ));
        }
    }
    Ok((poses, times))
}

/// The `u` column of a CSV motion with a header, or the `"u"` array of a JSON one.
fn parse_times(text: &str, file: &Path) -> Result<Option<Vec<f64>>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim_start().starts_with('{') {
        let doc: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| error(file, Some(e.line()), format!("invalid JSON: {e}")))?;
        let Some(items) = doc.get("u") else {
            return Ok(None);
        };
        let values: Option<Vec<f64>> = items
            .as_array()
            .and_then(|a| a.iter().map(|v| v.as_f64()).collect());
        return match values {
            Some(v) if v.iter().all(|x| x.is_finite()) => Ok(Some(v)),
            _ => Err(error(
                file,
                None,
                "\"u\" must be an array of finite numbers",
            )),
        };
    }
    let mut reader = csv_reader(text);
    let mut column: Option<Option<usize>> = None;
    let mut times = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            error(file, line, format!("unreadable CSV: {e}"))
        })?;
        let line = record.position().map(|p| p.line() as usize);
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        let index = match column {
            Some(index) => index,
            None => {
                let header = record.iter().any(|f| f.parse::<f64>().is_err());
                let index = header
                    .then(|| record.iter().position(|f| f.eq_ignore_ascii_case("u")))
                    .flatten();
                column = Some(index);
                if header {
                    continue;
                }
                index
            }
        };
        let Some(i) = index else {
            return Ok(None);
        };
        let field = record.get(i).unwrap_or("");
        let v: f64 = field.parse().map_err(|_| {
            error(
                file,
                line,
                if field.is_empty() {
                    "column u is missing".to_string()
                } else {
                    format!("column u: `{}` is not a number", echo(field))
                },
            )
        })?;
        if !v.is_finite() {
            return Err(error(file, line, format!("u is {v}: it must be finite")));
        }
        times.push(v);
    }
    Ok(column.flatten().map(|_| times))
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Path,
    Motion,
}

struct Row {
    values: Vec<f64>,
}

fn parse_rows(text: &str, file: &Path, kind: Kind) -> Result<Vec<Row>> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let rows = if text.trim_start().starts_with(['{', '[']) {
        parse_json(text, file, kind)?
    } else {
        parse_csv(text, file, kind)?
    };
    let (items, fewest) = match kind {
        Kind::Path => ("points", MIN_PATH_POINTS),
        Kind::Motion => ("poses", MIN_MOTION_POSES),
    };
    task_size(items, rows.len(), fewest).map_err(|e| error(file, None, e.to_string()))?;
    Ok(rows)
}

fn parse_json(text: &str, file: &Path, kind: Kind) -> Result<Vec<Row>> {
    let (key, width) = match kind {
        Kind::Path => ("points", 2),
        Kind::Motion => ("poses", 3),
    };
    let expected = format!(
        "a task in JSON is an object {{\"{key}\": [[{}], ...]}} (or CSV with columns {})",
        columns(kind).join(", "),
        columns(kind).join(",")
    );
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        error(
            file,
            Some(e.line()),
            format!("invalid JSON: {}", echo(&e.to_string())),
        )
    })?;
    if doc.is_array() {
        return Err(error(
            file,
            None,
            format!("the file is a JSON array; {expected}"),
        ));
    }
    let items = doc.get(key).and_then(|v| v.as_array()).ok_or_else(|| {
        error(
            file,
            None,
            format!("expected a JSON object with an array \"{key}\"; {expected}"),
        )
    })?;
    if items.len() > MAX_TASK_POINTS {
        return Err(error(
            file,
            None,
            format!(
                "\"{key}\" holds {} items, more than the {MAX_TASK_POINTS} a task may hold",
                items.len()
            ),
        ));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            let values: Option<Vec<f64>> = item
                .as_array()
                .filter(|a| a.len() == width)
                .and_then(|a| a.iter().map(|v| v.as_f64()).collect());
            let values = values.ok_or_else(|| {
                error(
                    file,
                    None,
                    format!(
                        "{key}[{i}] must be [{}] of numbers",
                        columns(kind).join(", ")
                    ),
                )
            })?;
            check_finite(&values, kind, file, None, &format!("{key}[{i}]"))?;
            Ok(Row { values })
        })
        .collect()
}

fn columns(kind: Kind) -> &'static [&'static str] {
    match kind {
        Kind::Path => &["x", "y"],
        Kind::Motion => &["x", "y", "theta"],
    }
}

fn check_finite(
    values: &[f64],
    kind: Kind,
    file: &Path,
    line: Option<usize>,
    at: &str,
) -> Result<()> {
    for (v, name) in values.iter().zip(columns(kind)) {
        if !v.is_finite() {
            return Err(error(
                file,
                line,
                format!("{at}{name} is {v}: coordinates must be finite numbers"),
            ));
        }
        if v.abs() > MAX_COORDINATE {
            return Err(error(
                file,
                line,
                format!(
                    "{at}{name} is {v:e}: coordinates are at most {MAX_COORDINATE:e} in magnitude"
                ),
            ));
        }
    }
    Ok(())
}

/// A reader of task CSV: no fixed header, rows of any width, `#` comments, fields trimmed.
fn csv_reader(text: &str) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes())
}

fn parse_csv(text: &str, file: &Path, kind: Kind) -> Result<Vec<Row>> {
    let mut reader = csv_reader(text);
    let mut layout: Option<Layout> = None;
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            error(file, line, format!("unreadable CSV: {e}"))
        })?;
        let line = record.position().map(|p| p.line() as usize);
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        // The first row is a header (any field not a number) or fixes the columns by count.
        let layout = match layout {
            Some(ref layout) => layout,
            None if record.iter().any(|f| f.parse::<f64>().is_err()) => {
                layout = Some(header_layout(&record, kind, file, line)?);
                continue;
            }
            None => layout.insert(positional_layout(&record, kind, file, line)?),
        };
        if rows.len() == MAX_TASK_POINTS {
            return Err(error(
                file,
                line,
                format!("more than {MAX_TASK_POINTS} rows, the most a task may hold"),
            ));
        }
        rows.push(layout.row(&record, kind, file, line)?);
    }
    Ok(rows)
}

/// Where a CSV file's columns are: the field index of each of [`columns`], and the factor
/// taking its angles to radians.
struct Layout {
    indexes: Vec<usize>,
    angle_factor: f64,
    /// Fields of every row: the header's, or the first row's without one.
    width: usize,
    /// Where the width was set, for messages.
    origin: &'static str,
}

/// Fields of a record, not counting empty ones at its end (a trailing comma).
fn field_count(record: &csv::StringRecord) -> usize {
    record.len() - record.iter().rev().take_while(|f| f.is_empty()).count()
}

impl Layout {
    /// The values of one data row, checked.
    fn row(
        &self,
        record: &csv::StringRecord,
        kind: Kind,
        file: &Path,
        line: Option<usize>,
    ) -> Result<Row> {
        let fields = field_count(record);
        if fields > self.width {
            return Err(error(
                file,
                line,
                format!(
                    "{fields} fields, but {} has {}: every row has the same columns",
                    self.origin, self.width
                ),
            ));
        }
        let mut values = Vec::with_capacity(self.indexes.len());
        for (&i, name) in self.indexes.iter().zip(columns(kind)) {
            let field = record.get(i).unwrap_or("");
            let v: f64 = field.parse().map_err(|_| {
                if field.is_empty() {
                    error(file, line, format!("column {name} is missing"))
                } else {
                    error(
                        file,
                        line,
                        format!("column {name}: `{}` is not a number", echo(field)),
                    )
                }
            })?;
            values.push(v);
        }
        if kind == Kind::Motion {
            values[2] *= self.angle_factor;
        }
        check_finite(&values, kind, file, line, "")?;
        Ok(Row { values })
    }
}

/// The columns of a file without a header: exactly [`columns`], in order, in radians.
fn positional_layout(
    record: &csv::StringRecord,
    kind: Kind,
    file: &Path,
    line: Option<usize>,
) -> Result<Layout> {
    let want = columns(kind).len();
    if field_count(record) != want {
        let hint = match kind {
            Kind::Path => "a path has columns x,y",
            Kind::Motion => {
                "a motion has columns x,y,theta (radians; a header `x,y,theta_deg` means degrees)"
            }
        };
        return Err(error(
            file,
            line,
            format!(
                "expected {want} columns, found {}: {hint}",
                field_count(record)
            ),
        ));
    }
    Ok(Layout {
        indexes: (0..want).collect(),
        angle_factor: 1.0,
        width: want,
        origin: "the first row",
    })
}

/// Column positions and the angle unit from a header row.
fn header_layout(
    record: &csv::StringRecord,
    kind: Kind,
    file: &Path,
    line: Option<usize>,
) -> Result<Layout> {
    let names: Vec<String> = record.iter().map(|f| f.to_ascii_lowercase()).collect();
    let read: &[&str] = match kind {
        Kind::Path => &["x", "y"],
        Kind::Motion => &["x", "y", "theta", "theta_deg", "u"],
    };
    for (i, name) in names.iter().enumerate() {
        if read.contains(&name.as_str()) && names[..i].contains(name) {
            return Err(error(
                file,
                line,
                format!(
                    "the header names column `{name}` twice (fields {} and {}): which one \
                     holds the values is ambiguous",
                    names[..i].iter().position(|n| n == name).unwrap_or(0) + 1,
                    i + 1
                ),
            ));
        }
    }
    let find = |name: &str| names.iter().position(|n| n == name);
    let mut indexes = Vec::new();
    let mut factor = 1.0;
    for &name in columns(kind) {
        let found = if name == "theta" {
            match (find("theta"), find("theta_deg")) {
                (Some(i), _) => Some(i),
                (None, Some(i)) => {
                    factor = std::f64::consts::PI / 180.0;
                    Some(i)
                }
                _ => None,
            }
        } else {
            find(name)
        };
        let i = found.ok_or_else(|| {
            let want = match kind {
                Kind::Path => "x,y".to_string(),
                Kind::Motion => "x,y,theta or x,y,theta_deg".to_string(),
            };
            let not_number = record.iter().find(|f| f.parse::<f64>().is_err());
            let problem = match not_number {
                // Some fields are numbers: more likely a data row with a typo than a header.
                Some(field) if record.iter().any(|f| f.parse::<f64>().is_ok()) => format!(
                    "`{}` is not a number (were this row a header, it would need the \
                     columns {want})",
                    echo(field)
                ),
                _ => format!(
                    "the header `{}` has no column `{name}` (expected {want})",
                    echo(&names.join(","))
                ),
            };
            error(file, line, problem)
        })?;
        indexes.push(i);
    }
    Ok(Layout {
        indexes,
        angle_factor: factor,
        width: field_count(record),
        origin: "the header",
    })
}

/// The name used for standard input in messages.
pub fn display_name(file: &Path) -> PathBuf {
    if file == Path::new("-") {
        PathBuf::from("<stdin>")
    } else {
        file.to_path_buf()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(text: &str) -> Result<Vec<Point>> {
        parse_path(text, Path::new("task.csv"))
    }

    fn message(r: Result<impl std::fmt::Debug>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn csv_with_and_without_header() {
        let with = path("x,y\n0,0\n1,0\n1,1\n0,1\n0.5,1.5\n").unwrap();
        let without = path("# a square\n0,0\n1,0\n\n1,1\n0,1\n0.5,1.5\n").unwrap();
        assert_eq!(with, without);
        let swapped = path("y,x\n0,0\n0,1\n1,1\n1,0\n1.5,0.5\n").unwrap();
        assert_eq!(swapped, with);
    }

    #[test]
    fn motion_in_degrees_and_json() {
        let text =
            "x,y,theta_deg,u\n2.0448,-0.1940,0,0.0\n1.9067,1.5029,30,0.2\n-0.8894,3.4852,-15,0.5\n";
        let poses = parse_poses(text, Path::new("m.csv")).unwrap();
        assert!((poses[1].theta - std::f64::consts::PI / 6.0).abs() < 1e-15);
        let json = r#"{"poses": [[0, 0, 0], [1, 0, 0.1], [2, 0, 0.2]]}"#;
        assert_eq!(
            parse_poses(json, Path::new("m.json")).unwrap()[2].theta,
            0.2
        );
        let json = r#"{"points": [[0, 0], [1, 0], [1, 1], [0, 1], [0, 2]]}"#;
        assert_eq!(path(json).unwrap().len(), 5);
    }

    #[test]
    fn byte_order_mark_and_trailing_commas_are_read() {
        let json = "\u{feff}{\"points\": [[0, 0], [1, 0], [1, 1], [0, 1], [0, 2]]}";
        assert_eq!(path(json).unwrap().len(), 5);
        let csv = "\u{feff}x,y\n0,0,\n1,0\n1,1\n0,1\n0,2\n";
        assert_eq!(path(csv).unwrap().len(), 5);
    }

    #[test]
    fn task_size_is_bounded() {
        let rows: String = (0..=MAX_TASK_POINTS)
            .map(|i| format!("{i},{}\n", i % 7))
            .collect();
        let m = message(path(&rows));
        assert!(m.contains("more than 100000 rows"), "{m}");
    }

    #[test]
    fn bad_input_names_file_line_and_problem() {
        let m = message(path("x,y\n0,0\n1,NaN\n1,1\n0,1\n2,2\n"));
        assert!(m.contains("task.csv, line 3") && m.contains("NaN"), "{m}");
        let m = message(path("0,0\n1,inf\n1,1\n0,1\n2,2\n"));
        assert!(m.contains("line 2") && m.contains("finite"), "{m}");
        let m = message(path("0,0\n1,0\n"));
        assert!(m.contains("at least 5 points"), "{m}");
        let m = message(path("1,1\n1,1\n1,1\n1,1\n1,1\n"));
        assert!(m.contains("all points are equal"), "{m}");
        let m = message(path("0,0,0\n1,0,0\n1,1,0\n0,1,0\n2,2,0\n"));
        assert!(
            m.contains("line 1") && m.contains("expected 2 columns, found 3"),
            "{m}"
        );
        let m = message(path("a,b\n0,0\n"));
        assert!(m.contains("no column `x`"), "{m}");
        let m = message(path("x,y\n0,0\n1,zero\n"));
        assert!(
            m.contains("line 3") && m.contains("`zero` is not a number"),
            "{m}"
        );
        let m = message(path("x,y\n0,0\n1\n"));
        assert!(
            m.contains("line 3") && m.contains("column y is missing"),
            "{m}"
        );
        let m = message(path(r#"{"points": [[0, 0], [1]]}"#));
        assert!(m.contains("points[1]"), "{m}");
        let m = message(path("{\"points\": [[0, 0],\n [1, 2"));
        assert!(m.contains("invalid JSON") && m.contains("line 2"), "{m}");
        let m = message(parse_poses("0,0,0\n0,0,0\n0,0,0\n", Path::new("m.csv")));
        assert!(m.contains("neither rotates nor translates"), "{m}");
        let m = message(path("x,y\n0,0\n1,0\n2,1,5\n1,2\n0,1\n"));
        assert!(
            m.contains("line 4") && m.contains("3 fields, but the header has 2"),
            "{m}"
        );
        let m = message(path("0,0\n1,0\n2,1\n1,2,7\n0,1\n"));
        assert!(
            m.contains("line 4") && m.contains("the first row has 2"),
            "{m}"
        );
        let m = message(path("0,zero\n1,0\n2,1\n1,2\n0,1\n"));
        assert!(
            m.contains("line 1") && m.contains("`zero` is not a number"),
            "{m}"
        );
        let m = message(path("0,0\n1,0\n1,1\n0,1\n2,2e60\n"));
        assert!(m.contains("line 5") && m.contains("at most 1e50"), "{m}");
        let m = message(path("1e12,0\n1e12,0\n1e12,1e-6\n1e12,0\n1e12,0\n"));
        assert!(m.contains("all points are equal (they lie within"), "{m}");
        let m = message(parse_poses("5,5,0\n5,5,0\n5,5,1e-15\n", Path::new("m.csv")));
        assert!(m.contains("every pose is the same"), "{m}");
        assert!(parse_poses("5,5,0\n5,5,1\n5,5,2\n", Path::new("m.csv")).is_ok());
        let m = message(parse_path("0,0\n1,0\n", Path::new("-")));
        assert!(m.starts_with("<stdin>:"), "{m}");
        let m = message(read_path(Path::new("/nonexistent/task.csv")));
        assert!(
            m.contains("/nonexistent/task.csv") && m.contains("cannot read"),
            "{m}"
        );
    }
}
