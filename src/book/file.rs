//! Book files: a TOML file that lists a book's pages, covers and options, read as the
//! command-line arguments of `pagecurl book` it stands for.
//!
//! Each key is the long name of one of `pagecurl book`'s options, and takes the value that
//! option takes on the command line, as a TOML string or number:
//!
//! ```toml
//! pages = ["cover-inside.png", "scans/"]   # or a folder, "scans/", or a number of plain leaves, 300
//! cover = "hard"
//! front-cover = "art/front.jpg"
//! paper = "a5"
//! thickness = 0.12                        # mm, as --thickness 0.12
//! open-at = 5
//! turn = "flick"                          # or a keyframe file
//! ```
//!
//! Paths (pages, cover prints, a keyframe file) are taken from the book file's folder. The
//! keys of a single run (`output`, `show`, `view`, `cell`, `quiet`) are not book content and
//! are refused; so is any key `pagecurl book` has no option for. A value is checked where the
//! option's own value is, with the same message.

use crate::input::{self, Kind};
use crate::{Error, Result};
use std::ffi::OsString;
use std::path::Path;

/// The options a book file may set: `pagecurl book`'s long names, and whether each takes a
/// path (taken from the book file's folder).
const KEYS: &[(&str, Value)] = &[
    ("pages", Value::Pages),
    ("cover", Value::Word),
    ("board", Value::Word),
    ("margin", Value::Word),
    ("front-cover", Value::Path),
    ("inside-front-cover", Value::Path),
    ("inside-back-cover", Value::Path),
    ("back-cover", Value::Path),
    ("open-at", Value::Word),
    ("riffle", Value::Word),
    ("duration", Value::Word),
    ("grid", Value::Word),
    ("size", Value::Word),
    ("paper", Value::Word),
    ("direction", Value::Word),
    ("thickness", Value::Word),
    ("orientation", Value::Word),
    ("turn", Value::Turn),
    ("max-error", Value::Word),
    ("max-targets", Value::Word),
];

/// What a key's value is.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Value {
    /// A string or a number, given to the option as it is.
    Word,
    /// A path.
    Path,
    /// A built-in turn's name, or a keyframe file's path.
    Turn,
    /// A number of plain leaves, or page images and folders: a path or a list of them.
    Pages,
}

