//! Argument parsing and error reporting for the `pagecurl` binary.

use clap::parser::ValueSource;
use clap::{ArgMatches, Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use pagecurl::input::printable;
use pagecurl::{
    Control, Error, Format, Grid, Interpolation, Keys, Options, Orientation, PageSize, Turn, limits,
};
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Exit status: the command line is wrong (an option's value, a combination, the format).
const EXIT_USAGE: u8 = 2;
/// Exit status: an input file (such as a turn's curves) is invalid.
const EXIT_INPUT: u8 = 3;
/// Exit status: reading or writing a file failed.
const EXIT_IO: u8 = 4;
/// Exit status: interrupted (Ctrl-C, SIGTERM or SIGHUP), as shells report a SIGINT.
const EXIT_INTERRUPTED: u8 = 130;
/// Exit status: standard output was closed before everything was written to it (`| head`),
/// as shells report a command ended by SIGPIPE (128 + 13): quietly, as such a command ends,
/// and with the status a `set -o pipefail` script expects of a cut-short writer.
const EXIT_BROKEN_PIPE: u8 = 141;

const MAIN_HELP: &str = "Formats (from the output's extension): .glb, .gltf (+ .bin): animated glTF 2.0; \
.obj: an OBJ sequence (NAME_0001.obj …, NAME.mtl, NAME.json); .pc2, .mdd: point caches with a \
base NAME.obj; .png, .apng: pictures (pagecurl preview).

Examples:
  pagecurl export -o page.glb                          a one-second turn, animated glTF
  pagecurl export -o page.obj --paper a5               an OBJ sequence of an A5 page
  pagecurl export -o card.glb --thickness 1.5mm        a card page
  pagecurl preview -o turn.png --turn flick            a contact sheet of the flick
  pagecurl inspect page.glb                            frames, vertices and errors of a file
  pagecurl shader --lang glsl -o pagecurl.glsl         the curl as a GPU shader library
  pagecurl curves --turn flick --json                  a turn's curves as data

Environment: PAGECURL_KERNEL=portable, avx2 or avx512 picks the curl kernel's instruction \
set (default: the fastest this CPU has; every choice writes the same bytes, only the speed \
differs); one the CPU lacks is refused as a usage error.

Exit status: 0 success, 2 usage error (bad option or combination), 3 invalid input \
(a file that is missing, not a regular file, too large or not valid), 4 I/O error (a file \
that exists cannot be read, or cannot be written), 130 interrupted, 141 standard output \
closed early.";

const EXPORT_HELP: &str = "Examples:
  pagecurl export -o page.glb                                a one-second turn
  pagecurl export -o page.gltf --frames 61 --fps 60          .gltf + .bin, 61 frames at 60 fps
  pagecurl export -o page.obj --paper a4 --grid 32x48        an OBJ sequence of an A4 page
  pagecurl export -o page.pc2 --thickness 0.1mm              a point cache with a base OBJ
  pagecurl export -o manga.glb --direction rtl --paper b6-jis --front p1.png --back p2.jpg
  pagecurl export -o mine.glb --turn my-turn.toml            your own curves (see fixtures/turn-example.toml)

Exit status: 0 success, 2 usage error (bad option or combination), 3 invalid input \
(a file that is missing, not a regular file, too large or not valid), 4 I/O error (a file \
that exists cannot be read, or cannot be written), 130 interrupted, 141 standard output \
closed early. A failed or interrupted export leaves existing files as \
they were.";

const PREVIEW_HELP: &str = "Examples:
  pagecurl preview -o turn.png                               9 moments of the default turn
  pagecurl preview -o flick.png --turn flick --view spine    the flick's profile along the binding
  pagecurl preview -o page.png --front p1.png --view above --shots 4 --columns 4
  pagecurl preview -o turn.apng --cell 160x120               every frame, as an animated PNG

Exit status: 0 success, 2 usage error (bad option or combination), 3 invalid input \
(a file that is missing, not a regular file, too large or not valid), 4 I/O error (a file \
that exists cannot be read, or cannot be written), 130 interrupted, 141 standard output \
closed early. A failed preview leaves an existing picture as it \
was.";

const BOOK_HELP: &str = "Examples:
  pagecurl book -o book.glb                                  20 plain leaves in hard covers
  pagecurl book -o book.glb --pages 300 --open-at 101        a thick book, open at page 101
  pagecurl book -o book.glb scans/                           a page a PNG/JPEG, in natural order
  pagecurl book -o manga.glb p1.png p2.png p3.png --direction rtl --paper b6-jis --cover soft
  pagecurl book -o book.gltf pages/ --front-cover front.jpg  .gltf + .bin, images beside
  pagecurl book -o book.glb mybook.toml                      pages, covers and options from a book file
  pagecurl book -o book.glb --pages 60 --riffle 8            and a clip riffle that flips through 8 leaves

Clips: turn_0001 turns leaf 1 (pages 1 and 2) over, back_0001 turns it back, and so on;
open and close move the front cover; riffle (with --riffle) flips through leaves from the
spread the book lies open at. Each plays from the spread it belongs to.

Exit status: 0 success, 2 usage error (bad option or combination), 3 invalid input \
(a file that is missing, not a regular file, too large or not valid), 4 I/O error, 130 \
interrupted, 141 standard output closed early. A failed export leaves existing files as \
they were.";

const INSPECT_HELP: &str = "Examples:
  pagecurl inspect page.glb                 a table of every frame
  pagecurl inspect page_0001.obj --json     an OBJ sequence, as JSON

Exit status: 0 success, 2 usage error, 3 the file is missing, not a regular file, too large \
or not a valid animated mesh, 4 I/O error (a file that exists cannot be read), 130 \
interrupted, 141 standard output closed early.";

const SHADER_HELP: &str = "Examples:
  pagecurl shader --lang glsl -o pagecurl.glsl               GLSL ES 3.00 (WebGL 2), no #version, no main
  pagecurl shader --lang wgsl                                WGSL to standard output
  pagecurl shader --lang hlsl --orientation upright --thickness 0 -o pagecurl.hlsl

Every language has the same functions: pagecurl_position(page_xy, curl) and \
pagecurl_normal(page_xy, curl) for the front face, pagecurl_back_position and \
pagecurl_back_normal for the back, pagecurl_rim_normal(a_xy, b_xy, curl) for the rim; page_xy \
in metres (page frame), curl = (theta, apex_y, rotation) in radians and metres; they return \
glTF coordinates, the numbers an export with the same options holds.

Exit status: 0 success, 2 usage error, 4 I/O error (the file cannot be written), 141 standard \
output closed early.";

const CURVES_HELP: &str = "Examples:
  pagecurl curves                                  the default turn's knobs
  pagecurl curves --turn my-turn.toml --json       a keyframed turn's keys and slopes, as JSON

A keyframed turn gives its keys (t, theta_deg, apex in page heights, rotation_deg) and the \
slopes of its monotone cubic at each key; a built-in turn gives the knobs of its construction \
(pagecurl::turn::DefaultTurn). web/pagecurl.js evaluates either as pagecurl does. A keyframe \
file is checked as it is read; the rules that depend on the page (no scroll, nothing below \
the book) are checked by export and preview, for their page.

Exit status: 0 success, 2 usage error, 3 invalid input (the turn file), 4 I/O error, 141 \
standard output closed early.";

/// Long work shows a progress bar on a terminal once it has run this long.
const PROGRESS_AFTER: Duration = Duration::from_millis(500);

#[derive(Parser)]
#[command(
    name = "pagecurl",
    version,
    about = "Page-turn animations for 3D books, exported as animated glTF 2.0, OBJ sequences and PC2/MDD point caches, and drawn as pictures.",
    after_help = MAIN_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Export a page turn: .glb, .gltf, .obj, .pc2 or .mdd, from the output's extension.
    #[command(after_help = EXPORT_HELP)]
    Export(ExportArgs),
    /// Draw a page turn as pictures: a contact sheet of frames (PNG) or an animated PNG,
    /// rendered from the exported mesh (prints, thickness and all) without a 3D program.
    #[command(after_help = PREVIEW_HELP)]
    Preview(PreviewArgs),
    /// Export a whole book as one glTF asset: leaves on two stacks, covers and a spine,
    /// every turn a clip of its own (turn_0001, back_0001, …, open, close), the motion
    /// stored once for every leaf.
    #[command(after_help = BOOK_HELP)]
    Book(BookArgs),
    /// Inspect an animated mesh: a .glb/.gltf with morph targets, an OBJ sequence (give any
    /// of its frames) or a point cache (.pc2, .mdd); frames, vertices, triangles and, per
    /// frame, edge-length error against the first frame, lowest point and normal length error;
    /// for a book, its clips played and how close its leaves come.
    #[command(after_help = INSPECT_HELP)]
    Inspect {
        /// The file to inspect.
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Read buffers a glTF names by an absolute path or a path leading out of its
        /// folder (with `..`); without it they are refused, and only files in the asset's
        /// folder or below are read.
        #[arg(long)]
        allow_outside: bool,
    },
    /// Write the curl as a GPU shader library in WGSL, GLSL or HLSL: the same curl, rotation
    /// and placement as the exports, for an engine or a web page that turns the page itself.
    #[command(after_help = SHADER_HELP)]
    Shader(ShaderArgs),
    /// Print a turn's curves as data: a keyframed turn's keys and the slopes of its monotone
    /// cubic, or a built-in turn's knobs, for a program that evaluates the turn itself.
    #[command(after_help = CURVES_HELP)]
    Curves {
        /// The turn: a built-in turn (default, flick, lazy) or a keyframe file (.toml or
        /// .json) [default: default].
        #[arg(
            long,
            value_name = "NAME|FILE",
            default_value = "default",
            hide_default_value = true
        )]
        turn: String,
        /// Print the curves as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args)]
struct ShaderArgs {
    /// The shading language: wgsl, glsl (GLSL ES 3.00, for WebGL 2 and OpenGL) or hlsl
    /// (Shader Model 5.0).
    #[arg(long, value_enum)]
    lang: LangArg,

    /// Output file [default: standard output]. An extension .wgsl, .glsl or .hlsl must name
    /// the --lang.
    #[arg(short, long, value_name = "PATH")]
    output: Option<PathBuf>,

    /// Where the book lies: flat on the ground (XZ plane, page facing +Y) or upright on a
    /// reading stand (XY plane, page facing +Z).
    #[arg(long, value_enum, default_value_t = OrientationArg::Flat)]
    orientation: OrientationArg,

    /// Reading direction: ltr pages start on the right and land on the left; rtl start on
    /// the left and land on the right.
    #[arg(long, value_enum, default_value_t = DirectionArg::Ltr)]
    direction: DirectionArg,

    /// Page thickness, as export takes it: millimetres, or a length with a unit (0.1mm,
    /// 100um) [default: 0.1 (mm); 0, or 0.001 to 10 mm].
    #[arg(long, value_name = "LENGTH", default_value = "0.1", hide_default_value = true, value_parser = parse_thickness, allow_hyphen_values = true)]
    thickness: f64,

    /// Print nothing on success (with -o).
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum LangArg {
    /// WGSL (WebGPU, wgpu).
    Wgsl,
    /// GLSL ES 3.00 (WebGL 2, OpenGL ES 3; desktop GLSL 3.30 and later).
    Glsl,
    /// HLSL, Shader Model 5.0.
    Hlsl,
}

#[derive(Args)]
struct ExportArgs {
    /// Output file: NAME.glb, NAME.gltf (+ NAME.bin), NAME.obj (writes NAME_0001.obj … with
    /// NAME.mtl and NAME.json), or a point cache NAME.pc2 or NAME.mdd (with a base NAME.obj,
    /// NAME.mtl and NAME.json).
    #[arg(short, long, value_name = "PATH")]
    output: PathBuf,

    #[command(flatten)]
    turn: TurnArgs,

    /// The most playback error allowed, at every instant: a relative change of a paper
    /// edge's length, and a distance from the exact turn in page heights. glTF keys are
    /// placed where the turn needs them to keep within it [default: 1e-3; 1e-6 to 0.1].
    #[arg(long, value_name = "E", value_parser = parse_max_error, allow_hyphen_values = true)]
    max_error: Option<f64>,

    /// The most morph targets the placed keys may take: a bound that needs more is refused
    /// [default: 240; 1 to 9999].
    #[arg(long, value_name = "N", value_parser = parse_targets, allow_hyphen_values = true)]
    max_targets: Option<usize>,

    /// Compress the glTF (EXT_meshopt_compression, required by the file): positions and
    /// normals rounded to fixed steps, every buffer view through meshoptimizer's codecs. Read
    /// by three.js, Babylon.js and glTFast (with its meshopt package), not by Blender 3.4 or
    /// Godot. The playback error printed is the compressed file's. glTF output only.
    #[arg(long)]
    compress: bool,

    /// Print nothing on success and show no progress bar (errors still go to stderr).
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Args)]
struct BookArgs {
    /// Output file: NAME.glb, or NAME.gltf (with NAME.bin and the images beside it); or
    /// NAME.png, a picture of the book at one instant of a clip (see --show).
    #[arg(short, long, value_name = "PATH")]
    output: PathBuf,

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
        value_parser = parse_leaves,
        allow_hyphen_values = true
    )]
    leaves: Option<usize>,

    /// The covers: hard boards a little larger than the pages, soft card the pages' size,
    /// or none (the text block alone).
    #[arg(long, value_enum, default_value_t = CoverArg::Hard)]
    cover: CoverArg,

    /// The boards' (and the spine's) thickness: millimetres, or a length with a unit
    /// [default: 2 mm hard, 0.3 mm soft; 0.01 to 20 mm].
    #[arg(long, value_name = "LENGTH", value_parser = parse_board, allow_hyphen_values = true)]
    board: Option<f64>,

    /// How far the boards reach past the pages at the head, tail and fore-edge
    /// [default: 3 mm hard, 0 soft; 0 to 50 mm].
    #[arg(long, value_name = "LENGTH", value_parser = parse_board, allow_hyphen_values = true)]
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
    #[arg(
        long,
        value_name = "PAGE",
        default_value_t = 1,
        hide_default_value = true,
        allow_hyphen_values = true
    )]
    open_at: usize,

    /// Add a clip `riffle` that flips through N leaves from the spread the book lies open
    /// at, each starting its turn an eighth of --duration after the one before [default: 0,
    /// none; 2 to 16].
    #[arg(
        long,
        value_name = "N",
        default_value_t = 0,
        hide_default_value = true,
        allow_hyphen_values = true
    )]
    riffle: usize,

    /// Every clip's length in seconds (a riffle of N leaves lasts 1 + (N - 1)/8 times as long)
    /// [default: 1; 0.001 to 100000].
    #[arg(long, value_name = "SECONDS", value_parser = parse_duration, allow_hyphen_values = true)]
    duration: Option<f64>,

    /// Quads across × along every leaf [default: 24x36; each 1 to 4096].
    #[arg(long, value_name = "COLSxROWS", value_parser = parse_grid, default_value = "24x36", hide_default_value = true, allow_hyphen_values = true)]
    grid: Grid,

    /// Page width × height, each a number with an optional unit mm, cm, m or in
    /// [default: 0.108x0.175, a paperback; each 1 mm to 10 m].
    #[arg(long, value_name = "WxH", value_parser = parse_size, allow_hyphen_values = true, conflicts_with = "paper")]
    size: Option<PageSize>,

    /// A named paper size, as for export (paperback, a4, a5, a6, b5, b6-jis, letter, legal,
    /// trade, digest, comic).
    #[arg(long, value_name = "NAME", value_parser = clap::builder::PossibleValuesParser::new(pagecurl::PAPERS.iter().map(|p| p.name)), hide_possible_values = true, ignore_case = true)]
    paper: Option<String>,

    /// Reading direction: ltr books start on the right-hand stack, rtl (manga) mirror the
    /// whole book and start on the left.
    #[arg(long, value_enum, default_value_t = DirectionArg::Ltr)]
    direction: DirectionArg,

    /// The paper's thickness: the leaves stack by it [default: 0.1 (mm); 0.001 to 10 mm].
    #[arg(long, value_name = "LENGTH", default_value = "0.1", hide_default_value = true, value_parser = parse_thickness, allow_hyphen_values = true)]
    thickness: f64,

    /// Where the book lies: flat on the ground or upright on a reading stand.
    #[arg(long, value_enum, default_value_t = OrientationArg::Flat)]
    orientation: OrientationArg,

    /// The turn's curves, the same for every leaf: default, flick, lazy or a keyframe file.
    #[arg(
        long,
        value_name = "NAME|FILE",
        default_value = "default",
        hide_default_value = true
    )]
    turn: String,

    /// The most playback error allowed at every instant of a turn, as for export
    /// [default: 1e-3; 1e-6 to 0.1].
    #[arg(long, value_name = "E", value_parser = parse_max_error, allow_hyphen_values = true)]
    max_error: Option<f64>,

    /// The most morph targets the leaf's keys may take [default: 240; 1 to 9999].
    #[arg(long, value_name = "N", value_parser = parse_targets, allow_hyphen_values = true)]
    max_targets: Option<usize>,

    /// A picture (-o NAME.png) shows this clip at this instant, seconds from its start
    /// [default: the turn of the first leaf not yet turned, half way through].
    #[arg(long, value_name = "CLIP[@SECONDS]")]
    show: Option<String>,

    /// A picture's camera: reader, above, below, spine or AZIMUTH,ELEVATION in degrees
    /// [default: reader].
    #[arg(long, value_name = "VIEW", default_value = "reader", hide_default_value = true, value_parser = pagecurl::preview::View::parse, allow_hyphen_values = true)]
    view: pagecurl::preview::View,

    /// A picture's size in pixels [default: 640x400; each 16 to 4096].
    #[arg(long, value_name = "WxH", value_parser = parse_cell, default_value = "640x400", hide_default_value = true)]
    cell: (u32, u32),

    /// Print nothing on success.
    #[arg(short, long)]
    quiet: bool,

    /// The book file these arguments came from, if any, and the options it set (long
    /// names) that the command line did not.
    #[arg(skip)]
    from_file: Option<(PathBuf, Vec<String>)>,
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

