//! Terminal concerns: standard output as a writer (a closed one included), the probing of
//! the standard descriptors, the progress bar on standard error, the one-line notes on it,
//! and the signal handler that removes temporary outputs.

use std::io::Write;

use super::error::{CommandError, CommandResult};

/// Prints one line to standard error; a failing standard error cannot be reported anywhere.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

/// A writer for a standard output that is closed: every write fails with `EBADF`.
#[derive(Debug, Clone, Copy, Default)]
pub struct ClosedOutput;

impl Write for ClosedOutput {
    fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
        Err(std::io::Error::new(
            std::io::ErrorKind::BrokenPipe,
            "standard output is closed",
        ))
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Whether standard descriptor `fd` was open when the process started (Unix); `true`
/// elsewhere. The Rust runtime reopens a closed standard descriptor on /dev/null for reading
/// and writing before `main`; a shell redirect to /dev/null opens it for writing only, so a
/// read-write /dev/null on 1 or 2 means the caller had closed it.
pub fn descriptor_open(fd: i32) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        // SAFETY: fcntl only queries the descriptor; fstat fills a zeroed struct.
        unsafe {
            let flags = libc::fcntl(fd, libc::F_GETFL);
            if flags == -1 {
                return false;
            }
            let mut st: libc::stat = std::mem::zeroed();
            if libc::fstat(fd, &mut st) != 0 {
                return false;
            }
            let null = std::fs::metadata("/dev/null").ok();
            let is_null = null.is_some_and(|m| m.rdev() == st.st_rdev as u64)
                && (st.st_mode & libc::S_IFMT) == libc::S_IFCHR;
            !(is_null && fd != 0 && (flags & libc::O_ACCMODE) == libc::O_RDWR)
        }
    }
    #[cfg(not(unix))]
    {
        let _ = fd;
        true
    }
}

pub fn out(w: &mut dyn Write, text: &str) -> CommandResult<()> {
    w.write_all(text.as_bytes())
        .and_then(|_| w.flush())
        .map_err(CommandError::Stdout)
}

/// The progress bar of the long commands (`sweep`, `robust`, `robust-atlas`) on standard
/// error: only when asked for, and only for work that lasts (it appears once a second has
/// passed, while the work is not done); `{bar:40} {pos}/{len} <unit>, {eta} left`. It may be
/// updated from the threads of a parallel run, with counts done in any order: it shows the
/// largest. Standard output is never touched.
pub struct Progress {
    show: bool,
    total: u64,
    unit: &'static str,
    started: std::time::Instant,
    shown: std::sync::atomic::AtomicU64,
    bar: std::sync::OnceLock<indicatif::ProgressBar>,
}

impl Progress {
    pub fn new(show: bool, total: u64, unit: &'static str) -> Self {
        Progress {
            show,
            total,
            unit,
            started: std::time::Instant::now(),
            shown: std::sync::atomic::AtomicU64::new(0),
            bar: std::sync::OnceLock::new(),
        }
    }

    /// `done` of the total are done.
    pub fn set(&self, done: u64) {
        if !self.show {
            return;
        }
        if self.bar.get().is_none()
            && (self.started.elapsed().as_secs_f64() <= 1.0 || done >= self.total)
        {
            return;
        }
        let bar = self.bar.get_or_init(|| {
            let b = indicatif::ProgressBar::new(self.total);
            b.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{bar:40}} {{pos}}/{{len}} {}, {{eta}} left",
                    self.unit
                ))
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            // The work before the bar appeared is not part of its rate.
            b.set_position(done);
            b.reset_eta();
            b
        });
        let before = self
            .shown
            .fetch_max(done, std::sync::atomic::Ordering::Relaxed);
        if done > before {
            bar.set_position(done);
        }
    }
}

/// Installs a handler for SIGINT, SIGTERM and SIGHUP that removes this process's temporary
/// outputs ([`bauv::store::remove_temporaries`]) and exits with status 130.
pub fn clean_up_on_signal() {
    let _ = ctrlc::set_handler(|| {
        // Standard error stays locked until the exit: the main thread, whose temporary
        // files vanish under it, cannot print a spurious error about them.
        let quiet = std::io::stderr().lock();
        bauv::store::remove_temporaries();
        std::mem::forget(quiet);
        std::process::exit(130);
    });
}
