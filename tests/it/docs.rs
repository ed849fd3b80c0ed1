//! The documentation as the tests read it: `README.md` and the pages of `docs/`. Other tests
//! run what the pages show (refusal tables, summary lines, commands, pictures); the tests here
//! hold the pages' links to the files and headings they name.

use std::collections::{BTreeMap, BTreeSet};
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

/// GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings, outside code blocks.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeMap::<String, usize>::new();
    let mut in_code = false;
    let mut found = BTreeSet::new();
    for line in text.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
        }
        if in_code || !line.starts_with('#') {
            continue;
        }
        let base = anchor(line.trim_start_matches('#'));
        let n = seen.entry(base.clone()).or_default();
        found.insert(if *n == 0 {
            base.clone()
        } else {
            format!("{base}-{n}")
        });
        *n += 1;
    }
    found
}

/// The targets of a page's links and pictures (`](target)`), outside code blocks.
fn links(text: &str) -> Vec<String> {
    let mut in_code = false;
    let mut found = Vec::new();
    for line in text.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        for part in line.split("](").skip(1) {
            found.push(part.split(')').next().unwrap().to_owned());
        }
    }
    found
}

#[test]
fn every_link_between_the_pages_leads_somewhere() {
    let mut checked = 0;
    let mut broken = Vec::new();
    for (page, text) in pages() {
        for target in links(&text).into_iter().filter(|t| !t.contains("://")) {
            let (path, fragment) = target.split_once('#').unwrap_or((&target, ""));
            let file = if path.is_empty() {
                page.clone()
            } else {
                page.parent().unwrap().join(path)
            };
            if !root().join(&file).exists() {
                broken.push(format!(
                    "{}: {target}: no file {}",
                    page.display(),
                    file.display()
                ));
            } else if !fragment.is_empty() {
                let text = std::fs::read_to_string(root().join(&file)).unwrap();
                if !anchors(&text).contains(fragment) {
                    broken.push(format!("{}: {target}: no heading #{fragment}", page.display()));
                }
            }
            checked += 1;
        }
    }
    assert!(checked >= 40, "only {checked} links");
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}

#[test]
fn a_broken_link_is_caught() {
    assert!(
        anchors("# Output files\n## Compressed glTF (`--compress`)\n").contains("compressed-gltf---compress")
    );
    assert!(!anchors("```\n# not a heading\n```\n").contains("not-a-heading"));
    assert_eq!(
        links("see [a](b.md#c) and ![d](e.png)\n```\n[x](y)\n```"),
        ["b.md#c", "e.png"]
    );
}

#[test]
fn the_readme_links_every_page_of_docs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let pages = pages();
    assert!(pages.len() >= 8, "{} pages", pages.len());
    for (page, _) in pages.iter().skip(1) {
        assert!(
            readme.contains(&format!("]({})", page.display())),
            "the README does not link {}",
            page.display()
        );
    }
}
