//! The documentation as the tests read it: `README.md` and the pages of `docs/`. Other tests
//! run what the pages show (refusal tables, summary lines, commands, pictures); the tests here
//! hold the option tables of `docs/options.md` to each command's `--help`, and the pages'
//! links to the files and headings they name.

use crate::common;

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

/// An option (or argument) as `pagecurl COMMAND --help` describes it.
#[derive(Debug, Default)]
struct HelpOption {
    short: Option<String>,
    takes_value: bool,
    /// What `[default: …]` says before its first `; `.
    default: Option<String>,
    /// What `[default: …]` says after its first `; `: the allowed range.
    range: Option<String>,
    /// The listed possible values.
    values: BTreeSet<String>,
}

/// The options of `pagecurl command --help`, keyed by long name (`--grid`) or, for an
/// argument, by its name (`PAGES`).
fn help_options(help: &str) -> BTreeMap<String, HelpOption> {
    // Each entry: its first line (the flags) and the lines of its description.
    let mut entries: Vec<(String, Vec<String>)> = Vec::new();
    let mut in_list = false;
    for line in help.lines() {
        if !line.starts_with(' ') && !line.is_empty() {
            in_list = line == "Options:" || line == "Arguments:";
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        if !in_list || line.trim().is_empty() {
            continue;
        }
        if indent < 8 {
            // A short help puts the description on the same line, after two spaces.
            let trimmed = line.trim();
            let (flags, rest) = trimmed.split_once("  ").unwrap_or((trimmed, ""));
            let rest = rest.trim();
            entries.push((
                flags.to_owned(),
                (!rest.is_empty()).then(|| rest.to_owned()).into_iter().collect(),
            ));
        } else if let Some((_, body)) = entries.last_mut() {
            body.push(line.trim().to_owned());
        }
    }
    let mut options = BTreeMap::new();
    for (flags, body) in entries {
        let tokens: Vec<&str> = flags.split_whitespace().collect();
        let long = tokens.iter().find(|t| t.starts_with("--"));
        let key = match long {
            Some(long) => (*long).to_owned(),
            None => tokens[0].trim_matches(['[', ']', '<', '>', '.']).to_owned(),
        };
        let mut option = HelpOption {
            short: tokens
                .iter()
                .find(|t| t.starts_with('-') && !t.starts_with("--"))
                .map(|t| t.trim_end_matches(',').to_owned()),
            takes_value: long.is_none() || tokens.iter().any(|t| t.starts_with('<')),
            ..HelpOption::default()
        };
        let text = body.join(" ");
        if let Some(start) = text.find("[default: ") {
            let inner = &text[start + "[default: ".len()..];
            let inner = &inner[..inner.find(']').expect("a closed [default: …]")];
            let (default, range) = match inner.split_once("; ") {
                Some((d, r)) => (d, Some(r)),
                None => (inner, None),
            };
            option.default = Some(default.to_owned());
            option.range = range.map(str::to_owned);
        }
        let mut listing = false;
        for line in &body {
            if line == "Possible values:" {
                listing = true;
            } else if listing && let Some(value) = line.strip_prefix("- ") {
                option
                    .values
                    .insert(value.split(':').next().unwrap().trim().to_owned());
            } else {
                listing = false;
            }
        }
        if let Some(start) = text.find("[possible values: ") {
            let inner = &text[start + "[possible values: ".len()..];
            let inner = &inner[..inner.find(']').unwrap()];
            option.values.extend(inner.split(", ").map(str::to_owned));
        }
        options.insert(key, option);
    }
    options
}

/// A row of an options table: `| option | for | default | allowed | meaning |`.
#[derive(Clone, Debug)]
struct Row {
    page: PathBuf,
    key: String,
    short: Option<String>,
    takes_value: bool,
    commands: Vec<String>,
    default: String,
    allowed: String,
}

/// The text between backticks in a table cell (or the cell, when it has none).
fn code(cell: &str) -> String {
    match cell.split('`').nth(1) {
        Some(inner) => inner.replace("\\|", "|"),
        None => cell.to_owned(),
    }
}

/// The rows of every `<!-- options -->` … `<!-- /options -->` table of `text`.
fn option_rows(page: &Path, text: &str) -> Vec<Row> {
    let mut rows = Vec::new();
    for block in text.split("<!-- options -->").skip(1) {
        let table = block.split("<!-- /options -->").next().unwrap();
        for line in table.lines().filter(|l| l.starts_with('|')).skip(2) {
            // Cells split at `|`, but not at an escaped `\|` inside one.
            let escaped = line.trim().replace("\\|", "\u{0}");
            let cells: Vec<String> = escaped
                .trim_matches('|')
                .split('|')
                .map(|cell| cell.trim().replace('\u{0}', "\\|"))
                .collect();
            assert_eq!(cells.len(), 5, "{}: row: {line}", page.display());
            let option = code(&cells[0]);
            let tokens: Vec<&str> = option.split_whitespace().collect();
            let long = tokens.iter().position(|t| t.starts_with("--"));
            let (key, takes_value) = match long {
                Some(i) => (tokens[i].to_owned(), tokens.len() > i + 1),
                None => (tokens[0].trim_end_matches(['…', '.']).to_owned(), true),
            };
            rows.push(Row {
                page: page.to_owned(),
                key,
                short: tokens
                    .iter()
                    .find(|t| t.starts_with('-') && !t.starts_with("--"))
                    .map(|t| t.trim_end_matches(',').to_owned()),
                takes_value,
                commands: cells[1]
                    .split(',')
                    .map(|c| c.trim().trim_matches('`').to_owned())
                    .collect(),
                default: cells[2].replace('`', ""),
                allowed: cells[3].to_owned(),
            });
        }
    }
    rows
}

/// The numbers written in `text` (`24x36` holds 24 and 36, `1e-3` is 0.001; the digits of
/// `.pc2` or `b6-jis` are no numbers), sorted, each once.
fn numbers(text: &str) -> Vec<f64> {
    let c: Vec<char> = text.replace('−', "-").chars().collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let free = i == 0
            || !(c[i - 1].is_alphanumeric() || c[i - 1] == '.')
            || (c[i - 1] == 'x' && i >= 2 && c[i - 2].is_ascii_digit());
        if !(c[i].is_ascii_digit() && free) {
            i += 1;
            continue;
        }
        let start = i;
        while i < c.len() && (c[i].is_ascii_digit() || c[i] == '.') {
            i += 1;
        }
        let digit_at = |k: usize| k < c.len() && c[k].is_ascii_digit();
        if i < c.len() && c[i] == 'e' && (digit_at(i + 1) || (c.get(i + 1) == Some(&'-') && digit_at(i + 2)))
        {
            i += 2;
            while digit_at(i) {
                i += 1;
            }
        }
        let number: String = c[start..i].iter().collect();
        found.push(number.trim_end_matches('.').parse::<f64>().unwrap());
    }
    found.sort_by(f64::total_cmp);
    found.dedup();
    found
}

