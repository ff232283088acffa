//! ARCHITECTURE.md stays true: every source file is named in it.

use std::path::Path;

fn sources(dir: &Path, root: &Path, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, root, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(
                p.strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/"),
            );
        }
    }
}

#[test]
fn every_source_file_is_in_the_architecture_table() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("ARCHITECTURE.md"))
            .unwrap();
    let mut files = Vec::new();
    sources(&root, &root, &mut files);
    assert!(files.len() > 40, "{files:?}");
    let missing: Vec<_> = files
        .iter()
        .filter(|f| {
            let name = f.rsplit('/').next().unwrap();
            let dir = f.rsplit_once('/').map_or("", |(d, _)| d);
            // Named by path, by file name in its folder's row (`tune/`, `refine.rs`), or by
            // the folder's pattern (`figures/<kind>.rs`, `figures/*.rs`).
            !(doc.contains(&format!("`{f}`"))
                || doc.contains(&format!("`{name}`"))
                || (!dir.is_empty()
                    && (doc.contains(&format!("`{dir}/<kind>.rs`"))
                        || doc.contains(&format!("`{dir}/*.rs`")))))
        })
        // The crate root and the folders' module lists.
        .filter(|f| {
            !matches!(
                f.as_str(),
                "lib.rs" | "figures/mod.rs" | "robust/mod.rs" | "control/mod.rs"
            )
        })
        .collect();
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md does not name {missing:?}"
    );
}

/// A module's path from `src/` (`sim/step.rs` and `sim/step/mod.rs` are `sim/step`; `lib.rs`
/// and `main.rs` are `lib` and `main`).
fn module_of(file: &str) -> String {
    let m = file.strip_suffix(".rs").unwrap();
    m.strip_suffix("/mod").unwrap_or(m).to_string()
}

/// Source text without comments and string literals (so that a doc link or a message is no
/// reference).
fn code(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("//") {
            continue;
        }
        let mut s = String::new();
        let mut chars = line.chars().peekable();
        let mut in_str = false;
        while let Some(c) = chars.next() {
            if in_str {
                match c {
                    '\\' => {
                        chars.next();
                    }
                    '"' => in_str = false,
                    _ => {}
                }
            } else if c == '"' {
                in_str = true;
            } else if c == '/' && chars.peek() == Some(&'/') {
                break;
            } else {
                s.push(c);
            }
        }
        out.push_str(&s);
        out.push('\n');
    }
    out
}

/// The paths of a `use` tree (`crate::a::{b, c::d}` → `crate::a::b`, `crate::a::c::d`).
fn use_paths(prefix: &str, tree: &str, out: &mut Vec<String>) {
    let mut depth = 0;
    let mut start = 0;
    let mut parts = Vec::new();
    for (i, c) in tree.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&tree[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&tree[start..]);
    for p in parts {
        let p = p.trim();
        if p.is_empty() {
            continue;
        }
        let join = |a: &str, b: &str| {
            if a.is_empty() {
                b.to_string()
            } else {
                format!("{a}::{b}")
            }
        };
        match p.find('{') {
            Some(i) => {
                let head = p[..i].trim().trim_end_matches("::");
                let inner = &p[i + 1..p.rfind('}').unwrap()];
                use_paths(&join(prefix, head), inner, out);
            }
            None => out.push(join(prefix, p.split(" as ").next().unwrap().trim())),
        }
    }
}

