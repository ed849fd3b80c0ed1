//! Book files: a TOML file that lists a book's pages, covers and options, read into a
//! [`Book`].
//!
//! Each key is the name of one of the book's options ([`Opt::name`]) and takes the value
//! that option takes written as text, as a TOML string or number:
//!
//! ```toml
//! pages = ["cover-inside.png", "scans/"]   # or a folder, "scans/", or a number of plain leaves, 300
//! cover = "hard"
//! front-cover = "art/front.jpg"
//! paper = "a5"
//! thickness = 0.12                        # mm, or a length with a unit, "120um"
//! open-at = 5
//! turn = "flick"                          # or a keyframe file
//! ```
//!
//! Paths (pages, cover prints, a keyframe file) are taken from the book file's folder, and
//! must lie in it or below unless the caller allows otherwise (an absolute path, `..` above
//! it or a symbolic link out of it is refused: a book file from elsewhere cannot embed the
//! reader's other files). The
//! keys of a single run (`output`, `show`, `view`, `cell`, `quiet`) are not book content and
//! are refused; so is any key that is not one of the book's options. A value is parsed as the
//! option's own text is ([`crate::values`]), and checked, with the rest of the book, where
//! the book is exported.

use super::{Book, Cover, Pages, pages};
use crate::error::{BookFileError, ParseError};
use crate::input::{self, Kind};
use crate::page::PageSize;
use crate::{Error, Opt, Result, Turn, values};
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// A book file, read.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct BookFile {
    /// The book the file describes: what it gives, the defaults for the rest.
    pub book: Book,
    /// The options the book takes from the file, in the order of their keys: those whose keys
    /// it gives, less those the caller gives itself. [`Opt::Pages`] is among them when the
    /// file gives a number of plain leaves (a list of images is the book's pages themselves).
    pub keys: Vec<Opt>,
    /// The keyframe file the book's turn was read from, when the file names one (and the
    /// caller does not give the turn): for messages about the turn's rules, which are
    /// checked when the book is exported.
    pub turn_file: Option<PathBuf>,
}

/// Reads a key's value into the book being read.
type Read = fn(&mut Reading, &toml::Value) -> std::result::Result<(), Problem>;

/// The options a book file takes, in the order a message lists them, and how each key's
/// value is read.
const KEYS: &[(Opt, Read)] = &[
    (Opt::Pages, |r, v| match v {
        toml::Value::Integer(n) => {
            r.book.pages = Pages::Plain(values::leaves(&n.to_string())?);
            Ok(())
        }
        toml::Value::String(p) => {
            r.pages = Some(vec![r.beside(p)?]);
            Ok(())
        }
        toml::Value::Array(list) if list.is_empty() => Err(Problem::Says(
            "the list is empty: list the page images and folders, or give a number of plain leaves",
        )),
        toml::Value::Array(list) => {
            let paths = list.iter().map(|item| match item {
                toml::Value::String(p) => r.beside(p),
                _ => Err(Problem::Kind("a list of page images and folders (strings)")),
            });
            r.pages = Some(paths.collect::<std::result::Result<_, _>>()?);
            Ok(())
        }
        _ => Err(Problem::Kind(
            "a number of plain leaves, or a list of page images and folders",
        )),
    }),
    (Opt::Cover, |r, v| set(&mut r.book.cover, parsed(v)?)),
    (Opt::Board, |r, v| {
        set(&mut r.book.board_thickness, Some(values::length(&word(v)?)?))
    }),
    (Opt::Margin, |r, v| {
        set(&mut r.book.margin, Some(values::length(&word(v)?)?))
    }),
    (Opt::FrontCover, |r, v| cover(r, v, |c| &mut c.front)),
    (Opt::InsideFrontCover, |r, v| cover(r, v, |c| &mut c.inside_front)),
    (Opt::InsideBackCover, |r, v| cover(r, v, |c| &mut c.inside_back)),
    (Opt::BackCover, |r, v| cover(r, v, |c| &mut c.back)),
    (Opt::OpenAt, |r, v| {
        set(&mut r.book.open_at, values::whole(&word(v)?)?)
    }),
    (Opt::Riffle, |r, v| {
        set(&mut r.book.riffle, values::whole(&word(v)?)?)
    }),
    (Opt::Duration, |r, v| {
        set(&mut r.book.duration, values::duration(&word(v)?)?)
    }),
    (Opt::Grid, |r, v| set(&mut r.book.grid, parsed(v)?)),
    (Opt::Size, |r, v| set(&mut r.book.size, parsed(v)?)),
    (Opt::Paper, |r, v| {
        let name = word(v)?;
        let paper = PageSize::paper(&name).ok_or_else(|| {
            let names: Vec<&str> = crate::PAPERS.iter().map(|p| p.name).collect();
            ParseError(format!("must be one of {} (got '{name}')", names.join(", ")))
        });
        set(&mut r.book.size, paper?)
    }),
    (Opt::Direction, |r, v| set(&mut r.book.direction, parsed(v)?)),
    (Opt::Thickness, |r, v| {
        set(&mut r.book.thickness, values::thickness(&word(v)?)?)
    }),
    (Opt::Orientation, |r, v| set(&mut r.book.orientation, parsed(v)?)),
    (Opt::Turn, |r, v| match v {
        toml::Value::String(t) => {
            r.turn = Some(match Turn::built_in(t) {
                Some(_) => t.clone(),
                None => r.beside(t)?.to_string_lossy().into_owned(),
            });
            Ok(())
        }
        _ => Err(Problem::Kind(
            "a built-in turn's name or a keyframe file (a string)",
        )),
    }),
    (Opt::MaxError, |r, v| {
        set(&mut r.book.max_error, Some(values::max_error(&word(v)?)?))
    }),
    (Opt::MaxTargets, |r, v| {
        set(&mut r.book.max_targets, values::max_targets(&word(v)?)?)
    }),
    (Opt::Interpolation, |r, v| {
        set(&mut r.book.interpolation, parsed(v)?)
    }),
    (Opt::Compress, |r, v| match v {
        toml::Value::Boolean(b) => set(&mut r.book.compress, *b),
        _ => Err(Problem::Kind("true or false")),
    }),
];

