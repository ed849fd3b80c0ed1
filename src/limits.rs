//! The allowed ranges of every option, in one place: the library checks them and the command
//! line's help prints them.

use std::ops::RangeInclusive;

/// Frames sampled per turn, both ends included.
pub const FRAMES: RangeInclusive<usize> = 2..=10_000;
/// Playback rate in frames per second.
pub const FPS: RangeInclusive<f64> = 0.001..=1000.0;
/// Quads along either side of the page.
pub const GRID_QUADS: RangeInclusive<u32> = 1..=4096;
/// Length of either side of the page, in metres.
pub const PAGE_SIDE_M: RangeInclusive<f64> = 0.001..=10.0;
/// Page thickness, in metres: 0 (a bare sheet), or from [`THICKNESS_MIN_M`] up.
pub const THICKNESS_M: RangeInclusive<f64> = 0.0..=0.01;
/// The thinnest page that is not a bare sheet, in metres: 1 µm, a tenth of the thinnest
/// tissue paper. Thinner faces would lie within `f32` rounding of each other, and their
/// offsets and rim normals would vanish.
pub const THICKNESS_MIN_M: f64 = 1e-6;
/// The largest `.glb` file, or `.gltf` + `.bin` pair, this tool writes: the GLB container
/// stores its lengths as 32-bit integers, and `.bin` buffers beyond that do not load in most
/// engines either.
pub const GLTF_MAX_BYTES: u64 = u32::MAX as u64;
/// The largest OBJ sequence (all frames together) or point cache this tool writes.
pub const OBJ_MAX_BYTES: u64 = 64 << 30;

/// Width or height of one preview picture, in pixels.
pub const PREVIEW_SIDE: RangeInclusive<u32> = 16..=4096;
/// Pictures on a preview's contact sheet.
pub const PREVIEW_SHOTS: RangeInclusive<usize> = 1..=100;

/// "`lo` to `hi` `unit`", for error messages and help texts.
pub(crate) fn describe_range<T: std::fmt::Display>(range: &RangeInclusive<T>, unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    format!("{} to {}{unit}", range.start(), range.end())
}

/// A number for a message: as written (`-1`, `25`, `0.5`) unless it is so small or so large
/// that it would take many zeros, then in scientific notation (`1e-300`, `-1e308`).
pub(crate) fn short_number(x: f64) -> String {
    if x.is_finite() && x != 0.0 && !(1e-4..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// A byte count for people: `1.5 GiB`.
pub(crate) fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}
