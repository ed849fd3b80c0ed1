//! OBJ sequence writer: `STEM_0001.obj` … `STEM_NNNN.obj`, one shared `STEM.mtl`, and a
//! `STEM.json` sidecar with the per-frame curl parameters.
//!
//! Every frame lists the same vertices in the same order (the front grid, then the back grid;
//! the order of the glTF export too), so mesh-sequence importers see identical topology.
//! Only the `v` and `vn` lines change from frame to frame; the `vt` and `f` lines are built
//! once and copied. Floats are written in their shortest round-trip form, so re-reading a file
//! gives back exactly the `f32` values computed.

use super::atomic::Staging;
use super::gltf::CurlExtras;
use super::{Control, Summary, file_stem, frame_label};
use crate::page::Page;
use crate::page::Side;
use crate::sample::{Animation, FrameBuf, FrameMetrics};
use crate::{Error, Format, Options, Result};
use std::io::Write;
use std::path::Path;
use std::sync::atomic::AtomicU64;

/// The material's name in the `.mtl`.
const MATERIAL: &str = "paper";

/// Exports the sequence for output path `path` (`DIR/STEM.obj`) into `dir`.
pub(crate) fn export(
    path: &Path,
    dir: &Path,
    animation: &Animation,
    options: &Options,
    control: &Control,
) -> Result<Summary> {
    let page = animation.page();
    let frames = animation.frames().len();
    let stem = file_stem(path);
    let mtl_name = format!("{stem}.mtl");
    let names: Vec<String> = (0..frames)
        .map(|k| format!("{stem}_{}.obj", frame_label(k, frames)))
        .collect();
    let vt = vt_lines(animation);
    let faces = face_lines(animation);

    let mut staging = Staging::default();
    let mut bytes = 0;
    let mut metrics = Vec::with_capacity(frames);
    let done = AtomicU64::new(0);
    // A frame's own text is about 100 bytes a vertex.
    let batch = super::stream::batch_len(100 * page.vertex_count());
    super::stream::ordered(
        frames,
        batch,
        FrameBuf::default,
        |frame, k| {
            control.check().map_err(|e| super::io_error(path, e))?;
            animation.sample_into(k, frame);
            let (mut head, mut vn) = (Vec::new(), Vec::new());
            frame_lines(&mut head, &mut vn, animation, options, k, &mtl_name, frame);
            Ok::<_, Error>((animation.measure(k, frame), head, vn))
        },
        |k, (m, head, vn)| {
            metrics.push(m);
            bytes += staging.write(&path.with_file_name(&names[k]), |w| {
                control.tick(&done, frames as u64)?;
                for part in [&head, &vt, &vn, &faces] {
                    w.write_all(part)?;
                }
                Ok(())
            })?;
            Ok(())
        },
    )?;
    bytes += staging.write(&path.with_file_name(&mtl_name), |w| {
        w.write_all(mtl_text().as_bytes())
    })?;
    let sidecar = CurlExtras::new(animation, options, &metrics, Some(names.clone()));
    let json = serde_json::to_vec_pretty(&sidecar).expect("sidecar serialises");
    bytes += staging.write(&path.with_file_name(format!("{stem}.json")), |w| {
        w.write_all(&json)
    })?;
    control
        .step(frames as u64, frames as u64)
        .map_err(|e| super::io_error(dir, e))?;
    let files = staging.commit()?;
    remove_stale_frames(dir, &stem, &names)?;
    Ok(Summary {
        format: Format::Obj,
        frames,
        vertices: page.vertex_count(),
        triangles: page.triangle_count(),
        bytes,
        files,
        metrics: metrics
            .into_iter()
            .reduce(FrameMetrics::worst)
            .expect("at least two frames"),
    })
}

/// An upper bound on the sequence's size, to refuse absurd exports before writing anything.
pub(crate) fn estimated_bytes(page: &Page, frames: usize) -> u64 {
    let (verts, tris) = (page.vertex_count() as u64, page.triangle_count() as u64);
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

/// Frame `k`'s own lines: the header and `v` lines into `head`, the `vn` lines into `vn`.
fn frame_lines(
    head: &mut Vec<u8>,
    vn: &mut Vec<u8>,
    animation: &Animation,
    options: &Options,
    k: usize,
    mtl_name: &str,
    frame: &FrameBuf,
) {
    let info = animation.frames()[k];
    let frames = animation.frames().len();
    let p = info.params;
    let _ = writeln!(
        head,
        "# pagecurl frame {} of {frames}: time {} s, t {}, theta {}, apex_y {}, rotation {}",
        k + 1,
        info.time,
        info.t,
        p.theta,
        p.apex_y,
        p.rotation
    );
    let _ = writeln!(head, "mtllib {mtl_name}\no page");
    let o = options.orientation;
    // Front grid, then the back grid at the same positions with opposite normals.
    for _ in [Side::Front, Side::Back] {
        for pos in &frame.positions {
            put_floats(head, b"v", &o.map(*pos).to_array());
        }
    }
    for sign in [1.0f32, -1.0] {
        for n in &frame.normals {
            put_floats(vn, b"vn", &(o.map(*n) * sign).to_array());
        }
    }
}

/// The `vt` lines: the same in every frame. OBJ's v axis points up, glTF's down.
fn vt_lines(animation: &Animation) -> Vec<u8> {
    let page = animation.page();
    let mut out = Vec::new();
    for side in [Side::Front, Side::Back] {
        for uv in page.uvs(side) {
            put_floats(&mut out, b"vt", &[uv[0], 1.0 - uv[1]]);
        }
    }
    out
}

/// The material and face lines: the same in every frame.
fn face_lines(animation: &Animation) -> Vec<u8> {
    let mut out = Vec::new();
    let _ = writeln!(out, "usemtl {MATERIAL}\ns off");
    let mut buf = itoa::Buffer::new();
    for tri in animation.page().triangles() {
        out.push(b'f');
        for i in tri {
            let i = buf.format(i + 1).as_bytes();
            out.push(b' ');
            for part in [i, b"/", i, b"/", i] {
                out.extend_from_slice(part);
            }
        }
        out.push(b'\n');
    }
    out
}

fn mtl_text() -> String {
    // Kd is the same linear off-white as the glTF material.
    format!(
        "# pagecurl paper\nnewmtl {MATERIAL}\nKa 0 0 0\nKd 0.913 0.879 0.807\nKs 0.04 0.04 0.04\nNs 10\nd 1\nillum 2\n"
    )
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
