//! What the commands tell their user: the one line each prints on success, every error with
//! the exit status it gives, and the flags the library's option ids stand for.

use pagecurl::input::printable;
use pagecurl::{BookFileError, Error, Opt};
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

/// Exit status: the command line is wrong (an option's value, a combination, the format).
pub(crate) const EXIT_USAGE: u8 = 2;
/// Exit status: an input file (such as a turn's curves) is invalid.
pub(crate) const EXIT_INPUT: u8 = 3;
/// Exit status: reading or writing a file failed.
pub(crate) const EXIT_IO: u8 = 4;
/// Exit status: interrupted (Ctrl-C, SIGTERM or SIGHUP), as shells report a SIGINT.
pub(crate) const EXIT_INTERRUPTED: u8 = 130;
/// Exit status: standard output was closed before everything was written to it (`| head`),
/// as shells report a command ended by SIGPIPE (128 + 13): quietly, as such a command ends,
/// and with the status a `set -o pipefail` script expects of a cut-short writer.
pub(crate) const EXIT_BROKEN_PIPE: u8 = 141;
/// Exit status: what should not happen (a report that cannot be written as JSON).
const EXIT_OTHER: u8 = 1;

/// The flag an option is given by: `--max-error` for [`Opt::MaxError`]. Every option's long
/// name is its [`Opt::name`] (the tests check that each has a flag of that name).
pub(crate) fn flag(opt: Opt) -> String {
    format!("--{}", opt.name())
}

/// The exit status `e` gives.
fn status(e: &Error) -> u8 {
    match e {
        Error::InvalidOption { .. }
        | Error::UnknownFormat { .. }
        | Error::TooLarge { .. }
        | Error::MemoryBudget { .. } => EXIT_USAGE,
        Error::Turn(_)
        | Error::Keyframes { .. }
        | Error::InvalidInput { .. }
        | Error::BookFile { .. }
        | Error::Inspect { .. } => EXIT_INPUT,
        Error::Io { .. } | Error::OutputFolder { .. } => EXIT_IO,
        Error::Cancelled => EXIT_INTERRUPTED,
        _ => EXIT_OTHER,
    }
}

/// Prints `e` on stderr, its options named by their flags, and returns its exit status.
/// Messages quote names, fields and paths from files: control characters in them are
/// escaped ([`printable`]), so that nothing read from a file reaches the terminal as is.
pub(crate) fn report(e: &Error) -> ExitCode {
    say(format_args!("error: {}", printable(&e.named(&flag).to_string())));
    ExitCode::from(status(e))
}

/// Reports `e` as [`report`] does, for a book that may come from a book file (`from_file`,
/// with the options the book took from it): an error about such an option names the file
/// before it, as does one about a value of the file's that is not the option's; the file is
/// then the invalid input. `command` is `pagecurl book`'s, whose flags the messages show as
/// clap shows them.
pub(crate) fn report_book(
    e: &Error,
    from_file: Option<(&Path, &[Opt])>,
    command: &clap::Command,
) -> ExitCode {
    let arg = |opt: Opt| {
        let arg = command.get_arguments().find(|a| a.get_long() == Some(opt.name()));
        arg.map_or_else(|| flag(opt), |a| a.to_string())
    };
    let message = match (e, from_file) {
        (Error::InvalidOption { option, .. }, Some((_, taken))) if taken.contains(option) => {
            e.named(&flag).to_string()
        }
        (
            Error::BookFile {
                problem:
                    BookFileError::Value {
                        option,
                        value,
                        message,
                    },
                ..
            },
            _,
        ) => {
            // As clap says it of a value on the command line: a value of a list of names
            // with no more.
            let listed = command
                .get_arguments()
                .find(|a| a.get_long() == Some(option.name()))
                .is_some_and(|a| !a.get_possible_values().is_empty());
            let why = if listed {
                String::new()
            } else {
                format!(": {}", message.named(&flag))
            };
            format!("invalid value '{value}' for '{}'{why}", arg(*option))
        }
        (
            Error::BookFile {
                problem: BookFileError::Conflict { option, with },
                ..
            },
            _,
        ) => format!(
            "the argument '{}' cannot be used with '{}'",
            arg(*option),
            arg(*with)
        ),
        _ => return report(e),
    };
    let file = match e {
        Error::BookFile { path, .. } => path.as_path(),
        _ => from_file.expect("an option taken from a book file").0,
    };
    let file = file.display().to_string();
    say(format_args!(
        "error: {}: {}",
        printable(&file),
        printable(&message)
    ));
    ExitCode::from(EXIT_INPUT)
}

