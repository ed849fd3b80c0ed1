//! Options' values written as text, as a command line or a book file gives them.
//!
//! Each parser refuses what is not a value of its kind, saying what the value must be; a
//! value's range is checked where it is used (by [`crate::Page::new`], [`crate::Timing`],
//! [`crate::Book`]'s export, …), with the option's [`crate::Opt`]. The types with a text form
//! of their own parse through [`FromStr`]: [`Grid`], [`crate::PageSize`],
//! [`crate::preview::View`], [`crate::Cover`], [`Direction`], [`Orientation`] and
//! [`Interpolation`].

pub use crate::error::ParseError;
use crate::limits;
use crate::model::mesh::{Direction, Orientation};
use crate::options::Interpolation;
use crate::page::{Grid, Unit, parse_length};
use std::fmt::Display;
use std::ops::RangeInclusive;
use std::str::FromStr;

/// `AxB` (or `A×B`, `AXB`) split into its two parts.
pub(crate) fn split_pair(s: &str) -> Result<(&str, &str), ParseError> {
    s.split_once(['x', 'X', '×'])
        .map(|(a, b)| (a.trim(), b.trim()))
        .ok_or_else(|| {
            ParseError(format!(
                "expected two values separated by 'x', like 24x36 (got '{s}')"
            ))
        })
}

/// `text` (the value as given, `s`, or what of it is the number) as a number, or what it
/// must be: `what` and its `range`, `from 2 to 10000`.
fn number<T: FromStr, R: Display>(
    s: &str,
    text: &str,
    what: &str,
    range: &RangeInclusive<R>,
) -> Result<T, ParseError> {
    text.trim().parse().map_err(|_| {
        ParseError(format!(
            "must be {what} from {} to {} (got '{s}')",
            range.start(),
            range.end()
        ))
    })
}

/// Evenly spaced frames ([`limits::FRAMES`]): a whole number.
pub fn frames(s: &str) -> Result<usize, ParseError> {
    number(s, s, "a whole number", &limits::FRAMES)
}

/// Their rate in frames a second ([`limits::FPS`]).
pub fn fps(s: &str) -> Result<f64, ParseError> {
    number(s, s, "a number", &limits::FPS)
}

/// The bound on playback error ([`limits::MAX_ERROR`]).
pub fn max_error(s: &str) -> Result<f64, ParseError> {
    let range = &limits::MAX_ERROR;
    let shown = format!("{:e}", range.start())..=range.end().to_string();
    number(s, s, "a number", &shown)
}

/// The most morph targets ([`limits::TARGETS`]): a whole number.
pub fn max_targets(s: &str) -> Result<usize, ParseError> {
    number(s, s, "a whole number", &limits::TARGETS)
}

/// A length in seconds ([`limits::DURATION_S`]), with or without an `s`: `1.5`, `1.5s`.
pub fn duration(s: &str) -> Result<f64, ParseError> {
    let text = s.trim().trim_end_matches('s');
    number(s, text, "a number of seconds", &limits::DURATION_S)
}

/// A page's (the paper's) thickness in metres, from millimetres or a length with a unit
/// (`0.1`, `0.1mm`, `100um`): see [`parse_length`].
pub fn thickness(s: &str) -> Result<f64, ParseError> {
    let range = &limits::THICKNESS_M;
    parse_length(s, Unit::MILLIMETRE).ok_or_else(|| {
        ParseError(format!(
            "must be a thickness from {} to {} mm: a number of millimetres, or with a unit mm, um, cm, m or in, like 0.1mm (got '{s}')",
            range.start() * 1e3,
            range.end() * 1e3
        ))
    })
}

/// A length in metres from millimetres or a length with a unit, as a book's boards and
/// margin take it (`2`, `2mm`, `0.3 cm`).
pub fn length(s: &str) -> Result<f64, ParseError> {
    parse_length(s, Unit::MILLIMETRE).ok_or_else(|| {
        ParseError(format!(
            "must be a length: a number of millimetres, or with a unit mm, um, cm, m or in, like 2mm (got '{s}')"
        ))
    })
}

/// A number of plain leaves ([`limits::BOOK_LEAVES`]).
pub fn leaves(s: &str) -> Result<usize, ParseError> {
    number(s, s, "a whole number of leaves", &limits::BOOK_LEAVES)
}