#[derive(Args)]
struct PreviewArgs {
    /// Output picture: NAME.png (a contact sheet, or with --animate an animated PNG) or
    /// NAME.apng (an animated PNG).
    #[arg(short, long, value_name = "PATH")]
    output: PathBuf,

    /// Where the camera looks from: reader (in front of the book, 40° up), above, below,
    /// spine (along the binding: the turn's profile), or AZIMUTH,ELEVATION in degrees
    /// [default: reader].
    #[arg(long, value_name = "VIEW", default_value = "reader", hide_default_value = true, value_parser = pagecurl::preview::View::parse, allow_hyphen_values = true)]
    view: pagecurl::preview::View,

    /// Pictures on the contact sheet, evenly spread over the turn [default: 9; 1 to 100].
    #[arg(long, value_name = "N", default_value_t = 9, hide_default_value = true)]
    shots: usize,

    /// Pictures per row of the contact sheet [default: as square as the shots allow].
    #[arg(long, value_name = "N")]
    columns: Option<usize>,

    /// Size of each picture in pixels [default: 320x240; each 16 to 4096].
    #[arg(long, value_name = "WxH", value_parser = parse_cell, default_value = "320x240", hide_default_value = true)]
    cell: (u32, u32),

    /// Write every frame as an animated PNG playing at --fps, instead of a contact sheet.
    #[arg(long)]
    animate: bool,

