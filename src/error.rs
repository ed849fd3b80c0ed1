//! The library's one error type, and the inspector's own ([`InspectError`]), which it
//! wraps.
//!
//! Errors name options by [`Opt`], never by a command line's spelling: shown plainly they
//! use [`Opt::name`]; [`Error::named`] shows them with a program's own names for its options.

use crate::options::opt::{Named, Names, ShowNamed, quoted};
use crate::turn::{KeyframeError, TurnViolation};
use crate::{Message, Opt};
use std::fmt;
use std::path::PathBuf;

/// Everything that can go wrong while building or exporting a page turn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An option is outside its allowed range, or two options do not go together.
    #[error("{option}: {message}")]
    InvalidOption {
        /// The option ([`Opt::Frames`], [`Opt::Grid`], …).
        option: Opt,
        /// What is wrong and what is allowed, naming any other option by its [`Opt`].
        message: Message,
    },
    /// The turn's curves break one of the rules every turn must keep (see [`crate::turn`]).
    #[error("invalid turn: {0}")]
    Turn(#[from] TurnViolation),
    /// A keyframe file (see [`crate::turn::keys`]) does not parse or breaks a rule of its own.
    #[error("{}: {source}", path.display())]
    Keyframes {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the key and field or the line and column.
        source: KeyframeError,
    },
    /// The output would be larger than its format (or this tool) allows.
    #[error("{}", self.named(&quoted))]
    TooLarge {
        /// The output format.
        format: &'static str,
        /// The size the output would have had.
        bytes: u64,
        /// The largest size allowed.
        limit: u64,
    },
    /// The export would need more memory than [`crate::limits::MEMORY_BUDGET`]: even one
    /// frame at a time does not fit.
    #[error("{}", self.named(&quoted))]
    MemoryBudget {
        /// The output format.
        format: &'static str,
        /// The grid asked for.
        grid: crate::Grid,
        /// The frames asked for.
        frames: usize,
        /// The least memory the export would need, in bytes.
        needed: u64,
        /// The budget, in bytes.
        budget: u64,
    },
    /// The output path names no format this library writes.
    #[error("output: cannot tell the format of {}: use a .glb, .gltf, .obj, .pc2 or .mdd extension", path.display())]
    UnknownFormat {
        /// The path as given.
        path: PathBuf,
    },
    /// An input file (a turn's keyframes, an image, a file to inspect) cannot be read or is
    /// not valid.
    #[error("{}: {message}", path.display())]
    InvalidInput {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A book file (see [`crate::book::read_book_file`]) gives an option a value it does not
    /// take, or gives two options that do not go together.
    #[error("{}: {problem}", path.display())]
    BookFile {
        /// The book file.
        path: PathBuf,
        /// What is wrong, naming the key.
        problem: BookFileError,
    },
    /// A file to inspect is not a valid animated mesh of its kind (see [`crate::inspect`]).
    #[error("{}: {source}", path.display())]
    Inspect {
        /// The file: the one given, or the frame, cache or buffer of it that is wrong.
        path: PathBuf,
        /// What is wrong.
        source: InspectError,
    },
    /// The output's folder does not exist, is not a folder, or cannot be written to.
    #[error("output folder {} {reason}", path.display())]
    OutputFolder {
        /// The folder.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The export was cancelled through [`crate::files::Control::cancel`]; its temporary
    /// files have been removed.
    #[error("export cancelled; nothing was written")]
    Cancelled,
    /// Reading or writing a file failed (or writing into a caller's writer, which has no
    /// path).
    #[error("{}{source}", path.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
    Io {
        /// The file or folder involved; `None` for a writer the caller handed in.
        path: Option<PathBuf>,
        /// What the operating system said.
        source: std::io::Error,
    },
}

impl Error {
    /// An [`Error::InvalidOption`] for a value outside its range.
    pub(crate) fn invalid(option: Opt, value: impl fmt::Display, allowed: impl fmt::Display) -> Error {
        Error::InvalidOption {
            option,
            message: format!("must be {allowed} (got {value})").into(),
        }
    }

    /// An [`Error::InvalidOption`] with a message that names no other option.
    pub(crate) fn option(option: Opt, message: impl Into<String>) -> Error {
        Error::InvalidOption {
            option,
            message: message.into().into(),
        }
    }

    /// The error as its `Display` shows it, but with every option it names (the one it is
    /// about and those its message refers to) named by `names`: pagecurl's binary shows
    /// [`Opt::MaxError`] as `--max-error`.
    #[must_use]
    pub fn named<'a>(&'a self, names: Names<'a>) -> impl fmt::Display + 'a {
        Named(self, names)
    }

    /// An [`Error::Io`] for `path`.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: Some(path.into()),
            source,
        }
    }
}

