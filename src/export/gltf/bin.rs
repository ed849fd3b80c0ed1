//! The binary buffer, written view after view as the buffer plan lays it out: the mesh's
//! indices, base shape and UVs, embedded images, the animation's times and weights, then the
//! morph targets, streamed frame by frame; or under `--compress`, the bitstreams the first
//! pass made (and the images as they are).

use super::Prepared;
use super::key_time;
use super::plan::{Content, View};
use crate::export::{Control, stream, write_vec3s};
use crate::model::frame::FrameBuf;
use glam::Vec3;
use std::io::{self, Write};
use std::sync::Mutex;
use std::sync::atomic::AtomicU64;

/// Vertices, triangles or floats written as one piece between checks for cancellation.
const PIECE: usize = 1 << 16;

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

impl Prepared<'_> {
    /// Writes the binary buffer, every view in the order the plan lays them out.
    pub(super) fn write_bin(&self, w: &mut dyn Write, control: &Control) -> io::Result<()> {
        let mut w = Counted { inner: w, written: 0 };
        for view in self.plan.views() {
            if let Some(packed) = self.packed.as_ref().filter(|_| view.compressed.is_some()) {
                debug_assert_eq!(w.written, view.offset, "{view:?}");
                control.check()?;
                let c = packed.get(view.content).expect("a packed view");
                w.write_all(&c.bytes)?;
                w.write_all(&[0; 3][..view.padding()])?;
                continue;
            }
            debug_assert_eq!(w.written, view.offset, "{view:?}");
            self.write_view(view, &mut w, control)?;
        }
        debug_assert_eq!(w.written, self.plan.len());
        Ok(())
    }

    fn write_view(&self, view: &View, w: &mut Counted, control: &Control) -> io::Result<()> {
        let layout = &self.source.layout;
        match view.content {
            Content::Indices { part, .. } => {
                // A bare sheet's back face indexes its own vertex set, from 0.
                let first = match (self.plan.shared_face, part) {
                    (Some(g), crate::model::mesh::Part::Back) => g as u32,
                    _ => 0,
                };
                self.write_indices(layout.triangles(part), first, w, control)?;
            }
            Content::Positions => {
                let points = self.plan.shared_face.unwrap_or(self.base.0.len());
                write_pieces(&self.base.0[..points], w, control)?;
            }
            Content::Normals => write_pieces(&self.base.1, w, control)?,
            Content::Uvs => {
                let uvs = layout.uvs();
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
            }
            Content::Image(i) => {
                control.check()?;
                w.write_all(&self.images[i].bytes)?;
            }
            Content::Times => {
                let bytes: Vec<u8> = (self.source.animation.frames().iter())
                    .flat_map(|f| key_time(f.time).to_le_bytes())
                    .collect();
                w.write_all(&bytes)?;
            }
            Content::WeightIndices => w.write_all(&self.weights.index_data())?,
            Content::WeightValues => w.write_all(&self.weights.value_data())?,
            // Stored as they are, every target is in this one view (see
            // [`super::plan::targets_per_view`]).
            Content::Targets { first, count } => {
                debug_assert_eq!((first, count), (0, self.plan.frames - 1));
                return self.write_targets(w, control);
            }
        }
        w.write_all(&[0; 3][..view.padding()])
    }

    /// Writes `triangles`' indices less `first`, the first vertex of their vertex set.
    fn write_indices(
        &self,
        triangles: &[[u32; 3]],
        first: u32,
        w: &mut Counted,
        control: &Control,
    ) -> io::Result<()> {
        let mut bytes = Vec::new();
        for piece in triangles.chunks(PIECE) {
            control.check()?;
            bytes.clear();
            for &i in piece.iter().flatten() {
                let i = i - first;
                if self.plan.wide_indices {
                    bytes.extend_from_slice(&i.to_le_bytes());
                } else {
                    bytes.extend_from_slice(&(i as u16).to_le_bytes());
                }
            }
            w.write_all(&bytes)?;
        }
        Ok(())
    }

    /// Every morph target, POSITION then NORMAL deltas from the base, key after key (the
    /// first key is the base: it has none): the second pass over the frames.
    fn write_targets(&self, w: &mut Counted, control: &Control) -> io::Result<()> {
        let (source, frames) = (&self.source, self.plan.frames);
        let done = AtomicU64::new(frames as u64 + 1);
        let (base, verts) = (&self.base, self.plan.vertices);
        // Target buffers go back to a pool once written, so that each frame reuses memory
        // already mapped instead of faulting in a fresh allocation.
        let pool: Mutex<Vec<Vec<Vec3>>> = Mutex::new(Vec::new());
        stream::ordered(
            frames - 1,
            self.batches,
            FrameBuf::default,
            |frame, target| {
                let k = target + 1;
                control.check()?;
                let mut target = pool
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .pop()
                    .unwrap_or_default();
                target.resize(2 * verts, Vec3::ZERO);
                let (positions, normals) = target.split_at_mut(verts);
                source.geometry_with(k, frame, |i, p, n| {
                    positions[i] = p - base.0[i];
                    normals[i] = n - base.1[i];
                });
                Ok(target)
            },
            |_, target| {
                control.tick(&done, 2 * frames as u64)?;
                match self.plan.shared_face {
                    // The front face's position deltas alone, then every normal delta.
                    Some(g) => {
                        write_vec3s(w, &target[..g])?;
                        write_vec3s(w, &target[verts..])?;
                    }
                    None => write_vec3s(w, &target)?,
                }
                pool.lock().unwrap_or_else(|e| e.into_inner()).push(target);
                Ok(())
            },
        )
    }
}

/// Writes `f32` triples in pieces, checking for cancellation between them.
fn write_pieces(values: &[Vec3], w: &mut Counted, control: &Control) -> io::Result<()> {
    for piece in values.chunks(PIECE) {
        control.check()?;
        write_vec3s(w, piece)?;
    }
    Ok(())
}
