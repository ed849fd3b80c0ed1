//! `EXT_meshopt_compression`: a buffer view's bytes in meshoptimizer's codecs, and the
//! filter and quantization steps that make the data small before they run.
//!
//! The extension compresses each buffer view on its own ([the specification]). A view holds
//! `count` elements of `stride` bytes and is stored in one of three bitstreams, its *mode*:
//! [`Mode::Attributes`] (byte-wise deltas between consecutive elements: vertex attributes,
//! morph target deltas, animation data), [`Mode::Triangles`] (triangle-list indices) or
//! [`Mode::Indices`] (any other index sequence, such as a sparse accessor's indices). The
//! codecs themselves are lossless; what makes data small is what is done to it first. A
//! decoder may run a [`Filter`] on attribute data after decompressing it: the exponential
//! filter turns 32-bit words `(e << 24) | m` back into the floats `m × 2^e`, so floats
//! rounded to a few mantissa bits with one exponent per component ([`exponential`]) compress
//! like small integers and still decode to `f32`, which every morph target accepts.
//!
//! What `--compress` stores, chosen by measuring the default turn (18 keys) with
//! `scripts/compress_bench`: positions and position deltas as floats through the exponential
//! filter, at a step tied to the playback bound and the shortest paper edge
//! ([`position_exponent`]); normal deltas the same way at 2^-8 ([`NORMAL_EXPONENT`]: they
//! reach 2 on a page that turns over, beyond any normalized integer); UVs as 16-bit
//! normalized integers ([`unorm16`], which glTF allows for texture coordinates without an
//! extension). 16-bit positions under `KHR_mesh_quantization` were a little smaller, but the
//! x deltas of a turn span twice the page's width, which fixes their step at 2W / 32767
//! (6.6 µm on the default page, 2.0e-3 of added stretch there, and more on finer grids); so
//! the file needs `EXT_meshopt_compression` alone. The codec sees byte-wise differences
//! between consecutive elements, so the order of the vertices matters as much as the
//! rounding (see [`super::pack`]).
//!
//! The codecs are meshoptimizer's, through the `meshopt` crate. The extension fixes their
//! format versions: version 0 of the attribute codec (header byte `0xa0`; newer versions
//! belong to `KHR_meshopt_compression`), version 1 of the index codecs (`0xe1`, `0xd1`).
//!
//! [the specification]: https://github.com/KhronosGroup/glTF/tree/main/extensions/2.0/Vendor/EXT_meshopt_compression

/// The extension's name, as `extensionsUsed` and buffer views spell it.
pub(crate) const EXTENSION: &str = "EXT_meshopt_compression";

/// The attribute codec's version that `EXT_meshopt_compression` decoders read.
const ATTRIBUTE_VERSION: i32 = 0;

/// The compression level given to the attribute codec (ignored by version 0, which has one).
const ATTRIBUTE_LEVEL: i32 = 2;

/// Which bitstream a view is stored in (the extension's `mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mode {
    /// Elements of any size, a multiple of 4 bytes up to 256: vertex attributes, morph
    /// target deltas, animation data.
    Attributes,
    /// Triangle-list indices, 2 or 4 bytes each, three per triangle. The decoder may return
    /// each triangle's indices rotated (the same triangle, wound the same way).
    Triangles,
    /// Any sequence of 2- or 4-byte indices, returned exactly.
    Indices,
}

impl Mode {
    /// The extension's name for it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Mode::Attributes => "ATTRIBUTES",
            Mode::Triangles => "TRIANGLES",
            Mode::Indices => "INDICES",
        }
    }
}

/// What a decoder does to attribute data after decompressing it (the extension's `filter`;
/// of its four, the two the writer uses: the octahedral and quaternion filters are for unit
/// vectors and rotations, which a page's normal deltas and weights are not).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Filter {
    /// Nothing: the data is used as stored.
    None,
    /// Floats as a mantissa and an exponent in each 32-bit word ([`exponential`]).
    Exponential,
}

impl Filter {
    /// The extension's name for it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Filter::None => "NONE",
            Filter::Exponential => "EXPONENTIAL",
        }
    }
}

