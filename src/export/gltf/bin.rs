//! The page's views' bytes, for the glTF layer's writer: the mesh's indices, base shape and
//! UVs, embedded images, the animation's times and weights, then the morph targets,
//! streamed frame by frame (the second pass over the frames); or under `--compress`, the
//! bitstreams the first pass made.

use super::Prepared;
use super::key_time;
use super::views::Content;
use crate::export::{Control, stream};
use crate::gltf::bin::{Buffer, write_indices, write_pieces, write_uvs, write_vec3s};
use crate::gltf::meshopt::Compressed;
use crate::gltf::plan::BufferPlan;
use crate::model::frame::FrameBuf;
use glam::Vec3;
use std::io::{self, Write};
use std::sync::Mutex;
use std::sync::atomic::AtomicU64;

impl Buffer for Prepared<'_> {
    type Content = Content;

    fn plan(&self) -> &BufferPlan<Content> {
        &self.plan.buffer
    }

    fn packed(&self, content: Content) -> Option<&Compressed> {
        self.packed.as_ref()?.get(content)
    }

    fn write_view(&self, content: Content, w: &mut dyn Write, control: &Control) -> io::Result<()> {
        let layout = &self.source.layout;
        match content {
            Content::Indices { part, .. } => {
                // A bare sheet's back face indexes its own vertex set, from 0.
                let first = match (self.plan.shared_face, part) {
                    (Some(g), crate::model::mesh::Part::Back) => g as u32,
                    _ => 0,
                };
                write_indices(layout.triangles(part), first, self.plan.wide_indices, w, control)
            }
            Content::Positions => {
                let points = self.plan.shared_face.unwrap_or(self.base.0.len());
                write_pieces(&self.base.0[..points], w, control)
            }
            Content::Normals => write_pieces(&self.base.1, w, control),
            Content::Uvs => write_uvs(&layout.uvs(), w, control),
            Content::Image(i) => w.write_all(&self.images[i].bytes),
            Content::Times => {
                let bytes: Vec<u8> = (self.source.animation.frames().iter())
                    .flat_map(|f| key_time(f.time).to_le_bytes())
                    .collect();
                w.write_all(&bytes)
            }
            Content::Weights => w.write_all(&self.weights.dense_data()),
            Content::WeightIndices => w.write_all(&self.weights.index_data()),
            Content::WeightValues => w.write_all(&self.weights.value_data()),
            // Stored as they are, every target is in this one view (see
            // [`super::views::targets_per_view`]).
            Content::Targets { first, count } => {
                debug_assert_eq!((first, count), (0, self.plan.targets));
                match self.basis {
                    Some(basis) => self.write_basis(&basis.targets, w, control),
                    None => self.write_targets(w, control),
                }
            }
        }
    }
}

impl Prepared<'_> {
    /// A basis's targets (each POSITION then NORMAL deltas for every vertex), as stored.
    fn write_basis(&self, targets: &[Vec<Vec3>], w: &mut dyn Write, control: &Control) -> io::Result<()> {
        for target in targets {
            control.check()?;
            self.write_target(target, w)?;
        }
        Ok(())
    }

    /// One target's deltas (POSITION for every vertex, then NORMAL) as the view stores them.
    fn write_target(&self, target: &[Vec3], w: &mut dyn Write) -> io::Result<()> {
        let verts = self.plan.vertices;
        match self.plan.shared_face {
            // The front face's position deltas alone, then every normal delta.
            Some(g) => {
                write_vec3s(w, &target[..g])?;
                write_vec3s(w, &target[verts..])
            }
            None => write_vec3s(w, target),
        }
    }

    /// Every morph target, POSITION then NORMAL deltas from the base, key after key (the
    /// first key is the base: it has none): the second pass over the frames.
    fn write_targets(&self, w: &mut dyn Write, control: &Control) -> io::Result<()> {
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
                self.write_target(&target, w)?;
                pool.lock().unwrap_or_else(|e| e.into_inner()).push(target);
                Ok(())
            },
        )
    }
}
