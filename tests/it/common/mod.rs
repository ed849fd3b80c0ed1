//! Shared by the integration tests: re-importing exports with the `gltf` and `tobj` crates
//! (never with pagecurl's own code), and the edge-length check that proves the isometry.
#![allow(dead_code)]

pub mod playback;

use glam::{DVec2, DVec3, Vec3};
use pagecurl::{Grid, Options};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Absolute slack for `f32` rounding in an edge length, in metres: positions are `f32` of
/// magnitude below 0.25 m (ulp 1.5e-8), computed to a few ulps and stored as base + delta.
pub const ROUNDING_M: f64 = 2e-7;

pub fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// Quick exports: a 6 × 9 grid and `frames` frames, everything else as by default (a thick
/// page).
pub fn small(frames: usize) -> Options {
    Options {
        frames,
        keys: pagecurl::Keys::Even,
        grid: Grid { cols: 6, rows: 9 },
        ..Options::default()
    }
}

/// [`small`] with the bare sheet: its two faces are the paper (thick pages have their own
/// tests).
pub fn sheet(frames: usize) -> Options {
    Options {
        thickness: 0.0,
        ..small(frames)
    }
}

/// [`sheet`] with both sides printed (`fixtures/front.png` and `fixtures/back.jpg`).
pub fn printed(frames: usize) -> Options {
    Options {
        front_image: Some(fixture("front.png")),
        back_image: Some(fixture("back.jpg")),
        ..sheet(frames)
    }
}