/// `text` without backticks, with single spaces and ASCII minus signs.
fn plain(text: &str) -> String {
    text.replace(['`'], "")
        .replace('−', "-")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The words between backticks in `text`.
fn quoted(text: &str) -> BTreeSet<String> {
    text.split('`').skip(1).step_by(2).map(str::to_owned).collect()
}

/// Where the option tables and the commands' `--help` disagree: nothing when every option of
/// every command is in exactly one row naming that command, and each row says what `--help`
/// says of its default, range and values.
fn disagreements(help: &BTreeMap<String, BTreeMap<String, HelpOption>>, rows: &[Row]) -> Vec<String> {
    let mut found = Vec::new();
    for row in rows {
        let at = format!(
            "{}: {} for {}",
            row.page.display(),
            row.key,
            row.commands.join(", ")
        );
        for command in &row.commands {
            let Some(options) = help.get(command) else {
                found.push(format!("{at}: there is no command {command}"));
                continue;
            };
            let Some(option) = options.get(&row.key) else {
                found.push(format!("{at}: `pagecurl {command} --help` has no {}", row.key));
                continue;
            };
            let said = |what: &str, help: &str, table: &str| {
                format!("{at}: `pagecurl {command} --help` says {what} {help:?}, the table {table:?}")
            };
            if option.short != row.short {
                found.push(said(
                    "the short name",
                    &format!("{:?}", option.short),
                    &format!("{:?}", row.short),
                ));
            }
            if option.takes_value != row.takes_value {
                found.push(format!("{at}: takes a value in --help: {}", option.takes_value));
            }
            if let Some(default) = &option.default {
                let differs = match numbers(default) {
                    n if n.is_empty() => plain(default) != plain(&row.default),
                    n => n != numbers(&row.default),
                };
                if differs {
                    found.push(said("the default is", default, &row.default));
                }
            }
            match &option.range {
                Some(range) if plain(range) != plain(&row.allowed) => {
                    found.push(said("the range is", range, &row.allowed));
                }
                None if !numbers(&row.allowed).is_empty() => {
                    found.push(said("no range, but", "", &row.allowed));
                }
                _ => {}
            }
            if !option.values.is_empty() && option.values != quoted(&row.allowed) {
                found.push(said(
                    "the values are",
                    &format!("{:?}", option.values),
                    &format!("{:?}", quoted(&row.allowed)),
                ));
            }
        }
    }
    for (command, options) in help {
        for key in options.keys().filter(|k| *k != "--help") {
            let naming = rows
                .iter()
                .filter(|r| &r.key == key && r.commands.contains(command))
                .count();
            if naming != 1 {
                found.push(format!(
                    "{key} of `pagecurl {command}` is in {naming} rows of the option tables, not one"
                ));
            }
        }
    }
    found
}

const COMMANDS: [&str; 6] = ["export", "preview", "book", "inspect", "shader", "curves"];

/// Every command's options, from its `--help`.
fn every_help() -> BTreeMap<String, BTreeMap<String, HelpOption>> {
    let dir = common::temp_dir();
    COMMANDS
        .iter()
        .map(|command| {
            let (status, stdout, stderr) = common::run(&[command, "--help"], dir.path());
            assert!(status.success(), "{command} --help: {stderr}");
            let options = help_options(&stdout);
            assert!(options.len() >= 3, "{command} --help: {options:?}");
            ((*command).to_owned(), options)
        })
        .collect()
}

fn every_row() -> Vec<Row> {
    let rows: Vec<Row> = pages()
        .iter()
        .flat_map(|(page, text)| option_rows(page, text))
        .collect();
    assert!(rows.len() >= 30, "only {} rows in the option tables", rows.len());
    rows
}

#[test]
fn the_option_tables_say_what_every_commands_help_says() {
    let found = disagreements(&every_help(), &every_row());
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn an_option_table_that_is_wrong_is_caught() {
    // The comparison above, fed a wrong default, a wrong range, an option --help lacks, a row
    // left out and a row given twice, must name each.
    let help = every_help();
    let rows = every_row();
    assert!(disagreements(&help, &rows).is_empty());
    let edit = |key: &str, change: &dyn Fn(&mut Row)| {
        let mut rows = rows.clone();
        let row = rows.iter_mut().find(|r| r.key == key).unwrap();
        change(row);
        disagreements(&help, &rows)
    };
    let found = edit("--grid", &|r| r.default = "24x37".into());
    assert!(
        found.len() == 3 && found[0].contains("the default is \"24x36\""),
        "{found:?}"
    );
    let found = edit("--fps", &|r| r.allowed = "0.001 to 100".into());
    assert!(found.len() == 2 && found[0].contains("the range is"), "{found:?}");
    let found = edit("--direction", &|r| r.allowed = "`ltr`, `rtl`, `ttb`".into());
    assert!(
        found.len() == 4 && found[0].contains("the values are"),
        "{found:?}"
    );
    let found = edit("--shots", &|r| r.key = "--shot".into());
    assert!(
        found.iter().any(|f| f.contains("has no --shot"))
            && found
                .iter()
                .any(|f| f.contains("--shots of `pagecurl preview` is in 0 rows")),
        "{found:?}"
    );
    let mut doubled = rows.clone();
    doubled.push(rows.iter().find(|r| r.key == "--animate").unwrap().clone());
    let found = disagreements(&help, &doubled);
    assert!(
        found == ["--animate of `pagecurl preview` is in 2 rows of the option tables, not one"],
        "{found:?}"
    );
}

#[test]
fn numbers_are_read_as_written() {
    assert_eq!(numbers("24x36"), [24.0, 36.0]);
    assert_eq!(numbers("0.108x0.175, a paperback"), [0.108, 0.175]);
    assert_eq!(numbers("1e-3"), [0.001]);
    assert_eq!(numbers("1, or (frames − 1) / fps"), [1.0]);
    assert_eq!(numbers("`*.pc2`, `b6-jis`, PNG"), Vec::<f64>::new());
}

#[test]
fn the_help_is_read_as_written() {
    let help = [
        "Options:",
        "  -o, --output <PATH>",
        "          Where [default: 9; 1 to 100]",
        "",
        "      --view <V>",
        "          Possible values:",
        "          - a: one",
        "          - b",
        "          ",
        "          [default: a]",
        "      --json           Print JSON",
        "",
        "Examples:",
        "  pagecurl x --y   z",
    ]
    .join("\n");
    let options = help_options(&help);
    assert_eq!(
        options.keys().collect::<Vec<_>>(),
        ["--json", "--output", "--view"]
    );
    let output = &options["--output"];
    assert_eq!(output.short.as_deref(), Some("-o"));
    assert_eq!(
        (output.default.as_deref(), output.range.as_deref()),
        (Some("9"), Some("1 to 100"))
    );
    let view = &options["--view"];
    assert_eq!(view.values, BTreeSet::from(["a".to_owned(), "b".to_owned()]));
    assert_eq!(view.default.as_deref(), Some("a"));
    assert!(!options["--json"].takes_value && view.takes_value);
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
