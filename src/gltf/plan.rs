//! The binary buffer's layout, worked out once from the asset's own description of its
//! views: every buffer view in the order it is written, with its offset, length, content and
//! how glTF reads it. The JSON's buffer views ([`super::json::views`]), the binary writer
//! ([`super::bin`]) and the size estimate all read the same plan, so they cannot disagree.
//!
//! An asset describes each view as a [`ViewSpec`]: its *content* (the asset's own key, by
//! which the writer later asks it for the bytes), its length stored as it is, the
//! [`Layout`] `--compress` stores it in, and its buffer-view target and stride. Under
//! `--compress` every view with a layout is written compressed (`EXT_meshopt_compression`):
//! the buffer holds the views' bitstreams, and each such view also has the place it takes
//! once decompressed, in a *fallback* buffer that holds no data (its `byteLength` only: a
//! decoder writes the views into memory of that size). A view without a layout (an image,
//! compressed already) is stored as it is either way.

use super::meshopt::Layout;
use gltf_json::buffer::Target;

/// `n` rounded up to a multiple of 4: every buffer view starts 4-byte aligned.
#[must_use]
pub(crate) fn pad4(n: u64) -> u64 {
    (n + 3) & !3
}

/// Whether vertex indices need 32 bits (16-bit indices may not use 65535, the restart value).
#[must_use]
pub(crate) fn wide_indices(vertices: usize) -> bool {
    vertices > usize::from(u16::MAX)
}

/// One buffer view as an asset describes it, before it is placed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ViewSpec<C> {
    /// What the view holds, in the asset's own terms.
    pub(crate) content: C,
    /// Its bytes stored as they are (before padding).
    pub(crate) bytes: u64,
    /// How `--compress` stores it; `None`: as it is, compressed or not (an image).
    pub(crate) packed: Option<Layout>,
    /// The buffer-view target: vertex attributes, indices, or neither (images, animation
    /// data).
    pub(crate) target: Option<Target>,
    /// The view's `byteStride`, for a view that several accessors read.
    pub(crate) stride: Option<usize>,
}

impl<C> ViewSpec<C> {
    /// A view of `bytes` bytes that `--compress` stores as `packed`, with no target or
    /// stride.
    pub(crate) fn new(content: C, bytes: u64, packed: Option<Layout>) -> ViewSpec<C> {
        ViewSpec {
            content,
            bytes,
            packed,
            target: None,
            stride: None,
        }
    }

    /// This view with the buffer-view target `target`.
    #[must_use]
    pub(crate) fn target(self, target: Target) -> ViewSpec<C> {
        ViewSpec {
            target: Some(target),
            ..self
        }
    }

    /// This view with the `byteStride` `stride`.
    #[must_use]
    pub(crate) fn stride(self, stride: Option<usize>) -> ViewSpec<C> {
        ViewSpec { stride, ..self }
    }
}

/// One buffer view placed: where it starts in the buffer, how many bytes it holds there
/// (before its padding) and what; compressed, where it lies once decompressed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct View<C> {
    /// What it holds, as its [`ViewSpec`] said.
    pub(crate) content: C,
    /// Where it starts in the buffer (a multiple of 4).
    pub(crate) offset: u64,
    /// Its bytes there: as they are, or its bitstream.
    pub(crate) bytes: u64,
    /// Compressed: its layout and place once decompressed.
    pub(crate) compressed: Option<Unpacked>,
    /// Its buffer-view target and stride, as its [`ViewSpec`] said.
    pub(crate) target: Option<Target>,
    pub(crate) stride: Option<usize>,
}

/// A compressed view once decompressed: its layout, and its place in the fallback buffer
/// (`layout.bytes()` from `offset`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Unpacked {
    pub(crate) layout: Layout,
    pub(crate) offset: u64,
}

impl<C> View<C> {
    /// The zero bytes written after the view's data, up to the next 4-byte boundary.
    pub(crate) fn padding(&self) -> usize {
        (pad4(self.bytes) - self.bytes) as usize
    }
}

/// The compressed size of each view under `--compress`: its bytes as compressed (or an
/// upper bound on them, for an estimate), given its content and layout.
pub(crate) type CompressedLen<'a, C> = &'a dyn Fn(C, Layout) -> u64;