/// The names in `dir`, files and folders, hidden ones too.
pub fn listing(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// A glTF asset as the `gltf` crate reads it.
pub struct GltfAsset {
    pub base: Vec<Vec3>,
    pub base_normals: Vec<Vec3>,
    pub uvs: Vec<[f32; 2]>,
    pub triangles: Vec<[u32; 3]>,
    /// Per target: POSITION and NORMAL deltas.
    pub targets: Vec<(Vec<Vec3>, Vec<Vec3>)>,
    pub times: Vec<f32>,
    pub weights: Vec<f32>,
    pub interpolation: gltf::animation::Interpolation,
    pub mesh_extras: serde_json::Value,
    pub double_sided: bool,
    /// Material name and triangle count of each primitive, in order.
    pub parts: Vec<(String, usize)>,
}

/// The `.glb` or `.gltf` at `path`, read as an engine does; a file compressed with
/// `EXT_meshopt_compression` decoded first ([`decompressed`]).
pub fn load_gltf(path: &Path) -> GltfAsset {
    let (doc, buffers, _) = match decompressed(path) {
        Some(glb) => gltf::import_slice(&glb),
        None => gltf::import(path),
    }
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(doc.meshes().count(), 1, "one mesh");
    let mesh = doc.meshes().next().unwrap();
    // One primitive per part of the page (front, back, rim), all sharing the same vertex
    // attributes and morph targets; or, for a bare sheet, a vertex set a face whose POSITION
    // accessors (base and targets) are the same. The sets are read one after the other, in
    // the order of their first primitive, into one mesh.
    let prims: Vec<_> = mesh.primitives().collect();
    assert!(prims.len() >= 2, "a primitive per side");
    let attribute_set = |p: &gltf::Primitive| {
        let mut a: Vec<(String, usize)> = p
            .attributes()
            .map(|(s, acc)| (format!("{s:?}"), acc.index()))
            .collect();
        a.sort();
        a
    };
    let targets_of = |p: &gltf::Primitive| {
        p.morph_targets()
            .map(|t| (t.positions().map(|a| a.index()), t.normals().map(|a| a.index())))
            .collect::<Vec<_>>()
    };
    let position_of = |p: &gltf::Primitive| {
        let base = p.get(&gltf::Semantic::Positions).map(|a| a.index());
        let targets: Vec<_> = p
            .morph_targets()
            .map(|t| t.positions().map(|a| a.index()))
            .collect();
        (base, targets)
    };
    let mut sets: Vec<Vec<(String, usize)>> = Vec::new();
    for p in &prims {
        let set = attribute_set(p);
        if !sets.contains(&set) {
            sets.push(set);
        }
        let first = prims
            .iter()
            .find(|q| attribute_set(q) == attribute_set(p))
            .unwrap();
        assert_eq!(
            targets_of(p),
            targets_of(first),
            "primitives of a vertex set share morph targets"
        );
    }
    assert!(sets.len() <= 2, "one vertex set, or one a face of a sheet");
    if sets.len() == 2 {
        assert_eq!(prims.len(), 2, "two vertex sets only for a bare sheet");
        assert_eq!(
            position_of(&prims[0]),
            position_of(&prims[1]),
            "a sheet's faces share positions"
        );
    }
    let v3 = |a: [f32; 3]| Vec3::from_array(a);
    let (mut base, mut base_normals, mut uvs) = (Vec::new(), Vec::new(), Vec::new());
    let mut targets: Vec<(Vec<Vec3>, Vec<Vec3>)> = Vec::new();
    let mut firsts = Vec::new();
    for set in &sets {
        let p = prims.iter().find(|q| attribute_set(q) == *set).unwrap();
        let reader = p.reader(|b| Some(&buffers[b.index()]));
        firsts.push(base.len() as u32);
        base.extend(reader.read_positions().expect("POSITION").map(v3));
        base_normals.extend(reader.read_normals().expect("NORMAL").map(v3));
        uvs.extend(reader.read_tex_coords(0).expect("TEXCOORD_0").into_f32());
        for (k, (dp, dn, _)) in reader.read_morph_targets().enumerate() {
            if targets.len() <= k {
                targets.push((Vec::new(), Vec::new()));
            }
            targets[k].0.extend(dp.expect("target POSITION").map(v3));
            targets[k].1.extend(dn.expect("target NORMAL").map(v3));
        }
    }
    let mut triangles = Vec::new();
    let mut parts = Vec::new();
    for p in &prims {
        let first = firsts[sets.iter().position(|s| *s == attribute_set(p)).unwrap()];
        let r = p.reader(|b| Some(&buffers[b.index()]));
        let flat: Vec<u32> = r
            .read_indices()
            .expect("indices")
            .into_u32()
            .map(|i| i + first)
            .collect();
        triangles.extend(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        parts.push((p.material().name().unwrap_or("").to_owned(), flat.len() / 3));
    }
    assert_eq!(doc.animations().count(), 1, "one animation");
    let anim = doc.animations().next().unwrap();
    assert_eq!(anim.channels().count(), 1, "one channel");
    let channel = anim.channels().next().unwrap();
    assert_eq!(
        channel.target().property(),
        gltf::animation::Property::MorphTargetWeights
    );
    let interpolation = channel.sampler().interpolation();
    let reader = channel.reader(|b| Some(&buffers[b.index()]));
    let times = reader.read_inputs().expect("input").collect();
    let weights = match reader.read_outputs().expect("output") {
        gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
        _ => panic!("output is not morph target weights"),
    };
    let mesh_extras = serde_json::from_str(mesh.extras().as_ref().expect("mesh extras").get()).unwrap();
    GltfAsset {
        base,
        base_normals,
        uvs,
        triangles,
        targets,
        times,
        weights,
        interpolation,
        mesh_extras,
        double_sided: prims.iter().any(|p| p.material().double_sided()),
        parts,
    }
}

/// The JSON of a `.glb` or `.gltf`.
pub fn gltf_json(path: &Path) -> serde_json::Value {
    gltf_parts(path).0
}

/// The JSON and the buffers of a `.glb` or `.gltf` (a buffer without a URI or GLB chunk has
/// none).
fn gltf_parts(path: &Path) -> (serde_json::Value, Vec<Option<Vec<u8>>>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let (json, bin): (&[u8], Option<&[u8]>) = if bytes.starts_with(b"glTF") {
        let json_len = word(12);
        let bin_at = 20 + json_len;
        let bin = (bytes.len() > bin_at).then(|| &bytes[bin_at + 8..bin_at + 8 + word(bin_at)]);
        (&bytes[20..bin_at], bin)
    } else {
        (&bytes[..], None)
    };
    let root: serde_json::Value = serde_json::from_slice(json).expect("glTF JSON");
    // Relative URIs, %XX escapes decoded.
    let file = |uri: &str| {
        let (mut name, mut bytes) = (Vec::new(), uri.bytes());
        while let Some(b) = bytes.next() {
            if b == b'%' {
                let hex = [bytes.next().unwrap(), bytes.next().unwrap()];
                name.push(u8::from_str_radix(std::str::from_utf8(&hex).unwrap(), 16).unwrap());
            } else {
                name.push(b);
            }
        }
        path.with_file_name(String::from_utf8(name).unwrap())
    };
    let buffers = root["buffers"]
        .as_array()
        .expect("buffers")
        .iter()
        .enumerate()
        .map(|(i, b)| match b["uri"].as_str() {
            Some(uri) => Some(std::fs::read(file(uri)).expect("buffer file")),
            None if i == 0 => bin.map(<[u8]>::to_vec),
            None => None,
        })
        .collect();
    (root, buffers)
}

/// A file compressed with `EXT_meshopt_compression`, decoded by meshoptimizer's own decoder
/// (the `meshopt` crate) and its exponential filter into a plain `.glb` (in memory) holding
/// one buffer; `None` for a file that is not compressed. Its images must be embedded.
pub fn decompressed(path: &Path) -> Option<Vec<u8>> {
    const EXT: &str = "EXT_meshopt_compression";
    let (mut root, buffers) = gltf_parts(path);
    let used = |root: &serde_json::Value, key: &str| {
        root[key].as_array().is_some_and(|a| a.iter().any(|e| e == EXT))
    };
    if !used(&root, "extensionsUsed") {
        return None;
    }
    assert!(used(&root, "extensionsRequired"), "{EXT} is required");
    // One buffer: each old one in turn (a fallback one as zeros), 4-byte aligned.
    let mut data = Vec::new();
    let mut starts = Vec::new();
    for (i, b) in root["buffers"].as_array().unwrap().iter().enumerate() {
        let len = b["byteLength"].as_u64().unwrap() as usize;
        starts.push(data.len());
        match &buffers[i] {
            Some(bytes) => data.extend_from_slice(&bytes[..len]),
            None => {
                assert_eq!(b["extensions"][EXT]["fallback"], true, "buffer {i} without data");
                data.resize(data.len() + len, 0);
            }
        }
        data.resize(data.len().next_multiple_of(4), 0);
    }
    for view in root["bufferViews"].as_array_mut().unwrap() {
        let old = view["buffer"].as_u64().unwrap() as usize;
        let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize + starts[old];
        if let Some(ext) = view["extensions"].as_object_mut().and_then(|e| e.remove(EXT)) {
            assert!(
                buffers[old].is_none(),
                "a compressed view decodes into the fallback"
            );
            let get = |k: &str| ext[k].as_u64().unwrap_or(0) as usize;
            let (count, stride) = (get("count"), get("byteStride"));
            let source = buffers[get("buffer")].as_ref().expect("compressed data");
            let encoded = &source[get("byteOffset")..get("byteOffset") + get("byteLength")];
            let decoded = decode_view(encoded, ext["mode"].as_str().unwrap(), count, stride);
            let decoded = match ext["filter"].as_str().unwrap_or("NONE") {
                "NONE" => decoded,
                "EXPONENTIAL" => {
                    let mut words: Vec<[u32; 1]> = decoded
                        .chunks_exact(4)
                        .map(|w| [u32::from_le_bytes(w.try_into().unwrap())])
                        .collect();
                    meshopt::decode_filter_exp(&mut words);
                    words.iter().flat_map(|w| w[0].to_le_bytes()).collect()
                }
                other => panic!("filter {other}"),
            };
            assert_eq!(decoded.len(), view["byteLength"].as_u64().unwrap() as usize);
            data[offset..offset + decoded.len()].copy_from_slice(&decoded);
            if view["extensions"].as_object().is_some_and(|e| e.is_empty()) {
                view.as_object_mut().unwrap().remove("extensions");
            }
        }
        view["buffer"] = 0.into();
        view["byteOffset"] = offset.into();
    }
    root["buffers"] = serde_json::json!([{ "byteLength": data.len() }]);
    for key in ["extensionsUsed", "extensionsRequired"] {
        root[key].as_array_mut().unwrap().retain(|e| e != EXT);
    }
    Some(glb_raw(&serde_json::to_vec(&root).unwrap(), &data))
}

/// One view's bitstream decoded as `mode` says: `count` elements of `stride` bytes.
fn decode_view(encoded: &[u8], mode: &str, count: usize, stride: usize) -> Vec<u8> {
    #[derive(Clone, Copy)]
    struct Element<const N: usize>([u8; N]);
    impl<const N: usize> Default for Element<N> {
        fn default() -> Self {
            Element([0; N])
        }
    }
    fn attributes<const N: usize>(encoded: &[u8], count: usize) -> Vec<u8> {
        let elements: Vec<Element<N>> =
            meshopt::decode_vertex_buffer(encoded, count).expect("attributes decode");
        elements.iter().flat_map(|e| e.0).collect()
    }
    fn bytes<T: bytemuck::Pod>(indices: Vec<T>) -> Vec<u8> {
        bytemuck::cast_slice(&indices).to_vec()
    }
    match (mode, stride) {
        ("ATTRIBUTES", 4) => attributes::<4>(encoded, count),
        ("ATTRIBUTES", 8) => attributes::<8>(encoded, count),
        ("ATTRIBUTES", 12) => attributes::<12>(encoded, count),
        ("ATTRIBUTES", 16) => attributes::<16>(encoded, count),
        ("TRIANGLES", 2) => {
            bytes(meshopt::decode_index_buffer::<u16>(encoded, count).expect("triangles decode"))
        }
        ("TRIANGLES", 4) => {
            bytes(meshopt::decode_index_buffer::<u32>(encoded, count).expect("triangles decode"))
        }
        ("INDICES", 2) => {
            bytes(meshopt::decode_index_sequence::<u16>(encoded, count).expect("indices decode"))
        }
        ("INDICES", 4) => {
            bytes(meshopt::decode_index_sequence::<u32>(encoded, count).expect("indices decode"))
        }
        other => panic!("mode and stride {other:?}"),
    }
}

impl GltfAsset {
    /// Positions with the given morph weights: base + Σ wᵢ·deltaᵢ.
    pub fn blend(&self, weights: &[f32]) -> (Vec<Vec3>, Vec<Vec3>) {
        let mut pos = self.base.clone();
        let mut nrm = self.base_normals.clone();
        for (w, (dp, dn)) in weights.iter().zip(&self.targets) {
            if *w != 0.0 {
                for i in 0..pos.len() {
                    pos[i] += *w * dp[i];
                    nrm[i] += *w * dn[i];
                }
            }
        }
        (pos, nrm)
    }

    /// This asset's vertices renumbered as `reference` (an export of the same page) has
    /// them: each matched with the reference's vertex at the same place at rest with about
    /// the same normal (a writer may store the vertices in another order). Where two are
    /// alike so (the rim's vertices where two of its segments meet), with the one whose
    /// neighbours (the vertices it shares triangles with) lie where its own do.
    ///
    /// # Panics
    /// If a vertex has no match, or the counts differ.
    pub fn in_order_of(&self, reference: &GltfAsset) -> GltfAsset {
        let n = reference.base.len();
        assert_eq!(self.base.len(), n, "vertex counts");
        let neighbours = |a: &GltfAsset| {
            let mut out = vec![Vec::new(); n];
            for t in &a.triangles {
                for (i, &v) in t.iter().enumerate() {
                    out[v as usize].extend([t[(i + 1) % 3], t[(i + 2) % 3]]);
                }
            }
            out
        };
        let (mine, theirs) = (neighbours(self), neighbours(reference));
        // How far vertex i's neighbours lie from the nearest of the reference vertex r's.
        let apart = |i: usize, r: usize| -> f32 {
            (mine[i].iter())
                .map(|&a| {
                    (theirs[r].iter())
                        .map(|&b| self.base[a as usize].distance(reference.base[b as usize]))
                        .fold(f32::INFINITY, f32::min)
                })
                .sum()
        };
        let mut taken = vec![false; n];
        // new_index[i]: where this asset's vertex i goes.
        let mut new_index = vec![0u32; n];
        for (i, (p, nrm)) in self.base.iter().zip(&self.base_normals).enumerate() {
            let best = (0..n)
                .filter(|&r| {
                    !taken[r]
                        && p.distance(reference.base[r]) < 1e-4
                        && nrm.distance(reference.base_normals[r]) < 0.1
                })
                .min_by(|&a, &b| apart(i, a).total_cmp(&apart(i, b)))
                .unwrap_or_else(|| panic!("vertex {i} at {p} is not at any of the reference's"));
            taken[best] = true;
            new_index[i] = best as u32;
        }
        let reorder = |values: &[Vec3]| -> Vec<Vec3> {
            let mut out = vec![Vec3::ZERO; n];
            for (i, v) in values.iter().enumerate() {
                out[new_index[i] as usize] = *v;
            }
            out
        };
        let mut uvs = vec![[0.0; 2]; n];
        for (i, uv) in self.uvs.iter().enumerate() {
            uvs[new_index[i] as usize] = *uv;
        }
        GltfAsset {
            base: reorder(&self.base),
            base_normals: reorder(&self.base_normals),
            uvs,
            triangles: (self.triangles.iter())
                .map(|t| t.map(|v| new_index[v as usize]))
                .collect(),
            targets: (self.targets.iter())
                .map(|(p, nrm)| (reorder(p), reorder(nrm)))
                .collect(),
            times: self.times.clone(),
            weights: self.weights.clone(),
            interpolation: self.interpolation,
            mesh_extras: self.mesh_extras.clone(),
            double_sided: self.double_sided,
            parts: self.parts.clone(),
        }
    }

    /// Frame (key) k: the base for the first, base + target k − 1 for the others.
    pub fn frame(&self, k: usize) -> (Vec<Vec3>, Vec<Vec3>) {
        let mut w = vec![0.0; self.targets.len()];
        if k > 0 {
            w[k - 1] = 1.0;
        }
        self.blend(&w)
    }

    /// Key `k`'s shape as the file stores it: the base plus the targets its weights give
    /// there (for one target a key, [`GltfAsset::frame`]).
    pub fn key_shape(&self, k: usize) -> (Vec<Vec3>, Vec<Vec3>) {
        self.blend(&self.weights_at(f64::from(self.times[k])))
    }

    /// Keys (frames): the base shape and a morph target for each of the others.
    pub fn keys(&self) -> usize {
        self.times.len()
    }

    /// The morph weights the animation's sampler gives at `time` seconds, evaluated as the
    /// glTF specification defines STEP, LINEAR and CUBICSPLINE, with a double-precision clock
    /// as browsers and engines have.
    pub fn weights_at(&self, time: f64) -> Vec<f32> {
        let n = self.targets.len();
        let cubic = self.interpolation == gltf::animation::Interpolation::CubicSpline;
        let per_key = if cubic { 3 * n } else { n };
        // A key's value (for CUBICSPLINE, the middle of in-tangent, value, out-tangent).
        let block = |i: usize, b: usize| &self.weights[i * per_key + b * n..i * per_key + (b + 1) * n];
        let value = if cubic { 1 } else { 0 };
        let key = |i: usize| block(i, value);
        let times: Vec<f64> = self.times.iter().map(|t| f64::from(*t)).collect();
        let last = times.len() - 1;
        if time <= times[0] {
            return key(0).to_vec();
        }
        if time >= times[last] {
            return key(last).to_vec();
        }
        let i = times.partition_point(|t| *t <= time) - 1;
        match self.interpolation {
            gltf::animation::Interpolation::Step => key(i).to_vec(),
            gltf::animation::Interpolation::Linear => {
                let s = ((time - times[i]) / (times[i + 1] - times[i])) as f32;
                key(i)
                    .iter()
                    .zip(key(i + 1))
                    .map(|(a, b)| a + s * (b - a))
                    .collect()
            }
            gltf::animation::Interpolation::CubicSpline => {
                let dt = times[i + 1] - times[i];
                let s = (time - times[i]) / dt;
                let (s2, s3) = (s * s, s * s * s);
                let h = [
                    2.0 * s3 - 3.0 * s2 + 1.0,
                    dt * (s3 - 2.0 * s2 + s),
                    -2.0 * s3 + 3.0 * s2,
                    dt * (s3 - s2),
                ];
                (0..n)
                    .map(|j| {
                        let terms = [
                            block(i, 1)[j],
                            block(i, 2)[j],
                            block(i + 1, 1)[j],
                            block(i + 1, 0)[j],
                        ];
                        h.iter().zip(terms).map(|(h, v)| h * f64::from(v)).sum::<f64>() as f32
                    })
                    .collect()
            }
        }
    }

    /// The per-frame column `name` of `mesh.extras.pagecurl.frames`.
    pub fn column(&self, name: &str) -> Vec<f64> {
        column(&self.mesh_extras["pagecurl"], name)
    }
}

/// A JSON file (a `.gltf`, a sidecar), parsed.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn column(pagecurl: &serde_json::Value, name: &str) -> Vec<f64> {
    pagecurl["frames"][name]
        .as_array()
        .unwrap_or_else(|| panic!("frames.{name} missing"))
        .iter()
        .map(|v| v.as_f64().unwrap_or(f64::NEG_INFINITY))
        .collect()
}

/// One material group of an OBJ frame as `tobj` reads it (tobj starts a new model at each
/// `usemtl`, numbering its vertices afresh in the order its faces use them).
pub struct ObjPart {
    pub material: String,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub texcoords: Vec<[f32; 2]>,
    pub triangles: Vec<[u32; 3]>,
    pub normal_triangles: Vec<[u32; 3]>,
    pub texcoord_triangles: Vec<[u32; 3]>,
}

/// An OBJ frame: its material groups and the materials of its `.mtl`.
pub struct ObjFrame {
    pub parts: Vec<ObjPart>,
    pub materials: Vec<tobj::Material>,
}

pub fn load_obj(path: &Path) -> ObjFrame {
    let opts = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ..Default::default()
    };
    let (models, materials) =
        tobj::load_obj(path, &opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let materials = materials.expect("mtl loads");
    let triples = |v: &[f32]| {
        v.chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect::<Vec<_>>()
    };
    let tris = |v: &[u32]| v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect::<Vec<_>>();
    let parts = models
        .iter()
        .map(|m| {
            let mesh = &m.mesh;
            ObjPart {
                material: mesh
                    .material_id
                    .map(|i| materials[i].name.clone())
                    .unwrap_or_default(),
                positions: triples(&mesh.positions),
                normals: triples(&mesh.normals),
                texcoords: mesh.texcoords.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
                triangles: tris(&mesh.indices),
                normal_triangles: tris(&mesh.normal_indices),
                texcoord_triangles: tris(&mesh.texcoord_indices),
            }
        })
        .collect();
    ObjFrame { parts, materials }
}

/// The frame files `STEM_NNNN.obj` in `dir`, sorted.
pub fn obj_frames(dir: &Path, stem: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with(&format!("{stem}_")) && name.ends_with(".obj")
        })
        .collect();
    files.sort();
    files
}