/// The keys of one run, which are not book content.
const RUN_KEYS: [&str; 5] = ["output", "show", "view", "cell", "quiet"];

/// What is wrong with one key's value.
enum Problem {
    /// Not the kind of TOML value the key takes: what it takes.
    Kind(&'static str),
    /// A value of the right kind that does not parse as the option's values do.
    Value(ParseError),
    /// A value of the right kind that the key does not take, and why.
    Says(&'static str),
    /// A path that leads out of the book file's folder, and how.
    Outside(String, crate::files::input::Outside),
}

impl From<ParseError> for Problem {
    fn from(e: ParseError) -> Problem {
        Problem::Value(e)
    }
}

/// A book file being read: the book so far, and what is read after every key is.
struct Reading<'a> {
    book: Book,
    folder: &'a Path,
    /// Page images and folders, to expand once every key is read.
    pages: Option<Vec<PathBuf>>,
    /// Whether paths may lead out of the file's folder.
    allow_outside: bool,
    /// A built-in turn's name or a keyframe file's path, to read once every key is.
    turn: Option<String>,
}

impl Reading<'_> {
    /// `path` as the book file gives it, taken from the file's folder: refused if it leads
    /// out of it, unless that is allowed.
    fn beside(&self, path: &str) -> std::result::Result<PathBuf, Problem> {
        let file = self.folder.join(path);
        if !self.allow_outside
            && let Some(how) = crate::files::input::outside(self.folder, Path::new(path), &file)
        {
            return Err(Problem::Outside(path.to_owned(), how));
        }
        Ok(file)
    }
}

/// A cover print's path, taken from the book file's folder, into the slot `slot` picks.
fn cover(
    r: &mut Reading,
    v: &toml::Value,
    slot: fn(&mut super::CoverImages) -> &mut Option<PathBuf>,
) -> std::result::Result<(), Problem> {
    let image = image(r, v)?;
    set(slot(&mut r.book.cover_images), Some(image))
}

/// An image's path, taken from the book file's folder.
fn image(r: &Reading, v: &toml::Value) -> std::result::Result<PathBuf, Problem> {
    match v {
        toml::Value::String(p) => r.beside(p),
        _ => Err(Problem::Kind("an image's path (a string)")),
    }
}

/// Puts `value` in `slot`.
fn set<T>(slot: &mut T, value: T) -> std::result::Result<(), Problem> {
    *slot = value;
    Ok(())
}

