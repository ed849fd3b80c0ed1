//! The options by name: what an error is about, and what a book file's keys are.
//!
//! The library never spells a command line's flags. An [`Error::InvalidOption`] says which
//! option it is about with an [`Opt`], and its [`Message`] refers to other options the same
//! way, so that a program shows each in its own words: pagecurl's binary as `--max-error`,
//! another program as its own field or setting. Shown plainly ([`std::fmt::Display`]), an
//! option is its [`Opt::name`] (in backticks where a message refers to it).
//!
//! [`Error::InvalidOption`]: crate::Error::InvalidOption

use std::fmt;

/// Declares [`Opt`] with each option's name, once.
macro_rules! options {
    ($($(#[$doc:meta])* $variant:ident = $name:literal,)*) => {
        /// An option of an export, a preview, a book, a shader or an inspection, by name.
        ///
        /// Each is a setting of [`crate::Options`], [`crate::Book`], [`crate::preview::Preview`],
        /// [`crate::book::BookPicture`], a shader or [`crate::inspect::InspectOptions`], or
        /// what they are written to or shown as.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[non_exhaustive]
        pub enum Opt {
            $($(#[$doc])* $variant,)*
        }

        impl Opt {
            /// Every option, in the order they are declared.
            pub const ALL: &[Opt] = &[$(Opt::$variant),*];

            /// Its name: lower case, words joined by `-` (`max-error`, `open-at`). A book
            /// file's keys are these names, and pagecurl's command line spells its long
            /// options after them.
            #[must_use]
            pub const fn name(self) -> &'static str {
                match self {
                    $(Opt::$variant => $name,)*
                }
            }
        }
    };
}

options! {
    /// What is written: its path, and the format its extension names.
    Output = "output",
    /// Evenly spaced frames ([`crate::Options::frames`], [`crate::Timing::frames`]).
    Frames = "frames",
    /// Their rate ([`crate::Options::fps`], [`crate::Timing::fps`]).
    Fps = "fps",
    /// The turn's (a book's clips') length in seconds ([`crate::Timing::duration`],
    /// [`crate::Book::duration`]).
    Duration = "duration",
    /// Quads across and along the page.
    Grid = "grid",
    /// The page's size.
    Size = "size",
    /// The page's size by the name of a paper ([`crate::PAPERS`]).
    Paper = "paper",
    /// The reading direction.
    Direction = "direction",
    /// The turn played backwards ([`crate::Options::reverse`]).
    Reverse = "reverse",
    /// The page's (the paper's) thickness.
    Thickness = "thickness",
    /// The image printed on the front of a page ([`crate::Options::front_image`]).
    Front = "front",
    /// The image printed on the back of a page ([`crate::Options::back_image`]).
    Back = "back",
    /// How glTF playback blends between keys.
    Interpolation = "interpolation",
    /// Where the book lies.
    Orientation = "orientation",
    /// The turn's curves.
    Turn = "turn",
    /// The bound on playback error keys are placed for.
    MaxError = "max-error",
    /// The most morph targets placed keys may take.
    MaxTargets = "max-targets",
    /// Compressed glTF ([`crate::Options::compress`]).
    Compress = "compress",
    /// How glTF keys are stored as morph targets ([`crate::Options::targets`]).
    Targets = "targets",
    /// A picture's camera ([`crate::preview::View`]).
    View = "view",
    /// Pictures on a contact sheet ([`crate::preview::Preview::shots`]).
    Shots = "shots",
    /// Pictures a row of a contact sheet ([`crate::preview::Preview::columns`]).
    Columns = "columns",
    /// A picture's size in pixels.
    Cell = "cell",
    /// A book's pages: a number of plain leaves ([`crate::Pages::Plain`]), or its images.
    Pages = "pages",
    /// A book's covers ([`crate::Book::cover`]).
    Cover = "cover",
    /// The thickness of a book's boards ([`crate::Book::board_thickness`]).
    Board = "board",
    /// How far a book's boards reach past its pages ([`crate::Book::margin`]).
    Margin = "margin",
    /// The print on the outside of a book's front cover.
    FrontCover = "front-cover",
    /// The print on the inside of a book's front cover.
    InsideFrontCover = "inside-front-cover",
    /// The print on the inside of a book's back cover.
    InsideBackCover = "inside-back-cover",
    /// The print on the outside of a book's back cover.
    BackCover = "back-cover",
    /// The page a book lies open at ([`crate::Book::open_at`]).
    OpenAt = "open-at",
    /// The leaves of a book's riffle clip ([`crate::Book::riffle`]).
    Riffle = "riffle",
    /// The clip and instant a picture of a book shows ([`crate::book::BookPicture`]).
    Show = "show",
    /// A shader's language.
    Lang = "lang",
    /// A report as JSON rather than as a table.
    Json = "json",
    /// Files an asset names outside its folder, read by [`crate::inspect`] only when asked
    /// ([`crate::inspect::InspectOptions::allow_outside`]).
    AllowOutside = "allow-outside",
}

impl fmt::Display for Opt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How a program names an option in what it shows: pagecurl's binary gives `--max-error` for
/// [`Opt::MaxError`].
pub type Names<'a> = &'a dyn Fn(Opt) -> String;

/// The plain names: an option referred to in a sentence as its [`Opt::name`] in backticks.
pub(crate) fn quoted(opt: Opt) -> String {
    format!("`{}`", opt.name())
}

/// What can be shown with a program's names for the options it mentions.
pub(crate) trait ShowNamed {
    /// Writes it, each option it mentions named by `names`.
    fn show(&self, f: &mut fmt::Formatter<'_>, names: Names<'_>) -> fmt::Result;
}

/// A [`ShowNamed`] with the names to show it with: what each `named` method returns.
pub(crate) struct Named<'a, T: ?Sized>(pub(crate) &'a T, pub(crate) Names<'a>);

impl<T: ShowNamed + ?Sized> fmt::Display for Named<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.show(f, self.1)
    }
}

/// Words about an option's value that may refer to other options ("give `max-error` 1e-3 or
/// more, or a finer `grid`"): text and [`Opt`]s, so that each program names them its own way
/// ([`Message::named`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Message {
    parts: Vec<Part>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
enum Part {
    Text(String),
    Opt(Opt),
}

impl Message {
    /// Adds `text` at the end.
    #[must_use]
    pub fn text(self, text: impl Into<String>) -> Message {
        self.push(Part::Text(text.into()))
    }

    /// Adds a reference to `opt` at the end.
    #[must_use]
    pub fn opt(self, opt: Opt) -> Message {
        self.push(Part::Opt(opt))
    }

    fn push(mut self, part: Part) -> Message {
        match (self.parts.last_mut(), part) {
            (Some(Part::Text(last)), Part::Text(text)) => last.push_str(&text),
            (_, part) => self.parts.push(part),
        }
        self
    }

    /// `text` before this message (`"context: message"`).
    #[must_use]
    pub(crate) fn after(self, text: impl Into<String>) -> Message {
        self.parts
            .into_iter()
            .fold(Message::default().text(text), Message::push)
    }

    /// The options it refers to, in order.
    pub fn refers_to(&self) -> impl Iterator<Item = Opt> + '_ {
        self.parts.iter().filter_map(|p| match p {
            Part::Opt(o) => Some(*o),
            Part::Text(_) => None,
        })
    }

    /// The message with each option it refers to named by `names`.
    #[must_use]
    pub fn named<'a>(&'a self, names: Names<'a>) -> impl fmt::Display + 'a {
        Named(self, names)
    }
}

