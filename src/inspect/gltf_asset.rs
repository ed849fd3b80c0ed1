//! glTF 2.0 (`.glb`, `.gltf`): a mesh's base shape and morph targets as frames.
//!
//! The JSON is parsed by the `gltf` crate's JSON types, but the GLB container, buffers and
//! accessors are read here, with every offset and length checked in checked arithmetic
//! before a byte is touched: the crate's own GLB split subtracts the header size from a
//! length read from the file, and its accessor reader computes `stride * (count - 1)`
//! unchecked, either of which panics on a malformed file in a debug build, and its
//! validator indexes `accessors` with a primitive's POSITION index before checking it.
//!
//! Every count that drives an allocation is checked first: against the bytes that back it
//! (an accessor against its buffer view, a buffer against its file), and against inspect's
//! memory budget ([`crate::limits::INSPECT_MEMORY_BYTES`]): the JSON's objects before it is
//! parsed, each accessor's values before they are read, and the mesh's vertices, triangles
//! and frames before they are rebuilt. An accessor without a buffer view (sparse, starting
//! from zeros) is backed by no data at all: it may only stand where another, backed count
//! fixes its size (a morph target's or a NORMAL's count must be the POSITION's, an
//! animation output's the keyframes' times the targets'), or else hold at most
//! [`MAX_ZERO_FILLED`] elements, all such accessors together.
//!
//! Buffers in files of their own are read only from the asset's folder or below, unless
//! [`InspectOptions::allow_outside`] says otherwise.

use super::measure::{self, Frames};
use super::{AnimationReport, FileKind, InspectError, InspectOptions, Parts, Report, curl_block, invalid};
use crate::input::{self, Kind};
use crate::{Error, Result};
use base64::Engine as _;
use glam::DVec3;
use gltf::json;
use json::accessor::{ComponentType, Type};
use json::validation::Checked::{self, Valid};
use std::cell::{Cell, OnceCell, RefCell};
use std::io::Read as _;
use std::path::{Component, Path};

/// Sparse accessors without a buffer view start from zeros, backed by no data. Where no
/// other count fixes their size (a base POSITION, indices, an animation's times), all of
/// them together may have at most this many elements.
pub(super) const MAX_ZERO_FILLED: u64 = 1 << 16;

/// Working memory per byte of glTF JSON once parsed, in bytes: numbers in `min`, `max` and
/// extras become 32-byte values (a number may take two bytes: `0,`), their vectors may
/// have twice the room they need, and the mesh's extras are parsed a second time.
const JSON_BYTE_COST: u64 = 48;
/// Working memory per JSON object or array once parsed, in bytes: the largest of glTF's
/// structures (a node, an accessor, a primitive with its attribute map) with room to spare;
/// `{}` is a whole node.
const JSON_OBJECT_COST: u64 = 320;

/// Extensions that move vertex data out of accessors, which this reader cannot decode.
const COMPRESSION: &[&str] = &["KHR_draco_mesh_compression", "EXT_meshopt_compression"];

type Fallible<T> = std::result::Result<T, InspectError>;

/// Inspects a glTF asset whose bytes are `bytes`: GLB if they start with the GLB magic, glTF
/// JSON otherwise.
pub(super) fn inspect(path: &Path, bytes: &[u8], options: &InspectOptions) -> Result<Report> {
    let glb = bytes.starts_with(b"glTF");
    let mut notes = Vec::new();
    let (json_bytes, bin) = if glb {
        split_glb(bytes, &mut notes).map_err(|m| invalid(path, m))?
    } else {
        (bytes, None)
    };
    check_json(json_bytes).map_err(|m| invalid(path, m))?;
    let root: json::Root = json::deserialize::from_slice(json_bytes)
        .map_err(|e| invalid(path, format!("bad glTF JSON: {e}")))?;
    let asset = Asset {
        dir: path.parent().unwrap_or(Path::new("")),
        buffers: root.buffers.iter().map(|_| OnceCell::new()).collect(),
        root,
        bin,
        glb,
        allow_outside: options.allow_outside,
        loaded: Cell::new(bin.map_or(0, |b| b.len() as u64)),
        zero_filled: Cell::new(0),
        io_error: RefCell::new(None),
    };
    let kind = if glb { FileKind::Glb } else { FileKind::Gltf };
    asset
        .report(path, kind, notes)
        .map_err(|m| asset.io_error.take().unwrap_or_else(|| invalid(path, m)))
}

/// Refuses glTF JSON that is larger than [`crate::limits::INSPECT_JSON_MAX_BYTES`] or whose
/// objects and arrays would need more than inspect's memory budget once parsed.
fn check_json(json: &[u8]) -> Fallible<()> {
    let limit = crate::limits::INSPECT_JSON_MAX_BYTES;
    let len = json.len() as u64;
    if len > limit {
        return Err(format!(
            "the glTF JSON has {len} bytes, over the {} limit",
            crate::limits::human_bytes(limit)
        )
        .into());
    }
    // Every object or array starts with one of these bytes (so do some bytes in strings:
    // the count is an upper bound).
    let objects = json.iter().filter(|b| matches!(b, b'{' | b'[')).count() as u64;
    measure::check_bytes(
        len.saturating_mul(JSON_BYTE_COST)
            .saturating_add(objects.saturating_mul(JSON_OBJECT_COST)),
        &format!("the glTF JSON ({objects} objects and arrays in {len} bytes)"),
    )
}

fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(b.try_into().ok()?))
}