    /// Leave out the playback time printed on each picture of the contact sheet.
    #[arg(long)]
    no_labels: bool,

    #[command(flatten)]
    turn: TurnArgs,

    /// Print nothing on success.
    #[arg(short, long)]
    quiet: bool,
}

/// The options that shape a turn and its mesh, shared by `export` and `preview`.
#[derive(Args)]
struct TurnArgs {
    /// Exactly N evenly spaced frames, both ends included: glTF keys then sit there
    /// instead of where the turn needs them (OBJ sequences, point caches and animated
    /// previews always take evenly spaced frames) [default: 31 over one second; 2 to 10000].
    #[arg(long, value_name = "N", value_parser = parse_frames, allow_hyphen_values = true)]
    frames: Option<usize>,

    /// The rate of evenly spaced frames: frame k plays at k / FPS seconds. With --frames
    /// it sets the turn's length; alone, the frames over --duration [default: 30; 0.001 to
    /// 1000].
    #[arg(long, value_name = "FPS", value_parser = parse_fps, allow_hyphen_values = true)]
    fps: Option<f64>,

    /// The turn's length in seconds [default: 1, or (frames - 1) / fps when both are given;
    /// 0.001 to 100000].
    #[arg(long, value_name = "SECONDS", value_parser = parse_duration, allow_hyphen_values = true)]
    duration: Option<f64>,

    /// Quads across × along the page [default: 24x36; each 1 to 4096].
    #[arg(long, value_name = "COLSxROWS", value_parser = parse_grid, default_value = "24x36", hide_default_value = true, allow_hyphen_values = true)]
    grid: Grid,

    /// Page width × height, each a number with an optional unit mm, cm, m or in (metres
    /// when there is none; a unit after the pair alone applies to both): 0.108x0.175,
    /// 148x210mm, 6inx9in [default: 0.108x0.175, a paperback; each 1 mm to 10 m].
    #[arg(long, value_name = "WxH", value_parser = parse_size, allow_hyphen_values = true, conflicts_with = "paper")]
    size: Option<PageSize>,