/// How a buffer view is stored: its bitstream, filter and elements (the extension's `mode`,
/// `filter`, `count` and `byteStride`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Layout {
    /// The bitstream.
    pub(crate) mode: Mode,
    /// The filter a decoder applies after decompressing.
    pub(crate) filter: Filter,
    /// Elements in the view.
    pub(crate) count: usize,
    /// Bytes per element.
    pub(crate) stride: usize,
}

impl Layout {
    /// The view's bytes once decompressed: `count × stride`.
    #[must_use]
    pub(crate) fn bytes(&self) -> u64 {
        self.count as u64 * self.stride as u64
    }

    /// The most bytes [`compress`] makes of a view of this layout, whatever its data
    /// (meshoptimizer's own bounds, `meshopt_encode*Bound`).
    #[must_use]
    pub(crate) fn bound(&self) -> u64 {
        let (count, stride) = (self.count as u64, self.stride as u64);
        match self.mode {
            Mode::Attributes => {
                // Blocks of up to 256 elements, a multiple of the codec's groups of 16: per
                // block a control byte for every 4 bytes of an element, and per byte of an
                // element a header of 2 bits a group and a byte for every element; then a
                // header byte, and the tail (the first element, padded to at least 32 bytes).
                let block = ((8192 / stride) & !15).min(256);
                let blocks = count.div_ceil(block);
                let header = (block / 16).div_ceil(4);
                let tail = (stride + stride / 4).max(32);
                1 + blocks * (stride / 4 + stride * (header + block)) + tail
            }
            // Bounded by the largest index the view may hold: 2^(8 × stride) − 1.
            Mode::Triangles => {
                let groups = (8 * stride + 1).div_ceil(7);
                1 + count / 3 * (2 + 3 * groups) + 16
            }
            Mode::Indices => {
                let groups = (8 * stride + 2).div_ceil(7);
                1 + count * groups + 4
            }
        }
    }
}

/// A buffer view's compressed form: the bytes, and what the extension's JSON says of them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Compressed {
    /// The bitstream.
    pub(crate) bytes: Vec<u8>,
    /// How it is laid out.
    pub(crate) layout: Layout,
}

/// Compresses `data`, laid out as `layout` says (little-endian, as glTF stores it; already
/// filtered when the layout's filter is not [`Filter::None`]).
///
/// # Panics
///
/// If `data` is not `count × stride` bytes, or the mode, filter and stride break the
/// extension's rules: attributes need a stride that is a multiple of 4 up to 256; triangles
/// and indices a stride of 2 or 4, no filter, and for triangles a count that is a multiple of
/// 3.
#[must_use]
pub(crate) fn compress(data: &[u8], layout: Layout) -> Compressed {
    let Layout {
        mode,
        filter,
        count,
        stride,
    } = layout;
    check_layout(data.len(), count, stride, mode, filter);
    let bytes = match mode {
        Mode::Attributes => encode_attributes(data, stride),
        Mode::Triangles | Mode::Indices => {
            let indices = widen(data, stride);
            let encoded = if mode == Mode::Triangles {
                ::meshopt::encode_index_buffer(&indices, vertex_bound(&indices))
            } else {
                ::meshopt::encode_index_sequence(&indices, vertex_bound(&indices))
            };
            encoded.expect("the index codecs encode any indices")
        }
    };
    Compressed { bytes, layout }
}

/// The rules the extension puts on a view's layout.
fn check_layout(len: usize, count: usize, stride: usize, mode: Mode, filter: Filter) {
    assert_eq!(
        Some(len),
        count.checked_mul(stride),
        "{count} elements of {stride} bytes"
    );
    match mode {
        Mode::Attributes => {
            assert!(
                stride > 0 && stride.is_multiple_of(4) && stride <= 256,
                "attribute stride {stride}"
            );
        }
        Mode::Triangles | Mode::Indices => {
            assert!(stride == 2 || stride == 4, "index stride {stride}");
            assert_eq!(filter, Filter::None, "indices take no filter");
            assert!(
                mode != Mode::Triangles || count.is_multiple_of(3),
                "{count} triangle indices"
            );
        }
    }
}