/// Splits a GLB into its JSON chunk and its BIN chunk, checking every length against the
/// data. Unknown chunk types are skipped, as the specification asks.
fn split_glb<'a>(bytes: &'a [u8], notes: &mut Vec<String>) -> Fallible<(&'a [u8], Option<&'a [u8]>)> {
    let (Some(version), Some(length)) = (le_u32(bytes, 4), le_u32(bytes, 8)) else {
        return Err(format!(
            "truncated GLB: {} bytes, less than the 12-byte header",
            bytes.len()
        )
        .into());
    };
    if version != 2 {
        return Err(format!("GLB version {version}: only version 2 is supported").into());
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(format!(
            "truncated GLB: the header says {length} bytes, the file has {}",
            bytes.len()
        )
        .into());
    }
    if length < bytes.len() {
        notes.push(format!(
            "{} bytes after the GLB's declared length ignored",
            bytes.len() - length
        ));
    }
    let data = bytes.get(..length).unwrap_or_default();
    let (mut at, mut index) = (12usize, 0usize);
    let (mut json, mut bin) = (None, None);
    while at < length {
        let (Some(chunk_len), Some(tag)) = (le_u32(data, at), data.get(at + 4..at + 8)) else {
            return Err(format!(
                "truncated GLB: {} bytes at offset {at}, too few for a chunk header",
                length - at
            )
            .into());
        };
        let start = at + 8;
        let end = start.checked_add(chunk_len as usize).filter(|e| *e <= length);
        let Some(chunk) = end.and_then(|e| data.get(start..e)) else {
            return Err(format!(
                "truncated GLB: chunk {index} ({}) says {chunk_len} bytes at offset {start}, {} remain",
                String::from_utf8_lossy(tag).trim_end_matches('\0'),
                length - start
            )
            .into());
        };
        match (index, tag) {
            (0, b"JSON") => json = Some(chunk),
            (0, _) => {
                return Err(format!(
                    "the first GLB chunk is {:?}, not JSON",
                    String::from_utf8_lossy(tag)
                )
                .into());
            }
            (_, b"BIN\0") if bin.is_none() => bin = Some(chunk),
            (_, b"JSON") => return Err("the GLB has a second JSON chunk".into()),
            _ => notes.push(format!("GLB chunk {index} of unknown type skipped")),
        }
        at = start + chunk.len();
        index += 1;
    }
    let json = json.ok_or("the GLB has no JSON chunk")?;
    Ok((json, bin))
}

fn size(value: u64, what: impl Fn() -> String) -> Fallible<usize> {
    usize::try_from(value).map_err(|_| format!("{}: {value} is too large", what()).into())
}

/// Decodes `%XX` escapes in a relative URI.
fn percent_decode(uri: &str) -> Option<String> {
    let mut out = Vec::with_capacity(uri.len());
    let mut bytes = uri.bytes();
    while let Some(b) = bytes.next() {
        if b == b'%' {
            let hex = [bytes.next()?, bytes.next()?];
            out.push(u8::from_str_radix(std::str::from_utf8(&hex).ok()?, 16).ok()?);
        } else {
            out.push(b);
        }
    }
    String::from_utf8(out).ok()
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

fn mode_name(mode: json::mesh::Mode) -> &'static str {
    use json::mesh::Mode;
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// One component at `at` in `bytes`, converted as glTF says (normalized integers to [0, 1]
/// or [−1, 1]).
fn component(bytes: &[u8], at: usize, ct: ComponentType, normalized: bool) -> Option<f64> {
    let b = bytes.get(at..at.checked_add(ct.size())?)?;
    Some(match ct {
        ComponentType::I8 => {
            let v = f64::from(i8::from_le_bytes(b.try_into().ok()?));
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        ComponentType::U8 => {
            let v = f64::from(u8::from_le_bytes(b.try_into().ok()?));
            if normalized { v / 255.0 } else { v }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes(b.try_into().ok()?));
            if normalized { (v / 32767.0).max(-1.0) } else { v }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes(b.try_into().ok()?));
            if normalized { v / 65535.0 } else { v }
        }
        ComponentType::U32 => f64::from(u32::from_le_bytes(b.try_into().ok()?)),
        ComponentType::F32 => f64::from(f32::from_le_bytes(b.try_into().ok()?)),
    })
}

/// An accessor whose elements [`Asset::locate`] has checked against their data.
struct Located<'a> {
    acc: &'a json::Accessor,
    ct: ComponentType,
    dims: usize,
    count: usize,
    /// The buffer view's bytes, the stride and the first element's offset; `None`: zeros.
    source: Option<(&'a [u8], usize, usize)>,
    /// The elements of unfixed zero-filled accessors, this one's included.
    zero_filled: u64,
}

/// Vertices that one or more primitives share: the same POSITION, NORMAL and target
/// accessors.
#[derive(PartialEq)]
struct VertexSet {
    position: usize,
    normal: Option<usize>,
    /// Per target: its POSITION and NORMAL accessors.
    targets: Vec<(Option<usize>, Option<usize>)>,
    /// First vertex in the concatenated mesh.
    offset: usize,
    count: usize,
}

/// The mesh read so far, primitive by primitive.
#[derive(Default)]
struct Geometry {
    /// The vertex sets, in the order their vertices are concatenated.
    sets: Vec<VertexSet>,
    /// Every vertex's base POSITION.
    base: Vec<DVec3>,
    /// Every base NORMAL, of the sets that have them, in the same order.
    base_normals: Vec<DVec3>,
    /// Every primitive's triangles, indexing the concatenated vertices.
    triangles: Vec<[u32; 3]>,
    /// Vertices so far.
    total: usize,
    /// Morph targets of every primitive (glTF requires the same number).
    target_count: Option<usize>,
}

