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

/// The line of the marker after which the files bauv wrote into the folder are listed, one
/// per line: a folder that holds anything else is not replaced (the user's file would go).
const MARKER_FILES: &str = "Files written:";

/// The marker's text for a folder holding `names` (sorted).
fn marker_text(names: &[String]) -> String {
    let mut text = format!("{MARKER_TEXT}{MARKER_FILES}\n");
    for n in names {
        text.push_str(n);
        text.push('\n');
    }
    text
}

/// The names a marker lists, or `None` for a marker without a list (written before lists
/// were kept, or by hand).
fn marker_files(text: &str) -> Option<Vec<&str>> {
    let (_, list) = text.split_once(&format!("{MARKER_FILES}\n"))?;
    Some(list.lines().collect())
}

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
    /// The output path exists and is not a folder (exit status 2: the request names it).
    #[error("{path}: exists and is not a folder; choose another --out")]
    NotAFolder {
        /// The path.
        path: String,
    },
    /// An input file cannot be used: missing, unreadable, a folder, too large, not UTF-8
    /// text, or not what it claims to be (exit status 2, as for any bad input).
    #[error("{path}: {message}")]
    Input {
        /// The file, with line and column and the field path where known.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The output folder is a bauv report that also holds files bauv did not write.
    #[error(
        "{path}: the report folder also holds {file}, which bauv did not write; move it out of the folder first, or choose another --out"
    )]
    ForeignFile {
        /// The folder.
        path: String,
        /// The first such file.
        file: String,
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
pub(crate) type StoreResult<T> = std::result::Result<T, StoreError>;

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

/// A JSON output with `format_version` as its first member, then the members of `data`: the
/// object of `sweep --json`, `robust --json`, `robust-atlas --json`, `tune --json` and the
/// boundary file, each with the version of its own format (it changes when a member is
/// renamed, removed or changes meaning, not when one is added).
#[derive(Debug, Serialize)]
pub struct Versioned<'a, T: ?Sized> {
    /// The version of the output's format.
    pub format_version: &'static str,
    /// The output's members.
    #[serde(flatten)]
    pub data: &'a T,
}

impl<'a, T: ?Sized> Versioned<'a, T> {
    /// `data` with `format_version`.
    pub fn new(format_version: &'static str, data: &'a T) -> Self {
        Versioned {
            format_version,
            data,
        }
    }
}

/// Reads a number that JSON stores as `null` when it is not finite (NaN, ±∞) back as NaN,
/// for fields where "no finite value" is itself the answer.
pub(crate) fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The JSON Schema of a field read with [`f64_or_nan`]: a number, or `null` for none.
#[cfg(feature = "schema")]
pub(crate) fn f64_or_nan_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({"type": ["number", "null"], "format": "double"})
}

/// Reads the bytes of an input file, at most `cap` of them: a larger file, or a device that
/// never ends (`/dev/zero`), is refused once the cap is passed, before it fills memory.
pub(crate) fn read_capped(path: &Path, cap: u64) -> StoreResult<Vec<u8>> {
    use std::io::Read;
    let input = |message: String| StoreError::Input {
        path: path.display().to_string(),
        message,
    };
    let reason = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::IsADirectory => "is a folder, not a file".to_string(),
        _ => format!("cannot read: {e}"),
    };
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(input("is a folder, not a file".into()));
    }
    let file = std::fs::File::open(path).map_err(|e| input(reason(e)))?;
    // Read in chunks so that what is no text (a device such as /dev/zero, a binary file)
    // is refused at its first NUL byte, not after the cap's worth of it.
    let mut bytes = Vec::new();
    let mut reader = file.take(cap + 1);
    let mut chunk = vec![0u8; 1 << 16];
    loop {
        let n = match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(input(reason(e))),
        };
        if let Some(i) = chunk[..n].iter().position(|&b| b == 0) {
            return Err(input(format!(
                "holds a NUL byte at byte {}: not a text file",
                bytes.len() + i
            )));
        }
        bytes.extend_from_slice(&chunk[..n]);
    }
    if bytes.len() as u64 > cap {
        return Err(input(format!(
            "larger than the limit of {} MiB for this kind of file",
            cap >> 20
        )));
    }
    Ok(bytes)
}

