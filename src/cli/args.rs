//! The options more than one command takes, each defined once, in the groups the commands
//! flatten: its flag, help, parser and how it reaches the library's settings.
//!
//! An option a command's settings hold a default for is an `Option` here, with no default of
//! clap's: the library's defaults ([`pagecurl::Options`], [`pagecurl::Book`], …) are the
//! only ones, and what is `None` was not given (so a book file's value stands). Where
//! commands take one option differently, the library says so with the option's name: a book
//! refuses `--thickness 0` ([`pagecurl::Book`]'s checks), a book's picture and a preview
//! each keep their own default `--cell`.

use clap::{ArgMatches, Args, ValueEnum};
use pagecurl::page::PageSize;
use pagecurl::preview::View;
use pagecurl::{Error, Grid, Interpolation, Keys, Opt, Options, Timing, Turn, values};
use std::path::{Path, PathBuf};

/// Puts `value`, when there is one, in `slot`.
pub(crate) fn put<T>(slot: &mut T, value: Option<T>) {
    if let Some(value) = value {
        *slot = value;
    }
}

/// Whether `opt` was given on the command line of the command `matches` are of, found by
/// its long name among the command's options.
pub(crate) fn given(command: &clap::Command, matches: &ArgMatches, opt: Opt) -> bool {
    command
        .get_arguments()
        .find(|a| a.get_long() == Some(opt.name()))
        .is_some_and(|a| {
            matches.value_source(a.get_id().as_str()) == Some(clap::parser::ValueSource::CommandLine)
        })
}

/// The file a command writes (`export`, `preview` and `book` require it; `shader` writes to
/// standard output without it).
#[derive(Args)]
pub(crate) struct Output {
    /// Output file, its format named by its extension: see Output below [default, for
    /// shader alone: standard output].
    #[arg(short, long, value_name = "PATH")]
    pub(crate) output: Option<PathBuf>,
}

impl Output {
    /// The path of a command that requires `-o` (clap has refused a command line without
    /// it).
    pub(crate) fn path(&self) -> &Path {
        self.output.as_deref().expect("the command requires --output")
    }
}

/// Whether files may be read from outside the folder of the file that names them.
#[derive(Args)]
pub(crate) struct AllowOutside {
    /// Read files that a glTF or a book file names by an absolute path or a path leading out
    /// of its folder (with `..` or a symbolic link); without it they are refused, and only
    /// files in that file's folder or below are read.
    #[arg(long)]
    pub(crate) allow_outside: bool,
}

/// What a command prints when all goes well.
#[derive(Args)]
pub(crate) struct Quiet {
    /// Print nothing on success (no summary line) and show no progress bar; errors still go
    /// to stderr.
    #[arg(short, long)]
    pub(crate) quiet: bool,
}

/// A report as JSON.
#[derive(Args)]
pub(crate) struct Json {
    /// Print the report (inspect) or the curves (curves) as JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// The turn's curves.
#[derive(Args)]
pub(crate) struct TurnArg {
    /// The turn's curves (a book's, the same for every leaf): a built-in turn (default,
    /// flick, lazy) or a keyframe file (.toml or .json; see fixtures/turn-example.toml)
    /// [default: default].
    #[arg(long, value_name = "NAME|FILE")]
    pub(crate) turn: Option<String>,
}

impl TurnArg {
    /// The turn's name or file, as given.
    pub(crate) fn name(&self) -> &str {
        self.turn.as_deref().unwrap_or(Turn::BUILT_IN[0])
    }

    /// The turn, read.
    pub(crate) fn read(&self) -> Result<Turn, Error> {
        Turn::from_arg(self.name())
    }

    /// The keyframe file the turn is read from, if it is not a built-in turn.
    pub(crate) fn file(&self) -> Option<&Path> {
        Turn::built_in(self.name())
            .is_none()
            .then(|| Path::new(self.name()))
    }

    /// [`name_the_file`] for this turn.
    pub(crate) fn name_the_file(&self, e: Error) -> Error {
        name_the_file(e, self.file())
    }
}

/// A turn read from a keyframe file (`file`) that breaks a rule: the error names the file.
pub(crate) fn name_the_file(e: Error, file: Option<&Path>) -> Error {
    match (e, file) {
        (Error::Turn(violation), Some(file)) => Error::InvalidInput {
            path: file.to_owned(),
            message: format!("invalid turn: {violation}"),
        },
        (e, _) => e,
    }
}

/// The page's size and grid.
#[derive(Args)]
pub(crate) struct PageArgs {
    /// Quads across × along the page (every leaf of a book) [default: 24x36; each 1 to
    /// 4096].
    #[arg(long, value_name = "COLSxROWS", allow_hyphen_values = true)]
    pub(crate) grid: Option<Grid>,

