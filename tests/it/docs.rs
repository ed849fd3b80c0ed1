//! The documentation as the tests read it: `README.md` and the pages of `docs/`. Other tests
//! run what the pages show (refusal tables, summary lines, commands, pictures).

use std::path::{Path, PathBuf};

/// The repository's root, which the pages' paths are relative to.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every page of the documentation, as (path from the repository's root, text): `README.md`
/// first, then `docs/*.md` by name.
pub fn pages() -> Vec<(PathBuf, String)> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .map(|p| p.strip_prefix(root()).unwrap().to_owned())
        .collect();
    names.sort();
    names.insert(0, PathBuf::from("README.md"));
    names
        .into_iter()
        .map(|name| {
            let text = std::fs::read_to_string(root().join(&name)).unwrap();
            (name, text)
        })
        .collect()
}

/// The one page that holds `needle`, and its text; panics if none or several do, so that a
/// table the tests run cannot be lost or doubled in a move.
pub fn page_holding(needle: &str) -> (PathBuf, String) {
    let mut found: Vec<(PathBuf, String)> = pages().into_iter().filter(|(_, t)| t.contains(needle)).collect();
    assert_eq!(
        found.len(),
        1,
        "{needle} is on {:?}, not on one page",
        found.iter().map(|(p, _)| p).collect::<Vec<_>>()
    );
    found.pop().unwrap()
}

/// The path by which the page at `page` links to `file` (both from the repository's root).
pub fn link_from(page: &Path, file: &Path) -> PathBuf {
    let dir = page.parent().unwrap_or(Path::new(""));
    match file.strip_prefix(dir) {
        Ok(rest) => rest.to_owned(),
        Err(_) => Path::new("..").join(file),
    }
}
