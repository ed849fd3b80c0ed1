//! The library's one error type, and the inspector's own ([`InspectError`]), which it
//! wraps.

use crate::turn::{KeyframeError, TurnViolation};
use std::path::PathBuf;

/// Everything that can go wrong while building or exporting a page turn.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An option is outside its allowed range, or two options do not go together. `option`
    /// is the option's name as the command line spells it, without the dashes.
    #[error("{option}: {message}")]
    InvalidOption {
        /// The option (`frames`, `fps`, `grid`, `size`, …).
        option: &'static str,
        /// What is wrong and what is allowed.
        message: String,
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
    #[error(
        "output would be {bytes} bytes ({}), over the {} limit of {format}; use a coarser --grid or fewer --frames",
        crate::limits::human_bytes(*bytes),
        crate::limits::human_bytes(*limit)
    )]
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
    #[error(
        "--grid {}x{} with --frames {frames}: exporting .{format} needs at least {} of memory, over the {} memory budget; use a coarser --grid",
        grid.cols,
        grid.rows,
        crate::limits::human_bytes(*needed),
        crate::limits::human_bytes(*budget)
    )]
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
    pub(crate) fn invalid(
        option: &'static str,
        value: impl std::fmt::Display,
        allowed: impl std::fmt::Display,
    ) -> Error {
        Error::InvalidOption {
            option,
            message: format!("must be {allowed} (got {value})"),
        }
    }

    /// An [`Error::Io`] for `path`.
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Error {
        Error::Io {
            path: Some(path.into()),
            source,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// What is wrong with a file that stops [`crate::inspect`] from rebuilding it exactly, wrapped
/// by [`Error::Inspect`] with the file it is about.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum InspectError {
    /// The file is not a valid animated mesh of its kind: truncated, malformed, inconsistent,
    /// or using what this reader does not decode. The message names the chunk, accessor,
    /// line or count.
    #[error("{0}")]
    Invalid(String),
    /// Rebuilding and measuring it would need more working memory than
    /// [`crate::limits::INSPECT_MEMORY_BYTES`]; refused before the memory is allocated.
    #[error("{what} would need about {} of memory, over inspect's budget of {}", crate::limits::human_bytes(*needed), crate::limits::human_bytes(*budget))]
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
            InspectError::Invalid(message) => InspectError::Invalid(format!("{context}: {message}")),
        }
    }
}

impl From<String> for InspectError {
    fn from(message: String) -> Self {
        InspectError::Invalid(message)
    }
}

impl From<&str> for InspectError {
    fn from(message: &str) -> Self {
        InspectError::Invalid(message.to_owned())
    }
}