/// Little-endian 2- or 4-byte indices as `u32`.
fn widen(data: &[u8], stride: usize) -> Vec<u32> {
    if stride == 2 {
        data.chunks_exact(2)
            .map(|b| u32::from(u16::from_le_bytes([b[0], b[1]])))
            .collect()
    } else {
        data.chunks_exact(4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    }
}

/// The vertex count the index encoders size their output for: one past the largest index.
fn vertex_bound(indices: &[u32]) -> usize {
    indices.iter().max().map_or(0, |&m| m as usize + 1)
}

/// Calls `$f::<N>` for the attribute stride `$stride` (a multiple of 4 up to 256): the
/// crate's codec functions take elements as a type of that size.
macro_rules! by_stride {
    ($stride:expr, $f:ident $args:tt) => {
        by_stride!(@arms $stride, $f $args;
            4 8 12 16 20 24 28 32 36 40 44 48 52 56 60 64 68 72 76 80 84 88 92 96 100 104 108
            112 116 120 124 128 132 136 140 144 148 152 156 160 164 168 172 176 180 184 188 192
            196 200 204 208 212 216 220 224 228 232 236 240 244 248 252 256)
    };
    (@arms $stride:expr, $f:ident $args:tt; $($n:literal)*) => {
        match $stride {
            $($n => $f::<$n> $args,)*
            other => unreachable!("attribute stride {other}"),
        }
    };
}

/// One element of `N` bytes, the type the crate's attribute codec reads and writes.
#[derive(Clone, Copy)]
#[repr(transparent)]
struct Element<const N: usize>([u8; N]);

impl<const N: usize> Default for Element<N> {
    fn default() -> Self {
        Element([0; N])
    }
}

fn encode_attributes(data: &[u8], stride: usize) -> Vec<u8> {
    fn encode<const N: usize>(data: &[u8]) -> Vec<u8> {
        let elements: Vec<Element<N>> = data
            .chunks_exact(N)
            .map(|c| Element(c.try_into().expect("N bytes")))
            .collect();
        ::meshopt::encode_vertex_buffer_level(&elements, ATTRIBUTE_LEVEL, Some(ATTRIBUTE_VERSION))
            .expect("the attribute codec encodes any elements")
    }
    by_stride!(stride, encode(data))
}

/// Decompresses a view as an `EXT_meshopt_compression` decoder does, before any filter:
/// `count × stride` bytes, or `None` if `bytes` is not a valid bitstream of that layout.
///
/// # Panics
///
/// On a layout [`compress`] refuses.
#[cfg(test)]
pub(crate) fn decompress(bytes: &[u8], count: usize, stride: usize, mode: Mode) -> Option<Vec<u8>> {
    check_layout(count * stride, count, stride, mode, Filter::None);
    fn decode<const N: usize>(bytes: &[u8], count: usize) -> Option<Vec<u8>> {
        let elements: Vec<Element<N>> = ::meshopt::decode_vertex_buffer(bytes, count).ok()?;
        Some(elements.iter().flat_map(|e| e.0).collect())
    }
    match (mode, stride) {
        (Mode::Attributes, _) => by_stride!(stride, decode(bytes, count)),
        (Mode::Triangles, 2) => narrow(::meshopt::decode_index_buffer::<u16>(bytes, count)),
        (Mode::Triangles, _) => narrow(::meshopt::decode_index_buffer::<u32>(bytes, count)),
        (Mode::Indices, 2) => narrow(::meshopt::decode_index_sequence::<u16>(bytes, count)),
        (Mode::Indices, _) => narrow(::meshopt::decode_index_sequence::<u32>(bytes, count)),
    }
}

/// Decoded indices as little-endian bytes.
#[cfg(test)]
fn narrow<T: bytemuck::Pod>(indices: ::meshopt::Result<Vec<T>>) -> Option<Vec<u8>> {
    indices.ok().map(|i| bytemuck::cast_slice(&i).to_vec())
}

/// Rounds `values`, vectors of `components` floats, to multiples of 2^`exponent` for the
/// exponential filter, and returns the 32-bit words to store (the filter's input:
/// `(e << 24) | (m & 0xff_ffff)`, decoding to m × 2^e; [`exponential_value`] gives that
/// float). Each value moves by at most half a step.
///
/// The step is absolute, so that a position's or a normal's error is bounded in its own
/// units whatever the data. Every component (x of every vector, y of every vector, …) keeps
/// one exponent, `exponent` unless its largest magnitude needs more than the filter's 24-bit
/// mantissa at that step, when it takes the smallest exponent that holds it. With one
/// exponent per component the top byte of every word repeats, and along smooth data the
/// mantissas change slowly: what the attribute codec compresses best.
///
/// # Panics
///
/// If `components` is 0 or does not divide `values.len()`, or a value is not finite.
#[must_use]
pub(crate) fn exponential(values: &[f32], components: usize, exponent: i32) -> Vec<u32> {
    assert!(
        components > 0 && values.len().is_multiple_of(components),
        "{} values in vectors of {components}",
        values.len()
    );
    assert!(
        values.iter().all(|v| v.is_finite()),
        "the exponential filter stores finite values"
    );
    let exponents: Vec<i32> = (0..components)
        .map(|c| {
            let largest = (values[c..].iter().step_by(components)).fold(0.0f32, |m, v| m.max(v.abs()));
            exponent
                .max(exponent_for(largest))
                .clamp(MIN_EXPONENT, MAX_EXPONENT)
        })
        .collect();
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let e = exponents[i % components];
            let m = (f64::from(v) * (-f64::from(e)).exp2()).round() as i64;
            let m = m.clamp(-MANTISSA_LIMIT, MANTISSA_LIMIT) as i32;
            ((e as u32) << 24) | (m as u32 & 0x00ff_ffff)
        })
        .collect()
}