/// Reads an input file as UTF-8 text of at most `cap` bytes ([`read_capped`]); a leading
/// byte-order mark is skipped, bytes that are not UTF-8 are refused with their line and
/// column.
pub(crate) fn read_text(path: &Path, cap: u64) -> StoreResult<String> {
    let mut bytes = read_capped(path, cap)?;
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let before = &e.as_bytes()[..at];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let col = at
            - before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1)
            + 1;
        StoreError::Input {
            path: format!("{}:{line}:{col}", path.display()),
            message: "not UTF-8 text (bauv reads UTF-8 JSON)".into(),
        }
    })
}

/// Parses JSON text read from `path` as `T`; an error names the line, the column and the
/// field path (`cases[0].spec.name`).
pub(crate) fn parse_json<T: DeserializeOwned>(text: &str, path: &Path) -> StoreResult<T> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let field = e.path().to_string();
        let inner = e.into_inner();
        let (line, column) = (inner.line(), inner.column());
        StoreError::Input {
            path: if field.is_empty() || field == "." {
                format!("{}:{line}:{column}", path.display())
            } else {
                format!("{}:{line}:{column}: {field}", path.display())
            },
            message: json_message(&inner),
        }
    })?;
    de.end().map_err(|e| StoreError::Input {
        path: format!("{}:{}:{}", path.display(), e.line(), e.column()),
        message: "unexpected text after the JSON value".into(),
    })?;
    Ok(value)
}

/// serde_json's message without its trailing " at line L column C" (the position is given
/// before the path), with control characters escaped.
pub(crate) fn json_message(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let text = match text.rfind(" at line ") {
        Some(i) => text[..i].to_string(),
        None => text,
    };
    readable(&text)
}

/// Reads results stored by [`round_trip`]'s text, as an input file of at most `cap` bytes.
pub fn read_json<T: DeserializeOwned>(path: &Path, cap: u64) -> StoreResult<T> {
    let text = read_text(path, cap)?;
    parse_json(&text, path)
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

/// serde's wording made readable: what an untagged axis accepts, what trailing text is;
/// control characters escaped.
pub(crate) fn readable(message: &str) -> String {
    let message = if message.starts_with("data did not match any variant of untagged enum Axis") {
        "expected an axis: {\"start\": a, \"stop\": b, \"count\": n} or a list of numbers"
            .to_string()
    } else if message.starts_with("trailing characters") {
        "unexpected text after the JSON value (a file holds one JSON object)".to_string()
    } else {
        message.to_string()
    };
    crate::error::printable(&message)
}

/// Writes `bytes` to `path` as they are: a file inside a folder being assembled by
/// [`atomic_dir`] (its temporary folder, which only this process writes), where the
/// folder as a whole is what appears atomically.
pub fn write_plain(path: &Path, bytes: impl AsRef<[u8]>) -> std::io::Result<()> {
    std::fs::write(path, bytes)
}

/// Why a run that writes its output as it goes (a sweep's records, the merge of a set of
/// shard files, a simulation's points) did not complete.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// Bad input to the library.
    #[error(transparent)]
    Invalid(#[from] crate::Error),
    /// Reading an input or writing an output file failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// Writing to the caller's writer (standard output) failed.
    #[error("writing to standard output: {0}")]
    Stdout(std::io::Error),
    /// Shard files that are not one whole run.
    #[error("{path}: {reason}")]
    Shards {
        /// The offending file (or the set, for a missing shard).
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// The computation has no answer for this input, or writing a record failed.
    #[error("{0}")]
    Failed(String),
}

/// Removes every temporary output of this process (what a SIGINT or SIGTERM handler
/// calls before exiting; the `bauv` binary installs one, a library caller keeps its own
/// handling).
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

/// Most symbolic links followed in a row before a path is called a loop (as Linux's
/// `MAXSYMLINKS`).
const MAX_LINKS: usize = 40;

/// The path an output is written to: symbolic links followed (an output given as a link,
/// to a file or to a folder, is written through it, and so is a dangling link: its target
/// is created), a trailing `.` dropped. A link that loops is refused.
pub(crate) fn resolve_output(path: &Path) -> StoreResult<PathBuf> {
    // `rep/.` is `rep`: components drop the trailing `.`.
    let start: PathBuf = path.components().collect();
    let is_link = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink());
    if !is_link(&start) {
        return Ok(start);
    }
    if std::fs::metadata(&start).is_ok() {
        // It leads to something: write there. What has no path of its own (the pipe behind
        // /dev/stdout) is written through the link itself.
        return Ok(std::fs::canonicalize(&start).unwrap_or(start));
    }
    // Dangling, or a loop: follow it by hand.
    let mut p = start;
    for _ in 0..MAX_LINKS {
        if !is_link(&p) {
            return Ok(p);
        }
        let target = std::fs::read_link(&p).map_err(io_error(&p))?;
        p = match p.parent() {
            Some(dir) if target.is_relative() => dir.join(target),
            _ => target,
        }
        .components()
        .collect();
    }
    Err(StoreError::Io {
        path: path.display().to_string(),
        message: format!("a symbolic link that loops (more than {MAX_LINKS} links in a row)"),
    })
}

/// A path with every link resolved as far as it exists: the canonical path where it exists,
/// else the canonical parent joined with the name (an output not written yet).
fn canonical(path: &Path) -> Option<PathBuf> {
    let p = resolve_output(path).ok()?;
    if let Ok(c) = std::fs::canonicalize(&p) {
        return Some(c);
    }
    // A path that does not exist yet (an output folder, with folders above it that writing
    // will create): its nearest existing ancestor, links resolved, and the names below it.
    let mut rest = Vec::new();
    let mut at = p.as_path();
    loop {
        let name = at.file_name()?;
        if name == ".." {
            return None;
        }
        rest.push(name.to_os_string());
        at = at
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if let Ok(c) = std::fs::canonicalize(at) {
            return Some(rest.iter().rev().fold(c, |acc, n| acc.join(n)));
        }
    }
}

/// The (device, inode) of the file a path leads to, where it exists.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(not(unix))]
fn identity(_path: &Path) -> Option<(u64, u64)> {
    None
}

/// Whether two paths lead to the same file or folder: by file identity where both exist
/// (links, hard links and `..` included), else by their resolved paths.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Some(x), Some(y)) = (identity(a), identity(b)) {
        return x == y;
    }
    a == b || matches!((canonical(a), canonical(b)), (Some(x), Some(y)) if x == y)
}

