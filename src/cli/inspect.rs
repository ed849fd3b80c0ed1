//! `pagecurl inspect`: what an animated mesh holds, measured.

use super::args::{AllowOutside, Json};
use super::report::{self, flag, report};
use super::signals::exit_on_interrupt;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub(crate) struct InspectArgs {
    /// The file to inspect.
    #[arg(value_name = "FILE")]
    file: PathBuf,

    #[command(flatten)]
    json: Json,

    #[command(flatten)]
    outside: AllowOutside,
}

pub(crate) fn run(args: &InspectArgs) -> ExitCode {
    // Inspecting writes no file: an interrupt may end it at once, with the status the help
    // gives.
    exit_on_interrupt();
    let options = pagecurl::inspect::InspectOptions {
        allow_outside: args.outside.allow_outside,
    };
    match pagecurl::inspect::inspect_with(&args.file, &options) {
        Ok(inspected) => {
            let text = if args.json.json {
                match report::json(&inspected, "the report") {
                    Ok(text) => text,
                    Err(code) => return code,
                }
            } else {
                inspected.named(&flag).to_string()
            };
            report::write_stdout(&text, "cannot write the report")
        }
        Err(e) => report(&e),
    }
}