struct Asset<'a> {
    dir: &'a Path,
    root: json::Root,
    bin: Option<&'a [u8]>,
    glb: bool,
    /// Buffers loaded from URIs, on first use.
    buffers: Vec<OnceCell<Vec<u8>>>,
    /// Whether buffer files outside the asset's folder may be read.
    allow_outside: bool,
    /// Bytes of buffers held so far (the BIN chunk and every buffer loaded).
    loaded: Cell<u64>,
    /// Elements of zero-filled accessors read so far whose count nothing else fixes.
    zero_filled: Cell<u64>,
    /// A buffer file that exists but could not be read: an I/O error, reported as such
    /// rather than as a problem of the asset.
    io_error: RefCell<Option<Error>>,
}

impl Asset<'_> {
    /// Buffer `i`'s bytes, exactly `byteLength` of them.
    fn buffer(&self, i: usize) -> Fallible<&[u8]> {
        let b = self.root.buffers.get(i).ok_or_else(|| {
            format!(
                "buffer {i} does not exist (the file has {})",
                self.root.buffers.len()
            )
        })?;
        let len = size(b.byte_length.0, || format!("buffer {i}: byteLength"))?;
        let data: &[u8] = match (&b.uri, self.buffers.get(i)) {
            (None, _) if self.glb && i == 0 => self
                .bin
                .ok_or("buffer 0 refers to the GLB's BIN chunk, but the file has none")?,
            (None, _) => return Err(format!("buffer {i} has no uri").into()),
            (Some(uri), Some(cell)) => {
                if cell.get().is_none() {
                    let loaded = self.load(i, uri, len)?;
                    let _ = cell.set(loaded);
                }
                cell.get().map(Vec::as_slice).unwrap_or_default()
            }
            (Some(_), None) => return Err(format!("buffer {i} does not exist").into()),
        };
        data.get(..len).ok_or_else(|| {
            format!(
                "buffer {i}: byteLength is {len} but the data has only {} bytes",
                data.len()
            )
            .into()
        })
    }

    /// Loads a buffer's URI: a base64 `data:` URI or a relative file path.
    fn load(&self, i: usize, uri: &str, len: usize) -> Fallible<Vec<u8>> {
        let limit = crate::limits::INSPECT_BUFFERS_MAX_BYTES;
        let total = self.loaded.get().saturating_add(len as u64);
        if total > limit {
            return Err(format!(
                "buffer {i}: byteLength {len} brings the asset's buffers to {total} bytes, over the {} limit",
                crate::limits::human_bytes(limit)
            )
            .into());
        }
        self.loaded.set(total);
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((meta, payload)) = rest.split_once(',') else {
                return Err(format!("buffer {i}: malformed data URI (no ',')").into());
            };
            if !meta.ends_with(";base64") {
                return Err(format!("buffer {i}: the data URI is not base64").into());
            }
            let engine = base64::engine::GeneralPurpose::new(
                &base64::alphabet::STANDARD,
                base64::engine::GeneralPurposeConfig::new()
                    .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
            );
            return engine
                .decode(payload.trim_end())
                .map_err(|e| format!("buffer {i}: the data URI is not valid base64: {e}").into());
        }
        let scheme = uri.split_once(':').is_some_and(|(s, _)| !s.contains('/'));
        if scheme {
            return Err(format!(
                "buffer {i}: URI {uri:?} is not a relative path; inspect reads data: URIs and files beside the glTF"
            ).into());
        }
        let name =
            percent_decode(uri).ok_or_else(|| format!("buffer {i}: URI {uri:?} has a malformed %-escape"))?;
        let file = self.dir.join(&name);
        if !self.allow_outside {
            self.check_inside(&name, &file)
                .map_err(|why| format!("buffer {i}: URI {uri:?} {why}; inspect reads only files in the asset's folder or below (--allow-outside reads it)"))?;
        }
        let opened = input::open(&file, &name, Kind::Buffer).map_err(|e| self.read_error(i, e))?;
        // Only what byteLength asks for, and no more than the file has.
        let mut data = Vec::with_capacity(len.min(usize::try_from(opened.len()).unwrap_or(usize::MAX)));
        opened
            .into_file()
            .take(len as u64)
            .read_to_end(&mut data)
            .map_err(|e| self.read_error(i, Error::io(&file, e)))?;
        Ok(data)
    }

    /// Why a buffer file `name` (as the URI gives it, decoded), at `file`, is not in the
    /// asset's folder or below, if it is not: an absolute path, `..` leading out of the
    /// folder, or a symbolic link on the way that leads out of it.
    fn check_inside(&self, name: &str, file: &Path) -> std::result::Result<(), &'static str> {
        let mut depth = 0usize;
        for part in Path::new(name).components() {
            match part {
                Component::Prefix(_) | Component::RootDir => return Err("is an absolute path"),
                Component::CurDir => {}
                Component::ParentDir => {
                    depth = depth.checked_sub(1).ok_or("leads out of the asset's folder")?;
                }
                Component::Normal(_) => depth += 1,
            }
        }
        // Within the folder by name; a link may still lead elsewhere. (A file that does not
        // exist is left to the read to report.)
        let dir = if self.dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            self.dir
        };
        if let (Ok(dir), Ok(target)) = (dir.canonicalize(), file.canonicalize()) {
            if !target.starts_with(&dir) {
                return Err("leads out of the asset's folder through a symbolic link");
            }
        }
        Ok(())
    }

    /// A buffer file that cannot be read, as a message; an I/O error is also kept, to be
    /// reported as such.
    fn read_error(&self, i: usize, e: Error) -> String {
        let message = match &e {
            Error::InvalidInput { message, .. } => format!("buffer {i}: {message}"),
            other => format!("buffer {i}: {other}"),
        };
        if matches!(e, Error::Io { .. }) {
            self.io_error.replace(Some(e));
        }
        message
    }

    /// Buffer view `i`'s bytes and its byte stride.
    fn view(&self, i: usize) -> Fallible<(&[u8], Option<usize>)> {
        let v = self.root.buffer_views.get(i).ok_or_else(|| {
            format!(
                "buffer view {i} does not exist (the file has {})",
                self.root.buffer_views.len()
            )
        })?;
        let data = self.buffer(v.buffer.value())?;
        let offset = size(v.byte_offset.map_or(0, |o| o.0), || {
            format!("buffer view {i}: byteOffset")
        })?;
        let len = size(v.byte_length.0, || format!("buffer view {i}: byteLength"))?;
        let bytes = offset
            .checked_add(len)
            .and_then(|end| data.get(offset..end))
            .ok_or_else(|| {
                format!(
                    "buffer view {i}: {len} bytes at offset {offset} reach past the end of buffer {} ({} bytes)",
                    v.buffer.value(),
                    data.len()
                )
            })?;
        Ok((bytes, v.byte_stride.map(|s| s.0)))
    }

    fn accessor(&self, i: usize, what: &str) -> Fallible<&json::Accessor> {
        self.root.accessors.get(i).ok_or_else(|| {
            format!(
                "{what}: accessor {i} does not exist (the file has {})",
                self.root.accessors.len()
            )
            .into()
        })
    }

    /// The elements of zero-filled accessors whose count nothing else fixes, with `acc`'s
    /// (when it is one); refused over [`MAX_ZERO_FILLED`].
    fn zero_filled(&self, acc: &json::Accessor) -> Fallible<u64> {
        let before = self.zero_filled.get();
        if acc.buffer_view.is_some() || acc.sparse.is_none() {
            return Ok(before);
        }
        let total = before.saturating_add(acc.count.0);
        if total > MAX_ZERO_FILLED {
            return Err(format!(
                "a sparse accessor without a buffer view may have at most {MAX_ZERO_FILLED} elements (count is {}{}): no data backs them, and no other count fixes them here",
                acc.count.0,
                if before > 0 {
                    format!(", {total} with the others")
                } else {
                    String::new()
                }
            ).into());
        }
        Ok(total)
    }

    /// Where accessor `i`'s elements are, after checking its type against `want` and its
    /// count against the data that backs it; nothing is allocated. `what` names it in
    /// messages. `fixed`: the caller has checked the accessor's count against another,
    /// backed count (see the [module docs](self)), which then bounds a zero-filled accessor.
    fn locate(&self, i: usize, want: Type, what: &str, fixed: bool) -> Fallible<Located<'_>> {
        let acc = self.accessor(i, what)?;
        let fail = |m: InspectError| m.within(format_args!("{what}: accessor {i}"));
        let Valid(t) = acc.type_ else {
            return Err(fail("unknown type".into()));
        };
        if t != want {
            return Err(fail(
                format!("type {} where {} is expected", type_name(t), type_name(want)).into(),
            ));
        }
        let Valid(json::accessor::GenericComponentType(ct)) = acc.component_type else {
            return Err(fail("unknown componentType".into()));
        };
        if acc.normalized && matches!(ct, ComponentType::U32 | ComponentType::F32) {
            return Err(fail(
                "normalized is only allowed for 8- and 16-bit integers".into(),
            ));
        }
        let dims = t.multiplicity();
        let elem = ct.size() * dims;
        let count = size(acc.count.0, || format!("{what}: accessor {i}: count"))?;
        let zero_filled = if fixed {
            self.zero_filled.get()
        } else {
            self.zero_filled(acc).map_err(fail)?
        };
        let source = match acc.buffer_view {
            Some(v) => {
                let (data, stride) = self.view(v.value()).map_err(fail)?;
                let stride = stride.unwrap_or(elem);
                if stride < elem {
                    return Err(fail(
                        format!("byteStride {stride} is less than an element ({elem} bytes)").into(),
                    ));
                }
                let start = size(acc.byte_offset.map_or(0, |o| o.0), || {
                    format!("{what}: accessor {i}: byteOffset")
                })?;
                if count > 0 {
                    let end = (count - 1)
                        .checked_mul(stride)
                        .and_then(|x| x.checked_add(start))
                        .and_then(|x| x.checked_add(elem));
                    if end.is_none_or(|e| e > data.len()) {
                        return Err(fail(format!(
                            "{count} elements of {elem} bytes (stride {stride}) from offset {start} reach past the end of buffer view {} ({} bytes)",
                            v.value(),
                            data.len()
                        ).into()));
                    }
                }
                Some((data, stride, start))
            }
            None if acc.sparse.is_some() => None,
            None => return Err(fail("has neither a bufferView nor sparse values".into())),
        };
        Ok(Located {
            acc,
            ct,
            dims,
            count,
            source,
            zero_filled,
        })
    }

    /// Accessor `i`'s elements, flattened (count × components), converted to `f64`, after
    /// [`Asset::locate`]'s checks and the memory budget's.
    fn read(&self, i: usize, want: Type, what: &str, fixed: bool) -> Fallible<Vec<f64>> {
        let fail = |m: InspectError| m.within(format_args!("{what}: accessor {i}"));
        let Located {
            acc,
            ct,
            dims,
            count,
            source,
            zero_filled,
        } = self.locate(i, want, what, fixed)?;
        // The values, as `f64`, before they are allocated: a byte of data may become 8.
        measure::check_bytes(
            (count as u64).saturating_mul(dims as u64).saturating_mul(8),
            &format!("{what}: accessor {i}: {count} elements"),
        )?;
        self.zero_filled.set(zero_filled);
        let mut values = match source {
            Some((data, stride, start)) => {
                let mut values = Vec::with_capacity(count * dims);
                for k in 0..count {
                    for c in 0..dims {
                        let at = start + k * stride + c * ct.size();
                        values.push(
                            component(data, at, ct, acc.normalized)
                                .ok_or_else(|| fail("element out of range".into()))?,
                        );
                    }
                }
                values
            }
            None => vec![0.0; count * dims],
        };
        if let Some(sparse) = &acc.sparse {
            self.apply_sparse(sparse, &mut values, count, ct, acc.normalized, dims)
                .map_err(fail)?;
        }
        Ok(values)
    }

    /// Substitutes a sparse accessor's values into `values`.
    fn apply_sparse(
        &self,
        sparse: &json::accessor::sparse::Sparse,
        values: &mut [f64],
        count: usize,
        ct: ComponentType,
        normalized: bool,
        dims: usize,
    ) -> Fallible<()> {
        let n = size(sparse.count.0, || "sparse count".into())?;
        if n > count {
            return Err(format!("sparse count {n} exceeds the accessor's count {count}").into());
        }
        let Valid(json::accessor::IndexComponentType(ict)) = sparse.indices.component_type else {
            return Err("unknown sparse index componentType".into());
        };
        if !matches!(ict, ComponentType::U8 | ComponentType::U16 | ComponentType::U32) {
            return Err("sparse indices must be unsigned integers".into());
        }
        let range = |view: usize, offset: u64, elem: usize, what: &str| -> Fallible<(&[u8], usize)> {
            let (data, _) = self.view(view)?;
            let start = size(offset, || format!("sparse {what} byteOffset"))?;
            let end = n.checked_mul(elem).and_then(|x| x.checked_add(start));
            if end.is_none_or(|e| e > data.len()) {
                return Err(format!(
                    "{n} sparse {what} of {elem} bytes from offset {start} reach past the end of buffer view {view} ({} bytes)",
                    data.len()
                ).into());
            }
            Ok((data, start))
        };
        let (index_data, index_start) = range(
            sparse.indices.buffer_view.value(),
            sparse.indices.byte_offset.0,
            ict.size(),
            "indices",
        )?;
        let elem = ct.size() * dims;
        let (value_data, value_start) = range(
            sparse.values.buffer_view.value(),
            sparse.values.byte_offset.0,
            elem,
            "values",
        )?;
        for j in 0..n {
            let index = component(index_data, index_start + j * ict.size(), ict, false)
                .ok_or("sparse index out of range")?;
            // Exact: an unsigned integer of at most 32 bits.
            let index = index as usize;
            if index >= count {
                return Err(format!(
                    "sparse index {index} (entry {j}) is out of range: the accessor has {count} elements"
                )
                .into());
            }
            for c in 0..dims {
                let at = value_start + j * elem + c * ct.size();
                let v = component(value_data, at, ct, normalized).ok_or("sparse value out of range")?;
                if let Some(slot) = values.get_mut(index * dims + c) {
                    *slot = v;
                }
            }
        }
        Ok(())
    }

    /// A VEC3 accessor of exactly `count` elements, as points. The count is compared
    /// before anything is read, so a zero-filled sparse accessor is never larger than the
    /// vertices. `fixed`: `count` comes from another accessor (the base POSITION), not from
    /// this one.
    fn read_vec3(&self, i: usize, count: usize, what: &str, fixed: bool) -> Fallible<Vec<DVec3>> {
        let declared = self.accessor(i, what)?.count.0;
        if declared != count as u64 {
            return Err(
                format!("{what}: accessor {i} has {declared} elements, the vertices number {count}").into(),
            );
        }
        let values = self.read(i, Type::Vec3, what, fixed)?;
        if values.len() != 3 * count {
            return Err(format!(
                "{what}: accessor {i} has {} elements, the vertices number {count}",
                values.len() / 3
            )
            .into());
        }
        Ok(values
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect())
    }

    /// A primitive's triangles, as indices into its vertex set (checked below `vertices`).
    fn triangles(
        &self,
        p: &json::mesh::Primitive,
        vertices: usize,
        what: &str,
        notes: &mut Vec<String>,
    ) -> Fallible<Vec<[u32; 3]>> {
        let flat: Vec<u32> = match p.indices {
            Some(i) => {
                let acc = self.accessor(i.value(), what)?;
                let integer = matches!(
                    acc.component_type,
                    Valid(json::accessor::GenericComponentType(
                        ComponentType::U8 | ComponentType::U16 | ComponentType::U32
                    ))
                );
                if !integer || acc.normalized {
                    return Err(format!(
                        "{what}: accessor {}: indices must be unsigned integers, not normalized",
                        i.value()
                    )
                    .into());
                }
                let values = self.read(i.value(), Type::Scalar, what, false)?;
                let mut flat = Vec::with_capacity(values.len());
                for (k, v) in values.into_iter().enumerate() {
                    // Exact: unsigned integers of at most 32 bits.
                    let v = v as u32;
                    if v as usize >= vertices {
                        return Err(format!(
                            "{what}: index {v} (entry {k} of accessor {}) is out of range: {vertices} vertices",
                            i.value()
                        ).into());
                    }
                    flat.push(v);
                }
                flat
            }
            // Non-indexed: consecutive vertices make the triangles.
            None => (0..vertices as u32).collect(),
        };
        if flat.len() % 3 != 0 {
            notes.push(format!(
                "{what}: {} {} is not a multiple of 3; the last {} ignored",
                flat.len(),
                if p.indices.is_some() {
                    "indices"
                } else {
                    "vertices (non-indexed)"
                },
                flat.len() % 3
            ));
        }
        Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
    }

    fn report(&self, path: &Path, kind: FileKind, mut notes: Vec<String>) -> Fallible<Report> {
        let root = &self.root;
        if let Some(e) = root
            .extensions_required
            .iter()
            .find(|e| COMPRESSION.contains(&e.as_str()))
        {
            return Err(format!("the file requires {e}, which inspect cannot decode").into());
        }
        self.validate(&mut notes)?;
        if root.meshes.is_empty() {
            return Err("the file has no meshes".into());
        }
        let has_targets = |m: &json::Mesh| {
            m.primitives
                .iter()
                .any(|p| p.targets.as_ref().is_some_and(|t| !t.is_empty()))
        };
        let (mi, mesh) = root
            .meshes
            .iter()
            .enumerate()
            .find(|(_, m)| has_targets(m))
            .or_else(|| root.meshes.first().map(|m| (0, m)))
            .ok_or("the file has no meshes")?;
        let mesh_name = |i: usize, m: &json::Mesh| match &m.name {
            Some(n) => format!("mesh {i} {n:?}"),
            None => format!("mesh {i}"),
        };
        if root.meshes.len() > 1 {
            let others = root
                .meshes
                .iter()
                .enumerate()
                .filter(|(i, m)| *i != mi && has_targets(m))
                .count();
            notes.push(format!(
                "the file has {} meshes; {} is inspected ({}){}",
                root.meshes.len(),
                mesh_name(mi, mesh),
                if has_targets(mesh) {
                    "the first with morph targets"
                } else {
                    "none has morph targets"
                },
                if others > 0 {
                    format!("; {others} other meshes with morph targets are not")
                } else {
                    String::new()
                }
            ));
        }
        if mesh.primitives.is_empty() {
            return Err(format!("{} has no primitives", mesh_name(mi, mesh)).into());
        }

        let mut g = Geometry::default();
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let what = format!("{} primitive {pi}", mesh_name(mi, mesh));
            self.add_primitive(&mut g, p, &what, &mut notes)?;
        }
        if g.total == 0 {
            return Err(format!("{} has no vertices", mesh_name(mi, mesh)).into());
        }
        let targets = g.target_count.unwrap_or(0);

        let has_normals = g.sets.iter().any(|s| s.normal.is_some());
        if g.sets
            .iter()
            .any(|s| s.normal.is_none() && s.targets.iter().any(|t| t.1.is_some()))
        {
            notes.push(
                "morph targets have NORMAL deltas for vertices without a base NORMAL; they are ignored"
                    .into(),
            );
        }

        let extras: Option<serde_json::Value> = mesh
            .extras
            .as_ref()
            .and_then(|raw| serde_json::from_str(raw.get()).ok());
        let target_names: Option<Vec<String>> = extras
            .as_ref()
            .and_then(|e| e.get("targetNames"))
            .and_then(|n| {
                n.as_array()?
                    .iter()
                    .map(|s| s.as_str().map(str::to_owned))
                    .collect::<Option<Vec<_>>>()
            })
            .filter(|n| n.len() == targets);
        let (animation, times) = self.animation(mi, targets)?;

        let curl = extras
            .as_ref()
            .and_then(|e| e.get("pagecurl"))
            .map(|block| curl_block(block, targets, &mut notes));
        let mut frames = Frames::new(g.total, &g.triangles);
        if let Some(g) = curl.as_ref().and_then(|c| super::face_vertices(&c.report)) {
            frames.pair_faces(g);
        }
        let normals = |n: &[DVec3]| if has_normals { Some(n.to_vec()) } else { None };
        frames.push(
            "base".into(),
            times.base,
            &g.base,
            normals(&g.base_normals).as_deref(),
        );
        for k in 0..targets {
            let mut positions = g.base.clone();
            let mut normals = g.base_normals.clone();
            let mut normal_offset = 0;
            for s in &g.sets {
                let (dp, dn) = s.targets.get(k).copied().unwrap_or_default();
                if let Some(a) = dp {
                    let what = format!("morph target {k} POSITION");
                    let delta = self.read_vec3(a, s.count, &what, true)?;
                    for (p, d) in positions.iter_mut().skip(s.offset).zip(delta) {
                        *p += d;
                    }
                }
                if s.normal.is_some() {
                    if let Some(a) = dn {
                        let what = format!("morph target {k} NORMAL");
                        let delta = self.read_vec3(a, s.count, &what, true)?;
                        for (n, d) in normals.iter_mut().skip(normal_offset).zip(delta) {
                            *n += d;
                        }
                    }
                    normal_offset += s.count;
                }
            }
            let label = match &target_names {
                Some(names) => names.get(k).cloned().unwrap_or_default(),
                None => format!("target {k}"),
            };
            let time = times.targets.get(k).copied().flatten();
            frames.push(label, time, &positions, has_normals.then_some(normals.as_slice()));
        }

        let primitives = mesh.primitives.len();
        let mut source = format!(
            "{}: {primitives} primitive{}",
            mesh_name(mi, mesh),
            if primitives == 1 { "" } else { "s" }
        );
        if primitives > 1 {
            source.push_str(&format!(
                " ({} vertex set{}: primitives sharing accessors share vertices)",
                g.sets.len(),
                if g.sets.len() == 1 { "" } else { "s" }
            ));
        }
        // An animation that shows one target per keyframe, in order, is a frame sequence: its
        // frames are the targets, and the g.base shape (never shown alone) is only the
        // reference. Otherwise the g.base shape is frame 0 and target k is frame k + 1.
        let sequence = animation
            .as_ref()
            .is_some_and(|a| targets > 0 && a.in_order && a.not_one_hot.is_empty() && a.keyframes == targets);
        if sequence {
            source.push_str(&format!(
                ", {targets} morph targets played one per keyframe: frame k is target k; edge errors are against the base shape"
            ));
        } else if targets > 0 {
            source.push_str(&format!(
                ", {targets} morph targets; frame 0 is the base shape, frame k is base + target k-1"
            ));
        } else {
            source.push_str(", no morph targets: the base shape is the only frame");
        }
        let parts = Parts {
            kind,
            source,
            frames,
            triangles: g.triangles.len(),
            has_normals,
            target_normals: Some((
                (0..targets)
                    .filter(|&k| {
                        has_normals
                            && g.sets
                                .iter()
                                .filter(|s| s.normal.is_some())
                                .all(|s| s.targets.get(k).is_some_and(|t| t.1.is_some()))
                    })
                    .count(),
                targets,
            )),
            time_unit: animation.as_ref().map(|_| "seconds"),
            animation,
            curl: curl.as_ref().map(|c| c.report.clone()),
            notes,
        };
        let curl_frames = curl.map(|c| c.frames).unwrap_or_default();
        Ok(parts.finish(path, if sequence { 0 } else { 1 }, &curl_frames, sequence))
    }

    /// Adds primitive `p` to the mesh read so far: its vertex set (read, with its base
    /// POSITION and NORMAL, unless an earlier primitive shares it) and its triangles. A new
    /// set's base is read (and so checked against its data) before the triangles, whose
    /// number may come from the POSITION count when the primitive is not indexed.
    fn add_primitive(
        &self,
        g: &mut Geometry,
        p: &json::mesh::Primitive,
        what: &str,
        notes: &mut Vec<String>,
    ) -> Fallible<()> {
        match p.mode {
            Valid(json::mesh::Mode::Triangles) => {}
            Valid(mode) => {
                return Err(format!(
                    "{what}: mode {} is not supported; inspect reads TRIANGLES only",
                    mode_name(mode)
                )
                .into());
            }
            Checked::Invalid => return Err(format!("{what}: unknown mode").into()),
        }
        let attribute = |s: json::mesh::Semantic| p.attributes.get(&Valid(s)).map(|i| i.value());
        let position =
            attribute(json::mesh::Semantic::Positions).ok_or_else(|| format!("{what} has no POSITION"))?;
        let targets: Vec<(Option<usize>, Option<usize>)> = p
            .targets
            .as_deref()
            .unwrap_or_default()
            .iter()
            .map(|t| (t.positions.map(|i| i.value()), t.normals.map(|i| i.value())))
            .collect();
        match g.target_count {
            None => g.target_count = Some(targets.len()),
            Some(n) if n != targets.len() => {
                return Err(format!(
                    "{what} has {} morph targets, primitive 0 has {n} (glTF requires the same number)",
                    targets.len()
                )
                .into());
            }
            Some(_) => {}
        }
        let mut set = VertexSet {
            position,
            normal: attribute(json::mesh::Semantic::Normals),
            targets,
            offset: 0,
            count: 0,
        };
        let existing = g
            .sets
            .iter()
            .position(|s| (s.position, s.normal, &s.targets) == (set.position, set.normal, &set.targets));
        // The working memory of the mesh so far with this primitive, before its vertices
        // and g.triangles are read: its counts, as the file declares them.
        let declared = self.accessor(position, &format!("{what} POSITION"))?.count.0;
        let new_vertices = if existing.is_some() { 0 } else { declared };
        let vertices = (g.total as u64).saturating_add(new_vertices);
        if vertices > u64::from(u32::MAX) {
            return Err(format!("{what}: more than {} vertices", u32::MAX).into());
        }
        if existing.is_none() {
            // Backed by data first (a zero-filled POSITION is not), then the budget.
            self.locate(position, Type::Vec3, &format!("{what} POSITION"), false)?;
        }
        let new_triangles = match p.indices {
            Some(i) => self.accessor(i.value(), what)?.count.0 / 3,
            None => declared / 3,
        };
        measure::check_memory(
            vertices,
            (g.triangles.len() as u64).saturating_add(new_triangles),
            set.targets.len() as u64 + 1,
        )
        .map_err(|m| format!("{what} POSITION: accessor {position}: the mesh's {m}"))?;
        let (offset, count) = match existing.and_then(|i| g.sets.get(i)) {
            Some(s) => (s.offset, s.count),
            None => {
                let count = size(declared, || format!("{what} POSITION count"))?;
                set.offset = g.total;
                set.count = count;
                // At most u32::MAX in all: checked above.
                g.total += count;
                g.base
                    .extend(self.read_vec3(position, count, &format!("{what} POSITION"), false)?);
                if let Some(n) = set.normal {
                    g.base_normals
                        .extend(self.read_vec3(n, count, &format!("{what} NORMAL"), true)?);
                }
                g.sets.push(set);
                (g.total - count, count)
            }
        };
        for t in self.triangles(p, count, what, notes)? {
            g.triangles.push(t.map(|i| i + offset as u32));
        }
        Ok(())
    }

    /// Runs the `gltf` crate's validator; what it finds becomes notes. Refuses the one
    /// problem the validator itself cannot survive (a POSITION index out of range).
    fn validate(&self, notes: &mut Vec<String>) -> Fallible<()> {
        use json::validation::Validate as _;
        let n = self.root.accessors.len();
        for (mi, m) in self.root.meshes.iter().enumerate() {
            for (pi, p) in m.primitives.iter().enumerate() {
                if let Some(i) = p.attributes.get(&Valid(json::mesh::Semantic::Positions)) {
                    if i.value() >= n {
                        return Err(format!(
                            "mesh {mi} primitive {pi}: POSITION refers to accessor {}, but the file has {n} accessors",
                            i.value()
                        ).into());
                    }
                }
            }
        }
        let mut problems = Vec::new();
        self.root
            .validate(&self.root, json::Path::new, &mut |path, error| {
                problems.push(format!("{}: {error}", path()));
            });
        if !problems.is_empty() {
            const SHOWN: usize = 3;
            let more = problems.len().saturating_sub(SHOWN);
            problems.truncate(SHOWN);
            notes.push(format!(
                "glTF validation: {}{}",
                problems.join("; "),
                if more > 0 {
                    format!("; and {more} more")
                } else {
                    String::new()
                }
            ));
        }
        Ok(())
    }

    /// The first animation channel on the morph weights of a node holding mesh `mesh`, and
    /// the time at which each frame is shown by a one-hot keyframe.
    fn animation(&self, mesh: usize, targets: usize) -> Fallible<(Option<AnimationReport>, FrameTimes)> {
        let mut times = FrameTimes {
            base: None,
            targets: vec![None; targets],
        };
        if targets == 0 {
            return Ok((None, times));
        }
        let holds = |node: usize| {
            self.root
                .nodes
                .get(node)
                .is_some_and(|n| n.mesh.is_some_and(|m| m.value() == mesh))
        };
        let found = self.root.animations.iter().enumerate().find_map(|(ai, a)| {
            a.channels.iter().enumerate().find_map(|(ci, c)| {
                (c.target.path == Valid(json::animation::Property::MorphTargetWeights)
                    && holds(c.target.node.value()))
                .then_some((ai, a, ci, c))
            })
        });
        let Some((ai, anim, ci, channel)) = found else {
            return Ok((None, times));
        };
        let what = format!("animation {ai} channel {ci}");
        let sampler = anim
            .samplers
            .get(channel.sampler.value())
            .ok_or_else(|| format!("{what}: sampler {} does not exist", channel.sampler.value()))?;
        let (interpolation, per_key) = match sampler.interpolation {
            Valid(json::animation::Interpolation::Linear) => ("LINEAR", 1),
            Valid(json::animation::Interpolation::Step) => ("STEP", 1),
            Valid(json::animation::Interpolation::CubicSpline) => ("CUBICSPLINE", 3),
            Checked::Invalid => return Err(format!("{what}: unknown interpolation").into()),
        };
        let inputs = self.read(
            sampler.input.value(),
            Type::Scalar,
            &format!("{what} input"),
            false,
        )?;
        let keys = inputs.len();
        // The output's count is compared before it is read: then it is fixed by the
        // keyframes and the targets.
        let output = sampler.output.value();
        let declared = self.accessor(output, &format!("{what} output"))?.count.0;
        let expected = keys.checked_mul(targets).and_then(|n| n.checked_mul(per_key));
        if expected.map(|n| n as u64) != Some(declared) {
            return Err(format!(
                "{what}: the output has {declared} values, expected {keys} keyframes × {targets} targets{}",
                if per_key == 3 { " × 3 (CUBICSPLINE)" } else { "" }
            )
            .into());
        }
        let outputs = self.read(output, Type::Scalar, &format!("{what} output"), true)?;
        let (mut one_hot, mut not_one_hot, mut in_order) = (0, Vec::new(), keys == targets);
        for (k, key) in outputs.chunks_exact(targets * per_key).enumerate() {
            // CUBICSPLINE stores in-tangents, values and out-tangents: the values are the middle.
            let weights = key
                .get(targets * (per_key / 2)..targets * (per_key / 2 + 1))
                .unwrap_or_default();
            let ones: Vec<usize> = (0..targets).filter(|&j| weights.get(j) == Some(&1.0)).collect();
            let zeros = weights.iter().filter(|w| **w == 0.0).count();
            let time = inputs.get(k).copied();
            match ones.as_slice() {
                [j] if zeros == targets - 1 => {
                    one_hot += 1;
                    in_order &= *j == k;
                    if let Some(slot) = times.targets.get_mut(*j) {
                        slot.get_or_insert(time.unwrap_or(f64::NAN));
                    }
                }
                [] if zeros == targets => {
                    in_order = false;
                    times.base.get_or_insert(time.unwrap_or(f64::NAN));
                }
                _ => {
                    in_order = false;
                    not_one_hot.push(k);
                }
            }
        }
        let node = channel.target.node.value();
        Ok((
            Some(AnimationReport {
                index: ai,
                name: anim.name.clone(),
                node,
                node_name: self.root.nodes.get(node).and_then(|n| n.name.clone()),
                interpolation,
                keyframes: keys,
                duration: inputs.last().copied(),
                one_hot,
                not_one_hot,
                in_order,
            }),
            times,
        ))
    }
}

/// When each frame is shown, from the animation's one-hot keyframes (and an all-zero one for
/// the base).
struct FrameTimes {
    base: Option<f64>,
    targets: Vec<Option<f64>>,
}
