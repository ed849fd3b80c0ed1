//! OBJ sequence writer: `STEM_0001.obj` … `STEM_NNNN.obj`, one shared `STEM.mtl`, and a
//! `STEM.json` sidecar with the per-frame curl parameters.
//!
//! Every frame lists the same vertices in the same order (that of [`crate::model::mesh`], the same as
//! the glTF export), so mesh-sequence importers see identical topology. Only the `v` and `vn`
//! lines change from frame to frame; the `vt` and `f` lines are built once and copied when
//! they fit in a share of the memory budget, and formatted again for each frame otherwise.
//! Small frames are formatted whole, one frame per thread; large ones piece by piece, every
//! thread on the same frame, so that memory stays within the budget (see
//! [`super::memory`]). Floats are written in their shortest round-trip form, so re-reading a
//! file gives back exactly the `f32` values computed. Each part of the page (front, back,
//! rim) has its own material; printed images are copied beside the sequence and named by
//! `map_Kd`.
//!
//! An export replaces the sequence of the same name as a set: frames of an earlier, longer
//! export are removed with the commit, but only those the earlier sidecar lists as its own
//! (see [`stale_frames`]).

use super::frames::{Scratch, Source, sidecar};
use super::images::Image;
use super::memory::{self, CHUNK_LINES, CHUNK_MEMORY, Needs, Plan, obj_text};
use super::{Control, Scene, Summary, file_stem, frame_label, io_error, stream};
use crate::files::staging::Staging;
use crate::format::sidecar::Sidecar;
use crate::model::frame::FrameMetrics;
use crate::model::mesh::{MeshLayout, MeshSize, Part};
use crate::{Error, Format, Result};
use glam::Vec3;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::AtomicU64;

/// The largest sidecar read back to find an earlier export's frames.
const SIDECAR_MAX_BYTES: u64 = 64 << 20;

/// How the text of a mesh's frames is made, decided from its size alone.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TextPlan {
    /// The `vt` and `f` lines are built once and kept.
    shared: bool,
    /// A frame's `v` and `vn` lines are formatted whole, by the thread that computes it.
    whole: bool,
}

impl TextPlan {
    pub(crate) fn of(size: &MeshSize) -> TextPlan {
        let verts = size.vertices as u64;
        let shared_bytes =
            verts * obj_text::UV_LINE + size.triangles as u64 * obj_text::face_line(size.vertices);
        TextPlan {
            shared: shared_bytes <= memory::SHARED_TEXT_MAX,
            whole: 2 * verts * obj_text::POSITION_LINE <= memory::WHOLE_FRAME_MAX,
        }
    }

    /// The memory writing OBJ frames of `size` takes: the shared text if kept (or the UVs
    /// it is made from if not), the pieces in flight if any, and per frame its sample (24
    /// bytes a grid vertex), its positions and normals (24 bytes a vertex) and, formatted
    /// whole, its `v` and `vn` lines.
    pub(crate) fn needs(&self, size: &MeshSize) -> Needs {
        let verts = size.vertices as u64;
        let shared = if self.shared {
            verts * obj_text::UV_LINE + size.triangles as u64 * obj_text::face_line(size.vertices)
        } else {
            0
        };
        let pieces = if self.shared && self.whole {
            0
        } else {
            CHUNK_MEMORY
        };
        // Formatted again for every frame, `vt` lines come from the UVs, made afresh.
        let uvs = if self.shared { 0 } else { 12 * verts };
        let text = if self.whole {
            2 * verts * obj_text::POSITION_LINE
        } else {
            0
        };
        Needs {
            fixed: shared + pieces + uvs,
            per_frame: 24 * size.grid_vertices as u64 + 24 * verts + text,
        }
    }
}

/// The memory an OBJ sequence of `size` needs, beyond [`Needs::common`].
pub(crate) fn needs(size: &MeshSize) -> Needs {
    TextPlan::of(size).needs(size)
}

/// One frame, computed and ready to write.
pub(crate) enum FrameText {
    /// Its `v` and `vn` lines.
    Whole(Vec<u8>, Vec<u8>),
    /// Its positions and normals, to be formatted piece by piece as they are written.
    Geometry(Vec<Vec3>, Vec<Vec3>),
}