    /// A named paper size (portrait, any case): paperback (108 × 175 mm), a4, a5, a6, b5, b6-jis,
    /// letter, legal, trade (6 × 9 in), digest (5.5 × 8.5 in), comic (6.625 × 10.25 in).
    #[arg(long, value_name = "NAME", value_parser = clap::builder::PossibleValuesParser::new(pagecurl::PAPERS.iter().map(|p| p.name)), hide_possible_values = true, ignore_case = true)]
    paper: Option<String>,

    /// Reading direction: ltr pages start on the right and land on the left; rtl (Arabic,
    /// Hebrew, manga) start on the left and land on the right.
    #[arg(long, value_enum, default_value_t = DirectionArg::Ltr)]
    direction: DirectionArg,

    /// Play the turn backwards (turning back a page).
    #[arg(long)]
    reverse: bool,

    /// Page thickness: millimetres, or a length with a unit (0.1mm, 100um, 1.5 mm). The
    /// page is a thin closed solid (two faces and a rim) that renders right everywhere; 0 is
    /// the bare sheet, two coincident single-sided faces, right only where back faces are
    /// culled [default: 0.1 (mm, common paper); 0, or 0.001 to 10 mm].
    #[arg(long, value_name = "LENGTH", default_value = "0.1", hide_default_value = true, value_parser = parse_thickness, allow_hyphen_values = true)]
    thickness: f64,

    /// Image printed on the front (PNG or JPEG): the side up at the start, reading the right
    /// way round as the page lies (ltr: its top-left at the top of the binding). Embedded in
    /// a .glb, copied beside other outputs.
    #[arg(long, value_name = "IMAGE")]
    front: Option<PathBuf>,

    /// Image printed on the back (PNG or JPEG): the side up after the turn, reading the
    /// right way round as the page lands (ltr: its top-left at the top of the outer edge).
    #[arg(long, value_name = "IMAGE")]
    back: Option<PathBuf>,

    /// How glTF playback blends between keys [default: cubic]. cubic: a smooth curve
    /// through the key shapes (CUBICSPLINE); linear: straight chords, along which the page's
    /// edges shrink; step: each key held until the next (evenly spaced frames). glTF output
    /// only: OBJ sequences and point caches hold frames, not playback.
    #[arg(long, value_enum)]
    interpolation: Option<InterpolationArg>,

    /// Where the book lies: flat on the ground (XZ plane, page facing +Y) or upright on a
    /// reading stand (XY plane, page facing +Z).
    #[arg(long, value_enum, default_value_t = OrientationArg::Flat)]
    orientation: OrientationArg,

    /// The turn's curves: a built-in turn (default, flick, lazy) or a keyframe file (.toml
    /// or .json; see fixtures/turn-example.toml) [default: default].
    #[arg(
        long,
        value_name = "NAME|FILE",
        default_value = "default",
        hide_default_value = true
    )]
    turn: String,
}

#[derive(Clone, Copy, ValueEnum)]
enum InterpolationArg {
    /// A smooth curve through the key shapes (glTF CUBICSPLINE).
    Cubic,
    /// Blend linearly between neighbouring keys (glTF LINEAR).
    Linear,
    /// Hold each frame until the next (glTF STEP).
    Step,
}

#[derive(Clone, Copy, ValueEnum)]
enum DirectionArg {
    /// Left to right: start on the right, land on the left.
    Ltr,
    /// Right to left: start on the left, land on the right.
    Rtl,
}

#[derive(Clone, Copy, ValueEnum)]
enum OrientationArg {
    /// On the ground: page (x, y, z) -> glTF (x, z, -y).
    Flat,
    /// On a reading stand: page (x, y, z) -> glTF (x, y, z).
    Upright,
}

/// Splits `AxB` (or `A×B`) into two parts.
fn split_pair(s: &str) -> Result<(&str, &str), String> {
    s.split_once(['x', 'X', '×'])
        .map(|(a, b)| (a.trim(), b.trim()))
        .ok_or_else(|| format!("expected two values separated by 'x', like 24x36 (got '{s}')"))
}

/// Parses a number for an option whose range is `range`, `kind` naming what it must be (`a
/// whole number`, `a number`): the range itself is checked where the value is used, with the
/// option's name.
fn parse_in<T: std::str::FromStr + std::fmt::Display>(
    s: &str,
    kind: &str,
    range: &std::ops::RangeInclusive<T>,
) -> Result<T, String> {
    s.trim().parse().map_err(|_| {
        format!(
            "must be {kind} from {} to {} (got '{s}')",
            range.start(),
            range.end()
        )
    })
}

fn parse_frames(s: &str) -> Result<usize, String> {
    parse_in(s, "a whole number", &limits::FRAMES)
}

fn parse_fps(s: &str) -> Result<f64, String> {
    parse_in(s, "a number", &limits::FPS)
}

fn parse_max_error(s: &str) -> Result<f64, String> {
    let range = &limits::MAX_ERROR;
    parse_in(s, "a number", range).map_err(|_| {
        format!(
            "must be a number from {:e} to {} (got '{s}')",
            range.start(),
            range.end()
        )
    })
}

fn parse_targets(s: &str) -> Result<usize, String> {
    parse_in(s, "a whole number", &limits::TARGETS)
}

fn parse_duration(s: &str) -> Result<f64, String> {
    let range = &limits::DURATION_S;
    s.trim().trim_end_matches('s').trim().parse().map_err(|_| {
        format!(
            "must be a number of seconds from {} to {} (got '{s}')",
            range.start(),
            range.end()
        )
    })
}

fn parse_grid(s: &str) -> Result<Grid, String> {
    let (a, b) = split_pair(s)?;
    let range = &limits::GRID_QUADS;
    let parse = |v: &str, what: &str| {
        v.parse::<u32>().map_err(|_| {
            format!(
                "{what} must be a whole number from {} to {} (got '{v}')",
                range.start(),
                range.end()
            )
        })
    };
    Ok(Grid {
        cols: parse(a, "columns")?,
        rows: parse(b, "rows")?,
    })
}

fn parse_size(s: &str) -> Result<PageSize, String> {
    PageSize::parse(s)
}

fn parse_thickness(s: &str) -> Result<f64, String> {
    let range = &limits::THICKNESS_M;
    pagecurl::page::parse_length(s, pagecurl::page::Unit::MILLIMETRE).ok_or_else(|| {
        format!(
            "must be a thickness from {} to {} mm: a number of millimetres, or with a unit mm, um, cm, m or in, like 0.1mm (got '{s}')",
            range.start() * 1e3,
            range.end() * 1e3
        )
    })
}

pub(crate) fn run() -> ExitCode {
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // The library would take another path than the one asked for; a command refuses instead,
    // as it refuses a bad option.
    if let Err(e) = pagecurl::kernel::requested() {
        say(format_args!("error: {e}"));
        return ExitCode::from(EXIT_USAGE);
    }
    match cli.command {
        Command::Export(args) => export(args),
        Command::Preview(args) => preview(args),
        Command::Book(args) => match with_book_file(args, matches.subcommand_matches("book")) {
            Ok(args) => book(args),
            Err(code) => code,
        },
        Command::Inspect {
            file,
            json,
            allow_outside,
        } => inspect(&file, json, allow_outside),
        Command::Shader(args) => shader(&args),
        Command::Curves { turn, json } => curves(&turn, json),
    }
}

