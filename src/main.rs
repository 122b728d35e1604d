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

/// Whether descriptor 1 was closed when the process started. The Rust runtime puts
/// `/dev/null` in place of a closed standard descriptor before `main`, so it is looked at
/// earlier, by an ELF constructor (which runs before the runtime's setup).
static STDOUT_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[cfg(target_os = "linux")]
#[used]
#[link_section = ".init_array"]
static SEE_STDOUT: extern "C" fn() = {
    extern "C" fn see_stdout() {
        let closed = std::fs::symlink_metadata("/proc/self/fd/1").is_err();
        STDOUT_CLOSED.store(closed, std::sync::atomic::Ordering::Relaxed);
    }
    see_stdout
};

/// Standard output, buffered; writes fail when it was closed (`kinatlas ... >&-`), where
/// they would otherwise vanish with a success status.
enum Stdout {
    Open(std::io::BufWriter<std::io::StdoutLock<'static>>),
    Closed,
}

impl Stdout {
    fn new() -> Stdout {
        if STDOUT_CLOSED.load(std::sync::atomic::Ordering::Relaxed) {
            Stdout::Closed
        } else {
            Stdout::Open(std::io::BufWriter::new(std::io::stdout().lock()))
        }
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