/// An OBJ file read line by line in file order, as `tobj` does not keep it (it renumbers
/// vertices in the order faces use them): `v` and `vt` lines and the vertex indices of `f`
/// lines (0-based).
pub struct ObjLines {
    pub v: Vec<Vec3>,
    pub vt: Vec<[f32; 2]>,
    pub f: Vec<[u32; 3]>,
}

pub fn obj_lines(path: &Path) -> ObjLines {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let floats = |rest: &str| -> Vec<f32> { rest.split(' ').map(|x| x.parse().unwrap()).collect() };
    let mut obj = ObjLines {
        v: Vec::new(),
        vt: Vec::new(),
        f: Vec::new(),
    };
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("v ") {
            let c = floats(rest);
            obj.v.push(Vec3::new(c[0], c[1], c[2]));
        } else if let Some(rest) = line.strip_prefix("vt ") {
            let c = floats(rest);
            obj.vt.push([c[0], c[1]]);
        } else if let Some(rest) = line.strip_prefix("f ") {
            let idx: Vec<u32> = rest
                .split(' ')
                .map(|c| c.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                .collect();
            obj.f.push([idx[0], idx[1], idx[2]]);
        }
    }
    obj
}

/// The `min` and `max` a glTF file states for its POSITION accessors (the base's first, then
/// each morph target's, in order), as the `gltf` crate reads them.
pub fn stated_position_bounds(path: &Path) -> Vec<([f64; 3], [f64; 3])> {
    let (doc, _, _) = gltf::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let prim = doc
        .meshes()
        .next()
        .expect("a mesh")
        .primitives()
        .next()
        .expect("a primitive");
    let bounds = |a: gltf::Accessor| {
        let v3 = |v: Option<gltf::json::Value>, what: &str| -> [f64; 3] {
            let v = v.unwrap_or_else(|| panic!("accessor {} has no {what}", a.index()));
            let n: Vec<f64> = v
                .as_array()
                .unwrap()
                .iter()
                // As the specification tells readers to take a FLOAT accessor's bounds: as
                // single-precision floats (the file writes the shortest decimal of each).
                .map(|x| f64::from(x.as_f64().unwrap() as f32))
                .collect();
            assert_eq!(n.len(), 3, "accessor {} {what}", a.index());
            [n[0], n[1], n[2]]
        };
        (v3(a.min(), "min"), v3(a.max(), "max"))
    };
    std::iter::once(prim.get(&gltf::Semantic::Positions).expect("POSITION"))
        .chain(
            prim.morph_targets()
                .map(|t| t.positions().expect("target POSITION")),
        )
        .map(bounds)
        .collect()
}