/// Writes the text of OBJ files of one export's mesh.
pub(crate) struct ObjText<'a> {
    source: &'a Source<'a>,
    mtl_name: String,
    plan: TextPlan,
    /// The `vt` lines and the material and `f` lines, when kept.
    shared: Option<(Vec<u8>, Vec<u8>)>,
    /// How pieces of text are batched.
    pieces: Plan,
    /// Position and normal buffers of frames already written, for reuse.
    pool: Mutex<Vec<(Vec<Vec3>, Vec<Vec3>)>>,
}

impl<'a> ObjText<'a> {
    /// OBJ text for `source`'s frames, naming materials from `mtl_name`. Builds the shared
    /// text if it is to be kept.
    pub(crate) fn new(
        source: &'a Source<'a>,
        mtl_name: String,
        control: &Control,
    ) -> io::Result<ObjText<'a>> {
        Self::with_plan(source, mtl_name, TextPlan::of(&source.layout.size()), control)
    }

    /// [`ObjText::new`] with the text made as `plan` says.
    fn with_plan(
        source: &'a Source<'a>,
        mtl_name: String,
        plan: TextPlan,
        control: &Control,
    ) -> io::Result<ObjText<'a>> {
        let longest = obj_text::face_line(source.layout.vertex_count()).max(obj_text::POSITION_LINE);
        let piece_bytes = CHUNK_LINES as u64 * longest;
        let threads = rayon::current_num_threads() as u64;
        let pieces = Plan {
            batch: (CHUNK_MEMORY / (2 * piece_bytes)).clamp(1, 4 * threads) as usize,
            overlap: true,
            bytes: CHUNK_MEMORY,
        };
        let mut text = ObjText {
            source,
            mtl_name,
            plan,
            shared: None,
            pieces,
            pool: Mutex::new(Vec::new()),
        };
        if plan.shared {
            let (mut vt, mut faces) = (Vec::new(), Vec::new());
            text.write_vt(&mut vt, control)?;
            text.write_faces(&mut faces, control)?;
            text.shared = Some((vt, faces));
        }
        Ok(text)
    }

    /// Computes frame `k` into `s`; returns its metrics and what is to be written of it.
    pub(crate) fn produce(&self, k: usize, s: &mut Scratch) -> (FrameMetrics, FrameText) {
        if self.plan.whole {
            let metrics = self.source.frame(k, s);
            let (mut v, mut vn) = (Vec::new(), Vec::new());
            for p in &s.positions {
                put_floats(&mut v, b"v", &p.to_array());
            }
            for n in &s.normals {
                put_floats(&mut vn, b"vn", &n.to_array());
            }
            return (metrics, FrameText::Whole(v, vn));
        }
        let (mut positions, mut normals) = self
            .pool
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .pop()
            .unwrap_or_default();
        let n = self.source.layout.vertex_count();
        positions.resize(n, Vec3::ZERO);
        normals.resize(n, Vec3::ZERO);
        let metrics = self.source.frame_with(k, &mut s.frame, |i, p, q| {
            positions[i] = p;
            normals[i] = q;
        });
        (metrics, FrameText::Geometry(positions, normals))
    }

    /// Working space for [`ObjText::produce`]: a frame's sample, and for frames formatted
    /// whole its positions and normals.
    pub(crate) fn scratch(&self) -> Scratch {
        if self.plan.whole {
            self.source.scratch()
        } else {
            Scratch::default()
        }
    }

    /// Writes frame `k` as a whole OBJ file.
    pub(crate) fn write(
        &self,
        k: usize,
        frame: FrameText,
        w: &mut dyn Write,
        control: &Control,
    ) -> io::Result<()> {
        let info = self.source.animation.frames()[k];
        let p = info.params;
        writeln!(
            w,
            "# pagecurl frame {} of {}: time {} s, t {}, theta {}, apex_y {}, rotation {}",
            k + 1,
            self.source.frames(),
            info.time,
            info.t,
            p.theta,
            p.apex_y,
            p.rotation
        )?;
        writeln!(w, "mtllib {}\no page", self.mtl_name)?;
        match frame {
            FrameText::Whole(v, vn) => {
                w.write_all(&v)?;
                self.write_vt(w, control)?;
                w.write_all(&vn)?;
            }
            FrameText::Geometry(positions, normals) => {
                self.lines(w, positions.len(), control, |i, out| {
                    put_floats(out, b"v", &positions[i].to_array());
                })?;
                self.write_vt(w, control)?;
                self.lines(w, normals.len(), control, |i, out| {
                    put_floats(out, b"vn", &normals[i].to_array());
                })?;
                self.pool
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((positions, normals));
            }
        }
        self.write_faces(w, control)
    }

    /// The `vt` lines: the same in every frame. OBJ's v axis points up, glTF's down.
    fn write_vt(&self, w: &mut dyn Write, control: &Control) -> io::Result<()> {
        if let Some((vt, _)) = &self.shared {
            return write_checked(w, vt, control);
        }
        let uvs = self.source.layout.uvs();
        self.lines(w, uvs.len(), control, |i, out| {
            put_floats(out, b"vt", &[uvs[i][0], 1.0 - uvs[i][1]]);
        })
    }

    /// The material and face lines: the same in every frame.
    fn write_faces(&self, w: &mut dyn Write, control: &Control) -> io::Result<()> {
        if let Some((_, faces)) = &self.shared {
            return write_checked(w, faces, control);
        }
        let layout = &self.source.layout;
        writeln!(w, "s off")?;
        for part in layout.parts() {
            writeln!(w, "usemtl {}", material(part))?;
            let triangles = layout.triangles(part);
            self.lines(w, triangles.len(), control, |t, out| put_face(out, triangles[t]))?;
        }
        Ok(())
    }

    /// Writes lines `0..n`, each made by `line`, formatted in pieces on every thread.
    fn lines(
        &self,
        w: &mut dyn Write,
        n: usize,
        control: &Control,
        line: impl Fn(usize, &mut Vec<u8>) + Sync,
    ) -> io::Result<()> {
        let pieces = n.div_ceil(CHUNK_LINES);
        stream::ordered(
            pieces,
            self.pieces,
            || (),
            |(), c| {
                control.check()?;
                let mut out = Vec::new();
                for i in c * CHUNK_LINES..((c + 1) * CHUNK_LINES).min(n) {
                    line(i, &mut out);
                }
                Ok(out)
            },
            |_, out| w.write_all(&out),
        )
    }
}

