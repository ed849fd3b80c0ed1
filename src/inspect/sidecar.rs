//! pagecurl's curl block, as inspect reads it: the sidecar ([`crate::format::sidecar`]) of
//! an OBJ sequence or a glTF mesh's `extras.pagecurl`, leniently, its problems becoming notes.

use super::{CurlReport, FrameCurl};
use crate::format::sidecar::{self, Column, Sidecar};

/// The vertices of one face of a page in pagecurl's layout, from its curl block's grid:
/// (cols + 1)(rows + 1).
pub(super) fn face_vertices(curl: &CurlReport) -> Option<usize> {
    let (cols, rows) = (curl.cols?, curl.rows?);
    usize::try_from(cols.checked_add(1)?.checked_mul(rows.checked_add(1)?)?).ok()
}

/// pagecurl's curl block (`mesh.extras.pagecurl`, or an OBJ sidecar), read leniently.
pub(super) struct CurlBlock {
    pub(super) report: CurlReport,
    /// One entry per frame, or empty when the columns are missing or do not fit.
    pub(super) frames: Vec<FrameCurl>,
    /// The `time` column, when it fits.
    pub(super) times: Option<Vec<f64>>,
    /// The `files` list (OBJ sidecar).
    pub(super) files: Option<Vec<String>>,
}

/// Reads a curl block expected to describe `expected` frames. Problems become notes.
pub(super) fn curl_block(value: &serde_json::Value, expected: usize, notes: &mut Vec<String>) -> CurlBlock {
    let block = Sidecar::read(value);
    let page = block.page.0.unwrap_or_default();
    let mut report = CurlReport {
        version: block.version.0,
        width: page.width.0,
        height: page.height.0,
        cols: page.cols.0,
        rows: page.rows.0,
        thickness: page.thickness.0,
        orientation: block.orientation.0,
        fps: block.fps.0,
        frames_with_parameters: 0,
    };
    if report.version.is_some_and(|v| v != sidecar::VERSION) {
        notes.push(format!(
            "curl parameters: layout version {} (this reader knows version {})",
            report.version.unwrap_or_default(),
            sidecar::VERSION
        ));
    }
    let columns = block.frames.0.unwrap_or_default();
    let column = |name: &str, column: &Column| -> std::result::Result<Vec<f64>, String> {
        let entries = column
            .0
            .as_ref()
            .ok_or_else(|| format!("no frames.{name} column"))?;
        if entries.len() != expected {
            return Err(format!(
                "frames.{name} has {} entries for {expected} frames",
                entries.len()
            ));
        }
        entries
            .iter()
            .map(|v| v.0.ok_or_else(|| format!("frames.{name} holds a non-number")))
            .collect()
    };
    let frames = match (
        column("t", &columns.t),
        column("theta", &columns.theta),
        column("apex_y", &columns.apex_y),
        column("rotation", &columns.rotation),
    ) {
        (Ok(t), Ok(theta), Ok(apex_y), Ok(rotation)) => (0..expected)
            .map(|k| FrameCurl {
                t: t[k],
                theta: theta[k],
                apex_y: apex_y[k],
                rotation: rotation[k],
            })
            .collect(),
        (a, b, c, d) => {
            let why = [a, b, c, d].into_iter().find_map(|r| r.err()).unwrap_or_default();
            notes.push(format!("curl parameters left out: {why}"));
            Vec::new()
        }
    };
    report.frames_with_parameters = frames.len();
    let files = block
        .files
        .0
        .and_then(|f| f.into_iter().map(|n| n.0).collect::<Option<Vec<_>>>());
    CurlBlock {
        report,
        frames,
        times: column("time", &columns.time).ok(),
        files,
    }
}