/// Whether `path` is the folder `dir` or lies inside it, links resolved: replacing `dir`
/// would then remove it.
pub fn inside(path: &Path, dir: &Path) -> bool {
    match (canonical(path), canonical(dir)) {
        (Some(p), Some(d)) => p.starts_with(&d),
        _ => false,
    }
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
    let path = &resolve_output(path)?;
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

/// Checks, before any work, that `path` can be written as [`atomic_file`] writes it: not a
/// folder, in a folder that exists.
pub fn check_output_file(path: &Path) -> StoreResult<()> {
    let path = &resolve_output(path)?;
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(StoreError::Io {
            path: path.display().to_string(),
            message: "is a folder; name a file to write".into(),
        });
    }
    let (dir, _) = parent_and_name(path)?;
    if !std::fs::metadata(&dir).is_ok_and(|m| m.is_dir()) {
        return Err(StoreError::Io {
            path: path.display().to_string(),
            message: format!("the folder {} does not exist", dir.display()),
        });
    }
    Ok(())
}

/// Writes `bytes` as [`atomic_file`] does.
pub fn write_file_atomic(path: &Path, bytes: &[u8]) -> StoreResult<()> {
    atomic_file(path, |w| w.write_all(bytes).map_err(io_error(path)))
}

/// Whether `dir` may be replaced by a report: it does not exist, is empty, or holds
/// [`MARKER`].
pub fn may_replace(dir: &Path) -> StoreResult<()> {
    let dir = &resolve_output(dir)?;
    match std::fs::symlink_metadata(dir) {
        Err(_) => Ok(()),
        Ok(m) if !m.is_dir() => Err(StoreError::NotAFolder {
            path: dir.display().to_string(),
        }),
        Ok(_) => {
            let empty = std::fs::read_dir(dir)
                .map_err(io_error(dir))?
                .next()
                .is_none();
            if empty {
                return Ok(());
            }
            let marker = dir.join(MARKER);
            if marker.is_file() {
                // Replacing the folder removes everything in it: only what bauv wrote.
                let text = read_text(&marker, 1 << 20).unwrap_or_default();
                if let Some(listed) = marker_files(&text) {
                    for e in std::fs::read_dir(dir).map_err(io_error(dir))?.flatten() {
                        let name = e.file_name().to_string_lossy().into_owned();
                        if name != MARKER && !listed.contains(&name.as_str()) {
                            return Err(StoreError::ForeignFile {
                                path: dir.display().to_string(),
                                file: crate::error::printable(&name),
                            });
                        }
                    }
                }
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
    let out = &resolve_output(out)?;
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
    let mut names: Vec<String> = std::fs::read_dir(&tmp)
        .map_err(|e| cleanup(E::from(io_error(&tmp)(e))))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    std::fs::write(tmp.join(MARKER), marker_text(&names))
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
