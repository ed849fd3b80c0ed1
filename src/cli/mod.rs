//! The `pagecurl` binary's command line: its commands, each with the options it takes, and
//! the runner that calls the library with them.
//!
//! - [`args`]: the options several commands take, each defined once in a group that the
//!   commands flatten;
//! - one file a command ([`export`], [`preview`], [`book`], [`inspect`], [`shader`],
//!   [`curves`]): the options only it takes, and its runner;
//! - [`report`]: the summary lines, the errors and their exit codes, and the flags the
//!   library's option ids ([`pagecurl::Opt`]) stand for;
//! - [`help`]: what `--help` says after the options; [`signals`]: interrupts and progress.

mod args;
mod book;
mod curves;
mod export;
mod help;
mod inspect;
mod preview;
mod report;
mod shader;
mod signals;

use clap::{Arg, CommandFactory, FromArgMatches, Parser, Subcommand};
use pagecurl::input::printable;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "pagecurl",
    version,
    about = "Page-turn animations for 3D books, exported as animated glTF 2.0, OBJ sequences and PC2/MDD point caches, and drawn as pictures.",
    after_help = help::MAIN
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// `-o` for a command that always writes a file (only `shader` may write to standard
/// output instead): the one definition of `-o`, made required.
fn required(arg: Arg) -> Arg {
    arg.required(true)
}

/// `--thickness` as `pagecurl book --help` states it: the paper its leaves stack by.
fn book_thickness(arg: Arg) -> Arg {
    arg.help(help::BOOK_THICKNESS).long_help(help::BOOK_THICKNESS)
}

/// `--cell` as `pagecurl book --help` states it: a book's picture's own default.
fn book_cell(arg: Arg) -> Arg {
    arg.help(help::BOOK_CELL).long_help(help::BOOK_CELL)
}

#[derive(Subcommand)]
enum Command {
    /// Export a page turn: .glb, .gltf, .obj, .pc2 or .mdd, from the output's extension.
    #[command(after_help = help::EXPORT, mut_arg("output", required))]
    Export(export::ExportArgs),
    /// Draw a page turn as pictures: a contact sheet of frames (PNG) or an animated PNG,
    /// rendered from the exported mesh (prints, thickness and all) without a 3D program.
    #[command(after_help = help::PREVIEW, mut_arg("output", required))]
    Preview(preview::PreviewArgs),
    /// Export a whole book as one glTF asset: leaves on two stacks, covers and a spine,
    /// every turn a clip of its own (turn_0001, back_0001, …, open, close), the motion
    /// stored once for every leaf.
    #[command(
        after_help = help::BOOK,
        mut_arg("output", required),
        mut_arg("thickness", book_thickness),
        mut_arg("cell", book_cell)
    )]
    Book(book::BookArgs),
    /// Inspect an animated mesh: a .glb/.gltf with morph targets, an OBJ sequence (give any
    /// of its frames) or a point cache (.pc2, .mdd); frames, vertices, triangles and, per
    /// frame, edge-length error against the first frame, lowest point and normal length error;
    /// for a book, its clips played and how close its leaves come.
    #[command(after_help = help::INSPECT)]
    Inspect(inspect::InspectArgs),
    /// Write the curl as a GPU shader library in WGSL, GLSL or HLSL: the same curl, rotation
    /// and placement as the exports, for an engine or a web page that turns the page itself.
    #[command(after_help = help::SHADER)]
    Shader(shader::ShaderArgs),
    /// Print a turn's curves as data: a keyframed turn's keys and the slopes of its monotone
    /// cubic, or a built-in turn's knobs, for a program that evaluates the turn itself.
    #[command(after_help = help::CURVES)]
    Curves(curves::CurvesArgs),
}

pub(crate) fn run() -> ExitCode {
    let mut command = Cli::command();
    command.build();
    let matches = match command.clone().try_get_matches() {
        Ok(matches) => matches,
        Err(e) => return report::parse_error(&e),
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => return report::parse_error(&e.with_cmd(&command)),
    };
    // The library would take another path than the one asked for; a command refuses instead,
    // as it refuses a bad option.
    if let Err(e) = pagecurl::kernel::requested() {
        report::say(format_args!("error: {}", printable(&e.to_string())));
        return ExitCode::from(report::EXIT_USAGE);
    }
    match &cli.command {
        Command::Export(args) => export::run(args),
        Command::Preview(args) => preview::run(args),
        Command::Book(args) => {
            let book = command.find_subcommand("book").expect("pagecurl book");
            let matches = matches
                .subcommand_matches("book")
                .expect("parsed as pagecurl book");
            book::run(args, matches, book)
        }
        Command::Inspect(args) => inspect::run(args),
        Command::Shader(args) => shader::run(args),
        Command::Curves(args) => curves::run(args),
    }
}