/// The least and greatest of each coordinate of `values`.
pub fn bounds_of(values: &[Vec3]) -> ([f64; 3], [f64; 3]) {
    let lo = values.iter().fold(Vec3::splat(f32::INFINITY), |a, v| a.min(*v));
    let hi = values
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |a, v| a.max(*v));
    (lo.as_dvec3().to_array(), hi.as_dvec3().to_array())
}

/// The cone curl written from Hong, Card and Chen's paper (equation (3): R = |P − A|,
/// β = α / sin θ, r = R sin θ), then the turn ρ about the binding; not pagecurl's code, and
/// checked against the oracle file by tests/it/oracle.rs. Page frame, metres.
pub fn textbook_deform(p: DVec2, theta: f64, apex_y: f64, rotation: f64) -> DVec3 {
    let curled = if theta == std::f64::consts::FRAC_PI_2 || apex_y == f64::NEG_INFINITY {
        DVec3::new(p.x, p.y, 0.0)
    } else {
        let big_r = p.x.hypot(p.y - apex_y);
        let r = big_r * theta.sin();
        let beta = p.x.atan2(p.y - apex_y) / theta.sin();
        DVec3::new(
            r * beta.sin(),
            big_r + apex_y - r * (1.0 - beta.cos()) * theta.sin(),
            r * (1.0 - beta.cos()) * theta.cos(),
        )
    };
    let (s, c) = rotation.sin_cos();
    DVec3::new(curled.x * c - curled.z * s, curled.y, curled.x * s + curled.z * c)
}