/// A string or a number, as text: the value as the option takes it written.
fn word(v: &toml::Value) -> std::result::Result<String, Problem> {
    match v {
        toml::Value::String(s) => Ok(s.clone()),
        toml::Value::Integer(i) => Ok(i.to_string()),
        toml::Value::Float(f) => Ok(f.to_string()),
        _ => Err(Problem::Kind("a string or a number, as the option takes")),
    }
}

/// A value of a type with a text form of its own.
fn parsed<T: FromStr<Err = ParseError>>(v: &toml::Value) -> std::result::Result<T, Problem> {
    Ok(word(v)?.parse()?)
}

/// `hard`, `soft` or `none` ([`Cover::name`]).
impl FromStr for Cover {
    type Err = ParseError;

    fn from_str(s: &str) -> std::result::Result<Cover, ParseError> {
        values::named(s, &[Cover::Hard, Cover::Soft, Cover::None], Cover::name)
    }
}

/// Whether `path` names a book file (by its `.toml` extension).
#[must_use]
pub fn is_book_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// Reads the book file at `path`: the book it describes and the options it gives.
///
/// `given` says which of the book's options the caller gives itself, taking the file's
/// place: their keys are still read and their values checked, but [`BookFile::keys`] leaves
/// them out and nothing they name is read (a keyframe file, a folder of pages). Every key
/// is read in the order of the keys' names, then the pages' folders, then the turn.
///
/// # Errors
///
/// [`Error::InvalidInput`] for a file that is missing, not a regular file, too large, not
/// TOML, or holds a key that is not a book option or a value of the wrong TOML type;
/// [`Error::BookFile`] for a value its option does not take, or two keys that do not go
/// together (`size` and `paper`), or a path that leads out of the file's folder when
/// `allow_outside` is false; what reading a folder of pages ([`super::images_in`]) or
/// a turn ([`Turn::from_arg`]) gives; [`Error::Io`] when the file exists but cannot be read.
pub fn read_book_file(path: &Path, given: impl Fn(Opt) -> bool, allow_outside: bool) -> Result<BookFile> {
    let table = read_table(path)?;
    let invalid = |message: String| Error::InvalidInput {
        path: path.to_owned(),
        message,
    };
    let mut reading = Reading {
        book: Book::default(),
        folder: path.parent().unwrap_or(Path::new("")),
        pages: None,
        allow_outside,
        turn: None,
    };
    let mut keys = Vec::new();
    for (key, value) in &table {
        let Some(&(option, read)) = KEYS.iter().find(|(o, _)| o.name() == key) else {
            let shown = input::printable(key);
            let why = if RUN_KEYS.contains(&key.as_str()) {
                format!("'{shown}' belongs on the command line, not in a book file")
            } else {
                format!("'{shown}' is not an option of pagecurl book")
            };
            let names: Vec<&str> = KEYS.iter().map(|(o, _)| o.name()).collect();
            return Err(invalid(format!("{why}; a book file takes {}", names.join(", "))));
        };
        match read(&mut reading, value) {
            Ok(()) => {}
            Err(Problem::Kind(expected)) => {
                return Err(invalid(format!(
                    "{key}: expected {expected}, got {}",
                    value.type_str()
                )));
            }
            Err(Problem::Says(why)) => return Err(invalid(format!("{key}: {why}"))),
            Err(Problem::Outside(named, how)) => {
                use crate::files::input::Outside;
                let how = match how {
                    Outside::Absolute => "is an absolute path",
                    Outside::Up => "leads out of the book file's folder",
                    Outside::Link => "leads out of the book file's folder through a symbolic link",
                };
                return Err(Error::BookFile {
                    path: path.to_owned(),
                    problem: BookFileError::Value {
                        option,
                        value: named,
                        message: crate::options::opt::message![
                            "it {how}; a book file reads only files in its folder or below (",
                            AllowOutside,
                            " reads it)"
                        ],
                    },
                });
            }
            Err(Problem::Value(e)) => {
                return Err(Error::BookFile {
                    path: path.to_owned(),
                    problem: BookFileError::Value {
                        option,
                        value: word(value).unwrap_or_default(),
                        message: e.0.into(),
                    },
                });
            }
        }
        let a_list_of_pages = option == Opt::Pages && !value.is_integer();
        if !given(option) && !a_list_of_pages {
            keys.push(option);
        }
    }
    if table.contains_key(Opt::Size.name()) && table.contains_key(Opt::Paper.name()) {
        return Err(Error::BookFile {
            path: path.to_owned(),
            problem: BookFileError::Conflict {
                option: Opt::Paper,
                with: Opt::Size,
            },
        });
    }
    let Reading {
        mut book,
        pages,
        turn,
        ..
    } = reading;
    if let Some(listed) = pages
        && !given(Opt::Pages)
    {
        let images = pages::images_and_folders(&listed)?;
        let leaves = images.len().div_ceil(2);
        if !crate::limits::BOOK_LEAVES.contains(&leaves) {
            // The file's list, named with the file (the command line's is checked with the
            // book's other counts).
            return Err(invalid(format!(
                "pages: must be {} (got {} images, {leaves} leaves)",
                crate::limits::describe_range(&crate::limits::BOOK_LEAVES, "leaves"),
                images.len()
            )));
        }
        book.pages = Pages::Images(images);
    }
    let mut turn_file = None;
    if let Some(turn) = turn
        && !given(Opt::Turn)
    {
        book.turn = Turn::from_arg(&turn)?;
        turn_file = Turn::built_in(&turn).is_none().then(|| PathBuf::from(turn));
    }
    Ok(BookFile {
        book,
        keys,
        turn_file,
    })
}