fn export(args: ExportArgs) -> ExitCode {
    let playback_only = [
        ("interpolation", args.turn.interpolation.is_some()),
        ("max-error", args.max_error.is_some()),
        ("max-targets", args.max_targets.is_some()),
    ];
    if let Ok(format) = Format::from_path(&args.output)
        && !format.plays()
        && let Some((option, _)) = playback_only.iter().find(|o| o.1)
    {
        return report(&Error::InvalidOption {
            option,
            message: format!(
                "applies to glTF output only (.glb, .gltf); a .{} export holds evenly spaced frames, not playback",
                format.name()
            ),
        });
    }
    let options = match args.options() {
        Ok(options) => options,
        Err(e) => return report(&e),
    };
    let progress = Progress::new(!args.quiet);
    let report_progress = |done: u64, total: u64| progress.update(done, total);
    let control = Control {
        progress: Some(&report_progress),
        cancel: Some(interrupt_flag()),
    };
    let result =
        pagecurl::export_with(&args.output, &options, &control).map_err(|e| args.turn.name_the_file(e));
    progress.finish();
    match result {
        Ok(summary) => {
            if args.quiet {
                return ExitCode::SUCCESS;
            }
            let output = args.output.display().to_string();
            let m = &summary.metrics;
            // The same names as `inspect` gives them: the paper (mid-surface) and the faces of
            // a thick page, or the edges of a bare sheet, whose faces are its paper.
            let edges = if options.thickness > 0.0 {
                format!(
                    "paper edge error {}, face edge error {}",
                    short_sci(m.max_edge_error),
                    short_sci(m.max_face_edge_error)
                )
            } else {
                format!("edge error {}", short_sci(m.max_edge_error))
            };
            let counts = match summary.playback {
                Some(_) => format!("{} keys ({} morph targets)", summary.frames, summary.frames - 1),
                None => format!("{} frames", summary.frames),
            };
            // A compressed file's figures are measured on its positions as a reader decodes them.
            let decoded = if options.compress { ", as decoded" } else { "" };
            let playback = summary.playback.map_or(String::new(), |p| {
                format!(
                    "; in playback ({}, at {} Hz and between keys{decoded}): paper stretch {}, position error {} page heights",
                    options.interpolation.name(),
                    pagecurl::playback::RATE_HZ,
                    short_sci(p.stretch),
                    short_sci(p.position)
                )
            });
            let line = format!(
                "wrote {} ({}): {counts}, {} vertices, {} bytes; at keyframes{decoded}: {edges}, lowest point {} m{playback}\n",
                printable(&output),
                summary.format.name(),
                summary.vertices,
                summary.bytes,
                short_sci(m.min_height),
            );
            let context = format!("wrote {}, but cannot write the summary", printable(&output));
            match write_stdout(&line, &context) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => report(&e),
    }
}

impl ExportArgs {
    /// The library's options these arguments give: [`TurnArgs::options`] and where glTF
    /// keys go.
    fn options(&self) -> Result<Options, Error> {
        let mut options = self.turn.options()?;
        options.compress = self.compress;
        let even = self.turn.frames.is_some() || self.turn.fps.is_some();
        let fit = [
            ("max-error", self.max_error.is_some()),
            ("max-targets", self.max_targets.is_some()),
        ];
        if let Some((option, _)) = fit.iter().find(|o| o.1) {
            let clash = if even {
                Some(
                    "--frames and --fps ask for evenly spaced keys; it places keys where the turn needs them: give one or the other",
                )
            } else if options.interpolation == Interpolation::Step {
                Some(
                    "step interpolation holds each key until the next, so it cannot follow the turn between keys and takes evenly spaced frames (--frames); use cubic or linear to place keys",
                )
            } else {
                None
            };
            if let Some(message) = clash {
                return Err(Error::InvalidOption {
                    option,
                    message: message.into(),
                });
            }
        }
        options.keys = if even {
            pagecurl::Keys::Even
        } else {
            let Keys::Fit {
                max_error,
                max_targets,
            } = Keys::default()
            else {
                unreachable!("keys are placed by default")
            };
            Keys::Fit {
                max_error: self.max_error.or(max_error),
                max_targets: self.max_targets.unwrap_or(max_targets),
            }
        };
        Ok(options)
    }
}

fn direction(arg: DirectionArg) -> pagecurl::Direction {
    match arg {
        DirectionArg::Ltr => pagecurl::Direction::Ltr,
        DirectionArg::Rtl => pagecurl::Direction::Rtl,
    }
}

fn orientation(arg: OrientationArg) -> Orientation {
    match arg {
        OrientationArg::Flat => Orientation::Flat,
        OrientationArg::Upright => Orientation::Upright,
    }
}

fn shader(args: &ShaderArgs) -> ExitCode {
    use pagecurl::shader::Language;
    let language = match args.lang {
        LangArg::Wgsl => Language::Wgsl,
        LangArg::Glsl => Language::Glsl,
        LangArg::Hlsl => Language::Hlsl,
    };
    let placement = pagecurl::Placement {
        orientation: orientation(args.orientation),
        direction: direction(args.direction),
        thickness: args.thickness,
    };
    let Some(output) = &args.output else {
        return match pagecurl::shader::source(language, placement) {
            Ok(text) => match write_stdout(&text, "cannot write the shader") {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            },
            Err(e) => report(&e),
        };
    };
    match pagecurl::shader::write(output, language, placement) {
        Ok(bytes) => {
            if args.quiet {
                return ExitCode::SUCCESS;
            }
            let output = output.display().to_string();
            let output = printable(&output);
            let line = format!("wrote {output} ({language}): {bytes} bytes\n");
            match write_stdout(&line, &format!("wrote {output}, but cannot write the summary")) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => report(&e),
    }
}

fn curves(turn: &str, json: bool) -> ExitCode {
    let curves = match Turn::from_arg(turn) {
        Ok(turn) => turn.curves(),
        Err(e) => return report(&e),
    };
    let text = if json {
        match serde_json::to_string_pretty(&curves) {
            Ok(text) => pagecurl::input::printable_json(&text).into_owned() + "\n",
            Err(e) => {
                say(format_args!("error: cannot write the curves as JSON: {e}"));
                return ExitCode::from(1);
            }
        }
    } else {
        curves_text(&curves)
    };
    match write_stdout(&text, "cannot write the curves") {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

/// The curves as a table.
fn curves_text(curves: &pagecurl::turn::Curves) -> String {
    use pagecurl::turn::CurvesKind;
    let name = printable(&curves.turn);
    match &curves.kind {
        CurvesKind::BuiltIn { built_in: k } => format!(
            "turn {name}: built in (pagecurl::turn::DefaultTurn) with lead {}, curl {}, apex_far {} and apex_near {} page heights\n",
            k.lead, k.curl, k.apex_far, k.apex_near
        ),
        CurvesKind::Keyframes { keys, slopes } => {
            let mut text = format!(
                "turn {name}: {} keys joined by monotone cubics (slopes per unit of t)\n{:>8} {:>11} {:>11} {:>9} {:>11} {:>12} {:>11}\n",
                keys.t.len(),
                "t",
                "theta_deg",
                "slope",
                "apex",
                "slope",
                "rotation_deg",
                "slope"
            );
            for k in 0..keys.t.len() {
                text += &format!(
                    "{:>8.4} {:>11.4} {:>11.4} {:>9.4} {:>11.4} {:>12.4} {:>11.4}\n",
                    keys.t[k],
                    keys.theta_deg[k],
                    slopes.theta_deg[k],
                    keys.apex[k],
                    slopes.apex[k],
                    keys.rotation_deg[k],
                    slopes.rotation_deg[k]
                );
            }
            text
        }
        _ => format!("turn {name}\n"),
    }
}

impl TurnArgs {
    /// Evenly spaced frames and their rate, from --frames, --fps and --duration: any two
    /// set the third; alone, --duration defaults to one second and --fps to 30.
    fn timing(&self) -> Result<(usize, f64), Error> {
        let (frames, fps, duration) = (self.frames, self.fps, self.duration);
        // A count, rate or length out of range is named as given, before anything is
        // worked out from it.
        let duration_range = &limits::DURATION_S;
        if let Some(d) = duration
            && !(d.is_finite() && duration_range.contains(&d))
        {
            return Err(Error::InvalidOption {
                option: "duration",
                message: format!(
                    "must be a number of seconds from {} to {} (got {d})",
                    duration_range.start(),
                    duration_range.end()
                ),
            });
        }
        let (frames_range, fps_range) = (&limits::FRAMES, &limits::FPS);
        if let Some(n) = frames
            && !frames_range.contains(&n)
        {
            return Err(Error::InvalidOption {
                option: "frames",
                message: format!(
                    "must be {} to {} (got {n})",
                    frames_range.start(),
                    frames_range.end()
                ),
            });
        }
        if let Some(f) = fps
            && !(f.is_finite() && fps_range.contains(&f))
        {
            return Err(Error::InvalidOption {
                option: "fps",
                message: format!("must be {} to {} (got {f})", fps_range.start(), fps_range.end()),
            });
        }

        let per_second = |n: usize, d: f64| (n - 1) as f64 / d;
        let (n, f) = match (frames, fps, duration) {
            (Some(n), Some(f), Some(d)) => {
                if ((n - 1) as f64 / f - d).abs() > 1e-9 * d {
                    return Err(Error::InvalidOption {
                        option: "duration",
                        message: format!(
                            "{n} frames at {f} fps last {} s, not {d} s: give two of --frames, --fps and --duration",
                            (n - 1) as f64 / f
                        ),
                    });
                }
                (n, f)
            }
            (Some(n), Some(f), None) => (n, f),
            (Some(n), None, d) => (n, per_second(n, d.unwrap_or(1.0))),
            (None, Some(f), d) => {
                let d = d.unwrap_or(1.0);
                let whole = (f * d).round();
                if (f * d - whole).abs() > 1e-6 * whole.max(1.0) || whole < 1.0 {
                    return Err(Error::InvalidOption {
                        option: "fps",
                        message: format!(
                            "{f} fps over {d} s is not a whole number of frames ({}): give --frames N, or a --duration it divides",
                            f * d
                        ),
                    });
                }
                (whole as usize + 1, f)
            }
            (None, None, d) => {
                let d = d.unwrap_or(1.0);
                let n = ((30.0 * d).round() as usize).max(1) + 1;
                (n, per_second(n, d))
            }
        };
        if !limits::FRAMES.contains(&n) {
            return Err(Error::InvalidOption {
                option: "duration",
                message: format!(
                    "{} s at {f} fps is {n} frames: must be {} to {}",
                    (n - 1) as f64 / f,
                    limits::FRAMES.start(),
                    limits::FRAMES.end()
                ),
            });
        }
        if !limits::FPS.contains(&f) {
            return Err(Error::InvalidOption {
                option: if fps.is_some() { "fps" } else { "duration" },
                message: format!(
                    "{n} frames over {} s are {f} frames a second: must be {} to {}",
                    (n - 1) as f64 / f,
                    limits::FPS.start(),
                    limits::FPS.end()
                ),
            });
        }
        Ok((n, f))
    }

    /// The library's options these arguments give.
    fn options(&self) -> Result<Options, Error> {
        let (frames, fps) = self.timing()?;
        let turn = pagecurl::Turn::from_arg(&self.turn)?;
        let size = match (&self.size, &self.paper) {
            (Some(size), _) => *size,
            (None, Some(name)) => PageSize::paper(name).expect("clap checked the name"),
            (None, None) => PageSize::default(),
        };
        Ok(Options {
            turn,
            direction: direction(self.direction),
            reverse: self.reverse,
            thickness: self.thickness,
            front_image: self.front.clone(),
            back_image: self.back.clone(),
            compress: false,
            size,
            grid: self.grid,
            frames,
            fps,
            keys: Keys::Even,
            interpolation: match self.interpolation.unwrap_or(InterpolationArg::Cubic) {
                InterpolationArg::Cubic => Interpolation::Cubic,
                InterpolationArg::Linear => Interpolation::Linear,
                InterpolationArg::Step => Interpolation::Step,
            },
            orientation: orientation(self.orientation),
        })
    }

    /// A keyframe file that breaks a rule: the error names the file.
    fn name_the_file(&self, e: Error) -> Error {
        match e {
            Error::Turn(violation) if Turn::built_in(&self.turn).is_none() => Error::InvalidInput {
                path: PathBuf::from(&self.turn),
                message: format!("invalid turn: {violation}"),
            },
            e => e,
        }
    }
}

fn parse_leaves(s: &str) -> Result<usize, String> {
    let range = &limits::BOOK_LEAVES;
    s.trim().parse().map_err(|_| {
        format!(
            "must be a whole number of leaves from {} to {} (got '{s}')",
            range.start(),
            range.end()
        )
    })
}

fn parse_board(s: &str) -> Result<f64, String> {
    pagecurl::page::parse_length(s, pagecurl::page::Unit::MILLIMETRE).ok_or_else(|| {
        format!(
            "must be a length: a number of millimetres, or with a unit mm, um, cm, m or in, like 2mm (got '{s}')"
        )
    })
}

impl BookArgs {
    /// The library's book these arguments give.
    fn book(&self) -> Result<pagecurl::Book, Error> {
        let mut images = Vec::new();
        for path in &self.page_images {
            if path.is_dir() {
                images.extend(pagecurl::book::images_in(path)?);
            } else {
                images.push(path.clone());
            }
        }
        let pages = match self.leaves {
            Some(n) => pagecurl::Pages::Plain(n),
            None if images.is_empty() => pagecurl::Pages::Plain(20),
            None => pagecurl::Pages::Images(images),
        };
        let size = match (&self.size, &self.paper) {
            (Some(size), _) => *size,
            (None, Some(name)) => PageSize::paper(name).expect("clap checked the name"),
            (None, None) => PageSize::default(),
        };
        let defaults = pagecurl::Book::default();
        // The rest is the test hooks' field, with the `test-hooks` feature.
        #[allow(clippy::needless_update)]
        Ok(pagecurl::Book {
            pages,
            cover: match self.cover {
                CoverArg::Hard => pagecurl::Cover::Hard,
                CoverArg::Soft => pagecurl::Cover::Soft,
                CoverArg::None => pagecurl::Cover::None,
            },
            board_thickness: self.board,
            margin: self.margin,
            cover_images: pagecurl::CoverImages {
                front: self.front_cover.clone(),
                inside_front: self.inside_front_cover.clone(),
                inside_back: self.inside_back_cover.clone(),
                back: self.back_cover.clone(),
            },
            open_at: self.open_at,
            riffle: self.riffle,
            size,
            grid: self.grid,
            thickness: self.thickness,
            turn: pagecurl::Turn::from_arg(&self.turn)?,
            direction: match self.direction {
                DirectionArg::Ltr => pagecurl::Direction::Ltr,
                DirectionArg::Rtl => pagecurl::Direction::Rtl,
            },
            orientation: match self.orientation {
                OrientationArg::Flat => Orientation::Flat,
                OrientationArg::Upright => Orientation::Upright,
            },
            duration: self.duration.unwrap_or(defaults.duration),
            max_error: self.max_error,
            max_targets: self.max_targets.unwrap_or(defaults.max_targets),
            ..defaults
        })
    }
}

/// A book file among the pages (`pagecurl book -o book.glb mybook.toml`) stands for the
/// options and pages it lists (see [`pagecurl::book::book_file_arguments`]): they are parsed
/// as if given on the command line, and what the command line itself gives (`matches`) takes
/// their place.
fn with_book_file(args: BookArgs, matches: Option<&ArgMatches>) -> Result<BookArgs, ExitCode> {
    let Some(file) = args
        .page_images
        .iter()
        .find(|p| pagecurl::book::is_book_file(p))
        .cloned()
    else {
        return Ok(args);
    };
    let shown = file.display().to_string();
    if args.page_images.len() > 1 {
        say(format_args!(
            "error: PAGES: a book file ({}) lists the pages itself: give it alone, without other pages or folders",
            printable(&shown)
        ));
        return Err(ExitCode::from(EXIT_USAGE));
    }
    let listed = pagecurl::book::book_file_arguments(&file).map_err(|e| report(&e))?;
    let mut argv: Vec<std::ffi::OsString> = vec!["pagecurl".into(), "book".into(), "-o".into()];
    argv.push(args.output.clone().into_os_string());
    argv.extend(listed.iter().cloned());
    let mut book = match Cli::try_parse_from(&argv) {
        Ok(Cli {
            command: Command::Book(book),
        }) => book,
        Ok(_) => unreachable!("parsed as pagecurl book"),
        Err(e) => {
            // clap's message for the option, without its usage lines: the option is the
            // file's key of the same name.
            let rendered = e.render().to_string();
            let first = rendered.lines().next().unwrap_or_default();
            let message = first.strip_prefix("error: ").unwrap_or(first);
            say(format_args!("error: {}: {message}", printable(&shown)));
            return Err(ExitCode::from(EXIT_INPUT));
        }
    };
    let given = |id: &str| matches.and_then(|m| m.value_source(id)) == Some(ValueSource::CommandLine);
    // The options the file set (their long names), for messages about their values.
    let file_only: Vec<String> = listed
        .iter()
        .filter_map(|a| a.to_str()?.strip_prefix("--").map(str::to_owned))
        .filter(|long| !long.is_empty())
        .filter(|long| {
            let id = if long == "pages" {
                "leaves".to_owned()
            } else {
                long.replace('-', "_")
            };
            !given(&id)
        })
        .collect();
    macro_rules! given {
        ($($field:ident),*) => {
            $(if given(stringify!($field)) {
                book.$field = args.$field.clone();
            })*
        };
    }
    given!(
        cover,
        board,
        margin,
        front_cover,
        inside_front_cover,
        inside_back_cover,
        back_cover,
        open_at,
        riffle,
        duration,
        grid,
        direction,
        thickness,
        orientation,
        turn,
        max_error,
        max_targets
    );
    // Options that go together are taken together.
    if given("leaves") {
        (book.leaves, book.page_images) = (args.leaves, Vec::new());
    }
    if given("size") || given("paper") {
        (book.size, book.paper) = (args.size, args.paper.clone());
    }
    // What is not book content comes from the command line alone.
    (book.show, book.view, book.cell, book.quiet) = (args.show, args.view, args.cell, args.quiet);
    book.from_file = Some((file, file_only));
    Ok(book)
}

/// Reports `e` as [`report`] does, but for a value a book file gave: then the file is named
/// before the option, and the file is the invalid input.
fn report_book(e: &Error, args: &BookArgs) -> ExitCode {
    if let (Error::InvalidOption { option, message }, Some((file, set))) = (e, &args.from_file)
        && set.iter().any(|s| s == option)
    {
        let file = file.display().to_string();
        say(format_args!(
            "error: {}: --{option}: {}",
            printable(&file),
            printable(message)
        ));
        return ExitCode::from(EXIT_INPUT);
    }
    report(e)
}

fn book(args: BookArgs) -> ExitCode {
    let book = match args.book() {
        Ok(book) => book,
        Err(e) => return report_book(&e, &args),
    };
    let control = Control {
        progress: None,
        cancel: Some(interrupt_flag()),
    };
    let is_png = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        return picture(&args, &book);
    }
    let name_the_file = |e: Error| match e {
        Error::Turn(violation) if Turn::built_in(&args.turn).is_none() => Error::InvalidInput {
            path: PathBuf::from(&args.turn),
            message: format!("invalid turn: {violation}"),
        },
        e => e,
    };
    match pagecurl::export_book_with(&args.output, &book, &control).map_err(name_the_file) {
        Ok(s) => {
            if args.quiet {
                return ExitCode::SUCCESS;
            }
            let output = args.output.display().to_string();
            let cover = match book.cover {
                pagecurl::Cover::None => String::new(),
                c => format!(" in {} covers", c.name()),
            };
            let riffle = s.riffle_gap.map_or(String::new(), |g| {
                format!(
                    "; riffle of {} leaves, their mid-surfaces at least {} m apart ({:.3} × the paper)",
                    book.riffle,
                    short_sci(g),
                    g / book.thickness
                )
            });
            let line = format!(
                "wrote {} ({}): {} leaves ({} pages){cover}, {} clips, {} keys ({} morph targets, shared by every leaf), {} vertices a leaf, {} bytes; at keyframes: paper edge error {}, face edge error {}; in playback (cubic, at {} Hz and between keys): paper stretch {}, position error {} page heights; leaves overlap by {} m{riffle}\n",
                printable(&output),
                s.format.name(),
                s.leaves,
                s.pages,
                s.clips.len(),
                s.keys,
                s.targets,
                s.vertices,
                s.bytes,
                short_sci(s.metrics.max_edge_error),
                short_sci(s.metrics.max_face_edge_error),
                pagecurl::playback::RATE_HZ,
                short_sci(s.playback.stretch),
                short_sci(s.playback.position),
                short_sci(s.overlap),
            );
            let context = format!("wrote {}, but cannot write the summary", printable(&output));
            match write_stdout(&line, &context) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => report_book(&e, &args),
    }
}

/// `pagecurl book -o NAME.png`: a picture of the book.
fn picture(args: &BookArgs, book: &pagecurl::Book) -> ExitCode {
    let (clip, time) = match args.show.as_deref().map(|s| s.split_once('@').unwrap_or((s, ""))) {
        None => (None, None),
        Some((clip, "")) => (Some(clip.to_owned()), None),
        Some((clip, time)) => match time.trim_end_matches('s').parse::<f64>() {
            Ok(t) => (Some(clip.to_owned()), Some(t)),
            Err(_) => {
                return report(&Error::InvalidOption {
                    option: "show",
                    message: format!(
                        "expected CLIP or CLIP@SECONDS, like turn_0001@0.5 (got '{}')",
                        printable(args.show.as_deref().unwrap_or(""))
                    ),
                });
            }
        },
    };
    let picture = pagecurl::book::BookPicture {
        clip,
        time,
        view: args.view,
        cell: args.cell,
    };
    match pagecurl::book::picture_book(&args.output, book, &picture) {
        Ok(bytes) => {
            if args.quiet {
                return ExitCode::SUCCESS;
            }
            let output = args.output.display().to_string();
            let line = format!(
                "wrote {}: a picture of the book, {} × {} pixels, {bytes} bytes\n",
                printable(&output),
                args.cell.0,
                args.cell.1
            );
            match write_stdout(
                &line,
                &format!("wrote {}, but cannot write the summary", printable(&output)),
            ) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => report(&e),
    }
}

fn preview(args: PreviewArgs) -> ExitCode {
    let options = match args.turn.options() {
        Ok(options) => options,
        Err(e) => return report(&e),
    };
    let preview = pagecurl::preview::Preview {
        view: args.view,
        cell: args.cell,
        shots: args.shots,
        columns: args.columns,
        animate: args.animate,
        labels: !args.no_labels,
    };
    match pagecurl::preview::preview(&args.output, &options, &preview) {
        Ok(summary) => {
            if args.quiet {
                return ExitCode::SUCCESS;
            }
            let output = args.output.display().to_string();
            let output = printable(&output);
            let line = format!(
                "wrote {output}: {} {}, {} × {} pixels, {} bytes\n",
                summary.pictures,
                if summary.animated {
                    "frames (animated PNG)"
                } else {
                    "pictures (contact sheet)"
                },
                summary.size.0,
                summary.size.1,
                summary.bytes
            );
            match write_stdout(&line, &format!("wrote {output}, but cannot write the summary")) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => report(&args.turn.name_the_file(e)),
    }
}

/// A figure in scientific notation with three significant digits (`1.52e-4`), 0 as `0`.
fn short_sci(x: f64) -> String {
    if x == 0.0 { "0".into() } else { format!("{x:.2e}") }
}

fn parse_cell(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = split_pair(s)?;
    let side = &limits::PREVIEW_SIDE;
    let parse = |v: &str, what: &str| {
        v.trim_end_matches("px").parse::<u32>().map_err(|_| {
            format!(
                "{what} must be a whole number of pixels from {} to {} (got '{v}')",
                side.start(),
                side.end()
            )
        })
    };
    Ok((parse(w, "width")?, parse(h, "height")?))
}

fn inspect(file: &std::path::Path, json: bool, allow_outside: bool) -> ExitCode {
    // Inspecting writes no file: an interrupt may end it at once, with the status the help
    // gives.
    exit_on_interrupt();
    let options = pagecurl::inspect::InspectOptions { allow_outside };
    match pagecurl::inspect::inspect_with(file, &options) {
        Ok(report) => {
            let text = if json {
                // Serialising plain numbers and strings cannot fail; should it, say so.
                match serde_json::to_string_pretty(&report) {
                    Ok(text) => pagecurl::input::printable_json(&text).into_owned() + "\n",
                    Err(e) => {
                        say(format_args!("error: cannot write the report as JSON: {e}"));
                        return ExitCode::from(1);
                    }
                }
            } else {
                report.to_string()
            };
            match write_stdout(&text, "cannot write the report") {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => report(&e),
    }
}

/// Writes `text` to standard output. A closed pipe ends the program quietly with
/// [`EXIT_BROKEN_PIPE`]; any other failure (a full disk) is reported on stderr, after
/// `context`, and gives [`EXIT_IO`].
fn write_stdout(text: &str, context: &str) -> Result<(), ExitCode> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ExitCode::from(EXIT_BROKEN_PIPE)),
        Err(e) => {
            say(format_args!("error: {context} to standard output: {e}"));
            Err(ExitCode::from(EXIT_IO))
        }
    }
}

/// Writes one line to stderr. Should stderr itself fail there is nowhere left to report it,
/// so the failure is ignored (where `eprintln!` would panic).
fn say(message: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "{message}");
}

/// Ctrl-C, SIGTERM or SIGHUP end the program at once with [`EXIT_INTERRUPTED`].
fn exit_on_interrupt() {
    // Without a handler the signal's default action ends the program all the same, only
    // with another status.
    let _ = ctrlc::set_handler(|| std::process::exit(i32::from(EXIT_INTERRUPTED)));
}

/// A flag raised by Ctrl-C, SIGTERM or SIGHUP, so an export can stop cleanly and remove its
/// temporary files.
fn interrupt_flag() -> &'static AtomicBool {
    static FLAG: OnceLock<&'static AtomicBool> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        // Without a handler the default action (exit at once) applies, which is still safe:
        // temporary files never replace the output.
        // A second signal means "now": exit at once.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::Relaxed) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
        });
        flag
    })
}

