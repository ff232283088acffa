//! STORE: the one place results become bytes on disk and come back.
//!
//! - Numbers are rounded to 12 significant digits when stored ([`to_rounded_json`]): far
//!   beyond what a figure or a table needs, and short of the last bits, which depend on the
//!   floating-point kernels of the machine, so committed reports compare byte for byte.
//! - A report is rendered from its results *as stored* ([`round_trip`]), so re-rendering the
//!   stored `results.json` gives the same bytes.
//! - Files and report folders are written to a temporary sibling and renamed into place
//!   ([`atomic_file`], [`atomic_dir`]): a failed run never leaves a half-written output and
//!   never damages an earlier one. A folder is replaced only if bauv wrote it (it holds the
//!   marker file [`MARKER`]) or it is empty.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::Serialize;
use serde::de::DeserializeOwned;

/// Name of the marker file written into every report folder.
pub const MARKER: &str = ".bauv-report";

const MARKER_TEXT: &str = "This folder was written by `bauv report` or `bauv redraw`; bauv replaces it as a whole when asked to write here again.\n";

/// Why something could not be stored or read back.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// File-system trouble at a path.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// The output folder exists and was not written by bauv.
    #[error(
        "{path}: the folder exists and is not a bauv report (no {MARKER} file); choose another --out, or empty or remove the folder yourself"
    )]
    NotAReport {
        /// The folder.
        path: String,
    },
    /// Results could not be serialized or parsed.
    #[error("{path}: {message}")]
    Json {
        /// The file (or what was being stored).
        path: String,
        /// What went wrong, with line and column when parsing.
        message: String,
    },
}

/// Result alias for storing.
pub type StoreResult<T> = std::result::Result<T, StoreError>;

/// An I/O error at `path`, as a [`StoreError`].
pub fn io_error(path: &Path) -> impl Fn(std::io::Error) -> StoreError + '_ {
    move |e| StoreError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Rounds every float in a JSON value to 12 significant digits.
fn round(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) => {
            if let Some(x) = n.as_f64().filter(|_| n.is_f64()) {
                let r: f64 = format!("{x:.11e}").parse().unwrap_or(x);
                if let Some(m) = serde_json::Number::from_f64(if r == 0.0 { 0.0 } else { r }) {
                    *n = m;
                }
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round),
        serde_json::Value::Object(o) => o.values_mut().for_each(round),
        _ => {}
    }
}

/// Serializes `data` as JSON with every number rounded to 12 significant digits (keys in
/// sorted order). Rounding twice gives the same text.
pub fn to_rounded_json<T: Serialize>(data: &T, pretty: bool) -> serde_json::Result<String> {
    let mut value = serde_json::to_value(data)?;
    round(&mut value);
    if pretty {
        let mut out = String::new();
        pretty_value(&value, 0, &mut out)?;
        Ok(out)
    } else {
        serde_json::to_string(&value)
    }
}

/// Indented JSON in which an array of numbers (or of other scalars) stays on one line, so
/// long series read as rows rather than one number per line.
fn pretty_value(v: &serde_json::Value, depth: usize, out: &mut String) -> serde_json::Result<()> {
    use serde_json::Value;
    let pad = |d: usize, out: &mut String| out.extend(std::iter::repeat_n("  ", d));
    match v {
        Value::Object(map) if !map.is_empty() => {
            out.push_str("{\n");
            for (i, (k, x)) in map.iter().enumerate() {
                pad(depth + 1, out);
                out.push_str(&serde_json::to_string(k)?);
                out.push_str(": ");
                pretty_value(x, depth + 1, out)?;
                out.push_str(if i + 1 < map.len() { ",\n" } else { "\n" });
            }
            pad(depth, out);
            out.push('}');
        }
        Value::Array(items) if items.iter().any(|x| x.is_object() || x.is_array()) => {
            out.push_str("[\n");
            for (i, x) in items.iter().enumerate() {
                pad(depth + 1, out);
                pretty_value(x, depth + 1, out)?;
                out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
            }
            pad(depth, out);
            out.push(']');
        }
        _ => out.push_str(&serde_json::to_string(v)?),
    }
    Ok(())
}

/// `data` as it will read back from its stored JSON, and that JSON (pretty, with a final
/// newline). Rendering from the returned value is what makes a redraw byte-identical.
pub fn round_trip<T: Serialize + DeserializeOwned>(data: &T) -> StoreResult<(T, String)> {
    let json = |e: serde_json::Error| StoreError::Json {
        path: "results".into(),
        message: e.to_string(),
    };
    let text = to_rounded_json(data, true).map_err(json)? + "\n";
    // A number that cannot be stored (NaN, ±∞ become null) is named by its path.
    let de = &mut serde_json::Deserializer::from_str(&text);
    let back: T = serde_path_to_error::deserialize(de).map_err(|e| StoreError::Json {
        path: format!("results at {}", e.path()),
        message: e.into_inner().to_string(),
    })?;
    Ok((back, text))
}