/// Whether `path` names a book file (by its `.toml` extension).
#[must_use]
pub fn is_book_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// The command-line arguments of `pagecurl book` that the book file at `path` stands for:
/// `--KEY VALUE` for each option (in the order of their names), then its page images and folders as
/// the command's page arguments.
///
/// # Errors
///
/// [`Error::InvalidInput`] for a file that is missing, not a regular file, too large, not
/// TOML, or holds a key that is not a book option or a value of the wrong type; [`Error::Io`]
/// when it exists but cannot be read.
pub fn book_file_arguments(path: &Path) -> Result<Vec<OsString>> {
    let bytes = input::read(path, "the book file", Kind::BookFile)?;
    let invalid = |message: String| Error::InvalidInput {
        path: path.to_owned(),
        message,
    };
    let text =
        std::str::from_utf8(&bytes).map_err(|_| invalid("is not UTF-8 text (a book file is TOML)".into()))?;
    let table: toml::Table = toml::from_str(text).map_err(|e| {
        let reason = e.message().trim_end().to_owned();
        let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
        invalid(match line {
            Some(line) => format!("is not a valid book file: line {line}: {reason}"),
            None => format!("is not a valid book file: {reason}"),
        })
    })?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let beside = |p: &str| -> OsString { folder.join(p).into_os_string() };
    let names = || KEYS.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ");
    let (mut options, mut pages) = (Vec::new(), Vec::new());
    for (key, value) in &table {
        let shown = input::printable(key);
        let Some(&(name, kind)) = KEYS.iter().find(|(k, _)| k == key) else {
            let why = match key.as_str() {
                "output" | "show" | "view" | "cell" | "quiet" => {
                    format!("'{shown}' belongs on the command line, not in a book file")
                }
                _ => format!("'{shown}' is not an option of pagecurl book"),
            };
            return Err(invalid(format!("{why}; a book file takes {}", names())));
        };
        let word = |v: &toml::Value| -> Option<String> {
            match v {
                toml::Value::String(s) => Some(s.clone()),
                toml::Value::Integer(i) => Some(i.to_string()),
                toml::Value::Float(f) => Some(f.to_string()),
                _ => None,
            }
        };
        let wrong =
            |expected: &str| invalid(format!("{name}: expected {expected}, got {}", value.type_str()));
        match (kind, value) {
            (Value::Pages, toml::Value::Integer(n)) => {
                options.extend(["--pages".into(), n.to_string().into()]);
            }
            (Value::Pages, toml::Value::String(p)) => pages.push(beside(p)),
            (Value::Pages, toml::Value::Array(list)) => {
                for item in list {
                    match item {
                        toml::Value::String(p) => pages.push(beside(p)),
                        _ => return Err(wrong("a list of page images and folders (strings)")),
                    }
                }
            }
            (Value::Pages, _) => {
                return Err(wrong(
                    "a number of plain leaves, or a list of page images and folders",
                ));
            }
            (Value::Path, toml::Value::String(p)) => {
                options.extend([format!("--{name}").into(), beside(p)]);
            }
            (Value::Path, _) => return Err(wrong("an image's path (a string)")),
            (Value::Turn, toml::Value::String(t)) => {
                let turn = match crate::Turn::built_in(t) {
                    Some(_) => t.into(),
                    None => beside(t),
                };
                options.extend([format!("--{name}").into(), turn]);
            }
            (Value::Turn, _) => return Err(wrong("a built-in turn's name or a keyframe file (a string)")),
            (Value::Word, v) => match word(v) {
                Some(w) => options.extend([format!("--{name}").into(), w.into()]),
                None => return Err(wrong("a string or a number, as the option takes")),
            },
        }
    }
    // The pages last, after a `--` so that a name starting with '-' stays a page.
    if !pages.is_empty() {
        options.push("--".into());
        options.extend(pages);
    }
    Ok(options)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn arguments(text: &str) -> Result<Vec<String>> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("book.toml");
        std::fs::write(&path, text).unwrap();
        let folder = dir.path().to_string_lossy().into_owned();
        book_file_arguments(&path).map(|args| {
            args.into_iter()
                .map(|a| a.to_string_lossy().replace(&folder, "DIR"))
                .collect()
        })
    }

    #[test]
    fn keys_become_options_and_paths_are_taken_from_the_files_folder() {
        let args = arguments(
            "pages = [\"a.png\", \"scans/\"]\ncover = \"soft\"\nthickness = 0.12\nopen-at = 5\n\
             front-cover = \"art/front.jpg\"\nturn = \"flick\"\n",
        )
        .unwrap();
        assert_eq!(
            args,
            [
                "--cover",
                "soft",
                "--front-cover",
                "DIR/art/front.jpg",
                "--open-at",
                "5",
                "--thickness",
                "0.12",
                "--turn",
                "flick",
                "--",
                "DIR/a.png",
                "DIR/scans/",
            ]
        );
        assert_eq!(
            arguments("pages = 300\nturn = \"my.toml\"").unwrap(),
            ["--pages", "300", "--turn", "DIR/my.toml"]
        );
    }

    #[test]
    fn what_is_not_a_book_option_is_refused_with_the_keys_a_file_takes() {
        let message = |text: &str| arguments(text).unwrap_err().to_string();
        let m = message("colour = \"red\"");
        assert!(
            m.contains("'colour' is not an option of pagecurl book; a book file takes pages, cover,"),
            "{m}"
        );
        let m = message("output = \"x.glb\"");
        assert!(m.contains("'output' belongs on the command line"), "{m}");
        let m = message("pages = true");
        assert!(m.contains("pages: expected a number of plain leaves"), "{m}");
        let m = message("cover = [1]");
        assert!(m.contains("cover: expected a string or a number"), "{m}");
        let m = message("cover = \"hard\"\ncover = \"soft\"");
        assert!(m.contains("is not a valid book file: line 2"), "{m}");
    }
}