/// A progress bar on stderr for work that takes more than a moment, only on a terminal.
struct Progress {
    enabled: bool,
    start: Instant,
    bar: Mutex<Option<indicatif::ProgressBar>>,
}

impl Progress {
    fn new(enabled: bool) -> Progress {
        Progress {
            enabled: enabled && std::io::IsTerminal::is_terminal(&std::io::stderr()),
            start: Instant::now(),
            bar: Mutex::new(None),
        }
    }

    fn update(&self, done: u64, total: u64) {
        if !self.enabled || self.start.elapsed() < PROGRESS_AFTER {
            return;
        }
        let mut bar = self.bar.lock().unwrap_or_else(|e| e.into_inner());
        let bar = bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::new(total);
            let style =
                indicatif::ProgressStyle::with_template("{elapsed:>4} [{bar:40}] {percent:>3}%  eta {eta}")
                    .expect("progress template")
                    .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        bar.set_position(done);
    }

    fn finish(&self) {
        if let Some(bar) = self.bar.lock().unwrap_or_else(|e| e.into_inner()).take() {
            bar.finish_and_clear();
        }
    }
}

/// Prints `e` on stderr, naming the option where there is one, and returns its exit status.
/// Messages quote names, fields and paths from files: control characters in them are
/// escaped ([`printable`]), so that nothing read from a file reaches the terminal as is.
fn report(e: &Error) -> ExitCode {
    let code = match e {
        Error::InvalidOption { option, message } => {
            say(format_args!("error: --{option}: {}", printable(message)));
            return ExitCode::from(EXIT_USAGE);
        }
        Error::UnknownFormat { .. } | Error::TooLarge { .. } | Error::MemoryBudget { .. } => EXIT_USAGE,
        Error::Turn(_) | Error::Keyframes { .. } | Error::InvalidInput { .. } | Error::Inspect { .. } => {
            EXIT_INPUT
        }
        Error::Io { .. } | Error::OutputFolder { .. } => EXIT_IO,
        Error::Cancelled => EXIT_INTERRUPTED,
        _ => 1,
    };
    say(format_args!("error: {}", printable(&e.to_string())));
    ExitCode::from(code)
}