/// A whole number, as a page number or a count of leaves is written (`5`).
pub fn whole(s: &str) -> Result<usize, ParseError> {
    s.parse()
        .map_err(|e: std::num::ParseIntError| ParseError(e.to_string()))
}

/// A picture's width × height in pixels ([`limits::PREVIEW_SIDE`]): `320x240`, `320pxx240px`.
pub fn cell(s: &str) -> Result<(u32, u32), ParseError> {
    let (w, h) = split_pair(s)?;
    let side = &limits::PREVIEW_SIDE;
    let parse = |v: &str, what: &str| {
        v.trim_end_matches("px").parse::<u32>().map_err(|_| {
            ParseError(format!(
                "{what} must be a whole number of pixels from {} to {} (got '{v}')",
                side.start(),
                side.end()
            ))
        })
    };
    Ok((parse(w, "width")?, parse(h, "height")?))
}

/// `COLSxROWS`: `24x36` ([`limits::GRID_QUADS`] each).
impl FromStr for Grid {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Grid, ParseError> {
        let (a, b) = split_pair(s)?;
        let range = &limits::GRID_QUADS;
        let parse = |v: &str, what: &str| {
            v.parse::<u32>().map_err(|_| {
                ParseError(format!(
                    "{what} must be a whole number from {} to {} (got '{v}')",
                    range.start(),
                    range.end()
                ))
            })
        };
        Ok(Grid {
            cols: parse(a, "columns")?,
            rows: parse(b, "rows")?,
        })
    }
}

/// The value of `all` whose `name` is `s` (exactly, as the names are written).
pub(crate) fn named<T: Copy>(s: &str, all: &[T], name: fn(T) -> &'static str) -> Result<T, ParseError> {
    all.iter().copied().find(|&v| name(v) == s).ok_or_else(|| {
        let names: Vec<&str> = all.iter().map(|&v| name(v)).collect();
        ParseError(format!("must be one of {} (got '{s}')", names.join(", ")))
    })
}

/// `ltr` or `rtl` ([`Direction::name`]).
impl FromStr for Direction {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Direction, ParseError> {
        named(s, &[Direction::Ltr, Direction::Rtl], Direction::name)
    }
}

/// `flat` or `upright` ([`Orientation::name`]).
impl FromStr for Orientation {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Orientation, ParseError> {
        named(s, &[Orientation::Flat, Orientation::Upright], Orientation::name)
    }
}

/// `cubic`, `linear` or `step` ([`Interpolation::name`]).
impl FromStr for Interpolation {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Interpolation, ParseError> {
        let all = [Interpolation::Cubic, Interpolation::Linear, Interpolation::Step];
        named(s, &all, Interpolation::name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_say_what_they_must_be() {
        assert_eq!(frames(" 31 "), Ok(31));
        assert_eq!(
            frames("abc").unwrap_err().to_string(),
            "must be a whole number from 2 to 10000 (got 'abc')"
        );
        assert_eq!(duration("1.5s"), Ok(1.5));
        assert_eq!(
            max_error("x").unwrap_err().to_string(),
            "must be a number from 1e-6 to 0.1 (got 'x')"
        );
        assert_eq!(thickness("100um"), Ok(1e-4));
        assert_eq!(length("2"), Ok(2e-3));
        assert_eq!(
            whole("1.5").unwrap_err().to_string(),
            "invalid digit found in string"
        );
        assert_eq!(cell("320x240px"), Ok((320, 240)));
    }

    #[test]
    fn names_parse_exactly_as_they_are_written() {
        assert_eq!("24x36".parse::<Grid>(), Ok(Grid { cols: 24, rows: 36 }));
        assert_eq!(
            "24".parse::<Grid>().unwrap_err().to_string(),
            "expected two values separated by 'x', like 24x36 (got '24')"
        );
        assert!("Rtl".parse::<Direction>().is_err());
        assert_eq!("rtl".parse::<Direction>(), Ok(Direction::Rtl));
        assert_eq!("upright".parse::<Orientation>(), Ok(Orientation::Upright));
        assert_eq!(
            "bezier".parse::<Interpolation>().unwrap_err().to_string(),
            "must be one of cubic, linear, step (got 'bezier')"
        );
    }
}