/// Writes `bytes` in pieces, checking for cancellation between them.
fn write_checked(w: &mut dyn Write, bytes: &[u8], control: &Control) -> io::Result<()> {
    for piece in bytes.chunks(4 << 20) {
        control.check()?;
        w.write_all(piece)?;
    }
    Ok(())
}

/// The `.mtl` text: one material per part, with its printed image if there is one.
fn mtl_text(layout: &MeshLayout, images: &[Image], stem: &str) -> String {
    let mut out = String::from("# pagecurl paper\n");
    for part in layout.parts() {
        let image = images.iter().find(|i| i.part == part);
        // Kd is the same linear colour as the glTF materials' base colour.
        let [r, g, b, _] = crate::format::part_color(part, image.is_some());
        let kd = format!("{r} {g} {b}");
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

/// The files beside the geometry of an OBJ-based export (`STEM.mtl`, image copies,
/// `STEM.json`), for checking before any work is done.
pub(crate) fn companion_paths(path: &Path, images: &[Image]) -> Vec<PathBuf> {
    let stem = file_stem(path);
    let mut paths = vec![path.with_file_name(format!("{stem}.mtl"))];
    paths.extend(images.iter().map(|i| path.with_file_name(i.file_name(&stem))));
    paths.push(path.with_file_name(format!("{stem}.json")));
    paths
}

/// The names of an OBJ sequence's `frames` frames: `STEM_0001.obj` ….
fn frame_names(stem: &str, frames: usize) -> Vec<String> {
    (0..frames)
        .map(|k| format!("{stem}_{}.obj", frame_label(k, frames)))
        .collect()
}

/// The files an OBJ sequence of `frames` frames at `path` writes: its frames, then
/// [`companion_paths`].
pub(crate) fn destinations(path: &Path, frames: usize, images: &[Image]) -> Vec<PathBuf> {
    let frames = frame_names(&file_stem(path), frames);
    let mut files: Vec<PathBuf> = frames.iter().map(|n| path.with_file_name(n)).collect();
    files.extend(companion_paths(path, images));
    files
}

/// Exports the sequence for output path `path` (`DIR/STEM.obj`).
pub(crate) fn export(path: &Path, scene: &Scene, control: &Control) -> Result<Summary> {
    let (source, images, plan) = (scene.source(), &scene.images[..], scene.batches);
    let frames = source.frames();
    let stem = file_stem(path);
    let names = frame_names(&stem, frames);
    let paths: Vec<PathBuf> = names.iter().map(|n| path.with_file_name(n)).collect();
    let stale = stale_frames(path, &stem, &names);
    let text = ObjText::new(&source, format!("{stem}.mtl"), control).map_err(|e| io_error(path, e))?;

    let mut staging = Staging::default();
    let mut bytes = 0;
    let mut metrics = Vec::with_capacity(frames);
    let done = AtomicU64::new(0);
    stream::ordered(
        frames,
        plan,
        || text.scratch(),
        |s, k| {
            control.check().map_err(|e| io_error(path, e))?;
            Ok::<_, Error>(text.produce(k, s))
        },
        |k, (m, frame)| {
            metrics.push(m);
            bytes += staging.write(&paths[k], |w| {
                control.tick(&done, frames as u64)?;
                text.write(k, frame, w, control)
            })?;
            Ok(())
        },
    )?;
    bytes += stage_companions(&mut staging, path, &source, images, &metrics, names)?;
    for file in stale {
        staging.remove(file);
    }
    control.check().map_err(|e| io_error(path, e))?;
    let files = staging.commit()?;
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
    let sidecar = sidecar(source, metrics, Some(files), None);
    let json = serde_json::to_vec_pretty(&sidecar).expect("sidecar serialises");
    bytes += staging.write(&path.with_file_name(format!("{stem}.json")), |w| {
        w.write_all(&json)
    })?;
    Ok(bytes)
}

/// An upper bound on the sequence's size, to refuse absurd exports before writing anything.
pub(crate) fn estimated_bytes(size: &MeshSize, frames: usize) -> u64 {
    let (verts, tris) = (size.vertices as u64, size.triangles as u64);
    let per_vertex = 2 * obj_text::POSITION_LINE + obj_text::UV_LINE;
    frames as u64 * (verts * per_vertex + tris * obj_text::face_line(size.vertices) + 256)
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

/// One `f` line: each corner's position, UV and normal share the vertex's (1-based) index.
fn put_face(out: &mut Vec<u8>, tri: [u32; 3]) {
    let mut buf = itoa::Buffer::new();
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

/// The frames of an earlier export of this sequence that the export just planned does not
/// write again, to be removed with its commit.
///
/// Only what the earlier sidecar `STEM.json` beside `path` lists is considered, and of that
/// only plain file names of the frame pattern (`STEM_` and at least four digits, `.obj`)
/// that are regular files beside `path`. A user's own files beside the sequence
/// (`STEM_20240101.obj` included, unless a sidecar claims it) are never touched, nor is
/// anything in another folder. A missing or unreadable sidecar means nothing is removed.
fn stale_frames(path: &Path, stem: &str, written: &[String]) -> Vec<PathBuf> {
    let sidecar = path.with_file_name(format!("{stem}.json"));
    let listed = read_listed_files(&sidecar).unwrap_or_default();
    let mut stale: Vec<PathBuf> = listed
        .into_iter()
        .filter(|name| is_frame_name(name, stem) && !written.contains(name))
        .map(|name| path.with_file_name(name))
        .filter(|p| std::fs::symlink_metadata(p).is_ok_and(|m| m.is_file()))
        .collect();
    stale.sort();
    stale.dedup();
    stale
}

/// The `files` list of a pagecurl sidecar at `path`, if there is one that reads.
fn read_listed_files(path: &Path) -> Option<Vec<String>> {
    use std::io::Read;
    // A regular file only: never wait on a FIFO or follow a link out of the folder.
    let meta = std::fs::symlink_metadata(path).ok()?;
    if !meta.is_file() || meta.len() > SIDECAR_MAX_BYTES {
        return None;
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .ok()?
        .take(SIDECAR_MAX_BYTES)
        .read_to_end(&mut bytes)
        .ok()?;
    let value: serde_json::Value = serde_json::from_slice(&bytes).ok()?;
    let sidecar = Sidecar::read(&value);
    sidecar.version.0?;
    sidecar.files.0.as_ref()?;
    Some(sidecar.listed_files().map(String::from).collect())
}

/// Whether `name` is a frame file name of the sequence `stem`: `STEM_NNNN.obj` with at least
/// four digits, and nothing that leads out of the folder.
fn is_frame_name(name: &str, stem: &str) -> bool {
    let Some(number) = name
        .strip_prefix(stem)
        .and_then(|r| r.strip_prefix('_'))
        .and_then(|r| r.strip_suffix(".obj"))
    else {
        return false;
    };
    number.len() >= 4 && number.bytes().all(|b| b.is_ascii_digit()) && !name.contains(['/', '\\'])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::Options;

    #[test]
    fn frame_names_are_recognised_strictly() {
        for name in ["scan_0001.obj", "scan_12345.obj", "scan_20240101.obj"] {
            assert!(is_frame_name(name, "scan"), "{name}");
        }
        for name in [
            "scan_001.obj",
            "scan_0001.OBJ",
            "scan_00a1.obj",
            "scan-0001.obj",
            "scans_0001.obj",
            "scan_0001.obj.bak",
            "../scan_0001.obj",
            "sub/scan_0001.obj",
            "scan_.obj",
            "other_0001.obj",
        ] {
            assert!(!is_frame_name(name, "scan"), "{name}");
        }
        // A stem that itself has a separator-like look is compared as a whole.
        assert!(!is_frame_name("a/b_0001.obj", "a/b"));
    }

    #[test]
    fn every_way_of_making_the_text_gives_the_same_bytes() {
        // Over 16384 vertices and triangles, so that pieces are several.
        let options = Options {
            grid: crate::Grid { cols: 100, rows: 90 },
            frames: 3,
            thickness: 0.0005,
            ..Options::default()
        };
        let animation = options.animation().unwrap();
        let source = Source::new(&animation, &options);
        let control = Control::default();
        let text = |shared, whole| {
            let text =
                ObjText::with_plan(&source, "x.mtl".into(), TextPlan { shared, whole }, &control).unwrap();
            let mut out = Vec::new();
            let (_, frame) = text.produce(2, &mut text.scratch());
            text.write(2, frame, &mut out, &control).unwrap();
            out
        };
        let reference = text(true, true);
        assert!(reference.len() > 1 << 20);
        for (shared, whole) in [(true, false), (false, true), (false, false)] {
            assert!(text(shared, whole) == reference, "shared {shared}, whole {whole}");
        }
    }

    #[test]
    fn text_plans_keep_shared_text_for_small_meshes_only() {
        let page =
            |cols, rows| crate::Page::new(crate::PageSize::default(), crate::Grid { cols, rows }).unwrap();
        let small = TextPlan::of(&MeshSize::of(&page(24, 36), 0.0));
        assert!(small.shared && small.whole);
        let large = TextPlan::of(&MeshSize::of(&page(2048, 2048), 0.0));
        assert!(!large.shared && !large.whole);
        let size = MeshSize::of(&page(2048, 2048), 0.0);
        let needs = large.needs(&size);
        // Pieces in flight and the UVs; per frame the sample and the geometry, no text.
        assert_eq!(needs.fixed, CHUNK_MEMORY + 12 * size.vertices as u64);
        assert_eq!(needs.per_frame, 24 * (size.grid_vertices + size.vertices) as u64);
    }
}
