//! The `kinatlas` command line: a thin layer over the library (see [`cli`]).

mod cli;

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

/// The error maps allocate in parallel on every grid point; mimalloc's thread-local heaps
/// avoid the system allocator's arena locks.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let mut out = Stdout::new();
    let result = cli::run(&cli, &mut out).and_then(|()| out.flush().map_err(Into::into));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}

/// Standard output, buffered; writes fail when it was closed (`kinatlas ... >&-`), where
/// they would otherwise vanish with a success status.
enum Stdout {
    Open(std::io::BufWriter<std::io::StdoutLock<'static>>),
    Closed,
}

impl Stdout {
    fn new() -> Stdout {
        let stdout = std::io::stdout();
        if Stdout::was_closed(&stdout) {
            Stdout::Closed
        } else {
            Stdout::Open(std::io::BufWriter::new(stdout.lock()))
        }
    }

    /// Whether descriptor 1 was closed when the process started. The Rust runtime opens
    /// `/dev/null` read-write in place of a closed standard descriptor, while a shell's
    /// `>/dev/null` opens it write-only: a readable `/dev/null` is a closed output.
    fn was_closed(stdout: &std::io::Stdout) -> bool {
        use std::io::Read;
        use std::os::fd::AsFd;
        use std::os::unix::fs::{FileTypeExt, MetadataExt};
        let Ok(fd) = stdout.as_fd().try_clone_to_owned() else {
            return true;
        };
        let mut file = std::fs::File::from(fd);
        let null = match (file.metadata(), std::fs::metadata("/dev/null")) {
            (Ok(out), Ok(null)) => out.file_type().is_char_device() && out.rdev() == null.rdev(),
            _ => false,
        };
        // Reading `/dev/null` reads nothing; a write-only descriptor refuses to.
        null && file.read(&mut [0u8; 1]).is_ok()
    }

    fn closed() -> std::io::Error {
        std::io::Error::other("cannot write the answer: standard output is closed")
    }
}

impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Stdout::Open(out) => out.write(buf),
            Stdout::Closed => Err(Stdout::closed()),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Stdout::Open(out) => out.flush(),
            Stdout::Closed => Ok(()),
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
