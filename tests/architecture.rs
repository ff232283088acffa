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