    /// Page width × height, each a number with an optional unit mm, cm, m or in (metres
    /// when there is none; a unit after the pair alone applies to both): 0.108x0.175,
    /// 148x210mm, 6inx9in [default: 0.108x0.175, a paperback; each 1 mm to 10 m].
    #[arg(
        long,
        value_name = "WxH",
        allow_hyphen_values = true,
        conflicts_with = "paper"
    )]
    size: Option<PageSize>,

    /// A named paper size (portrait, any case): paperback (108 × 175 mm), a4, a5, a6, b5,
    /// b6-jis, letter, legal, trade (6 × 9 in), digest (5.5 × 8.5 in), comic (6.625 × 10.25
    /// in).
    #[arg(long, value_name = "NAME", value_parser = clap::builder::PossibleValuesParser::new(pagecurl::PAPERS.iter().map(|p| p.name)), hide_possible_values = true, ignore_case = true)]
    paper: Option<String>,
}

impl PageArgs {
    /// The page's size, if `--size` or `--paper` gives one.
    pub(crate) fn size(&self) -> Option<PageSize> {
        match (&self.size, &self.paper) {
            (Some(size), _) => Some(*size),
            (None, Some(name)) => Some(PageSize::paper(name).expect("clap checked the name")),
            (None, None) => None,
        }
    }
}

/// Where the page lies and how thick it is.
#[derive(Args)]
pub(crate) struct PlacementArgs {
    /// Reading direction: ltr pages start on the right and land on the left; rtl (Arabic,
    /// Hebrew, manga) start on the left and land on the right, and mirror a whole book
    /// [default: ltr].
    #[arg(long, value_enum)]
    pub(crate) direction: Option<DirectionArg>,

    /// Where the book lies: flat on the ground (XZ plane, page facing +Y) or upright on a
    /// reading stand (XY plane, page facing +Z) [default: flat].
    #[arg(long, value_enum)]
    pub(crate) orientation: Option<OrientationArg>,

    /// Page thickness: millimetres, or a length with a unit (0.1mm, 100um, 1.5 mm). The page
    /// is a thin closed solid (two faces and a rim) that renders right everywhere; 0 is the
    /// bare sheet, two coincident single-sided faces, right only where back faces are culled
    /// [default: 0.1 (mm, common paper); 0, or 0.001 to 10 mm].
    // `pagecurl book --help` states its own (help::BOOK_THICKNESS): a book's paper cannot be 0.
    #[arg(long, value_name = "LENGTH", value_parser = values::thickness, allow_hyphen_values = true)]
    pub(crate) thickness: Option<f64>,
}

impl PlacementArgs {
    /// The placement these options give, the library's defaults for the rest.
    pub(crate) fn placement(&self) -> pagecurl::Placement {
        let mut placement = pagecurl::Options::default().placement();
        put(&mut placement.direction, self.direction.map(Into::into));
        put(&mut placement.orientation, self.orientation.map(Into::into));
        put(&mut placement.thickness, self.thickness);
        placement
    }
}

/// The turn's length.
#[derive(Args)]
pub(crate) struct DurationArg {
    /// The turn's length in seconds, every clip's in a book (whose riffle of N leaves lasts
    /// 1 + (N - 1)/8 times as long) [default: 1, or (frames - 1) / fps when both are given;
    /// 0.001 to 100000].
    #[arg(long, value_name = "SECONDS", value_parser = values::duration, allow_hyphen_values = true)]
    pub(crate) duration: Option<f64>,
}

/// Evenly spaced frames, and the turn's length: a [`Timing`].
#[derive(Args)]
pub(crate) struct TimingArgs {
    /// Exactly N evenly spaced frames, both ends included: glTF keys then sit there
    /// instead of where the turn needs them (OBJ sequences, point caches and animated
    /// previews always take evenly spaced frames) [default: 31 over one second; 2 to 10000].
    #[arg(long, value_name = "N", value_parser = values::frames, allow_hyphen_values = true)]
    frames: Option<usize>,

    /// The rate of evenly spaced frames: frame k plays at k / FPS seconds. With --frames
    /// it sets the turn's length; alone, the frames over --duration [default: 30; 0.001 to
    /// 1000].
    #[arg(long, value_name = "FPS", value_parser = values::fps, allow_hyphen_values = true)]
    fps: Option<f64>,

