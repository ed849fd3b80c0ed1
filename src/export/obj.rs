//! OBJ sequence writer: `STEM_0001.obj` … `STEM_NNNN.obj`, one shared `STEM.mtl`, and a
//! `STEM.json` sidecar with the per-frame curl parameters.
//!
//! Every frame lists the same vertices in the same order (that of [`crate::mesh`], the same as
//! the glTF export), so mesh-sequence importers see identical topology. Only the `v` and `vn`
//! lines change from frame to frame; the `vt` and `f` lines are built once and copied. Floats
//! are written in their shortest round-trip form, so re-reading a file gives back exactly the
//! `f32` values computed. Each part of the page (front, back, rim) has its own material;
//! printed images are copied beside the sequence and named by `map_Kd`.

use super::atomic::Staging;
use super::frames::{Metadata, Scratch, Source};
use super::images::{self, Image};
use super::{Control, Summary, file_stem, frame_label};
use crate::mesh::{MeshLayout, Part};
use crate::sample::{Animation, FrameMetrics};
use crate::{Error, Format, Options, Result};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::AtomicU64;

/// Writes the text of OBJ files of one export's mesh.
pub(crate) struct ObjText<'a> {
    source: &'a Source<'a>,
    mtl_name: String,
    vt: Vec<u8>,
    faces: Vec<u8>,
}

impl<'a> ObjText<'a> {
    /// OBJ text for `source`'s frames, naming materials from `mtl_name`.
    pub(crate) fn new(source: &'a Source<'a>, mtl_name: String) -> ObjText<'a> {
        ObjText {
            vt: vt_lines(&source.layout),
            faces: face_lines(&source.layout),
            source,
            mtl_name,
        }
    }

    /// Frame `k` as a whole OBJ file, and the frame's metrics.
    pub(crate) fn frame(&self, k: usize, s: &mut Scratch) -> (FrameMetrics, Vec<u8>) {
        let metrics = self.source.frame(k, s);
        let mut out = Vec::with_capacity(self.vt.len() + self.faces.len() + 90 * s.positions.len());
        let info = self.source.animation.frames()[k];
        let p = info.params;
        let _ = writeln!(
            out,
            "# pagecurl frame {} of {}: time {} s, t {}, theta {}, apex_y {}, rotation {}",
            k + 1,
            self.source.frames(),
            info.time,
            info.t,
            p.theta,
            p.apex_y,
            p.rotation
        );
        let _ = writeln!(out, "mtllib {}\no page", self.mtl_name);
        for v in &s.positions {
            put_floats(&mut out, b"v", &v.to_array());
        }
        out.extend_from_slice(&self.vt);
        for n in &s.normals {
            put_floats(&mut out, b"vn", &n.to_array());
        }
        out.extend_from_slice(&self.faces);
        (metrics, out)
    }
}

/// The `.mtl` text: one material per part, with its printed image if there is one.
fn mtl_text(layout: &MeshLayout, images: &[Image], stem: &str) -> String {
    let mut out = String::from("# pagecurl paper\n");
    for part in layout.parts() {
        let image = images.iter().find(|i| i.part == part);
        // Kd is the same linear off-white as the glTF materials; white under an image.
        let kd = match (part, image) {
            (_, Some(_)) => "1 1 1",
            (Part::Rim, None) => "0.8 0.77 0.7",
            _ => "0.913 0.879 0.807",
        };
        out.push_str(&format!(
            "\nnewmtl {}\nKa 0 0 0\nKd {kd}\nKs 0.04 0.04 0.04\nNs 10\nd 1\nillum 2\n",
            material(part)
        ));
        if let Some(image) = image {
            out.push_str(&format!("map_Kd {}\n", image.file_name(stem)));
        }
    }
    out
}

fn material(part: Part) -> String {
    format!("paper_{}", part.name())
}

/// Exports the sequence for output path `path` (`DIR/STEM.obj`) into `dir`.
pub(crate) fn export(
    path: &Path,
    dir: &Path,
    animation: &Animation,
    options: &Options,
    control: &Control,
) -> Result<Summary> {
    let source = Source::new(animation, options);
    let images = images::load(options)?;
    let frames = source.frames();
    let stem = file_stem(path);
    let mtl_name = format!("{stem}.mtl");
    let names: Vec<String> = (0..frames)
        .map(|k| format!("{stem}_{}.obj", frame_label(k, frames)))
        .collect();
    let text = ObjText::new(&source, mtl_name.clone());

    let mut staging = Staging::default();
    let mut bytes = 0;
    let mut metrics = Vec::with_capacity(frames);
    let done = AtomicU64::new(0);
    // A frame's text is about 100 bytes a vertex.
    let batch = super::stream::batch_len(100 * source.layout.vertex_count());
    super::stream::ordered(
        frames,
        batch,
        || source.scratch(),
        |s, k| {
            control.check().map_err(|e| super::io_error(path, e))?;
            Ok::<_, Error>(text.frame(k, s))
        },
        |k, (m, file)| {
            metrics.push(m);
            bytes += staging.write(&path.with_file_name(&names[k]), |w| {
                control.tick(&done, frames as u64)?;
                w.write_all(&file)
            })?;
            Ok(())
        },
    )?;
    bytes += stage_companions(&mut staging, path, &source, &images, &metrics, names.clone())?;
    control
        .step(frames as u64, frames as u64)
        .map_err(|e| super::io_error(dir, e))?;
    let files = staging.commit()?;
    remove_stale_frames(dir, &stem, &names)?;
    Ok(Summary::new(Format::Obj, &source, bytes, files, &metrics))
}