/// The front normal of [`textbook_deform`] at `p`, from its derivatives along x and y (central
/// differences: accurate to about 1e-9).
pub fn textbook_normal(p: DVec2, theta: f64, apex_y: f64, rotation: f64) -> DVec3 {
    let h = 1e-6;
    let at = |dx: f64, dy: f64| textbook_deform(p + DVec2::new(dx, dy), theta, apex_y, rotation);
    let along_x = at(h, 0.0) - at(-h, 0.0);
    let along_y = at(0.0, h) - at(0.0, -h);
    along_x.cross(along_y).normalize()
}

/// A point cache read back byte by byte: frame times (MDD) and positions.
pub struct Cache {
    pub points: usize,
    pub times: Vec<f32>,
    pub frames: Vec<Vec<Vec3>>,
}

pub fn read_cache(path: &Path) -> Cache {
    let bytes = std::fs::read(path).unwrap();
    let i32_le = |o: usize| i32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    let i32_be = |o: usize| i32::from_be_bytes(bytes[o..o + 4].try_into().unwrap());
    let f32_le = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    let f32_be = |o: usize| f32::from_be_bytes(bytes[o..o + 4].try_into().unwrap());
    let (points, samples, start, times, read): (usize, usize, usize, Vec<f32>, &dyn Fn(usize) -> f32) =
        if path.extension().unwrap() == "pc2" {
            assert_eq!(&bytes[..12], b"POINTCACHE2\0");
            assert_eq!(i32_le(12), 1, "version");
            assert_eq!(
                (f32_le(20), f32_le(24)),
                (0.0, 1.0),
                "start frame and sample rate"
            );
            (i32_le(16) as usize, i32_le(28) as usize, 32, Vec::new(), &f32_le)
        } else {
            let (frames, points) = (i32_be(0) as usize, i32_be(4) as usize);
            let times = (0..frames).map(|k| f32_be(8 + 4 * k)).collect();
            (points, frames, 8 + 4 * frames, times, &f32_be)
        };
    assert_eq!(
        bytes.len(),
        start + 12 * points * samples,
        "size matches the header"
    );
    let frames = (0..samples)
        .map(|k| {
            (0..points)
                .map(|i| {
                    let o = start + 12 * (k * points + i);
                    Vec3::new(read(o), read(o + 4), read(o + 8))
                })
                .collect()
        })
        .collect();
    Cache {
        points,
        times,
        frames,
    }
}