/// Prints clap's refusal of the command line (or its help, or the version) and returns its
/// exit status. A refusal quotes what was typed, so it is printed as text: each value clap
/// quotes escaped as [`printable`] escapes it, then every control character left but the
/// newlines of clap's own layout (its colours too: the message is printed plain).
pub(crate) fn parse_error(e: &clap::Error) -> ExitCode {
    use clap::error::ContextValue;
    if !e.use_stderr() {
        e.exit();
    }
    let mut text = e.render().to_string();
    for (_, value) in e.context() {
        let values = match value {
            ContextValue::String(v) => std::slice::from_ref(v),
            ContextValue::Strings(v) => v.as_slice(),
            _ => &[],
        };
        for v in values.iter().filter(|v| printable(v) != v.as_str()) {
            text = text.replace(v.as_str(), &printable(v));
        }
    }
    let text: String = text
        .split('\n')
        .map(|line| printable(line).into_owned())
        .collect::<Vec<_>>()
        .join("\n");
    let _ = write!(std::io::stderr().lock(), "{text}");
    ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(EXIT_USAGE))
}

/// Writes one line to stderr. Should stderr itself fail there is nowhere left to report it,
/// so the failure is ignored (where `eprintln!` would panic).
pub(crate) fn say(message: std::fmt::Arguments<'_>) {
    let _ = writeln!(std::io::stderr().lock(), "{message}");
}

/// A refusal of the command line that clap does not make itself.
pub(crate) fn usage_error(message: std::fmt::Arguments<'_>) -> ExitCode {
    say(format_args!("error: {message}"));
    ExitCode::from(EXIT_USAGE)
}

/// Writes `text` to standard output. A closed pipe ends the program quietly with
/// [`EXIT_BROKEN_PIPE`]; any other failure (a full disk) is reported on stderr, after
/// `context`, and gives [`EXIT_IO`].
pub(crate) fn write_stdout(text: &str, context: &str) -> ExitCode {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::from(EXIT_BROKEN_PIPE),
        Err(e) => {
            say(format_args!("error: {context} to standard output: {e}"));
            ExitCode::from(EXIT_IO)
        }
    }
}

/// A report (or the curves) as pretty JSON, its strings escaped for a terminal; should
/// that fail, says so and gives the status.
pub(crate) fn json(value: &impl serde::Serialize, what: &str) -> Result<String, ExitCode> {
    match serde_json::to_string_pretty(value) {
        Ok(text) => Ok(pagecurl::input::printable_json(&text).into_owned() + "\n"),
        Err(e) => {
            say(format_args!("error: cannot write {what} as JSON: {e}"));
            Err(ExitCode::from(EXIT_OTHER))
        }
    }
}

/// How a command that writes `output` ends: unless `quiet`, the summary line of what
/// `result` says it wrote (`wrote OUTPUT`, then `line` of it); or `result`'s error, for the
/// command to report.
pub(crate) fn finish<T>(
    result: Result<T, Error>,
    output: &Path,
    quiet: bool,
    line: impl FnOnce(&T) -> String,
) -> Result<ExitCode, Error> {
    let written = result?;
    if quiet {
        return Ok(ExitCode::SUCCESS);
    }
    let output = output.display().to_string();
    let output = printable(&output);
    Ok(write_stdout(
        &format!("wrote {output}{}\n", line(&written)),
        &format!("wrote {output}, but cannot write the summary"),
    ))
}

/// The instants a playback of `duration` seconds was measured at, as a summary line says
/// them: `240 Hz`, or for a turn too long for that, `2400 instants` spread over it.
fn rate(duration: f64) -> String {
    use pagecurl::playback::{MOST_INSTANTS, RATE_HZ, rate_hz};
    if rate_hz(duration) < RATE_HZ {
        format!("{MOST_INSTANTS} instants")
    } else {
        format!("{RATE_HZ} Hz")
    }
}