/// The book file at `path` as a TOML table, in the order of its keys' names.
fn read_table(path: &Path) -> Result<toml::Table> {
    let bytes = input::read(path, "the book file", Kind::BookFile)?;
    let invalid = |message: String| Error::InvalidInput {
        path: path.to_owned(),
        message,
    };
    let text =
        std::str::from_utf8(&bytes).map_err(|_| invalid("is not UTF-8 text (a book file is TOML)".into()))?;
    toml::from_str(text).map_err(|e| {
        let reason = e.message().trim_end().to_owned();
        let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
        invalid(match line {
            Some(line) => format!("is not a valid book file: line {line}: {reason}"),
            None => format!("is not a valid book file: {reason}"),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::Grid;

    /// Reads `text` as a book file in a folder of its own; `given` as for [`read_book_file`].
    fn read(text: &str, given: &[Opt]) -> (tempfile::TempDir, Result<BookFile>) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("book.toml");
        std::fs::write(&path, text).unwrap();
        let read = read_book_file(&path, |o| given.contains(&o), false);
        (dir, read)
    }

    #[test]
    fn keys_set_the_book_and_paths_are_taken_from_the_files_folder() {
        let (dir, read) = read(
            "cover = \"soft\"\nthickness = 0.12\nopen-at = 5\ngrid = \"6x9\"\npaper = \"a5\"\n\
             front-cover = \"art/front.jpg\"\nturn = \"flick\"\nmax-error = 2e-3\npages = 3\n",
            &[],
        );
        let file = read.unwrap();
        let book = &file.book;
        assert_eq!(book.cover, Cover::Soft);
        assert_eq!(book.thickness, 1.2e-4);
        assert_eq!((book.open_at, book.grid), (5, Grid { cols: 6, rows: 9 }));
        assert_eq!(Some(book.size), PageSize::paper("a5"));
        assert_eq!(book.cover_images.front, Some(dir.path().join("art/front.jpg")));
        assert_eq!((&book.turn, book.max_error), (&Turn::Flick, Some(2e-3)));
        assert_eq!(book.pages, Pages::Plain(3));
        // The keys in the order of their names.
        assert_eq!(
            file.keys,
            [
                Opt::Cover,
                Opt::FrontCover,
                Opt::Grid,
                Opt::MaxError,
                Opt::OpenAt,
                Opt::Pages,
                Opt::Paper,
                Opt::Thickness,
                Opt::Turn
            ]
        );
    }

    #[test]
    fn what_the_caller_gives_is_left_out_and_not_read() {
        // A keyframe file that is not there: read only when the turn is the file's.
        let text = "turn = \"missing.toml\"\nriffle = 4\n";
        let (_dir, refused) = read(text, &[]);
        assert!(matches!(refused, Err(Error::InvalidInput { .. })), "{refused:?}");
        let (_dir, taken) = read(text, &[Opt::Turn]);
        let file = taken.unwrap();
        assert_eq!((file.keys, file.book.riffle), (vec![Opt::Riffle], 4));
        // A folder of pages the caller's own pages replace is not read.
        let (_dir, taken) = read("pages = \"nowhere/\"\n", &[Opt::Pages]);
        assert!(taken.unwrap().keys.is_empty());
        // A list of pages is the pages themselves, not the option of plain leaves.
        let (_dir, taken) = read("pages = [\"a.png\"]\n", &[]);
        let file = taken.unwrap();
        assert_eq!(file.book.pages, Pages::Images(vec![_dir.path().join("a.png")]));
        assert!(file.keys.is_empty(), "{:?}", file.keys);
    }

    #[test]
    fn what_is_not_a_book_option_is_refused_with_the_keys_a_file_takes() {
        for (text, refusal) in [
            (
                "colour = \"red\"",
                "'colour' is not an option of pagecurl book; a book file takes pages, cover,",
            ),
            ("output = \"x.glb\"", "'output' belongs on the command line"),
            ("pages = true", "pages: expected a number of plain leaves"),
            ("pages = []", "pages: the list is empty: list the page images"),
            ("cover = [1]", "cover: expected a string or a number"),
            (
                "cover = \"hard\"\ncover = \"soft\"",
                "is not a valid book file: line 2",
            ),
        ] {
            let m = read(text, &[]).1.unwrap_err().to_string();
            assert!(m.contains(refusal), "{text}: {m}");
        }
        // Paths leading out of the file's folder are refused unless allowed, naming the key.
        for (text, how) in [
            ("pages = [\"../a.png\"]", "leads out of the book file's folder"),
            (
                "pages = \"sub/../../scans/\"",
                "leads out of the book file's folder",
            ),
            ("back-cover = \"/etc/a.png\"", "is an absolute path"),
            ("turn = \"../turn.toml\"", "leads out of the book file's folder"),
        ] {
            let (_dir, read_back) = read(text, &[]);
            let m = read_back.unwrap_err().to_string();
            assert!(
                m.contains(&format!(
                    "it {how}; a book file reads only files in its folder or below"
                )),
                "{text}: {m}"
            );
        }
        let outside = tempfile::tempdir().unwrap();
        let (dir, _) = read("", &[]);
        std::os::unix::fs::symlink(outside.path(), dir.path().join("link")).unwrap();
        std::fs::write(outside.path().join("a.png"), b"").unwrap();
        std::fs::write(
            dir.path().join("book.toml"),
            "pages = [\"link/a.png\", \"link/a.png\"]",
        )
        .unwrap();
        let path = dir.path().join("book.toml");
        let m = read_book_file(&path, |_| false, false).unwrap_err().to_string();
        assert!(
            m.contains("it leads out of the book file's folder through a symbolic link"),
            "{m}"
        );
        let allowed = read_book_file(&path, |_| false, true).unwrap();
        assert_eq!(
            allowed.book.pages,
            Pages::Images(vec![dir.path().join("link/a.png"); 2])
        );
        // A list longer than a book holds is refused as the file's, the file named.
        let long = format!("pages = [{}]", vec!["\"a.png\""; 20_001].join(", "));
        let e = read(&long, &[]).1.unwrap_err();
        assert!(matches!(e, Error::InvalidInput { .. }), "{e:?}");
        let m = e.to_string();
        assert!(
            m.contains("book.toml: pages: must be 1 to 10000 leaves (got 20001 images, 10001 leaves)"),
            "{m}"
        );
    }

    #[test]
    fn a_value_its_option_does_not_take_names_the_key_and_the_value() {
        let refused = |text: &str| match read(text, &[]).1 {
            Err(Error::BookFile { problem, .. }) => problem,
            other => panic!("{text}: {other:?}"),
        };
        assert_eq!(
            refused("grid = \"ax3\""),
            BookFileError::Value {
                option: Opt::Grid,
                value: "ax3".into(),
                message: "columns must be a whole number from 1 to 4096 (got 'a')".into()
            }
        );
        let BookFileError::Value { option, value, .. } = refused("open-at = 1.5") else {
            panic!("not a value")
        };
        assert_eq!((option, value.as_str()), (Opt::OpenAt, "1.5"));
        assert_eq!(
            refused("size = \"0.1x0.2\"\npaper = \"a5\""),
            BookFileError::Conflict {
                option: Opt::Paper,
                with: Opt::Size
            }
        );
    }
}