/// glTF/OBJ output coordinates (default flat orientation) back to the page frame.
pub fn to_page_frame(v: Vec3) -> DVec3 {
    DVec3::new(v.x as f64, -v.z as f64, v.y as f64)
}

/// Distance from the cone apex (0, Ay) to the segment a–b of the rest page.
fn apex_distance(a: DVec2, b: DVec2, apex_y: f64) -> f64 {
    let apex = DVec2::new(0.0, apex_y);
    let ab = b - a;
    let s = ((apex - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (a + s * ab).distance(apex)
}

/// The outcome of checking every triangle edge of one frame against its rest length.
#[derive(Debug, Clone, Copy, Default)]
pub struct EdgeReport {
    /// Largest shortening (rest − chord) / rest.
    pub max_shortening: f64,
    /// Largest lengthening (chord − rest) / rest.
    pub max_stretch: f64,
    /// Edges outside the allowed band.
    pub failures: usize,
    pub edges: usize,
}

/// Compares every triangle edge of `positions` with its length on the rest page `rest`
/// (page frame). A chord between two points of the cone is never longer than the rest edge
/// (the edge maps to a geodesic of the same length), and is shorter by at most κ²L²/24 of its
/// length, κ = cot θ / (distance of the edge from the apex) being the largest normal
/// curvature along it. Both bounds get [`ROUNDING_M`] of slack.
pub fn check_edges(
    rest: &[DVec3],
    triangles: &[[u32; 3]],
    positions: &[DVec3],
    theta: f64,
    apex_y: f64,
) -> EdgeReport {
    let mut report = EdgeReport::default();
    let cot = if theta == std::f64::consts::FRAC_PI_2 {
        0.0
    } else {
        1.0 / theta.tan()
    };
    for tri in triangles {
        for k in 0..3 {
            let (a, b) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
            let rest_len = rest[a].distance(rest[b]);
            let chord = positions[a].distance(positions[b]);
            let kappa = if apex_y.is_finite() {
                cot / apex_distance(rest[a].truncate(), rest[b].truncate(), apex_y)
            } else {
                0.0
            };
            let allowed_short = kappa * kappa * rest_len * rest_len / 24.0 * rest_len + ROUNDING_M;
            let (short, long) = (rest_len - chord, chord - rest_len);
            report.max_shortening = report.max_shortening.max(short / rest_len);
            report.max_stretch = report.max_stretch.max(long / rest_len);
            if short > allowed_short || long > ROUNDING_M {
                report.failures += 1;
            }
            report.edges += 1;
        }
    }
    report
}

/// Runs `bin` (the pagecurl binary) with `args`, returning (status, stdout, stderr).
pub fn run(args: &[&str], cwd: &Path) -> (std::process::ExitStatus, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pagecurl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run pagecurl");
    (
        out.status,
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// [`run`], killed if it has not ended after `patience` (the test then fails): for runs
/// that a regression could make wait forever (a FIFO opened for writing).
pub fn run_bounded(
    args: &[&str],
    cwd: &Path,
    patience: std::time::Duration,
) -> (std::process::ExitStatus, String, String) {
    use std::process::Stdio;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_pagecurl"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run pagecurl");
    let out = drain(child.stdout.take().unwrap());
    let err = drain(child.stderr.take().unwrap());
    let status = wait_bounded(&mut child, patience, &format_args!("pagecurl {args:?}"));
    let text = |t: std::thread::JoinHandle<Vec<u8>>| String::from_utf8_lossy(&t.join().unwrap()).into_owned();
    (status, text(out), text(err))
}

/// Reads `pipe` to its end on a thread of its own (so that a child filling one pipe never
/// waits on the other): its bytes, once joined.
pub fn drain(mut pipe: impl std::io::Read + Send + 'static) -> std::thread::JoinHandle<Vec<u8>> {
    std::thread::spawn(move || {
        let mut bytes = Vec::new();
        let _ = pipe.read_to_end(&mut bytes);
        bytes
    })
}

/// Waits for `child` to end: its status. If it has not ended after `patience`, it is killed
/// and the test fails, naming it `what`.
pub fn wait_bounded(
    child: &mut std::process::Child,
    patience: std::time::Duration,
    what: &dyn std::fmt::Display,
) -> std::process::ExitStatus {
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > patience {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} had not ended after {patience:?}: killed");
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

// ---------------------------------------------------------------------------------------------
// Seeded mutation fuzzing.

/// xorshift64*: small, seeded, good enough to pick mutations.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Numbers that break assumptions when they replace a number in a text file.
pub const NASTY_NUMBERS: &[&str] = &[
    "0",
    "1",
    "-1",
    "3",
    "7",
    "99",
    "255",
    "65536",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "0.5",
    "-0",
];

/// Integers that break assumptions when they replace a 32-bit word of a binary header.
pub const NASTY_WORDS: &[u32] = &[0, 1, 3, 4, 12, 0x7fff_ffff, 0x8000_0000, 0xffff_ffff, 0xffff_fff0];

/// Mutates `bytes` in one to three ways: bit flips, truncation, insertion, deletion, a
/// nasty 32-bit word over the header, and (`text`) a nasty number over one of the text's.
pub fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>, text: bool) {
    for _ in 0..1 + rng.below(3) {
        let len = bytes.len();
        match rng.below(if text { 7 } else { 6 }) {
            0 => {
                for _ in 0..1 + rng.below(4) {
                    let i = rng.below(len);
                    if let Some(b) = bytes.get_mut(i) {
                        *b ^= 1 << rng.below(8);
                    }
                }
            }
            1 => bytes.truncate(rng.below(len + 1)),
            2 => {
                let at = rng.below(len + 1);
                let n = 1 + rng.below(8);
                let insert: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
                bytes.splice(at..at, insert);
            }
            3 | 4 => {
                // A big integer over a 32-bit word, mostly in the header.
                let limit = if rng.below(4) == 0 { len } else { len.min(64) };
                let at = rng.below(limit / 4 + 1) * 4;
                let word = NASTY_WORDS[rng.below(NASTY_WORDS.len())];
                let word = if rng.below(2) == 0 {
                    word.to_le_bytes()
                } else {
                    word.to_be_bytes()
                };
                for (k, b) in word.iter().enumerate() {
                    if let Some(slot) = bytes.get_mut(at + k) {
                        *slot = *b;
                    }
                }
            }
            5 => {
                let at = rng.below(len + 1);
                let end = (at + 1 + rng.below(16)).min(len);
                if at < end {
                    bytes.drain(at..end);
                }
            }
            _ => {
                // Replace one number of the text with a nasty one.
                let starts: Vec<usize> = (0..len)
                    .filter(|&i| {
                        bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric())
                    })
                    .collect();
                if starts.is_empty() {
                    continue;
                }
                let start = starts[rng.below(starts.len())];
                let end = (start..len)
                    .find(|&i| !(bytes[i].is_ascii_digit() || bytes[i] == b'.'))
                    .unwrap_or(len);
                let nasty = NASTY_NUMBERS[rng.below(NASTY_NUMBERS.len())];
                bytes.splice(start..end, nasty.bytes());
            }
        }
    }
}

/// File names and contents of a folder.
pub type Snapshot = std::collections::BTreeMap<String, Vec<u8>>;

/// Every file in `dir` (hidden ones too, folders left out) with its contents.
pub fn snapshot(dir: &Path) -> Snapshot {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

/// A file of `fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures").join(name)
}

/// GLB bytes: header, JSON chunk (space-padded), BIN chunk (zero-padded).
pub fn glb_bytes(root: &serde_json::Value, bin: &[u8]) -> Vec<u8> {
    glb_raw(&serde_json::to_vec(root).unwrap(), bin)
}

/// GLB bytes around any JSON text.
pub fn glb_raw(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}