/// A figure in scientific notation with three significant digits (`1.52e-4`), 0 as `0`.
pub(crate) fn short_sci(x: f64) -> String {
    if x == 0.0 { "0".into() } else { format!("{x:.2e}") }
}

/// `pagecurl export`'s line: what was written, its keys or frames, and its errors.
pub(crate) fn export_line(options: &pagecurl::Options, summary: &pagecurl::Summary) -> String {
    let m = &summary.metrics;
    // The same names as `inspect` gives them: the paper (mid-surface) and the faces of a
    // thick page, or the edges of a bare sheet, whose faces are its paper.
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
        Some(_) => {
            let targets = summary.targets.unwrap_or(summary.frames - 1);
            match summary.basis {
                true => format!("{} keys on {targets} morph targets (a basis)", summary.frames),
                false => format!("{} keys ({targets} morph targets)", summary.frames),
            }
        }
        None => format!("{} frames", summary.frames),
    };
    // A compressed file's figures are measured on its positions as a reader decodes them.
    let decoded = if options.compress { ", as decoded" } else { "" };
    let playback = summary.playback.map_or(String::new(), |p| {
        format!(
            "; in playback ({}, at {} and between keys{decoded}): paper stretch {}, position error {} page heights",
            options.interpolation.name(),
            rate(options.duration()),
            short_sci(p.stretch),
            short_sci(p.position)
        )
    });
    format!(
        " ({}): {counts}, {} vertices, {} bytes; at keyframes{decoded}: {edges}, lowest point {} m{playback}",
        summary.format.name(),
        summary.vertices,
        summary.bytes,
        short_sci(m.min_height),
    )
}

/// `pagecurl book`'s line: the book's leaves and clips, its size, its errors and how close
/// its leaves come.
pub(crate) fn book_line(book: &pagecurl::Book, s: &pagecurl::BookSummary) -> String {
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
    // A compressed book's figures are measured on its leaf as a reader decodes it.
    let decoded = if book.compress { ", as decoded" } else { "" };
    format!(
        " ({}): {} {} ({} pages){cover}, {} clips, {} keys ({} morph targets, shared by every leaf), {} vertices a leaf, {} bytes; at keyframes{decoded}: paper edge error {}, face edge error {}; in playback ({}, at {} and between keys{decoded}): paper stretch {}, position error {} page heights; leaves overlap by {} m{riffle}",
        s.format.name(),
        s.leaves,
        if s.leaves == 1 { "leaf" } else { "leaves" },
        s.pages,
        s.clips.len(),
        s.keys,
        s.targets,
        s.vertices,
        s.bytes,
        short_sci(s.metrics.max_edge_error),
        short_sci(s.metrics.max_face_edge_error),
        book.interpolation.name(),
        rate(book.duration),
        short_sci(s.playback.stretch),
        short_sci(s.playback.position),
        short_sci(s.overlap),
    )
}

/// `pagecurl book -o NAME.png`'s line.
pub(crate) fn book_picture_line(cell: (u32, u32), bytes: u64) -> String {
    format!(
        ": a picture of the book, {} × {} pixels, {bytes} bytes",
        cell.0, cell.1
    )
}

/// `pagecurl preview`'s line.
pub(crate) fn preview_line(summary: &pagecurl::preview::PreviewSummary) -> String {
    format!(
        ": {} {}, {} × {} pixels, {} bytes",
        summary.pictures,
        if summary.animated {
            "frames (animated PNG)"
        } else {
            "pictures (contact sheet)"
        },
        summary.size.0,
        summary.size.1,
        summary.bytes
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn every_option_the_library_names_is_a_flag_of_that_name() {
        let cli = super::super::Cli::command();
        let longs: Vec<&str> = cli
            .get_subcommands()
            .flat_map(|c| c.get_arguments())
            .filter_map(|a| a.get_long())
            .collect();
        for opt in pagecurl::Opt::ALL {
            assert!(longs.contains(&opt.name()), "no command has {}", flag(*opt));
        }
    }
}