/// The largest magnitude of the filter's signed 24-bit mantissa.
const MANTISSA_LIMIT: i64 = (1 << 23) - 1;

/// The exponents [`exponential`] uses: the decoder builds 2^e as an `f32` from its bits, so
/// e stays well inside the normal range.
const MIN_EXPONENT: i32 = -100;
const MAX_EXPONENT: i32 = 100;

/// The smallest exponent e at which `largest` rounds to a mantissa within the filter's 24
/// bits.
fn exponent_for(largest: f32) -> i32 {
    let largest = f64::from(largest);
    if largest == 0.0 {
        return MIN_EXPONENT;
    }
    let fits = |e: i32| (largest * (-f64::from(e)).exp2()).round() <= MANTISSA_LIMIT as f64;
    let mut e = largest.log2().floor() as i32 - 22;
    while !fits(e) {
        e += 1;
    }
    while fits(e - 1) {
        e -= 1;
    }
    e
}

/// The exponent of the largest power of two not above `step` (> 0): the step
/// [`exponential`] rounds to for a wanted precision.
#[must_use]
pub(crate) fn step_exponent(step: f64) -> i32 {
    assert!(step > 0.0 && step.is_finite(), "step {step}");
    (step.log2().floor() as i32).clamp(MIN_EXPONENT, MAX_EXPONENT)
}

/// The step exponent for positions and position deltas under `--compress`: the largest
/// power of two not above `max_error × shortest_edge` (metres), the playback bound times the
/// shortest paper edge. Rounding both ends of an edge of length L by up to half a step each
/// changes its length by about step / L at most, so the stretch this adds stays near the
/// bound the keys were placed for, on any grid and any page size; on the default page (edges
/// of 4.5 mm, bound 1e-3) it is 2^-18 m, which adds 1.4e-3 of stretch and 2.5e-5 page
/// heights on the default turn.
#[must_use]
pub(crate) fn position_exponent(max_error: f64, shortest_edge: f64) -> i32 {
    step_exponent(max_error * shortest_edge)
}

