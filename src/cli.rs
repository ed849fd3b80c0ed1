//! Argument parsing and error reporting for the `pagecurl` binary.

use clap::{Args, Parser, Subcommand, ValueEnum};
use pagecurl::{Control, Error, Format, Grid, Interpolation, Options, Orientation, PageSize, Turn, limits};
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

const EXIT_CODES: &str = "Exit status: 0 success, 2 usage error (bad option or combination), \
3 invalid input, 4 I/O error (cannot read or write a file), 130 interrupted. \
A failed or interrupted export leaves existing files as they were.";

/// Long work shows a progress bar on a terminal once it has run this long.
const PROGRESS_AFTER: Duration = Duration::from_millis(500);

#[derive(Parser)]
#[command(name = "pagecurl", version, about = "Page-turn animations for 3D books, exported as animated glTF 2.0 or OBJ sequences.", after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Export a page turn. The format comes from the output's extension.
    #[command(after_help = EXIT_CODES)]
    Export(ExportArgs),
    /// Inspect an animated mesh: a .glb/.gltf with morph targets, an OBJ sequence (give any
    /// of its frames) or a point cache (.pc2, .mdd); frames, vertices, triangles and, per
    /// frame, edge-length error against the first frame, lowest point and normal length error.
    #[command(after_help = EXIT_CODES)]
    Inspect {
        /// The file to inspect.
        #[arg(value_name = "FILE")]
        file: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Measure the kernel and the exporters (the figures of BENCHMARKS.md) and print a
    /// report in Markdown.
    Bench(BenchArgs),
    /// Export quietly and print the process's peak resident memory in KiB (used by `bench`).
    #[command(hide = true)]
    BenchExport {
        #[arg(short, long)]
        output: PathBuf,
        #[arg(long, default_value_t = 31)]
        frames: usize,
    },
}

#[derive(Args)]
struct BenchArgs {
    /// Small sizes and one round, to check that every benchmark runs (for CI).
    #[arg(long)]
    quick: bool,
    /// Folder for the benchmark's files [default: a new temporary folder in the system's
    /// temporary directory]. Disk speed matters: pick the disk you export to.
    #[arg(long, value_name = "DIR")]
    dir: Option<PathBuf>,
    /// Run only these sections (comma-separated) [default: all].
    #[arg(long, value_name = "SECTIONS", value_delimiter = ',', value_parser = clap::builder::PossibleValuesParser::new(crate::bench::SECTIONS))]
    only: Vec<String>,
}

#[derive(Args)]
struct ExportArgs {
    /// Output file: NAME.glb, NAME.gltf (+ NAME.bin), NAME.obj (writes NAME_0001.obj … with
    /// NAME.mtl and NAME.json), or a point cache NAME.pc2 or NAME.mdd (with a base NAME.obj,
    /// NAME.mtl and NAME.json).
    #[arg(short, long, value_name = "PATH")]
    output: PathBuf,

    /// Frames sampled, both ends included [default: 31; 2 to 10000].
    #[arg(long, value_name = "N", default_value = "31", hide_default_value = true, value_parser = parse_frames, allow_hyphen_values = true)]
    frames: usize,

    /// Playback rate in frames per second; frame k plays at k / FPS seconds
    /// [default: 30; 0.001 to 1000].
    #[arg(long, value_name = "FPS", default_value = "30", hide_default_value = true, value_parser = parse_fps, allow_hyphen_values = true)]
    fps: f64,

    /// Quads across × along the page [default: 24x36; each 1 to 4096].
    #[arg(long, value_name = "COLSxROWS", value_parser = parse_grid, default_value = "24x36", hide_default_value = true, allow_hyphen_values = true)]
    grid: Grid,

    /// Page width × height, each a number with an optional unit mm, cm, m or in (metres
    /// when there is none): 0.108x0.175, 148mmx210mm, 6inx9in [default: 0.108x0.175, a
    /// paperback; each 1 mm to 10 m].
    #[arg(long, value_name = "WxH", value_parser = parse_size, allow_hyphen_values = true, conflicts_with = "paper")]
    size: Option<PageSize>,

    /// A named paper size (portrait): paperback (108 × 175 mm), a4, a5, a6, b5, b6-jis,
    /// letter, legal, trade (6 × 9 in), digest (5.5 × 8.5 in), comic (6.625 × 10.25 in).
    #[arg(long, value_name = "NAME", value_parser = clap::builder::PossibleValuesParser::new(pagecurl::PAPERS.iter().map(|p| p.name)), hide_possible_values = true)]
    paper: Option<String>,

    /// Reading direction: ltr pages start on the right and land on the left; rtl (Arabic,
    /// Hebrew, manga) start on the left and land on the right.
    #[arg(long, value_enum, default_value_t = DirectionArg::Ltr)]
    direction: DirectionArg,

    /// Play the turn backwards (turning back a page).
    #[arg(long)]
    reverse: bool,

    /// Page thickness in millimetres: above 0, the page gets two faces offset from its
    /// mid-surface and a closed rim, like card or a board book [default: 0; 0 to 10].
    #[arg(long, value_name = "MM", default_value = "0", hide_default_value = true, value_parser = parse_thickness, allow_hyphen_values = true)]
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

    /// How glTF playback blends between frames [default: linear]. glTF output only: OBJ
    /// sequences and point caches hold frames, not playback.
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