impl ShowNamed for Message {
    fn show(&self, f: &mut fmt::Formatter<'_>, names: Names<'_>) -> fmt::Result {
        for part in &self.parts {
            match part {
                Part::Text(t) => f.write_str(t)?,
                Part::Opt(o) => f.write_str(&names(*o))?,
            }
        }
        Ok(())
    }
}

impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.show(f, &quoted)
    }
}

impl From<String> for Message {
    fn from(text: String) -> Message {
        Message::default().text(text)
    }
}

impl From<&str> for Message {
    fn from(text: &str) -> Message {
        Message::default().text(text)
    }
}

/// A [`Message`] from text (each a format string, with the names it uses captured from the
/// scope) and options, by their [`Opt`] variant's name:
/// `message!["give ", MaxError, " {least:.1e} or more"]`.
macro_rules! message {
    (@ $m:ident) => {};
    (@ $m:ident $text:literal $(, $($rest:tt)*)?) => {
        $m = $m.text(format!($text));
        $crate::options::opt::message!(@ $m $($($rest)*)?)
    };
    (@ $m:ident $opt:ident $(, $($rest:tt)*)?) => {
        $m = $m.opt($crate::Opt::$opt);
        $crate::options::opt::message!(@ $m $($($rest)*)?)
    };
    ($($parts:tt)+) => {{
        let mut m = $crate::Message::default();
        $crate::options::opt::message!(@ m $($parts)+);
        m
    }};
}
pub(crate) use message;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_names_options_as_it_is_asked_to() {
        let least = 2.5e-3;
        let m = message!["give ", MaxError, " {least:.1e} or more, or a finer ", Grid];
        assert_eq!(
            m.named(&|o| format!("--{}", o.name())).to_string(),
            "give --max-error 2.5e-3 or more, or a finer --grid"
        );
        assert_eq!(
            m.to_string(),
            "give `max-error` 2.5e-3 or more, or a finer `grid`"
        );
        assert_eq!(m.refers_to().collect::<Vec<_>>(), [Opt::MaxError, Opt::Grid]);
        let m = m.after("frame 3: ");
        assert!(m.to_string().starts_with("frame 3: give `max-error`"), "{m}");
    }

    #[test]
    fn names_are_distinct_words_joined_by_dashes() {
        let mut names: Vec<&str> = Opt::ALL.iter().map(|o| o.name()).collect();
        assert!(
            names.iter().all(|n| !n.is_empty()
                && !n.starts_with('-')
                && n.chars().all(|c| c.is_ascii_lowercase() || c == '-')),
            "{names:?}"
        );
        names.sort_unstable();
        let count = names.len();
        names.dedup();
        assert_eq!(names.len(), count, "a name given twice");
    }
}