/// The crate's modules each file refers to (`use crate::…`, `crate::…`, `super::…`),
/// resolved to the longest module path that exists; a module's own path left out.
fn references(files: &[String]) -> std::collections::BTreeMap<String, Vec<String>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let modules: std::collections::BTreeSet<String> = files.iter().map(|f| module_of(f)).collect();
    let mut refs = std::collections::BTreeMap::new();
    for f in files {
        let module = module_of(f);
        let here: Vec<&str> = if module == "lib" || module == "main" {
            Vec::new()
        } else {
            module.split('/').collect()
        };
        let text = code(&std::fs::read_to_string(root.join(f)).unwrap());
        let mut paths = Vec::new();
        let mut rest = text.as_str();
        while let Some(i) = rest.find("use ") {
            let before = rest[..i].chars().last();
            rest = &rest[i + 4..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let tree = rest.trim_start();
            if tree.starts_with("crate") || tree.starts_with("super") || tree.starts_with("self") {
                let end = tree.find(';').unwrap();
                use_paths(
                    "",
                    &tree[..end].split_whitespace().collect::<String>(),
                    &mut paths,
                );
            }
        }
        for start in ["crate::", "super::"] {
            let mut at = 0;
            while let Some(i) = text[at..].find(start) {
                let i = at + i;
                at = i + start.len();
                if text[..i]
                    .chars()
                    .last()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':')
                {
                    continue;
                }
                let end = text[i..]
                    .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .map_or(text.len(), |e| i + e);
                paths.push(text[i..end].trim_end_matches(':').to_string());
            }
        }
        let mut found = std::collections::BTreeSet::new();
        for p in paths {
            let mut segs: Vec<&str> = p.split("::").collect();
            let mut base: Vec<&str> = match segs.first() {
                Some(&"crate") => {
                    segs.remove(0);
                    Vec::new()
                }
                Some(&"self") => {
                    segs.remove(0);
                    here.clone()
                }
                Some(&"super") => {
                    let mut b = here.clone();
                    while segs.first() == Some(&"super") {
                        segs.remove(0);
                        b.pop();
                    }
                    b
                }
                _ => continue,
            };
            base.extend(segs);
            while !base.is_empty() && !modules.contains(&base.join("/")) {
                base.pop();
            }
            let target = base.join("/");
            if !target.is_empty() && target != module {
                found.insert(target);
            }
        }
        refs.insert(module, found.into_iter().collect());
    }
    refs
}

/// The fenced block of ARCHITECTURE.md opened by ```` ```tag ````: its lines.
fn block(doc: &str, tag: &str) -> Vec<String> {
    let open = format!("```{tag}\n");
    let start = doc
        .find(&open)
        .unwrap_or_else(|| panic!("ARCHITECTURE.md has no {open}"))
        + open.len();
    let end = start + doc[start..].find("```").unwrap();
    doc[start..end]
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(String::from)
        .collect()
}

/// Whether `module` is `pattern` or lies in it; a `*` segment of the pattern stands for any
/// one segment (`kinds/*/report` holds `kinds/paper/report/findings`).
fn lies_in(module: &str, pattern: &str) -> bool {
    let m: Vec<&str> = module.split('/').collect();
    let p: Vec<&str> = pattern.split('/').collect();
    m.len() >= p.len() && p.iter().zip(&m).all(|(p, m)| *p == "*" || p == m)
}

/// The layer of `module`: the layer of the longest module path of the table it lies in
/// (the most segments; a named segment before a `*`).
fn layer_of<'a>(module: &str, table: &'a [(String, Vec<String>)]) -> Option<(usize, &'a str)> {
    let mut best: Option<((usize, usize), usize, &str)> = None;
    for (i, (name, modules)) in table.iter().enumerate() {
        for m in modules {
            let rank = (
                m.split('/').count(),
                m.split('/').filter(|s| *s != "*").count(),
            );
            if lies_in(module, m) && best.is_none_or(|(r, _, _)| rank > r) {
                best = Some((rank, i, name));
            }
        }
    }
    best.map(|(_, i, name)| (i, name))
}

/// The rendering: the report and figure modules and each study kind's report.
const RENDER: [&str; 3] = ["report", "figures", "kinds/*/report"];