/// Every buffer view of an asset's one buffer, in the order they are written.
#[derive(Clone, Debug)]
pub(crate) struct BufferPlan<C> {
    views: Vec<View<C>>,
    len: u64,
    /// Under `--compress`, the fallback buffer's length: every view decompressed.
    fallback_len: Option<u64>,
}

impl<C: Copy> BufferPlan<C> {
    /// The views `specs` placed one after the other, each 4-byte aligned; under
    /// `--compress` (`compressed` given), every view with a layout compressed to the bytes
    /// `compressed` gives.
    pub(crate) fn new(
        specs: impl IntoIterator<Item = ViewSpec<C>>,
        compressed: Option<CompressedLen<C>>,
    ) -> BufferPlan<C> {
        let (mut offset, mut fallback) = (0, 0);
        let views = specs
            .into_iter()
            .map(|spec| {
                let packed = compressed.and_then(|len| Some((spec.packed?, len)));
                let (bytes, compressed) = match packed {
                    Some((layout, len)) => {
                        let unpacked = Unpacked {
                            layout,
                            offset: fallback,
                        };
                        fallback += pad4(layout.bytes());
                        (len(spec.content, layout), Some(unpacked))
                    }
                    None => (spec.bytes, None),
                };
                let view = View {
                    content: spec.content,
                    offset,
                    bytes,
                    compressed,
                    target: spec.target,
                    stride: spec.stride,
                };
                offset += pad4(bytes);
                view
            })
            .collect();
        BufferPlan {
            views,
            len: offset,
            fallback_len: compressed.map(|_| fallback),
        }
    }

    /// The buffer's length in bytes, padding included.
    pub(crate) fn len(&self) -> u64 {
        self.len
    }

    /// Under `--compress`, the fallback buffer's length: where the views lie decompressed.
    pub(crate) fn fallback_len(&self) -> Option<u64> {
        self.fallback_len
    }

    /// Every view, in the order they are written.
    pub(crate) fn views(&self) -> &[View<C>] {
        &self.views
    }

    /// Bytes of the largest view stored as it is: what a writer that builds one view at a
    /// time holds at once.
    pub(crate) fn largest_plain_view(&self) -> u64 {
        (self.views.iter())
            .filter(|v| v.compressed.is_none())
            .map(|v| v.bytes)
            .max()
            .unwrap_or(0)
    }

    /// The bytes of every compressed view's bitstream together: what a writer that packs
    /// them before writing holds.
    pub(crate) fn compressed_bytes(&self) -> u64 {
        (self.views.iter())
            .filter(|v| v.compressed.is_some())
            .map(|v| v.bytes)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::super::meshopt::{Filter, Mode};
    use super::*;

    fn attributes(count: usize) -> Option<Layout> {
        Some(Layout {
            mode: Mode::Attributes,
            filter: Filter::None,
            count,
            stride: 4,
        })
    }

    #[test]
    fn views_follow_each_other_aligned_and_compressed_ones_have_a_place_in_the_fallback() {
        let specs = [
            ViewSpec::new(0, 6, attributes(3)).target(Target::ElementArrayBuffer),
            ViewSpec::new(1, 7, None),
            ViewSpec::new(2, 12, attributes(3)).stride(Some(4)),
        ];
        let plain = BufferPlan::new(specs, None);
        let offsets: Vec<u64> = plain.views().iter().map(|v| v.offset).collect();
        assert_eq!(offsets, [0, 8, 16]);
        assert_eq!((plain.len(), plain.fallback_len()), (28, None));
        assert_eq!(plain.views()[0].padding(), 2);
        assert_eq!(plain.views()[0].target, Some(Target::ElementArrayBuffer));
        assert_eq!(plain.views()[2].stride, Some(4));
        assert_eq!(plain.largest_plain_view(), 12);
        // Compressed, every view with a layout takes 5 bytes; the image keeps its 7.
        let packed = BufferPlan::new(specs, Some(&|_, _| 5));
        let offsets: Vec<u64> = packed.views().iter().map(|v| v.offset).collect();
        assert_eq!(offsets, [0, 8, 16]);
        assert_eq!(packed.len(), 24);
        assert!(packed.views()[1].compressed.is_none());
        let fallback: Vec<u64> = (packed.views().iter())
            .filter_map(|v| Some(v.compressed?.offset))
            .collect();
        assert_eq!(fallback, [0, 12]);
        assert_eq!(packed.fallback_len(), Some(24));
        assert_eq!(packed.compressed_bytes(), 10);
    }
}