/// Stages what an OBJ-based export writes beside its geometry: `STEM.mtl`, copies of the
/// printed images, and the `STEM.json` sidecar listing `files`. Returns the bytes written.
pub(crate) fn stage_companions(
    staging: &mut Staging,
    path: &Path,
    source: &Source,
    images: &[Image],
    metrics: &[FrameMetrics],
    files: Vec<String>,
) -> Result<u64> {
    let stem = file_stem(path);
    let mtl = mtl_text(&source.layout, images, &stem);
    let mut bytes = staging.write(&path.with_file_name(format!("{stem}.mtl")), |w| {
        w.write_all(mtl.as_bytes())
    })?;
    for image in images {
        bytes += staging.write(&path.with_file_name(image.file_name(&stem)), |w| {
            w.write_all(&image.bytes)
        })?;
    }
    let sidecar = Metadata::new(source, metrics, Some(files));
    let json = serde_json::to_vec_pretty(&sidecar).expect("sidecar serialises");
    bytes += staging.write(&path.with_file_name(format!("{stem}.json")), |w| {
        w.write_all(&json)
    })?;
    Ok(bytes)
}

/// An upper bound on the sequence's size, to refuse absurd exports before writing anything.
pub(crate) fn estimated_bytes(layout: &MeshLayout, frames: usize) -> u64 {
    let (verts, tris) = (layout.vertex_count() as u64, layout.triangle_count() as u64);
    let index_digits = verts.to_string().len() as u64;
    // A shortest-form f32 takes at most 15 characters ("-1.2345678e-38").
    let per_vertex = 2 * (2 + 3 * 16) + (3 + 2 * 16);
    let per_triangle = 2 + 3 * (3 * index_digits + 3);
    frames as u64 * (verts * per_vertex + tris * per_triangle + 256)
}

fn put_floats(out: &mut Vec<u8>, tag: &[u8], values: &[f32]) {
    let mut buf = ryu::Buffer::new();
    out.extend_from_slice(tag);
    for v in values {
        out.push(b' ');
        out.extend_from_slice(buf.format(*v).as_bytes());
    }
    out.push(b'\n');
}

/// The `vt` lines: the same in every frame. OBJ's v axis points up, glTF's down.
fn vt_lines(layout: &MeshLayout) -> Vec<u8> {
    let mut out = Vec::new();
    for uv in layout.uvs() {
        put_floats(&mut out, b"vt", &[uv[0], 1.0 - uv[1]]);
    }
    out
}

/// The material and face lines: the same in every frame.
fn face_lines(layout: &MeshLayout) -> Vec<u8> {
    let mut out = Vec::new();
    let mut buf = itoa::Buffer::new();
    let _ = writeln!(out, "s off");
    for part in layout.parts() {
        let _ = writeln!(out, "usemtl {}", material(part));
        for tri in layout.triangles(part) {
            out.push(b'f');
            for i in tri {
                let i = buf.format(i + 1).as_bytes();
                out.push(b' ');
                for piece in [i, b"/", i, b"/", i] {
                    out.extend_from_slice(piece);
                }
            }
            out.push(b'\n');
        }
    }
    out
}

/// Deletes `STEM_NNNN.obj` files in `dir` that the export just written does not include (left
/// by an earlier, longer or differently padded export), so the folder holds one sequence.
fn remove_stale_frames(dir: &Path, stem: &str, written: &[String]) -> Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let prefix = format!("{stem}_");
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(number) = name.strip_prefix(&prefix).and_then(|r| r.strip_suffix(".obj")) else {
            continue;
        };
        let is_frame = number.len() >= 4 && number.bytes().all(|b| b.is_ascii_digit());
        if is_frame && !written.iter().any(|w| w == name) {
            let stale = entry.path();
            std::fs::remove_file(&stale).map_err(|e| Error::io(&stale, e))?;
        }
    }
    Ok(())
}
