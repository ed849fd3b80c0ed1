//! `pagecurl export`: one page's turn as glTF, an OBJ sequence or a point cache.

use super::args::{CompressArg, KeysArgs, Output, PageTurnArgs, Quiet, TargetsArg};
use super::report::{self, report};
use super::signals::{Progress, interrupt_flag};
use clap::Args;
use pagecurl::{Control, Error, Format, Interpolation, Keys, Message, Opt, Options};
use std::process::ExitCode;

#[derive(Args)]
pub(crate) struct ExportArgs {
    #[command(flatten)]
    output: Output,

    #[command(flatten)]
    turn: PageTurnArgs,

    #[command(flatten)]
    keys: KeysArgs,

    #[command(flatten)]
    compress: CompressArg,

    #[command(flatten)]
    targets: TargetsArg,

    #[command(flatten)]
    quiet: Quiet,
}

pub(crate) fn run(args: &ExportArgs) -> ExitCode {
    let output = args.output.path();
    let playback_only = [
        (Opt::Interpolation, args.turn.interpolation.get().is_some()),
        (Opt::MaxError, args.keys.max_error.is_some()),
        (Opt::MaxTargets, args.keys.max_targets.is_some()),
        (Opt::Targets, args.targets.targets.is_some()),
    ];
    if let Ok(format) = Format::from_path(output)
        && !format.plays()
        && let Some(&(option, _)) = playback_only.iter().find(|o| o.1)
    {
        return report(&Error::InvalidOption {
            option,
            message: format!(
                "applies to glTF output only (.glb, .gltf); a .{} export holds evenly spaced frames, not playback",
                format.name()
            )
            .into(),
        });
    }
    let options = match args.options() {
        Ok(options) => options,
        Err(e) => return report(&e),
    };
    let progress = Progress::new(!args.quiet.quiet);
    let report_progress = |done: u64, total: u64| progress.update(done, total);
    let control = Control {
        progress: Some(&report_progress),
        cancel: Some(interrupt_flag()),
    };
    let result =
        pagecurl::export_with(output, &options, &control).map_err(|e| args.turn.turn.name_the_file(e));
    progress.finish();
    report::finish(result, output, args.quiet.quiet, |s| {
        report::export_line(&options, s)
    })
    .unwrap_or_else(|e| report(&e))
}

impl ExportArgs {
    /// The library's options these arguments give: [`PageTurnArgs::options`] and where glTF
    /// keys go.
    fn options(&self) -> Result<Options, Error> {
        let mut options = self.turn.options()?;
        options.compress = self.compress.compress;
        if let Some(targets) = self.targets.targets {
            options.targets = targets.into();
        }
        let even = self.turn.timing.timing().is_even();
        let fit = [
            (Opt::MaxError, self.keys.max_error.is_some()),
            (Opt::MaxTargets, self.keys.max_targets.is_some()),
        ];
        if let Some(&(option, _)) = fit.iter().find(|o| o.1) {
            let clash = if even {
                Some(
                    Message::default()
                        .opt(Opt::Frames)
                        .text(" and ")
                        .opt(Opt::Fps)
                        .text(" ask for evenly spaced keys; it places keys where the turn needs them: give one or the other"),
                )
            } else if options.interpolation == Interpolation::Step {
                Some(
                    Message::from("step interpolation holds each key until the next, so it cannot follow the turn between keys and takes evenly spaced frames (")
                        .opt(Opt::Frames)
                        .text("); use cubic or linear to place keys"),
                )
            } else {
                None
            };
            if let Some(message) = clash {
                return Err(Error::InvalidOption { option, message });
            }
        }
        options.keys = if even {
            Keys::Even
        } else {
            let Keys::Fit {
                max_error,
                max_targets,
            } = Keys::default()
            else {
                unreachable!("keys are placed by default")
            };
            Keys::Fit {
                max_error: self.keys.max_error.or(max_error),
                max_targets: self.keys.max_targets.unwrap_or(max_targets),
            }
        };
        Ok(options)
    }
}
