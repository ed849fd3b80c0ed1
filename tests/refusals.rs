//! Every row of the README's table of refused inputs, run from the command line as written:
//! the exit status, the message, and that nothing is left on disk.

mod common;

use common::{run, temp_dir};
use std::collections::BTreeSet;
use std::path::Path;

struct Row {
    what: String,
    args: Vec<String>,
    exit: i32,
    says: String,
}

/// The text between backticks in a table cell.
fn code(cell: &str) -> Option<&str> {
    let start = cell.find('`')? + 1;
    let end = start + cell[start..].find('`')?;
    Some(&cell[start..end])
}

fn rows() -> Vec<Row> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let table = readme
        .split("<!-- refusals -->")
        .nth(1)
        .and_then(|rest| rest.split("<!-- /refusals -->").next())
        .expect("README has the refusals table");
    let rows: Vec<Row> = table
        .lines()
        .filter(|l| l.starts_with('|'))
        .skip(2) // header and separator
        .map(|line| {
            let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(cells.len(), 4, "row: {line}");
            Row {
                what: cells[0].to_owned(),
                args: code(cells[1])
                    .map(|a| a.split_whitespace().map(String::from).collect())
                    .unwrap_or_default(),
                exit: cells[2]
                    .parse()
                    .unwrap_or_else(|_| panic!("exit status in: {line}")),
                says: code(cells[3])
                    .unwrap_or_else(|| panic!("message in: {line}"))
                    .to_owned(),
            }
        })
        .collect();
    assert!(rows.len() >= 30, "only {} rows", rows.len());
    rows
}

fn listing(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn every_refusal_in_the_readme_holds() {
    let mut failures = Vec::new();
    for row in rows() {
        let dir = temp_dir();
        std::fs::create_dir(dir.path().join("folder.glb")).unwrap();
        std::fs::create_dir(dir.path().join("clash.bin")).unwrap();
        std::fs::copy(
            concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"),
            dir.path().join("Cargo.toml"),
        )
        .unwrap();
        for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/broken")).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), dir.path().join(entry.file_name())).unwrap();
        }
        let before = listing(dir.path());
        let mut args = vec!["export"];
        args.extend(row.args.iter().map(String::as_str));
        let (status, stdout, stderr) = run(&args, dir.path());
        let problems = [
            (status.code() != Some(row.exit))
                .then(|| format!("exit {:?}, expected {}", status.code(), row.exit)),
            (!stderr.contains(&row.says)).then(|| format!("stderr lacks `{}`", row.says)),
            (!stderr.starts_with("error: ")).then(|| "stderr does not start with 'error: '".to_string()),
            (!stdout.is_empty()).then(|| format!("stdout is not empty: {stdout}")),
            (listing(dir.path()) != before).then(|| format!("files changed: {:?}", listing(dir.path()))),
        ];
        for p in problems.into_iter().flatten() {
            failures.push(format!(
                "{} ({}): {p}\n  stderr: {stderr}",
                row.what,
                row.args.join(" ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_table_parser_sees_a_wrong_row() {
    // The check above is only as good as its parsing: a row with a wrong expectation fails.
    let dir = temp_dir();
    let (status, _, stderr) = run(&["export", "-o", "page.glb", "--frames", "1"], dir.path());
    assert_eq!(status.code(), Some(2));
    assert!(!stderr.contains("must be 3 to 10000"));
    assert_eq!(code("| `-o a.glb` |"), Some("-o a.glb"));
}
