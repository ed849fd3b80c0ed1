//! Point caches: PC2 (little-endian) and MDD (big-endian), with topology from `NAME.obj`
//! beside the cache when it exists.
//!
//! The header's counts are checked against the file's length before anything is allocated,
//! and samples are read one at a time, so memory holds two frames whatever the cache's size.

use super::measure::{self, Frames};
use super::{FileKind, Report, WHAT, file_name, invalid};
use crate::input::{self, Kind as InputKind};
use crate::{Result, format};
use glam::DVec3;
use std::io::{BufReader, Read};
use std::path::Path;

/// PC2 header: magic, version, points, start frame, sample rate, samples.
const PC2_HEADER: u64 = format::PC2_HEADER_BYTES;
/// MDD header: frames, points (the times follow).
const MDD_HEADER: u64 = format::MDD_HEADER_BYTES;

fn word(bytes: &[u8], at: usize, big_endian: bool) -> [u8; 4] {
    let mut w = [0u8; 4];
    if let Some(b) = bytes.get(at..at + 4) {
        w.copy_from_slice(b);
    }
    if big_endian {
        w.reverse();
    }
    w
}

/// Inspects a point cache: `kind` is [`FileKind::Pc2`] or [`FileKind::Mdd`].
pub(super) fn inspect(path: &Path, kind: FileKind) -> Result<Report> {
    let mdd = kind == FileKind::Mdd;
    let cannot = |e: std::io::Error| {
        crate::Error::io(
            path,
            std::io::Error::new(e.kind(), format!("cannot read {WHAT}: {e}")),
        )
    };
    let file = input::open(path, WHAT, InputKind::PointCache)?;
    let len = file.len();
    // At most `len` bytes are read: the header's counts are checked against it.
    let mut reader = BufReader::new(file.into_file());
    let name = if mdd { "MDD" } else { "PC2" };
    let header_len = if mdd { MDD_HEADER } else { PC2_HEADER };
    if len < header_len {
        return Err(invalid(
            path,
            format!("truncated {name}: {len} bytes, less than the {header_len}-byte header"),
        ));
    }
    let mut header = vec![0u8; header_len as usize];
    reader.read_exact(&mut header).map_err(cannot)?;
    let big = mdd;
    let int = |at: usize| i32::from_le_bytes(word(&header, at, big));
    let float = |at: usize| f32::from_le_bytes(word(&header, at, big));
    let mut notes = Vec::new();
    let (samples, points, start, rate) = if mdd {
        (int(0), int(4), 0.0, 0.0)
    } else {
        if !header.starts_with(format::PC2_MAGIC) {
            return Err(invalid(
                path,
                "not a PC2 file: it does not start with POINTCACHE2",
            ));
        }
        let version = int(12);
        if version != format::PC2_VERSION {
            return Err(invalid(
                path,
                format!("PC2 version {version}: only version 1 is known"),
            ));
        }
        (int(28), int(16), f64::from(float(20)), f64::from(float(24)))
    };
    let (samples, points) = match (u64::try_from(samples), u64::try_from(points)) {
        (Ok(s), Ok(p)) => (s, p),
        _ => {
            return Err(invalid(
                path,
                format!("the header says {samples} samples of {points} points: counts cannot be negative"),
            ));
        }
    };
    if points == 0 || samples == 0 {
        return Err(invalid(
            path,
            format!("the header says {samples} samples of {points} points: the cache holds nothing"),
        ));
    }
    // MDD: one time per frame, then the frames. PC2: the frames.
    let times_len = if big { 4 * samples } else { 0 };
    let needed = samples
        .checked_mul(points)
        .and_then(|n| n.checked_mul(12))
        .and_then(|n| n.checked_add(header_len + times_len));
    let have = len - header_len;
    match needed {
        Some(n) if n <= len => {
            if n < len {
                notes.push(format!("{} bytes after the last sample ignored", len - n));
            }
        }
        _ => {
            return Err(invalid(
                path,
                format!(
                    "truncated {name}: the header says {samples} samples of {points} points ({} bytes), but {have} bytes follow the header",
                    needed.map_or_else(|| "more than 2^64".to_string(), |n| (n - header_len).to_string())
                ),
            ));
        }
    }
    measure::check_memory(points, 0, samples).map_err(|m| invalid(path, m))?;
    // Both fit in memory now: bounded by the file's length and the budget.
    let (samples, points) = (samples as usize, points as usize);
    let times: Vec<f64> = if mdd {
        let mut bytes = vec![0u8; 4 * samples];
        reader.read_exact(&mut bytes).map_err(cannot)?;
        bytes
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(word(c, 0, true))))
            .collect()
    } else {
        (0..samples).map(|k| start + k as f64 * rate).collect()
    };

    let obj_path = path.with_extension("obj");
    // An OBJ beside the cache is read if there is anything by its name (a FIFO or a folder
    // there is refused, not passed over).
    let (triangles, topology) = if std::fs::metadata(&obj_path).is_ok() {
        let obj = super::obj::read(&obj_path)?;
        if obj.positions.len() != points {
            return Err(invalid(
                &obj_path,
                format!(
                    "{} vertices, but {} has {points} points",
                    obj.positions.len(),
                    file_name(path)
                ),
            ));
        }
        let topology = format!(
            "edges from {} ({} triangles)",
            file_name(&obj_path),
            obj.triangles.len()
        );
        (obj.triangles, topology)
    } else {
        let topology = format!("no {} beside it: points only, no edges", file_name(&obj_path));
        (Vec::new(), topology)
    };

    measure::check_memory(points as u64, triangles.len() as u64, samples as u64)
        .map_err(|m| invalid(path, m))?;
    let mut frames = Frames::new(points, &triangles);
    let mut bytes = vec![0u8; 12 * points];
    let mut positions = vec![DVec3::ZERO; points];
    for (k, time) in times.iter().enumerate() {
        reader.read_exact(&mut bytes).map_err(cannot)?;
        for (p, c) in positions.iter_mut().zip(bytes.chunks_exact(12)) {
            let f = |at| f64::from(f32::from_le_bytes(word(c, at, big)));
            *p = DVec3::new(f(0), f(4), f(8));
        }
        frames.push(format!("sample {k}"), Some(*time), &positions, None);
    }
    let source = if mdd {
        format!("MDD: {points} points, {samples} frames; {topology}")
    } else {
        format!(
            "PC2 v1: {points} points, {samples} samples from frame {start} every {rate} frames; {topology}"
        )
    };
    let report = Report {
        time_unit: Some(if mdd { "seconds" } else { "frames" }),
        ..Report::new(path, kind, source, triangles.len(), notes)
    };
    Ok(report.measured(frames, 0, &[], false))
}
