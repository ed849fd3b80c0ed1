//! The mesh as frames: the primitives' vertex sets and triangles, the validator's notes,
//! and the report.

use super::*;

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

/// Vertices that one or more primitives share: the same POSITION, NORMAL and target
/// accessors.
#[derive(PartialEq)]
struct VertexSet {
    pub(super) position: usize,
    pub(super) normal: Option<usize>,
    /// Per target: its POSITION and NORMAL accessors.
    pub(super) targets: Vec<(Option<usize>, Option<usize>)>,
    /// First vertex in the concatenated mesh.
    pub(super) offset: usize,
    pub(super) count: usize,
}

/// The mesh read so far, primitive by primitive.
#[derive(Default)]
struct Geometry {
    /// The vertex sets, in the order their vertices are concatenated.
    pub(super) sets: Vec<VertexSet>,
    /// Every vertex's base POSITION.
    pub(super) base: Vec<DVec3>,
    /// Every base NORMAL, of the sets that have them, in the same order.
    pub(super) base_normals: Vec<DVec3>,
    /// Every primitive's triangles, indexing the concatenated vertices.
    pub(super) triangles: Vec<[u32; 3]>,
    /// Vertices so far.
    pub(super) total: usize,
    /// Morph targets of every primitive (glTF requires the same number).
    pub(super) target_count: Option<usize>,
}