    /// Print nothing on success and show no progress bar (errors still go to stderr).
    #[arg(short, long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum InterpolationArg {
    /// Blend linearly between neighbouring frames (glTF LINEAR).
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

fn parse_frames(s: &str) -> Result<usize, String> {
    let range = &limits::FRAMES;
    s.trim().parse().map_err(|_| {
        format!(
            "must be a whole number from {} to {} (got '{s}')",
            range.start(),
            range.end()
        )
    })
}

fn parse_fps(s: &str) -> Result<f64, String> {
    let range = &limits::FPS;
    s.trim().parse().map_err(|_| {
        format!(
            "must be a number from {} to {} (got '{s}')",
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
    s.trim().parse::<f64>().map(|mm| mm / 1000.0).map_err(|_| {
        format!(
            "must be a number of millimetres from {} to {} (got '{s}')",
            range.start() * 1e3,
            range.end() * 1e3
        )
    })
}

pub(crate) fn run() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Export(args) => export(args),
        Command::Bench(args) => bench(args),
        Command::Inspect { file, json } => inspect(&file, json),
        Command::BenchExport { output, frames } => {
            match crate::bench::export_and_report_peak(&output, frames) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(EXIT_IO)
                }
            }
        }
    }
}

fn export(args: ExportArgs) -> ExitCode {
    if let (Ok(format), Some(_)) = (Format::from_path(&args.output), args.interpolation) {
        if !format.plays() {
            return report(&Error::InvalidOption {
                option: "interpolation",
                message: format!(
                    "applies to glTF output only (.glb, .gltf); a .{} export holds frames, not playback",
                    format.name()
                ),
            });
        }
    }
    let turn = match pagecurl::Turn::from_arg(&args.turn) {
        Ok(turn) => turn,
        Err(e) => return report(&e),
    };
    let size = match (&args.size, &args.paper) {
        (Some(size), _) => *size,
        (None, Some(name)) => PageSize::paper(name).expect("clap checked the name"),
        (None, None) => PageSize::default(),
    };
    let options = Options {
        turn,
        direction: match args.direction {
            DirectionArg::Ltr => pagecurl::Direction::Ltr,
            DirectionArg::Rtl => pagecurl::Direction::Rtl,
        },
        reverse: args.reverse,
        thickness: args.thickness,
        front_image: args.front.clone(),
        back_image: args.back.clone(),
        size,
        grid: args.grid,
        frames: args.frames,
        fps: args.fps,
        interpolation: match args.interpolation.unwrap_or(InterpolationArg::Linear) {
            InterpolationArg::Linear => Interpolation::Linear,
            InterpolationArg::Step => Interpolation::Step,
        },
        orientation: match args.orientation {
            OrientationArg::Flat => Orientation::Flat,
            OrientationArg::Upright => Orientation::Upright,
        },
    };
    let progress = Progress::new(!args.quiet);
    let report_progress = |done: u64, total: u64| progress.update(done, total);
    let control = Control {
        progress: Some(&report_progress),
        cancel: Some(interrupt_flag()),
    };
    let result = pagecurl::export_with(&args.output, &options, &control).map_err(|e| match e {
        // A keyframe file that breaks a rule: say which file.
        Error::Turn(violation) if Turn::built_in(&args.turn).is_none() => Error::InvalidInput {
            path: PathBuf::from(&args.turn),
            message: format!("invalid turn: {violation}"),
        },
        e => e,
    });
    progress.finish();
    match result {
        Ok(summary) => {
            if !args.quiet {
                println!(
                    "wrote {} ({}): {} frames, {} vertices, {} bytes, max edge error {:.2e}, min z {:.2e} m",
                    args.output.display(),
                    summary.format.name(),
                    summary.frames,
                    summary.vertices,
                    summary.bytes,
                    summary.metrics.max_edge_error,
                    summary.metrics.min_height,
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => report(&e),
    }
}

fn inspect(file: &std::path::Path, json: bool) -> ExitCode {
    match pagecurl::inspect::inspect(file) {
        Ok(report) => {
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&report).expect("report serialises")
                );
            } else {
                print!("{report}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => report(&e),
    }
}

fn bench(args: BenchArgs) -> ExitCode {
    let plan = if args.quick {
        crate::bench::Plan::quick()
    } else {
        crate::bench::Plan::full()
    };
    let temp;
    let dir = match args.dir {
        Some(dir) => dir,
        None => match tempfile::tempdir() {
            Ok(d) => {
                temp = d;
                temp.path().to_owned()
            }
            Err(e) => {
                eprintln!("error: cannot make a temporary folder: {e}");
                return ExitCode::from(EXIT_IO);
            }
        },
    };
    match crate::bench::run(&plan, &dir, &args.only) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: benchmark: {e}");
            ExitCode::from(EXIT_IO)
        }
    }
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
fn report(e: &Error) -> ExitCode {
    let code = match e {
        Error::InvalidOption { option, message } => {
            eprintln!("error: --{option}: {message}");
            return ExitCode::from(EXIT_USAGE);
        }
        Error::UnknownFormat { .. } | Error::TooLarge { .. } | Error::MemoryBudget { .. } => EXIT_USAGE,
        Error::Turn(_) | Error::InvalidInput { .. } => EXIT_INPUT,
        Error::Io { .. } | Error::OutputFolder { .. } => EXIT_IO,
        Error::Cancelled => EXIT_INTERRUPTED,
        _ => 1,
    };
    eprintln!("error: {e}");
    ExitCode::from(code)
}