/// Reads a number that JSON stores as `null` when it is not finite (NaN, ±∞) back as NaN,
/// for fields where "no finite value" is itself the answer.
pub fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Reads results stored by [`round_trip`]'s text.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> StoreResult<T> {
    let text = std::fs::read_to_string(path).map_err(io_error(path))?;
    serde_json::from_str(&text).map_err(|e| StoreError::Json {
        path: format!("{}:{}:{}", path.display(), e.line(), e.column()),
        message: e.to_string(),
    })
}

/// Writes figure data beside a figure: compact rounded JSON with a final newline.
pub fn write_data<T: Serialize>(data: &T, path: &Path) -> StoreResult<()> {
    let text = to_rounded_json(data, false).map_err(|e| StoreError::Json {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    std::fs::write(path, text + "\n").map_err(io_error(path))
}

/// The temporary files and folders this process is writing, so a signal handler can remove
/// them (process-level bookkeeping of files on disk, not state of any computation).
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A temporary path registered for removal on a signal; removed from the list when dropped.
struct Registered(PathBuf);

impl Registered {
    fn new(path: PathBuf) -> Self {
        if let Ok(mut t) = TEMPORARIES.lock() {
            t.push(path.clone());
        }
        Registered(path)
    }
}

impl Drop for Registered {
    fn drop(&mut self) {
        if let Ok(mut t) = TEMPORARIES.lock() {
            t.retain(|p| p != &self.0);
        }
    }
}

/// Removes every temporary output of this process (what a SIGINT or SIGTERM handler
/// calls before exiting).
pub fn remove_temporaries() {
    let paths = TEMPORARIES.lock().map(|t| t.clone()).unwrap_or_default();
    for p in paths {
        if p.is_dir() {
            let _ = std::fs::remove_dir_all(&p);
        } else {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// Installs a handler for SIGINT, SIGTERM and SIGHUP that removes this process's temporary
/// outputs and exits with status 130. For binaries; a library caller keeps its own handling.
pub fn clean_up_on_signal() {
    let _ = ctrlc::set_handler(|| {
        remove_temporaries();
        std::process::exit(130);
    });
}

/// Whether a process with this id is running (Linux: /proc); elsewhere assume it is.
fn alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// Removes temporaries of `name` in `dir` left by runs that were killed (their process is
/// gone): `.NAME.tmpPID` and `.NAME.tmp-PID`; a previous report `.NAME.old-PID` is put back
/// when `NAME` is missing (a run killed between the two renames of a swap), else removed.
fn remove_stale(dir: &Path, name: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let prefix = format!(".{name}.");
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let pid = ["tmp-", "old-", "tmp"]
            .iter()
            .find_map(|tag| rest.strip_prefix(tag))
            .and_then(|p| p.parse::<u32>().ok());
        if let Some(pid) = pid
            && pid != std::process::id()
            && !alive(pid)
        {
            let p = e.path();
            let target = dir.join(name);
            if rest.starts_with("old-") && !target.exists() {
                let _ = std::fs::rename(&p, &target);
            } else if p.is_dir() {
                let _ = std::fs::remove_dir_all(&p);
            } else {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
}

/// Follows symbolic links so that an output given as a link is written through it.
fn resolve(path: &Path) -> PathBuf {
    // `rep/.` is `rep`: components drop the trailing `.`.
    let path = &path.components().collect::<PathBuf>();
    std::fs::canonicalize(path)
        .ok()
        .filter(|_| std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()))
        .unwrap_or_else(|| path.to_path_buf())
}

fn parent_and_name(path: &Path) -> StoreResult<(PathBuf, String)> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf();
    let name = path
        .file_name()
        .filter(|n| *n != "." && *n != "..")
        .ok_or_else(|| StoreError::Io {
            path: path.display().to_string(),
            message: "not a file or folder name".into(),
        })?
        .to_string_lossy()
        .to_string();
    Ok((parent, name))
}

/// Streams into a temporary file beside `path`, then renames it into place, so a failed run
/// leaves no half-written file. A path that exists and is not a regular file (a device such
/// as /dev/null, a pipe) is written directly: renaming over it would replace it. A symbolic
/// link is followed.
pub fn atomic_file<T, E: From<StoreError>>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<T, E>,
) -> Result<T, E> {
    let path = &resolve(path);
    let fail = |e: std::io::Error| E::from(io_error(path)(e));
    if std::fs::metadata(path).is_ok_and(|m| !m.file_type().is_file()) {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(fail)?;
        let mut w = std::io::BufWriter::new(file);
        let v = fill(&mut w)?;
        w.flush().map_err(fail)?;
        return Ok(v);
    }
    let (dir, name) = parent_and_name(path)?;
    remove_stale(&dir, &name);
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let _registered = Registered::new(tmp.clone());
    let file = std::fs::File::create(&tmp).map_err(fail)?;
    let mut w = std::io::BufWriter::new(file);
    let result = fill(&mut w).and_then(|v| {
        w.flush().map_err(fail)?;
        drop(w);
        std::fs::rename(&tmp, path).map_err(fail)?;
        Ok(v)
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Writes `bytes` as [`atomic_file`] does.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> StoreResult<()> {
    atomic_file(path, |w| w.write_all(bytes).map_err(io_error(path)))
}

/// Whether `dir` may be replaced by a report: it does not exist, is empty, or holds
/// [`MARKER`].
pub fn may_replace(dir: &Path) -> StoreResult<()> {
    match std::fs::symlink_metadata(dir) {
        Err(_) => Ok(()),
        Ok(m) if !m.is_dir() => Err(StoreError::Io {
            path: dir.display().to_string(),
            message: "exists and is not a folder".into(),
        }),
        Ok(_) => {
            let empty = std::fs::read_dir(dir)
                .map_err(io_error(dir))?
                .next()
                .is_none();
            if empty || dir.join(MARKER).is_file() {
                Ok(())
            } else {
                Err(StoreError::NotAReport {
                    path: dir.display().to_string(),
                })
            }
        }
    }
}

/// Exchanges two paths atomically where the OS allows it (Linux `renameat2` with
/// `RENAME_EXCHANGE`); `Ok(false)` where it does not, so the caller falls back.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let ca = CString::new(a.as_os_str().as_bytes())?;
    let cb = CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both are valid NUL-terminated paths; AT_FDCWD makes them relative to the cwd.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    match e.raw_os_error() {
        Some(libc::ENOSYS) | Some(libc::EINVAL) | Some(libc::ENOTSUP) => Ok(false),
        _ => Err(e),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> std::io::Result<bool> {
    Ok(false)
}

/// Builds a folder with `fill` in a temporary sibling of `out`, writes [`MARKER`] into it,
/// then swaps it into place; on failure the temporary folder is removed and `out` is
/// untouched. Refuses (before any work) to replace a folder bauv did not write.
pub fn atomic_dir<T, E: From<StoreError>>(
    out: &Path,
    fill: impl FnOnce(&Path) -> Result<T, E>,
) -> Result<T, E> {
    let out = &resolve(out);
    may_replace(out)?;
    let (parent, name) = parent_and_name(out)?;
    std::fs::create_dir_all(&parent).map_err(|e| E::from(io_error(&parent)(e)))?;
    remove_stale(&parent, &name);
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let _registered = Registered::new(tmp.clone());
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir(&tmp).map_err(|e| E::from(io_error(&tmp)(e)))?;
    let cleanup = |e: E| {
        let _ = std::fs::remove_dir_all(&tmp);
        e
    };
    let value = fill(&tmp).map_err(cleanup)?;
    std::fs::write(tmp.join(MARKER), MARKER_TEXT)
        .map_err(|e| cleanup(E::from(io_error(&tmp)(e))))?;
    if out.exists() {
        // Re-checked: the folder may have changed while the report was computed.
        may_replace(out).map_err(|e| cleanup(E::from(e)))?;
        match exchange(&tmp, out) {
            Ok(true) => {
                // `tmp` now holds the previous report.
                let _ = std::fs::remove_dir_all(&tmp);
                return Ok(value);
            }
            Ok(false) => {}
            Err(e) => return Err(cleanup(E::from(io_error(out)(e)))),
        }
        // Not registered for removal: if the run dies between the two renames, the next run
        // puts the previous report back (see `remove_stale`).
        let old = parent.join(format!(".{name}.old-{}", std::process::id()));
        std::fs::rename(out, &old).map_err(|e| cleanup(E::from(io_error(out)(e))))?;
        if let Err(e) = std::fs::rename(&tmp, out) {
            let _ = std::fs::rename(&old, out);
            return Err(cleanup(E::from(io_error(out)(e))));
        }
        let _ = std::fs::remove_dir_all(&old);
    } else if let Err(e) = std::fs::rename(&tmp, out) {
        return Err(cleanup(E::from(io_error(out)(e))));
    }
    Ok(value)
}