    #[command(flatten)]
    duration: DurationArg,
}

impl TimingArgs {
    pub(crate) fn timing(&self) -> Timing {
        Timing {
            frames: self.frames,
            fps: self.fps,
            duration: self.duration.duration,
        }
    }
}

/// Where glTF keys are placed: within a bound, with at most so many targets.
#[derive(Args)]
pub(crate) struct KeysArgs {
    /// The most playback error allowed, at every instant: a relative change of a paper
    /// edge's length, and a distance from the exact turn in page heights. glTF keys are
    /// placed where the turn needs them to keep within it [default: 1e-3; 1e-6 to 0.1].
    #[arg(long, value_name = "E", value_parser = values::max_error, allow_hyphen_values = true)]
    pub(crate) max_error: Option<f64>,

    /// The most morph targets the placed keys (a book's leaf's) may take: a bound that
    /// needs more is refused [default: 240; 1 to 9999].
    #[arg(long, value_name = "N", value_parser = values::max_targets, allow_hyphen_values = true)]
    pub(crate) max_targets: Option<usize>,
}

/// Compressed glTF.
#[derive(Args)]
pub(crate) struct CompressArg {
    /// Compress the glTF (EXT_meshopt_compression, required by the file): positions and
    /// normals rounded to fixed steps, every buffer view through meshoptimizer's codecs. Read
    /// by three.js, Babylon.js and glTFast (with its meshopt package), not by Blender 3.4 or
    /// Godot. The playback error printed is the compressed file's. glTF output only.
    #[arg(long)]
    pub(crate) compress: bool,
}

/// How a page's glTF keys are stored as morph targets.
#[derive(Args)]
pub(crate) struct TargetsArg {
    /// How glTF keys are stored as morph targets [default: basis]. basis: a few targets
    /// (the keys' principal directions, each key a mix of them, weights in 0 to 1), for LINEAR
    /// keys placed for the bound (elsewhere, and where no basis of at most 48
    /// targets keeps within the bound, one target a key); keys: one target a key, key k
    /// showing target k alone (one-hot weights). glTF output only.
    #[arg(long, value_enum)]
    pub(crate) targets: Option<TargetsValue>,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum TargetsValue {
    /// A few targets, each key a mix of them.
    Basis,
    /// One target a key, one-hot weights.
    Keys,
}

impl From<TargetsValue> for pagecurl::Targets {
    fn from(arg: TargetsValue) -> Self {
        match arg {
            TargetsValue::Basis => pagecurl::Targets::Basis,
            TargetsValue::Keys => pagecurl::Targets::Keys,
        }
    }
}

/// A picture's camera and size.
#[derive(Args)]
pub(crate) struct PictureArgs {
    /// Where the camera looks from: reader (in front of the book, 40° up), above, below,
    /// spine (along the binding: the turn's profile), or AZIMUTH,ELEVATION in degrees
    /// [default: reader].
    #[arg(long, value_name = "VIEW", allow_hyphen_values = true)]
    pub(crate) view: Option<View>,

    /// Size of each picture in pixels [default: 320x240; each 16 to 4096].
    // `pagecurl book --help` states its own (help::BOOK_CELL): a book's picture is 640x400.
    #[arg(long, value_name = "WxH", value_parser = values::cell)]
    pub(crate) cell: Option<(u32, u32)>,
}

/// The options that shape one page's turn and its mesh: `export`'s and `preview`'s.
#[derive(Args)]
pub(crate) struct PageTurnArgs {
    #[command(flatten)]
    pub(crate) timing: TimingArgs,

    #[command(flatten)]
    page: PageArgs,

    #[command(flatten)]
    placement: PlacementArgs,

    /// Play the turn backwards (turning back a page).
    #[arg(long)]
    reverse: bool,

    /// Image printed on the front (PNG or JPEG): the side up at the start, reading the right
    /// way round as the page lies (ltr: its top-left at the top of the binding). Embedded in
    /// a .glb, copied beside other outputs.
    #[arg(long, value_name = "IMAGE")]
    front: Option<PathBuf>,

    /// Image printed on the back (PNG or JPEG): the side up after the turn, reading the
    /// right way round as the page lands (ltr: its top-left at the top of the outer edge).
    #[arg(long, value_name = "IMAGE")]
    back: Option<PathBuf>,

    #[command(flatten)]
    pub(crate) interpolation: InterpolationArgs,