impl Asset<'_> {
    /// A primitive's triangles, as indices into its vertex set (checked below `vertices`).
    pub(super) fn triangles(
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
        if !flat.len().is_multiple_of(3) {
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

    pub(super) fn report(&self, path: &Path, kind: FileKind, mut notes: Vec<String>) -> Fallible<Report> {
        let root = &self.root;
        if let Some(e) = root
            .extensions_required
            .iter()
            .find(|e| COMPRESSION.contains(&e.as_str()))
        {
            return Err(format!("the file requires {e}, which inspect cannot decode").into());
        }
        self.validate(&mut notes)?;
        // What the validator calls an error in the hierarchy and the animations is refused
        // before anything is measured; the channels' data is read here, once.
        let parent = self.check_nodes()?;
        let clips = self.clips()?;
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
        // Checked primitive by primitive before each was read; held from here on.
        self.charge(
            measure::memory(g.total as u64, g.triangles.len() as u64, targets as u64 + 1),
            || format!("{}: the mesh", mesh_name(mi, mesh)),
        )?;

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
        let (animation, times) = self.animation(mi, targets, &clips)?;

        // An animation that shows one target per keyframe, in order, is a frame sequence: its
        // frames are the targets, and the base shape (never shown alone) is only the
        // reference. Otherwise the base shape is frame 0 and target k is frame k + 1.
        let sequence = animation
            .as_ref()
            .is_some_and(|a| targets > 0 && a.in_order && a.not_one_hot.is_empty() && a.keyframes == targets);
        // An animation most of whose keyframes mix several targets (a basis of targets, as
        // pagecurl writes by default) shows its keyframes' shapes: its frames are those, each
        // the base plus the targets its weights give there.
        let mixed = !sequence
            && times.sampler.is_some()
            && animation
                .as_ref()
                .is_some_and(|a| targets > 0 && 2 * a.not_one_hot.len() > a.keyframes);
        let keyframes = times.sampler.as_ref().map_or(0, |s| s.times.len());
        let frame_count = match (sequence, mixed) {
            (true, _) => targets,
            (false, true) => keyframes,
            (false, false) => targets + 1,
        };
        let curl = extras
            .as_ref()
            .and_then(|e| e.get("pagecurl"))
            .map(|block| curl_block(block, frame_count, &mut notes));
        let faces = curl.as_ref().and_then(|c| super::super::face_vertices(&c.report));
        let new_frames = || {
            let mut frames = Frames::new(g.total, &g.triangles);
            if let Some(g) = faces {
                frames.pair_faces(g);
            }
            frames
        };
        let mut frames = new_frames();
        // Playing the animation keeps every target's deltas: within the working memory, or
        // not played.
        let keep = times.sampler.is_some()
            && self
                .charge(
                    (targets as u64).saturating_mul(g.total as u64).saturating_mul(24),
                    || "the morph targets' deltas, to play the animation".into(),
                )
                .is_ok();
        let mut deltas: Vec<Vec<DVec3>> = Vec::new();
        let normals = |n: &[DVec3]| if has_normals { Some(n.to_vec()) } else { None };
        if mixed && keep {
            let sampler = times.sampler.as_ref().expect("a sampler");
            self.charge(
                (targets as u64).saturating_mul(g.total as u64).saturating_mul(24),
                || "the morph targets' NORMAL deltas, to show the keyframes".into(),
            )?;
            let mut normal_deltas: Vec<Vec<DVec3>> = Vec::with_capacity(targets);
            for k in 0..targets {
                let (positions, normals) = self.target_frame(&g, k)?;
                deltas.push(positions.iter().zip(&g.base).map(|(p, b)| *p - *b).collect());
                normal_deltas.push(
                    normals
                        .iter()
                        .zip(&g.base_normals)
                        .map(|(p, b)| *p - *b)
                        .collect(),
                );
            }
            for (k, &time) in sampler.times.iter().enumerate() {
                let (mut positions, mut normals) = (g.base.clone(), g.base_normals.clone());
                let weights = sampler.weights(targets, time);
                super::playback::add_weighted(&mut positions, &weights, &deltas);
                super::playback::add_weighted(&mut normals, &weights, &normal_deltas);
                let label = format!("key {k}");
                frames.push(
                    label,
                    Some(time),
                    &positions,
                    has_normals.then_some(normals.as_slice()),
                );
            }
        } else {
            frames.push(
                "base".into(),
                times.base,
                &g.base,
                normals(&g.base_normals).as_deref(),
            );
        }
        for k in (0..targets).filter(|_| !(mixed && keep)) {
            let (positions, normals) = self.target_frame(&g, k)?;
            let label = match &target_names {
                Some(names) => names.get(k).cloned().unwrap_or_default(),
                None => format!("target {k}"),
            };
            let time = times.targets.get(k).copied().flatten();
            frames.push(label, time, &positions, has_normals.then_some(normals.as_slice()));
            if keep {
                deltas.push(positions.iter().zip(&g.base).map(|(p, b)| *p - *b).collect());
            }
        }
        // The animation's sampler and a book's clips' (each one's weights sampler on this
        // mesh's targets), each distinct sampler played once.
        let (sampled, samplers) = if keep {
            self.clip_samplers(mi, targets, &clips)
        } else {
            (Vec::new(), Vec::new())
        };
        let main = times.sampler.as_ref().filter(|_| keep);
        let (main_play, clips_played) =
            super::playback::play_all(main, &samplers, &g.base, &deltas, new_frames, &mut notes);
        let playback = match (&times.sampler, keep) {
            (Some(_), true) => main_play.map(|mut p| {
                p.claimed = extras
                    .as_ref()
                    .and_then(|e| e.pointer("/pagecurl/playback"))
                    .map(|c| crate::inspect::report::ClaimedPlayback {
                        stretch: c.get("stretch").and_then(serde_json::Value::as_f64),
                        position: c.get("position").and_then(serde_json::Value::as_f64),
                        max_error: c.get("max_error").and_then(serde_json::Value::as_f64),
                    });
                p
            }),
            (Some(_), false) => {
                notes.push("the animation is not played between its keys: its targets' deltas do not fit the working memory".into());
                None
            }
            _ => None,
        };
        let clip_playback: Vec<crate::inspect::report::ClipPlayback> = sampled
            .into_iter()
            .map(|c| crate::inspect::report::ClipPlayback {
                name: c.name,
                node: c.node,
                rigid_channels: c.rigid,
                playback: c.sampler.and_then(|i| clips_played[i].clone()),
            })
            .collect();

        let leaf_gap = self.leaf_gap(&clips, &parent, &mut notes)?;

        let source = source_line(
            &mesh_name(mi, mesh),
            mesh.primitives.len(),
            g.sets.len(),
            targets,
            sequence,
            mixed && keep,
            animation
                .as_ref()
                .is_some_and(|a| a.in_order && a.not_one_hot.is_empty() && a.keyframes == targets + 1),
        );
        let report = Report {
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
            playback,
            clips: clip_playback,
            leaf_gap,
            curl: curl.as_ref().map(|c| c.report.clone()),
            ..Report::new(path, kind, source, g.triangles.len(), notes)
        };
        let curl_frames = curl.map(|c| c.frames).unwrap_or_default();
        // Parameters for every frame (a sequence's, or one per key with the base the first
        // key's) start at frame 0; for the targets alone, at frame 1.
        // Parameters for the keyframes of a basis start at frame 0 too.
        let keyframes_listed = sequence || (mixed && keep);
        let first = usize::from(!keyframes_listed && curl_frames.len() != targets + 1);
        Ok(report.measured(frames, first, &curl_frames, sequence))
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
        // and triangles are read: its counts, as the file declares them.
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
        let triangles = (g.triangles.len() as u64).saturating_add(new_triangles);
        let frames = set.targets.len() as u64 + 1;
        self.fits(measure::memory(vertices, triangles, frames), || {
            format!("{what} POSITION: accessor {position}: the mesh's {vertices} vertices, {triangles} triangles and {frames} frames")
        })?;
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

    /// Morph target `k` as a frame: the base positions and normals plus the target's
    /// POSITION and NORMAL deltas, set by set (a set without a base NORMAL ignores the
    /// target's).
    fn target_frame(&self, g: &Geometry, k: usize) -> Fallible<(Vec<DVec3>, Vec<DVec3>)> {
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
        Ok((positions, normals))
    }

    /// Runs the `gltf` crate's validator; what it finds becomes notes. Refuses the one
    /// problem the validator itself cannot survive (a POSITION index out of range).
    pub(super) fn validate(&self, notes: &mut Vec<String>) -> Fallible<()> {
        use json::validation::Validate as _;
        let n = self.root.accessors.len();
        for (mi, m) in self.root.meshes.iter().enumerate() {
            for (pi, p) in m.primitives.iter().enumerate() {
                if let Some(i) = p.attributes.get(&Valid(json::mesh::Semantic::Positions))
                    && i.value() >= n
                {
                    return Err(format!(
                            "mesh {mi} primitive {pi}: POSITION refers to accessor {}, but the file has {n} accessors",
                            i.value()
                        ).into());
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
}

/// The report's source line: which mesh, how its primitives share vertices, and how its
/// targets become frames.
fn source_line(
    mesh: &str,
    primitives: usize,
    sets: usize,
    targets: usize,
    sequence: bool,
    mixed: bool,
    base_keyed: bool,
) -> String {
    let mut source = format!(
        "{mesh}: {primitives} primitive{}",
        if primitives == 1 { "" } else { "s" }
    );
    if primitives > 1 {
        source.push_str(&format!(
            " ({sets} vertex set{}: primitives sharing accessors share vertices)",
            if sets == 1 { "" } else { "s" }
        ));
    }
    if mixed {
        source.push_str(&format!(
            ", {targets} morph targets mixed by every keyframe (a basis): frame k is keyframe k, the base shape plus the targets its weights give; edge errors are against the base shape"
        ));
    } else if sequence {
        source.push_str(&format!(
            ", {targets} morph targets played one per keyframe: frame k is target k; edge errors are against the base shape"
        ));
    } else if targets > 0 {
        source.push_str(&format!(
            ", {targets} morph targets; frame 0 is the base shape, frame k is base + target k-1{}",
            if base_keyed {
                ", played one per keyframe (the first keyframe shows the base shape)"
            } else {
                ""
            }
        ));
    } else {
        source.push_str(", no morph targets: the base shape is the only frame");
    }
    source
}