impl ShowNamed for Error {
    fn show(&self, f: &mut fmt::Formatter<'_>, name: Names<'_>) -> fmt::Result {
        use crate::limits::human_bytes;
        match self {
            Error::InvalidOption { option, message } => {
                write!(f, "{}: {}", name(*option), message.named(name))
            }
            Error::TooLarge { format, bytes, limit } => write!(
                f,
                "output would be {bytes} bytes ({}), over the {} limit of {format}; use a coarser {} or fewer {}",
                human_bytes(*bytes),
                human_bytes(*limit),
                name(Opt::Grid),
                name(Opt::Frames)
            ),
            Error::MemoryBudget {
                format,
                grid,
                frames,
                needed,
                budget,
            } => write!(
                f,
                "{} {}x{} with {} {frames}: exporting .{format} needs at least {} of memory, over the {} memory budget; use a coarser {}",
                name(Opt::Grid),
                grid.cols,
                grid.rows,
                name(Opt::Frames),
                human_bytes(*needed),
                human_bytes(*budget),
                name(Opt::Grid)
            ),
            Error::BookFile { path, problem } => {
                write!(f, "{}: {}", path.display(), problem.named(name))
            }
            Error::Inspect {
                path,
                source: InspectError::Invalid(message),
            } => write!(f, "{}: {}", path.display(), message.named(name)),
            e => write!(f, "{e}"),
        }
    }
}

/// What is wrong with a book file's key, wrapped by [`Error::BookFile`] with the file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BookFileError {
    /// The key's value is not one its option takes: it does not parse as the option's values
    /// do.
    #[error("{option}: {message}")]
    Value {
        /// The option, whose name is the key.
        option: Opt,
        /// The value as the file gives it (a number written as text).
        value: String,
        /// Why it is not one of the option's values.
        message: Message,
    },
    /// Two keys whose options do not go together.
    #[error("{option} cannot be given with {with}")]
    Conflict {
        /// The first of the two, in the order of their names.
        option: Opt,
        /// The other.
        with: Opt,
    },
}

impl BookFileError {
    /// The problem, with the options named by `names` (see [`Error::named`]).
    #[must_use]
    pub fn named<'a>(&'a self, names: Names<'a>) -> impl fmt::Display + 'a {
        Named(self, names)
    }
}

impl ShowNamed for BookFileError {
    fn show(&self, f: &mut fmt::Formatter<'_>, name: Names<'_>) -> fmt::Result {
        match self {
            BookFileError::Value { option, message, .. } => {
                write!(f, "{}: {}", name(*option), message.named(name))
            }
            BookFileError::Conflict { option, with } => {
                write!(f, "{} cannot be given with {}", name(*option), name(*with))
            }
        }
    }
}

/// A value written as text that does not parse as its option's values do: what it must be,
/// and what it was. See [`crate::values`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ParseError(pub(crate) String);

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What is wrong with a file that stops [`crate::inspect`] from rebuilding it exactly, wrapped
/// by [`Error::Inspect`] with the file it is about.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum InspectError {
    /// The file is not a valid animated mesh of its kind: truncated, malformed, inconsistent,
    /// or using what this reader does not decode. The message names the chunk, accessor,
    /// line or count (and any option that would have it read, by its [`Opt`]).
    #[error("{0}")]
    Invalid(Message),
    /// Rebuilding and measuring it would need more working memory than
    /// [`crate::limits::INSPECT_MEMORY_BYTES`]; refused before the memory is allocated.
    #[error(
        "{what} would need about {} of memory, over inspect's budget of {}",
        crate::limits::human_bytes(*needed),
        crate::limits::human_bytes(*budget)
    )]
    OverBudget {
        /// What would need it: the counts or the accessor.
        what: String,
        /// The memory it would need, in bytes.
        needed: u64,
        /// The budget, in bytes.
        budget: u64,
    },
}

impl InspectError {
    /// This error with `context` said first (`context: message`).
    #[must_use]
    pub(crate) fn within(self, context: impl std::fmt::Display) -> InspectError {
        match self {
            InspectError::OverBudget { what, needed, budget } => InspectError::OverBudget {
                what: format!("{context}: {what}"),
                needed,
                budget,
            },
            InspectError::Invalid(message) => InspectError::Invalid(message.after(format!("{context}: "))),
        }
    }
}

impl From<String> for InspectError {
    fn from(message: String) -> Self {
        InspectError::Invalid(message.into())
    }
}

impl From<&str> for InspectError {
    fn from(message: &str) -> Self {
        InspectError::Invalid(message.into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_named_as_the_program_asks() {
        let flags = |o: Opt| format!("--{}", o.name());
        let e = Error::TooLarge {
            format: "glb",
            bytes: 5 << 30,
            limit: 4 << 30,
        };
        assert_eq!(
            e.to_string(),
            "output would be 5368709120 bytes (5.0 GiB), over the 4.0 GiB limit of glb; use a coarser `grid` or fewer `frames`"
        );
        assert!(
            e.named(&flags)
                .to_string()
                .ends_with("use a coarser --grid or fewer --frames")
        );
        let e = Error::InvalidOption {
            option: Opt::MaxError,
            message: Message::from("give ").opt(Opt::Grid),
        };
        assert_eq!(e.to_string(), "max-error: give `grid`");
        assert_eq!(e.named(&flags).to_string(), "--max-error: give --grid");
        let e = Error::Inspect {
            path: "a.gltf".into(),
            source: InspectError::Invalid(Message::from("(").opt(Opt::AllowOutside).text(" reads it)")),
        };
        assert_eq!(e.named(&flags).to_string(), "a.gltf: (--allow-outside reads it)");
        let e = Error::BookFile {
            path: "b.toml".into(),
            problem: BookFileError::Conflict {
                option: Opt::Paper,
                with: Opt::Size,
            },
        };
        assert_eq!(e.to_string(), "b.toml: paper cannot be given with size");
        assert_eq!(
            e.named(&flags).to_string(),
            "b.toml: --paper cannot be given with --size"
        );
    }
}
