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
/// Page thickness, in metres.
pub const THICKNESS_M: RangeInclusive<f64> = 0.0..=0.01;
/// The largest `.glb` file, or `.gltf` + `.bin` pair, this tool writes: the GLB container
/// stores its lengths as 32-bit integers, and `.bin` buffers beyond that do not load in most
/// engines either.
pub const GLTF_MAX_BYTES: u64 = u32::MAX as u64;
/// The largest OBJ sequence (all frames together) or point cache this tool writes.
pub const OBJ_MAX_BYTES: u64 = 64 << 30;

/// The memory an export may take, in bytes, whatever the number of cores: frames are batched
/// to fit it, and an export that does not fit even one frame at a time is refused before any
/// work is done. 1 GiB leaves room for the importing application and the page cache on a
/// small machine or CI runner, and still takes every grid the glTF size limit allows at a
/// few frames up to about 2048 × 2048; larger batches would not make exports faster, as
/// writing is then bound by the disk.
pub const MEMORY_BUDGET: u64 = 1 << 30;

/// "`lo` to `hi` `unit`", for error messages and help texts.
pub(crate) fn describe_range<T: std::fmt::Display>(range: &RangeInclusive<T>, unit: &str) -> String {
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    format!("{} to {}{unit}", range.start(), range.end())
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
