//! The binary buffer, written view after view as the buffer plan lays it out: each view's
//! bytes from the asset that planned it ([`Buffer::write_view`]), or under `--compress` the
//! bitstream it packed ([`Buffer::packed`]), then the view's padding. Every view is checked
//! (in debug builds) to start where the plan put it.

use super::meshopt::Compressed;
use super::plan::BufferPlan;
use crate::files::Control;
use glam::Vec3;
use std::fmt::Debug;
use std::io::{self, Write};

/// Vertices, triangles or floats written as one piece between checks for cancellation.
pub(crate) const PIECE: usize = 1 << 16;

/// An asset's buffer: its plan, and the bytes of each view.
pub(crate) trait Buffer {
    /// What a view holds, in the asset's terms (see [`super::plan::ViewSpec::content`]).
    type Content: Copy + Debug;

    /// The buffer's layout.
    fn plan(&self) -> &BufferPlan<Self::Content>;

    /// Writes the bytes of the view holding `content`, as they are (without padding),
    /// checking `control` between pieces of a long one.
    fn write_view(&self, content: Self::Content, w: &mut dyn Write, control: &Control) -> io::Result<()>;

    /// Under `--compress`, the bitstream of the view holding `content`.
    fn packed(&self, content: Self::Content) -> Option<&Compressed>;
}

/// A writer that counts what it is given, to check each view starts where it was planned.
struct Counted<'a> {
    inner: &'a mut dyn Write,
    written: u64,
}

impl Write for Counted<'_> {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(bytes)?;
        self.written += n as u64;
        Ok(n)
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.inner.write_all(bytes)?;
        self.written += bytes.len() as u64;
        Ok(())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

/// Writes `buffer`'s bytes, every view in the order its plan lays them out.
pub(crate) fn write_bin(buffer: &impl Buffer, w: &mut dyn Write, control: &Control) -> io::Result<()> {
    let plan = buffer.plan();
    let mut w = Counted { inner: w, written: 0 };
    for view in plan.views() {
        debug_assert_eq!(w.written, view.offset, "{view:?}");
        control.check()?;
        if view.compressed.is_some() {
            let c = buffer.packed(view.content).expect("a packed view");
            debug_assert_eq!(c.bytes.len() as u64, view.bytes, "{view:?}");
            w.write_all(&c.bytes)?;
        } else {
            buffer.write_view(view.content, &mut w, control)?;
        }
        debug_assert_eq!(w.written, view.offset + view.bytes, "{view:?}");
        w.write_all(&[0; 3][..view.padding()])?;
    }
    debug_assert_eq!(w.written, plan.len());
    Ok(())
}

/// Writes `f32` triples as little-endian bytes, straight from memory where the machine is
/// little-endian.
pub(crate) fn write_vec3s(w: &mut dyn Write, values: &[Vec3]) -> io::Result<()> {
    if cfg!(target_endian = "little") {
        w.write_all(bytemuck::cast_slice(values))
    } else {
        let bytes: Vec<u8> = (values.iter())
            .flat_map(|v| v.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        w.write_all(&bytes)
    }
}

/// Writes `f32` triples in pieces, checking for cancellation between them.
pub(crate) fn write_pieces(values: &[Vec3], w: &mut dyn Write, control: &Control) -> io::Result<()> {
    for piece in values.chunks(PIECE) {
        control.check()?;
        write_vec3s(w, piece)?;
    }
    Ok(())
}

/// Writes `f32`s as little-endian bytes.
pub(crate) fn write_floats(w: &mut dyn Write, values: &[f32]) -> io::Result<()> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    w.write_all(&bytes)
}

/// Writes texture coordinates as `f32` pairs, in pieces.
pub(crate) fn write_uvs(uvs: &[[f32; 2]], w: &mut dyn Write, control: &Control) -> io::Result<()> {
    let mut bytes = Vec::new();
    for piece in uvs.chunks(PIECE) {
        control.check()?;
        bytes.clear();
        for uv in piece {
            bytes.extend_from_slice(&uv[0].to_le_bytes());
            bytes.extend_from_slice(&uv[1].to_le_bytes());
        }
        w.write_all(&bytes)?;
    }
    Ok(())
}

/// Writes `triangles`' indices less `first` (the first vertex of their vertex set), 32-bit
/// when `wide`, in pieces.
pub(crate) fn write_indices(
    triangles: &[[u32; 3]],
    first: u32,
    wide: bool,
    w: &mut dyn Write,
    control: &Control,
) -> io::Result<()> {
    let mut bytes = Vec::new();
    for piece in triangles.chunks(PIECE) {
        control.check()?;
        bytes.clear();
        for &i in piece.iter().flatten() {
            let i = i - first;
            if wide {
                bytes.extend_from_slice(&i.to_le_bytes());
            } else {
                bytes.extend_from_slice(&(i as u16).to_le_bytes());
            }
        }
        w.write_all(&bytes)?;
    }
    Ok(())
}