    #[command(flatten)]
    pub(crate) turn: TurnArg,
}

impl PageTurnArgs {
    /// The library's options these arguments give, with evenly spaced keys.
    pub(crate) fn options(&self) -> Result<Options, Error> {
        let (frames, fps) = self.timing.timing().resolve()?;
        let placement = self.placement.placement();
        let mut options = Options {
            frames,
            fps,
            keys: Keys::Even,
            turn: self.turn.read()?,
            direction: placement.direction,
            orientation: placement.orientation,
            thickness: placement.thickness,
            reverse: self.reverse,
            front_image: self.front.clone(),
            back_image: self.back.clone(),
            ..Options::default()
        };
        put(&mut options.size, self.page.size());
        put(&mut options.grid, self.page.grid);
        put(&mut options.interpolation, self.interpolation.get());
        Ok(options)
    }
}

/// How glTF playback blends between keys: `export`'s, `preview`'s and `book`'s.
#[derive(Args)]
pub(crate) struct InterpolationArgs {
    /// How glTF playback blends between keys [default: linear]. linear: straight chords
    /// between key shapes (LINEAR; a book's rotations by slerp), which every importer plays,
    /// along which a page's edges shrink, so it takes more keys; cubic: a smooth curve through
    /// them (CUBICSPLINE; fewer keys, but Godot 3, Blender's own importer and assimp play it
    /// wrong: docs/engines.md); step: each key held until the next (evenly spaced frames; not
    /// for a book). glTF output only: OBJ sequences and point caches hold frames, not playback.
    #[arg(long, value_enum)]
    pub(crate) interpolation: Option<InterpolationArg>,
}

impl InterpolationArgs {
    /// The interpolation given, if one was.
    pub(crate) fn get(&self) -> Option<Interpolation> {
        self.interpolation.map(Into::into)
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum InterpolationArg {
    /// A smooth curve through the key shapes (glTF CUBICSPLINE).
    Cubic,
    /// Blend linearly between neighbouring keys (glTF LINEAR).
    Linear,
    /// Hold each frame until the next (glTF STEP; not for a book).
    Step,
}

impl From<InterpolationArg> for Interpolation {
    fn from(arg: InterpolationArg) -> Self {
        match arg {
            InterpolationArg::Cubic => Interpolation::Cubic,
            InterpolationArg::Linear => Interpolation::Linear,
            InterpolationArg::Step => Interpolation::Step,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum DirectionArg {
    /// Left to right: start on the right, land on the left.
    Ltr,
    /// Right to left: start on the left, land on the right.
    Rtl,
}

impl From<DirectionArg> for pagecurl::Direction {
    fn from(arg: DirectionArg) -> Self {
        match arg {
            DirectionArg::Ltr => pagecurl::Direction::Ltr,
            DirectionArg::Rtl => pagecurl::Direction::Rtl,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum OrientationArg {
    /// On the ground: page (x, y, z) -> glTF (x, z, -y).
    Flat,
    /// On a reading stand: page (x, y, z) -> glTF (x, y, z).
    Upright,
}

impl From<OrientationArg> for pagecurl::Orientation {
    fn from(arg: OrientationArg) -> Self {
        match arg {
            OrientationArg::Flat => pagecurl::Orientation::Flat,
            OrientationArg::Upright => pagecurl::Orientation::Upright,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names clap takes for a value enum, with the library value each stands for.
    fn names<T: ValueEnum + Copy, U>(into: impl Fn(T) -> U) -> Vec<(String, U)> {
        T::value_variants()
            .iter()
            .map(|v| (v.to_possible_value().unwrap().get_name().to_owned(), into(*v)))
            .collect()
    }

    #[test]
    fn the_command_line_takes_the_names_a_book_file_does() {
        for (name, value) in names::<DirectionArg, _>(From::from) {
            assert_eq!(name.parse::<pagecurl::Direction>(), Ok(value), "{name}");
            assert_eq!(value.name(), name);
        }
        for (name, value) in names::<OrientationArg, _>(From::from) {
            assert_eq!(name.parse::<pagecurl::Orientation>(), Ok(value), "{name}");
            assert_eq!(value.name(), name);
        }
        for (name, value) in names::<TargetsValue, pagecurl::Targets>(From::from) {
            assert_eq!(value.name(), name);
        }
        for (name, value) in names::<InterpolationArg, Interpolation>(From::from) {
            assert_eq!(name.parse::<Interpolation>(), Ok(value), "{name}");
            assert_eq!(value.name(), name);
        }
    }
}
