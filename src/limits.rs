//! The allowed ranges of every option, in one place: the library checks them and the command
//! line's help prints them.

use std::ops::RangeInclusive;

/// Frames sampled per turn, both ends included.
pub const FRAMES: RangeInclusive<usize> = 2..=10_000;
/// Playback rate in frames per second.
pub const FPS: RangeInclusive<f64> = 0.001..=1000.0;
/// The bound on playback error a glTF export places its keys for (`--max-error`): a
/// relative change of edge length and a distance in page heights.
pub const MAX_ERROR: RangeInclusive<f64> = 1e-6..=0.1;
/// The most morph targets a glTF export with keys placed by the bound may have
/// (`--max-targets`).
pub const TARGETS: RangeInclusive<usize> = 1..=9_999;
/// The turn's length in seconds (`--duration`).
pub const DURATION_S: RangeInclusive<f64> = 0.001..=100_000.0;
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

/// Leaves in a book (`pagecurl book --pages`, or images / 2).
pub const BOOK_LEAVES: RangeInclusive<usize> = 1..=10_000;

/// Leaves a book's `riffle` clip flips through (0: no riffle clip).
pub const RIFFLE_LEAVES: RangeInclusive<usize> = 2..=16;
/// A book's boards' (and spine's) thickness, in metres (`--board`).
pub const BOARD_M: RangeInclusive<f64> = 1e-5..=0.02;
/// How far a book's boards reach past its pages, in metres (`--margin`).
pub const MARGIN_M: RangeInclusive<f64> = 0.0..=0.05;

/// Width or height of one preview picture, in pixels.
pub const PREVIEW_SIDE: RangeInclusive<u32> = 16..=4096;
/// Pictures on a preview's contact sheet.
pub const PREVIEW_SHOTS: RangeInclusive<usize> = 1..=100;
/// The largest image (`--front`, `--back`) read, in bytes. An image within
/// [`IMAGE_MAX_PIXELS`] is far smaller when compressed; the bytes are held in memory and
/// embedded or copied as they are.
pub const IMAGE_MAX_BYTES: u64 = 256 << 20;
/// The longest side of an image, in pixels: the largest texture size GPUs commonly support
/// (and WebGL's usual maximum).
pub const IMAGE_MAX_SIDE: u32 = 16_384;
/// The most pixels an image may have (8192 × 8192). Images are decoded in full to check
/// them; a JPEG's decoder holds its pixels (3 bytes each) and, when it is progressive, its
/// coefficients (2 bytes per sample): at most about 600 MiB at this size. PNGs are decoded a
/// row at a time.
pub const IMAGE_MAX_PIXELS: u64 = 1 << 26;
/// The largest keyframe file (`--turn FILE`), in bytes: room for over ten thousand keys.
pub const KEYFRAMES_MAX_BYTES: u64 = 1 << 20;
/// The largest file `inspect` reads whole as a `.glb` (or before it can tell the kind):
/// a GLB stores its length in 32 bits.
pub const INSPECT_GLB_MAX_BYTES: u64 = u32::MAX as u64;
/// The largest glTF JSON `inspect` parses (a `.gltf`, or a GLB's JSON chunk), in bytes;
/// pagecurl's own 10000-frame `.gltf` has 5.6 MB. Its objects are also counted against
/// [`INSPECT_MEMORY_BYTES`] before it is parsed.
pub const INSPECT_JSON_MAX_BYTES: u64 = 64 << 20;
/// The most bytes of buffers (a GLB's BIN chunk, `.bin` files, `data:` URIs) one glTF asset
/// may have, all buffers together: what a GLB can hold.
pub const INSPECT_BUFFERS_MAX_BYTES: u64 = u32::MAX as u64;
/// The largest OBJ file `inspect` reads (a frame of a sequence, or a point cache's base).
/// Its vertices and faces also count against [`INSPECT_MEMORY_BYTES`].
pub const INSPECT_OBJ_MAX_BYTES: u64 = 2 << 30;
/// The largest OBJ sidecar (`NAME.json`) `inspect` reads.
pub const INSPECT_SIDECAR_MAX_BYTES: u64 = 64 << 20;
/// The largest point cache `inspect` reads: the largest pagecurl writes. It is read as a
/// stream, one sample at a time.
pub const INSPECT_CACHE_MAX_BYTES: u64 = OBJ_MAX_BYTES;
/// The working memory `inspect` may use for what it rebuilds from a file (vertices, normals,
/// triangles, edges, accessor values, per-frame reports, parsed JSON), estimated from the
/// file's counts before anything is allocated; the file's own bytes come on top. Enough for
/// about 16 million vertices: pagecurl's exports up to a 2800 × 2800 grid.
pub const INSPECT_MEMORY_BYTES: u64 = 4 << 30;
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
