//! Every row of the documentation's tables of refused inputs (`docs/limits.md` for `export`,
//! `docs/book.md`, `docs/web.md` for `shader`: wherever a table's markers are), run from the
//! command line as written: the exit status, the message, and that nothing is left on disk.

use crate::{common, docs};

use common::{listing, run, temp_dir};

#[derive(Clone)]
struct Row {
    /// The subcommand the table is about: `export`, `shader`, `book`.
    command: &'static str,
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

/// Every table of refusals: `export`'s, then `shader`'s.
fn rows() -> Vec<Row> {
    let rows = table("refusals", "export");
    assert!(rows.len() >= 30, "only {} rows", rows.len());
    let shader = table("refusals shader", "shader");
    assert!(shader.len() >= 5, "only {} rows for shader", shader.len());
    rows.into_iter().chain(shader).collect()
}

/// The rows of the table between `<!-- MARKER -->` and `<!-- /MARKER -->`, on whichever
/// page of the documentation holds it, each run as `pagecurl COMMAND …`.
fn table(marker: &str, command: &'static str) -> Vec<Row> {
    let (page, text) = docs::page_holding(&format!("<!-- {marker} -->"));
    let table = text
        .split(&format!("<!-- {marker} -->"))
        .nth(1)
        .and_then(|rest| rest.split(&format!("<!-- /{marker} -->")).next())
        .unwrap_or_else(|| panic!("{} has no end to the table {marker}", page.display()));
    let rows: Vec<Row> = table
        .lines()
        .filter(|l| l.starts_with('|'))
        .skip(2) // header and separator
        .map(|line| {
            let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(cells.len(), 4, "row: {line}");
            Row {
                command,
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
    rows
}

/// What is wrong when `row` is run in a folder holding the files the table's rows refer to:
/// nothing when the program refuses as the row says.
fn problems(row: &Row) -> Vec<String> {
    let dir = temp_dir();
    std::fs::create_dir(dir.path().join("folder.glb")).unwrap();
    std::fs::create_dir(dir.path().join("clash.bin")).unwrap();
    std::fs::write(dir.path().join("page.txt"), "not an image\n").unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml"),
        dir.path().join("Cargo.toml"),
    )
    .unwrap();
    for entry in std::fs::read_dir(common::fixture("broken")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dir.path().join(entry.file_name())).unwrap();
    }
    let before = listing(dir.path());
    let mut args = vec![row.command];
    args.extend(row.args.iter().map(String::as_str));
    let (status, stdout, stderr) = run(&args, dir.path());
    let problems = [
        (status.code() != Some(row.exit)).then(|| format!("exit {:?}, expected {}", status.code(), row.exit)),
        (!stderr.contains(&row.says)).then(|| format!("stderr lacks `{}`", row.says)),
        (!stderr.starts_with("error: ")).then(|| "stderr does not start with 'error: '".to_string()),
        (!stdout.is_empty()).then(|| format!("stdout is not empty: {stdout}")),
        (listing(dir.path()) != before).then(|| format!("files changed: {:?}", listing(dir.path()))),
    ];
    problems
        .into_iter()
        .flatten()
        .map(|p| format!("{} ({}): {p}\n  stderr: {stderr}", row.what, row.args.join(" ")))
        .collect()
}

#[test]
fn every_refusal_in_the_docs_holds() {
    let rows = rows();
    assert!(rows.len() >= 30, "only {} rows", rows.len());
    let failures: Vec<String> = rows.iter().flat_map(problems).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_book_refusal_in_the_docs_holds() {
    let rows = table("book refusals", "book");
    assert!(rows.len() >= 10, "only {} rows", rows.len());
    let failures: Vec<String> = rows.iter().flat_map(problems).collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_row_that_expects_the_wrong_thing_is_caught() {
    // The check above is only as good as its comparison: the first row of the table, with its
    // exit status or its message changed, must fail it, and as written must pass.
    let row = rows().into_iter().next().unwrap();
    assert_eq!(problems(&row), Vec::<String>::new(), "the row as written");
    let wrong_exit = Row {
        exit: row.exit + 1,
        ..row.clone()
    };
    let found = problems(&wrong_exit);
    assert!(
        found.len() == 1 && found[0].contains(&format!("expected {}", row.exit + 1)),
        "{found:?}"
    );
    let wrong_message = Row {
        says: format!("{} but not this", row.says),
        ..row.clone()
    };
    let found = problems(&wrong_message);
    assert!(found.len() == 1 && found[0].contains("stderr lacks"), "{found:?}");
    let accepted = Row {
        args: vec!["-o".into(), "page.glb".into(), "--frames".into(), "3".into()],
        ..row.clone()
    };
    let found = problems(&accepted);
    assert!(
        found.iter().any(|p| p.contains("files changed")) && found.iter().any(|p| p.contains("exit Some(0)")),
        "{found:?}"
    );
}

#[test]
fn a_table_cell_gives_the_text_between_its_backticks() {
    assert_eq!(code("| `-o a.glb` |"), Some("-o a.glb"));
    assert_eq!(code("| no code |"), None);
}
