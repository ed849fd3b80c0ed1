//! `pagecurl curves`: a turn's curves as data.

use super::args::{Json, TurnArg};
use super::report::{self, report};
use clap::Args;
use pagecurl::input::printable;
use pagecurl::turn::{Curves, CurvesKind};
use std::process::ExitCode;

#[derive(Args)]
pub(crate) struct CurvesArgs {
    #[command(flatten)]
    turn: TurnArg,

    #[command(flatten)]
    json: Json,
}

pub(crate) fn run(args: &CurvesArgs) -> ExitCode {
    let curves = match args.turn.read() {
        Ok(turn) => turn.curves(),
        Err(e) => return report(&e),
    };
    let text = if args.json.json {
        match report::json(&curves, "the curves") {
            Ok(text) => text,
            Err(code) => return code,
        }
    } else {
        table(&curves)
    };
    report::write_stdout(&text, "cannot write the curves")
}

/// The curves as a table.
fn table(curves: &Curves) -> String {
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
