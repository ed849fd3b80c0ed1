//! `pagecurl book`: a whole book as one glTF asset, or a picture of it.

use super::args::{
    AllowOutside, CompressArg, DurationArg, InterpolationArgs, KeysArgs, Output, PageArgs, PictureArgs,
    PlacementArgs, Quiet, TurnArg, given, name_the_file, put,
};
use super::report::{self, report, report_book, usage_error};
use super::signals::interrupt_flag;
use clap::{ArgMatches, Args, ValueEnum};
use pagecurl::book::{BookPicture, is_book_file, read_book_file};
use pagecurl::input::printable;
use pagecurl::{Book, Control, Error, Opt, Pages, values};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args)]
pub(crate) struct BookArgs {
    #[command(flatten)]
    output: Output,

    /// The pages: PNG or JPEG images, page 1 first (the front of leaf 1, page 2 its back,
    /// …), or folders of them, whose images are taken in natural order (2.png before 10.png);
    /// or one book file (.toml) that lists the pages, covers and options (see
    /// fixtures/book-example.toml); options on the command line take the place of the file's.
    #[arg(value_name = "PAGES")]
    page_images: Vec<PathBuf>,

    /// N plain leaves (2N blank pages), without images [default: 20; 1 to 10000].
    #[arg(
        long = "pages",
        value_name = "N",
        conflicts_with = "page_images",
        value_parser = values::leaves,
        allow_hyphen_values = true
    )]
    leaves: Option<usize>,

    /// The covers: hard boards a little larger than the pages, soft card the pages' size,
    /// or none (the text block alone) [default: hard].
    #[arg(long, value_enum)]
    cover: Option<CoverArg>,

    /// The boards' (and the spine's) thickness: millimetres, or a length with a unit
    /// [default: 2 mm hard, 0.3 mm soft; 0.01 to 20 mm].
    #[arg(long, value_name = "LENGTH", value_parser = values::length, allow_hyphen_values = true)]
    board: Option<f64>,

    /// How far the boards reach past the pages at the head, tail and fore-edge
    /// [default: 3 mm hard, 0 soft; 0 to 50 mm].
    #[arg(long, value_name = "LENGTH", value_parser = values::length, allow_hyphen_values = true)]
    margin: Option<f64>,

    /// Image printed on the outside of the front cover (PNG or JPEG).
    #[arg(long, value_name = "IMAGE")]
    front_cover: Option<PathBuf>,

    /// Image printed on the inside of the front cover, beside page 1.
    #[arg(long, value_name = "IMAGE")]
    inside_front_cover: Option<PathBuf>,

    /// Image printed on the inside of the back cover, beside the last page.
    #[arg(long, value_name = "IMAGE")]
    inside_back_cover: Option<PathBuf>,

    /// Image printed on the outside of the back cover.
    #[arg(long, value_name = "IMAGE")]
    back_cover: Option<PathBuf>,

    /// The page the book lies open at: the spread that shows it [default: 1; 1 to the
    /// number of pages].
    #[arg(long, value_name = "PAGE", value_parser = values::whole, allow_hyphen_values = true)]
    open_at: Option<usize>,

    /// Add a clip `riffle` that flips through N leaves from the spread the book lies open
    /// at, each starting its turn an eighth of --duration after the one before [default: 0,
    /// none; 2 to 16].
    #[arg(long, value_name = "N", value_parser = values::whole, allow_hyphen_values = true)]
    riffle: Option<usize>,

    #[command(flatten)]
    duration: DurationArg,

    #[command(flatten)]
    page: PageArgs,

    #[command(flatten)]
    placement: PlacementArgs,

    #[command(flatten)]
    turn: TurnArg,

    #[command(flatten)]
    keys: KeysArgs,

    #[command(flatten)]
    interpolation: InterpolationArgs,

    #[command(flatten)]
    compress: CompressArg,

    /// A picture (-o NAME.png) shows this clip at this instant, seconds from its start
    /// [default: the turn of the first leaf not yet turned, half way through].
    #[arg(long, value_name = "CLIP[@SECONDS]")]
    show: Option<String>,

    #[command(flatten)]
    picture: PictureArgs,

    #[command(flatten)]
    outside: AllowOutside,

    #[command(flatten)]
    quiet: Quiet,
}

#[derive(Clone, Copy, ValueEnum)]
enum CoverArg {
    /// Hard boards, a little larger than the pages.
    Hard,
    /// Soft card, the pages' size.
    Soft,
    /// No covers: the text block alone.
    None,
}

impl From<CoverArg> for pagecurl::Cover {
    fn from(arg: CoverArg) -> Self {
        match arg {
            CoverArg::Hard => pagecurl::Cover::Hard,
            CoverArg::Soft => pagecurl::Cover::Soft,
            CoverArg::None => pagecurl::Cover::None,
        }
    }
}

/// A book file among the pages, and what the book takes from it.
struct FromFile {
    path: PathBuf,
    keys: Vec<Opt>,
    turn_file: Option<PathBuf>,
}