/// The layering of ARCHITECTURE.md holds: each module uses only its own layer and the layers
/// below, compute never uses rendering, only the store (and the binary) writes files, and
/// no two files use each other, directly or around a loop, but for the exceptions named there.
#[test]
fn the_layers_hold() {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = manifest.join("src");
    let doc = std::fs::read_to_string(manifest.join("ARCHITECTURE.md")).unwrap();
    let mut files = Vec::new();
    sources(&root, &root, &mut files);
    files.sort();
    let table: Vec<(String, Vec<String>)> = block(&doc, "layers")
        .iter()
        .map(|l| {
            let (name, modules) = l.split_once(':').expect("`layer: module module …`");
            (
                name.trim().to_string(),
                modules.split_whitespace().map(String::from).collect(),
            )
        })
        .collect();
    let exceptions: Vec<(String, String)> = block(&doc, "layer-exceptions")
        .iter()
        .map(|l| {
            let mut w = l.split_whitespace();
            (w.next().unwrap().to_string(), w.next().unwrap().to_string())
        })
        .collect();
    let binary = |m: &str| m == "main" || m == "cli" || m.starts_with("cli/");
    let refs = references(&files);
    let mut wrong = Vec::new();
    for (a, b) in &exceptions {
        if !refs.get(a).is_some_and(|u| u.contains(b)) {
            wrong.push(format!(
                "the exception {a} → {b} no longer occurs; remove it"
            ));
        }
    }
    for (module, uses) in &refs {
        if module == "lib" {
            continue;
        }
        let Some((layer, name)) = layer_of(module, &table) else {
            wrong.push(format!("{module} is in no layer"));
            continue;
        };
        let render = |m: &str| RENDER.iter().any(|r| lies_in(m, r));
        for u in uses {
            let excepted = exceptions.iter().any(|(a, b)| a == module && b == u);
            match layer_of(u, &table) {
                Some((l, above)) if l > layer && !excepted => {
                    wrong.push(format!("{module} ({name}) uses {u} ({above})"))
                }
                None => wrong.push(format!("{module} uses {u}, which is in no layer")),
                _ => {}
            }
            if render(u) && !render(module) && !binary(module) {
                wrong.push(format!("{module} (compute) uses {u} (rendering)"));
            }
        }
    }
    // Files are written by the store alone (and the binary's terminal outputs).
    for f in &files {
        let module = module_of(f);
        if module == "store" || binary(&module) {
            continue;
        }
        let text = code(&std::fs::read_to_string(root.join(f)).unwrap());
        for call in ["fs::write", "File::create", "OpenOptions"] {
            if text.contains(call) {
                wrong.push(format!(
                    "{f} calls {call}; files are written through store.rs"
                ));
            }
        }
    }
    // No cycles between files (a file may use its own parent module, the folder's list and
    // shared types): the strongly connected parts of the graph without those edges.
    let ancestor = |a: &str, b: &str| a.starts_with(&format!("{b}/"));
    let edges = |m: &str| -> Vec<String> {
        refs.get(m)
            .map(|u| {
                u.iter()
                    .filter(|u| !ancestor(m, u))
                    .filter(|u| !exceptions.iter().any(|(a, b)| a == m && b == *u))
                    .cloned()
                    .collect()
            })
            .unwrap_or_default()
    };
    for start in refs.keys() {
        // Whether `start` reaches itself again.
        let mut seen = std::collections::BTreeSet::new();
        let mut stack: Vec<(String, Vec<String>)> = vec![(start.clone(), vec![start.clone()])];
        while let Some((m, path)) = stack.pop() {
            for n in edges(&m) {
                if &n == start {
                    let mut cycle = path.clone();
                    cycle.push(n.clone());
                    let min = cycle.iter().min().unwrap();
                    if min == start {
                        wrong.push(format!("a cycle: {}", cycle.join(" → ")));
                    }
                } else if seen.insert(n.clone()) {
                    let mut p = path.clone();
                    p.push(n.clone());
                    stack.push((n, p));
                }
            }
        }
    }
    wrong.dedup();
    assert!(
        wrong.is_empty(),
        "the layering of ARCHITECTURE.md does not hold:\n{}",
        wrong.join("\n")
    );
}
