//! `pagecurl preview`: a page's turn drawn as a contact sheet or an animated PNG.

use super::args::{Output, PageTurnArgs, PictureArgs, Quiet, put};
use super::report::{self, report};
use super::signals::interrupt_flag;
use clap::Args;
use pagecurl::preview::Preview;
use std::process::ExitCode;

#[derive(Args)]
pub(crate) struct PreviewArgs {
    #[command(flatten)]
    output: Output,

    #[command(flatten)]
    picture: PictureArgs,

    /// Pictures on the contact sheet, evenly spread over the turn [default: 9; 1 to 100].
    #[arg(long, value_name = "N")]
    shots: Option<usize>,

    /// Pictures per row of the contact sheet [default: as square as the shots allow].
    #[arg(long, value_name = "N")]
    columns: Option<usize>,

    /// Write every frame as an animated PNG playing at --fps, instead of a contact sheet.
    #[arg(long)]
    animate: bool,

    /// Leave out the playback time printed on each picture of the contact sheet.
    #[arg(long)]
    no_labels: bool,

    #[command(flatten)]
    turn: PageTurnArgs,

    #[command(flatten)]
    quiet: Quiet,
}

pub(crate) fn run(args: &PreviewArgs) -> ExitCode {
    let options = match args.turn.options() {
        Ok(options) => options,
        Err(e) => return report(&e),
    };
    let mut preview = Preview {
        columns: args.columns,
        animate: args.animate,
        labels: !args.no_labels,
        ..Preview::default()
    };
    put(&mut preview.view, args.picture.view);
    put(&mut preview.cell, args.picture.cell);
    put(&mut preview.shots, args.shots);
    let output = args.output.path();
    let control = pagecurl::Control {
        progress: None,
        cancel: Some(interrupt_flag()),
    };
    let result = pagecurl::preview::preview_with(output, &options, &preview, &control);
    report::finish(result, output, args.quiet.quiet, report::preview_line)
        .unwrap_or_else(|e| report(&args.turn.turn.name_the_file(e)))
}