/// `pagecurl book`, with `matches` and `command` those of its command line.
pub(crate) fn run(args: &BookArgs, matches: &ArgMatches, command: &clap::Command) -> ExitCode {
    let is_picture = args
        .output
        .path()
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_picture && let Some(code) = picture_options_for_gltf(|opt| given(command, matches, opt)) {
        return code;
    }
    let (base, from_file) = match args.book_file() {
        Ok(None) => (Book::default(), None),
        Ok(Some(path)) => match read_book_file(
            path,
            |opt| given(command, matches, opt),
            args.outside.allow_outside,
        ) {
            Ok(read) => {
                let from_file = FromFile {
                    path: path.to_owned(),
                    keys: read.keys,
                    turn_file: read.turn_file,
                };
                (read.book, Some(from_file))
            }
            Err(e) => return report_book(&e, None, command),
        },
        Err(code) => return code,
    };
    let report = |e: &Error| {
        let from = from_file.as_ref().map(|f| (f.path.as_path(), f.keys.as_slice()));
        report_book(e, from, command)
    };
    let book = match args.book(base, from_file.is_some()) {
        Ok(book) => book,
        Err(e) => return report(&e),
    };
    let output = args.output.path();
    if is_picture {
        return picture(args, &book);
    }
    let turn_file = match &args.turn.turn {
        Some(_) => args.turn.file(),
        None => from_file.as_ref().and_then(|f| f.turn_file.as_deref()),
    };
    let control = Control {
        progress: None,
        cancel: Some(interrupt_flag()),
    };
    let result = pagecurl::export_book_with(output, &book, &control).map_err(|e| name_the_file(e, turn_file));
    report::finish(result, output, args.quiet.quiet, |s| report::book_line(&book, s))
        .unwrap_or_else(|e| report(&e))
}

/// A usage error if the command line gives a picture's option (`--show`, `--view`, `--cell`)
/// for a glTF book, rather than ignoring it; `given` tells whether an option is on the command
/// line. (The library refuses the converse, `--compress` for a picture.)
fn picture_options_for_gltf(given: impl Fn(Opt) -> bool) -> Option<ExitCode> {
    let opt = [Opt::Show, Opt::View, Opt::Cell]
        .into_iter()
        .find(|&o| given(o))?;
    Some(usage_error(format_args!(
        "--{}: applies to a picture only (-o NAME.png); a glTF book has every clip and no camera",
        opt.name()
    )))
}

impl BookArgs {
    /// The book file among the pages, if there is one: then it must be the only page.
    fn book_file(&self) -> Result<Option<&Path>, ExitCode> {
        let Some(file) = self.page_images.iter().find(|p| is_book_file(p)) else {
            return Ok(None);
        };
        if self.page_images.len() > 1 {
            let shown = file.display().to_string();
            return Err(usage_error(format_args!(
                "PAGES: a book file ({}) lists the pages itself: give it alone, without other pages or folders",
                printable(&shown)
            )));
        }
        Ok(Some(file))
    }

    /// `book` (the defaults, or a book file's) with what these arguments give in place of
    /// its own; `from_file` when the pages are a book file's.
    fn book(&self, mut book: Book, from_file: bool) -> Result<Book, Error> {
        if !from_file && !self.page_images.is_empty() {
            book.pages = Pages::Images(pagecurl::book::images_and_folders(&self.page_images)?);
        }
        put(&mut book.pages, self.leaves.map(Pages::Plain));
        put(&mut book.cover, self.cover.map(Into::into));
        put(&mut book.board_thickness, self.board.map(Some));
        put(&mut book.margin, self.margin.map(Some));
        let covers = &mut book.cover_images;
        put(&mut covers.front, self.front_cover.clone().map(Some));
        put(
            &mut covers.inside_front,
            self.inside_front_cover.clone().map(Some),
        );
        put(&mut covers.inside_back, self.inside_back_cover.clone().map(Some));
        put(&mut covers.back, self.back_cover.clone().map(Some));
        put(&mut book.open_at, self.open_at);
        put(&mut book.riffle, self.riffle);
        put(&mut book.duration, self.duration.duration);
        put(&mut book.size, self.page.size());
        put(&mut book.grid, self.page.grid);
        put(&mut book.direction, self.placement.direction.map(Into::into));
        put(&mut book.orientation, self.placement.orientation.map(Into::into));
        put(&mut book.thickness, self.placement.thickness);
        if self.turn.turn.is_some() {
            book.turn = self.turn.read()?;
        }
        put(&mut book.max_error, self.keys.max_error.map(Some));
        put(&mut book.max_targets, self.keys.max_targets);
        put(&mut book.interpolation, self.interpolation.get());
        book.compress |= self.compress.compress;
        Ok(book)
    }
}

/// `pagecurl book -o NAME.png`: a picture of the book.
fn picture(args: &BookArgs, book: &Book) -> ExitCode {
    let shown = args.show.as_deref().map(|s| s.split_once('@').unwrap_or((s, "")));
    let (clip, time) = match shown {
        None => (None, None),
        Some((clip, "")) => (Some(clip.to_owned()), None),
        Some((clip, time)) => match time.trim_end_matches('s').parse::<f64>() {
            Ok(t) => (Some(clip.to_owned()), Some(t)),
            Err(_) => {
                let got = printable(args.show.as_deref().unwrap_or("")).into_owned();
                return report(&Error::InvalidOption {
                    option: Opt::Show,
                    message: format!("expected CLIP or CLIP@SECONDS, like turn_0001@0.5 (got '{got}')")
                        .into(),
                });
            }
        },
    };
    let mut picture = BookPicture {
        clip,
        time,
        ..BookPicture::default()
    };
    put(&mut picture.view, args.picture.view);
    put(&mut picture.cell, args.picture.cell);
    let output = args.output.path();
    let control = Control {
        progress: None,
        cancel: Some(interrupt_flag()),
    };
    let result = pagecurl::book::picture_book_with(output, book, &picture, &control);
    report::finish(result, output, args.quiet.quiet, |&bytes| {
        report::book_picture_line(picture.cell, bytes)
    })
    .unwrap_or_else(|e| report(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_takes_the_cover_names_a_book_file_does() {
        for arg in CoverArg::value_variants() {
            let name = arg.to_possible_value().unwrap().get_name().to_owned();
            let cover = pagecurl::Cover::from(*arg);
            assert_eq!(name.parse::<pagecurl::Cover>(), Ok(cover), "{name}");
            assert_eq!(cover.name(), name);
        }
    }
}
