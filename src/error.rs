//! The library's error type: one enum, one variant per thing a caller can check.

use std::path::PathBuf;

/// Most characters of a user's text quoted in a message ([`echo`]).
pub const ECHO_CHARS: usize = 80;

/// A user's text as a message quotes it: at most [`ECHO_CHARS`] characters, longer text cut
/// there and ended with `…`, so a huge field or option value cannot make a huge message.
pub fn echo(text: &str) -> String {
    match text.char_indices().nth(ECHO_CHARS) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

/// Result with the crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything kinatlas can refuse, each variant saying what to check.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A task file could not be read or parsed: check the named file and line.
    #[error("{file}{}: {problem}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Input {
        /// The file (or `-` for standard input).
        file: PathBuf,
        /// 1-based line number, when the problem is on one line.
        line: Option<usize>,
        /// What is wrong, in words a user can act on.
        problem: String,
    },
    /// The data is well-formed but geometrically degenerate (all points equal, a curve of
    /// zero length, a motion that does not move): there is no shape to describe.
    #[error("degenerate input: {0}")]
    Degenerate(String),
    /// A mechanism's dimensions are invalid (non-positive or non-finite lengths).
    #[error("invalid mechanism: {0}")]
    InvalidMechanism(String),
    /// An option is out of its documented range (a condition between options, or one not
    /// named by a front end).
    #[error("invalid option: {0}")]
    InvalidOption(String),
    /// A user's option has a value it cannot take: check the named option. Displayed with
    /// the command line's flag (`-k`, `--max-link-ratio`); [`Error::worded`] names the key
    /// an HTTP body or a Python call gives instead (`k`, `max_link_ratio`).
    #[error("invalid option: {} {problem}", Wording::Flags.name(key))]
    Option {
        /// The option's key: the long option name with `-` written `_`.
        key: String,
        /// What is wrong, phrased to follow the option's name ("must be between 1 and 1000,
        /// got 0").
        problem: String,
    },
    /// A task or a requested size exceeds a documented limit (the message names it).
    #[error("too large: {0}")]
    TooLarge(String),
    /// The work was cancelled before it finished: a server request past its time limit or
    /// whose client went away ([`crate::cancel`]).
    #[error("cancelled: the computation was stopped before it finished")]
    Cancelled,
    /// A library file cannot be used: see [`StoreError`].
    #[error(transparent)]
    Store(Box<StoreError>),
    /// A picture could not be drawn or encoded: the message names the drawing or PNG
    /// encoder failure (the picture's size and the data drawn are the things to check).
    #[error("plot: {0}")]
    Plot(String),
    /// A path to write names something kinatlas must not replace: a symbolic link, a
    /// directory, a device, a FIFO, a file of another kind, or one of the command's inputs
    /// (see [`crate::library::output`]): name a new file or one of the same kind.
    #[error("refusing to write {}: {problem}", path.display())]
    Output {
        /// The path.
        path: PathBuf,
        /// What it is, and what to name instead.
        problem: String,
    },
    /// An I/O failure outside parsing.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Why a library file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// Nothing at the path: build a library first.
    #[error("{0}: no library there; build one with `kinatlas build`")]
    Missing(PathBuf),
    /// The file is not a kinatlas library (not SQLite, or another application's database).
    #[error("{path}: not a kinatlas library ({reason})")]
    Foreign {
        /// The file.
        path: PathBuf,
        /// What gave it away.
        reason: String,
    },
    /// A kinatlas library of another format version: rebuild it.
    #[error(
        "{path}: library format version {found}, but this kinatlas reads version {expected}; \
         rebuild it with `kinatlas build`"
    )]
    IncompatibleVersion {
        /// The file.
        path: PathBuf,
        /// Its format version.
        found: i64,
        /// The version this build reads.
        expected: i64,
    },
    /// A shard set is incomplete or inconsistent (a shard missing, listed twice, of another
    /// preset, or ranges that overlap): the detail names the file; rebuild the set.
    #[error("{manifest}: shard set: {detail}")]
    ShardSet {
        /// The manifest.
        manifest: PathBuf,
        /// What is wrong, naming the shard file.
        detail: String,
    },
    /// The file is there but cannot be read: check the reason (its permissions, a lock
    /// another program holds, a rollback journal beside it). Nothing says it is damaged.
    #[error("{path}: cannot read the library: {reason}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What stops the read, and what to do.
        reason: String,
    },
    /// The file is damaged (truncated, overwritten, or a checksum does not match): rebuild it.
    #[error("{path}: the library is damaged ({detail}); rebuild it with `kinatlas build`")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
}

/// How a front end names options in messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wording {
    /// The command line's flags: `-k`, `--grid`, `--max-link-ratio`.
    Flags,
    /// The keys of an HTTP body's `options` and Python's keyword arguments: `k`, `grid`,
    /// `max_link_ratio`.
    Keys,
}

impl Wording {
    /// The option `key` (`max_link_ratio`) as this front end writes it.
    pub fn name(self, key: &str) -> String {
        match self {
            Wording::Keys => key.to_string(),
            Wording::Flags if key.len() == 1 => format!("-{key}"),
            Wording::Flags => format!("--{}", key.replace('_', "-")),
        }
    }
}

impl Error {
    /// An [`Error::Option`]: `option` is the key (`max_link_ratio`) or the flag
    /// (`--max-link-ratio`, `-k`) of the option `problem` is about.
    pub fn option(option: &str, problem: impl Into<String>) -> Error {
        Error::Option {
            key: option.trim_start_matches('-').replace('-', "_"),
            problem: problem.into(),
        }
    }

    /// The message in the words of a front end: as displayed, but with an option named as
    /// `wording` names it.
    pub fn worded(&self, wording: Wording) -> String {
        match self {
            Error::Option { key, problem } => {
                format!("invalid option: {} {problem}", wording.name(key))
            }
            e => e.to_string(),
        }
    }
}

impl From<StoreError> for Error {
    fn from(e: StoreError) -> Self {
        Error::Store(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn echo_caps_long_text_at_a_character_boundary() {
        assert_eq!(echo("x,y"), "x,y");
        let long = "é".repeat(ECHO_CHARS + 5);
        let shown = echo(&long);
        assert_eq!(shown.chars().count(), ECHO_CHARS + 1);
        assert!(shown.ends_with('…') && shown.starts_with("éé"), "{shown}");
        assert_eq!(echo(&"a".repeat(ECHO_CHARS)), "a".repeat(ECHO_CHARS));
    }
}