/// The step exponent for normal deltas under `--compress`: normals are unit vectors whose
/// deltas reach 2 on a page that turns over, and 2^-8 keeps what is shown within about 0.2°
/// of the uncompressed normals.
pub(crate) const NORMAL_EXPONENT: i32 = -8;

/// The float a word stored for the exponential filter decodes to: its low 24 bits as a
/// signed mantissa m, its top 8 bits as a signed exponent e, the value m × 2^e (exact in
/// `f32`).
#[must_use]
pub(crate) fn exponential_value(word: u32) -> f32 {
    let m = ((word << 8) as i32) >> 8;
    let e = (word as i32) >> 24;
    (f64::from(m) * f64::from(e).exp2()) as f32
}

/// `x` in [0, 1] as an unsigned normalized 16-bit integer (glTF's `UNSIGNED_SHORT` with
/// `normalized`, which reads back as `q / 65535`), rounded to nearest.
#[must_use]
pub(crate) fn unorm16(x: f32) -> u16 {
    (f64::from(x.clamp(0.0, 1.0)) * 65535.0).round() as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(mode: Mode, filter: Filter, count: usize, stride: usize) -> Layout {
        Layout {
            mode,
            filter,
            count,
            stride,
        }
    }

    /// A smooth field of `n` vec3s, like a morph target's deltas along a grid.
    fn smooth(n: usize) -> Vec<f32> {
        (0..n)
            .flat_map(|i| {
                let t = i as f32 / 37.0;
                [0.1 * t.sin(), 0.05 * (1.3 * t).cos() - 0.02, -0.2 * t / (1.0 + t)]
            })
            .collect()
    }

    fn bytes_of(values: &[f32]) -> Vec<u8> {
        values.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    #[test]
    fn attributes_come_back_exactly_at_every_stride_and_count() {
        // Counts around the codec's groups of 16 and blocks of up to 256 elements.
        for stride in [4, 8, 12, 16, 28, 64, 256] {
            for count in [0, 1, 15, 16, 17, 255, 256, 257, 1000, 4097] {
                let data: Vec<u8> = (0..count * stride)
                    .map(|i| (i * 7 + i / stride * 3 + (i * i) % 11) as u8)
                    .collect();
                let c = compress(&data, layout(Mode::Attributes, Filter::None, count, stride));
                assert_eq!(
                    c.bytes[0], 0xa0,
                    "version 0 header, stride {stride} count {count}"
                );
                assert_eq!(
                    decompress(&c.bytes, count, stride, Mode::Attributes).as_deref(),
                    Some(&data[..]),
                    "stride {stride} count {count}"
                );
            }
        }
    }

    #[test]
    fn the_bounds_are_meshoptimizers_and_hold_for_data_that_does_not_compress() {
        // Bytes with no pattern the codecs can use: an xorshift sequence.
        let mut state = 0x9e37_79b9u32;
        let mut noise = |n: usize| -> Vec<u8> {
            (0..n)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    state as u8
                })
                .collect()
        };
        for stride in [4, 12, 20, 256] {
            for count in [0, 1, 17, 256, 1000] {
                let l = layout(Mode::Attributes, Filter::None, count, stride);
                // SAFETY: a pure function of two sizes, with the preconditions it asserts
                // (a stride that is a multiple of 4, up to 256) met.
                let theirs = unsafe { ::meshopt::ffi::meshopt_encodeVertexBufferBound(count, stride) };
                assert_eq!(l.bound(), theirs as u64, "stride {stride} count {count}");
                let c = compress(&noise(count * stride), l);
                assert!(c.bytes.len() as u64 <= l.bound(), "stride {stride} count {count}");
            }
        }
        for (stride, vertices) in [(2, 1usize << 16), (4, 1 << 32)] {
            let (t, i) = (
                layout(Mode::Triangles, Filter::None, 3000, stride),
                layout(Mode::Indices, Filter::None, 3000, stride),
            );
            // SAFETY: as above; the index count is a multiple of 3.
            let (ts, is) = unsafe {
                (
                    ::meshopt::ffi::meshopt_encodeIndexBufferBound(3000, vertices),
                    ::meshopt::ffi::meshopt_encodeIndexSequenceBound(3000, vertices),
                )
            };
            assert_eq!((t.bound(), i.bound()), (ts as u64, is as u64), "stride {stride}");
        }
    }

    #[test]
    fn smooth_floats_shrink_and_come_back_exactly() {
        let values = smooth(2000);
        let data = bytes_of(&values);
        let c = compress(&data, layout(Mode::Attributes, Filter::None, 2000, 12));
        assert_eq!(
            decompress(&c.bytes, 2000, 12, Mode::Attributes),
            Some(data.clone())
        );
        assert!(c.bytes.len() < data.len(), "{} of {}", c.bytes.len(), data.len());
    }

    /// Triangles as sets of rotations: the codec may rotate a triangle's indices.
    fn canonical(indices: &[u32]) -> Vec<[u32; 3]> {
        indices
            .chunks_exact(3)
            .map(|t| {
                let r = (0..3).min_by_key(|&r| t[r]).unwrap();
                [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
            })
            .collect()
    }

    /// A grid's triangles, as the page writes them: two a quad, along its (+x, +y) diagonal.
    fn grid_triangles(cols: u32, rows: u32, first: u32) -> Vec<u32> {
        let at = |i: u32, j: u32| first + j * (cols + 1) + i;
        let mut out = Vec::new();
        for j in 0..rows {
            for i in 0..cols {
                out.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                out.extend([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        out
    }

    #[test]
    fn triangles_come_back_the_same_and_wound_the_same_way() {
        for (indices, stride) in [
            (grid_triangles(24, 36, 0), 2),
            (grid_triangles(24, 36, 925), 2),
            (grid_triangles(300, 300, 0), 4),
            (vec![5, 0, 70000], 4),
            (vec![], 2),
        ] {
            let data: Vec<u8> = if stride == 2 {
                indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect()
            } else {
                indices.iter().flat_map(|&i| i.to_le_bytes()).collect()
            };
            let c = compress(
                &data,
                layout(Mode::Triangles, Filter::None, indices.len(), stride),
            );
            assert_eq!(c.bytes[0], 0xe1, "version 1 header");
            let back = decompress(&c.bytes, indices.len(), stride, Mode::Triangles).expect("decodes");
            assert_eq!(canonical(&widen(&back, stride)), canonical(&indices));
            if indices.len() > 1000 {
                // About a byte a triangle once the first vertex is 0, more for a part whose
                // vertices start later.
                assert!(
                    3 * c.bytes.len() < 2 * data.len(),
                    "{} of {}",
                    c.bytes.len(),
                    data.len()
                );
            }
        }
    }

    #[test]
    fn index_sequences_come_back_exactly() {
        for (indices, stride) in [
            ((0..500).map(|i| i * 3 % 1000).collect::<Vec<u32>>(), 2),
            (vec![7, 1 << 29, 0, 12], 4),
            (vec![0], 2),
        ] {
            let data: Vec<u8> = if stride == 2 {
                indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect()
            } else {
                indices.iter().flat_map(|&i| i.to_le_bytes()).collect()
            };
            let c = compress(&data, layout(Mode::Indices, Filter::None, indices.len(), stride));
            assert_eq!(c.bytes[0], 0xd1, "version 1 header");
            assert_eq!(
                decompress(&c.bytes, indices.len(), stride, Mode::Indices),
                Some(data)
            );
        }
    }

    #[test]
    fn a_bitstream_of_another_layout_is_refused() {
        let data = bytes_of(&smooth(100));
        let c = compress(&data, layout(Mode::Attributes, Filter::None, 100, 12));
        assert_eq!(decompress(&c.bytes, 100, 16, Mode::Attributes), None);
        assert_eq!(
            decompress(&c.bytes[..c.bytes.len() - 1], 100, 12, Mode::Attributes),
            None
        );
    }

    #[test]
    #[should_panic(expected = "attribute stride 6")]
    fn attributes_need_a_stride_of_whole_words() {
        let _ = compress(&[0; 12], layout(Mode::Attributes, Filter::None, 2, 6));
    }

    #[test]
    #[should_panic(expected = "indices take no filter")]
    fn indices_take_no_filter() {
        let _ = compress(&[0; 6], layout(Mode::Triangles, Filter::Exponential, 3, 2));
    }

    #[test]
    fn the_exponential_filter_decodes_as_the_codec_does_within_half_a_step() {
        let values = smooth(3000);
        for exponent in [-24, -19, -12, -6, 0] {
            let words = exponential(&values, 3, exponent);
            // meshoptimizer's own filter decoder agrees with ours, bit for bit.
            let mut decoded: Vec<[u32; 3]> = words.chunks_exact(3).map(|w| [w[0], w[1], w[2]]).collect();
            ::meshopt::decode_filter_exp(&mut decoded);
            for (i, (&w, &d)) in words.iter().zip(decoded.iter().flatten()).enumerate() {
                let ours = exponential_value(w);
                assert_eq!(ours.to_bits(), d, "value {i} at 2^{exponent}");
                let error = (f64::from(ours) - f64::from(values[i])).abs();
                assert!(
                    error <= f64::from(exponent).exp2() / 2.0,
                    "value {i} at 2^{exponent}: {error}"
                );
            }
            // One exponent, the step asked for: the top byte of every word.
            assert!(
                words.iter().all(|&w| (w as i32) >> 24 == exponent),
                "2^{exponent}"
            );
        }
    }

    #[test]
    fn the_exponential_filter_widens_a_step_its_mantissa_cannot_hold() {
        // 0.3 in steps of 2^-30 needs a 29-bit mantissa: x takes 2^-24, y keeps 2^-30.
        let values = [0.3, 1e-4, -0.25, -2e-4];
        let words = exponential(&values, 2, -30);
        assert_eq!(
            words.iter().map(|&w| (w as i32) >> 24).collect::<Vec<_>>(),
            [-24, -30, -24, -30]
        );
        for (&w, &v) in words.iter().zip(&values) {
            let step = f64::from((w as i32) >> 24).exp2();
            assert!((f64::from(exponential_value(w)) - f64::from(v)).abs() <= step / 2.0);
        }
        assert_eq!(exponent_for(0.3), -24);
        assert!(0.3f64 * 2f64.powi(25) > MANTISSA_LIMIT as f64);
    }

    #[test]
    fn the_exponential_filter_keeps_zeros_signs_and_extremes() {
        let values = [0.0, -0.0, 2.0, -2.0, 1e-30, 3.0e5];
        for exponent in [-110, -8, 0, 20] {
            let back: Vec<f32> = (exponential(&values, 1, exponent).iter())
                .map(|&w| exponential_value(w))
                .collect();
            assert_eq!(back[0], 0.0);
            assert_eq!(back[3], -back[2], "{exponent}: {back:?}");
            // 3e5 needs a step of 2^-4 at least.
            let step = 2f32.powi(exponent.max(-4));
            for (b, v) in back.iter().zip(values) {
                assert!((b - v).abs() <= step / 2.0, "{exponent}: {back:?}");
            }
        }
        assert!(
            exponential(&[0.0; 6], 3, -12)
                .iter()
                .all(|&w| exponential_value(w) == 0.0)
        );
        assert_eq!(
            (step_exponent(1.0), step_exponent(0.99), step_exponent(3.8e-6)),
            (0, -1, -19)
        );
        // The default page: 24 × 36 quads over 108 × 175 mm, bound 1e-3.
        assert_eq!(position_exponent(1e-3, 0.108 / 24.0), -18);
    }

    #[test]
    fn unorm16_reads_back_within_half_a_step() {
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            let back = f64::from(unorm16(x)) / 65535.0;
            assert!((back - f64::from(x)).abs() <= 0.5 / 65535.0 + 1e-9, "{x}");
        }
        assert_eq!(
            (unorm16(0.0), unorm16(1.0), unorm16(-1.0), unorm16(2.0)),
            (0, 65535, 0, 65535)
        );
    }
}
