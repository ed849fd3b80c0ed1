//! Why a file cannot be inspected: the inspector's own error, wrapped by the crate's
//! [`Error::Inspect`](crate::Error::Inspect) with the file it is about.

use crate::limits::human_bytes;

/// What is wrong with a file that stops it from being rebuilt exactly.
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
    #[error("{what} would need about {} of memory, over inspect's budget of {}", human_bytes(*needed), human_bytes(*budget))]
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
