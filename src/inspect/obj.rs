//! OBJ files and sequences (`NAME_0001.obj`, `NAME_0002.obj`, … with an optional `NAME.json`
//! sidecar).
//!
//! OBJ is read here rather than with `tobj`, because `tobj` renumbers vertices in the order
//! faces first use them and drops unused ones, while a point cache's point i is the file's
//! i-th `v` line; reading the lines directly also lets errors name the line.

use super::measure::{self, Frames};
use super::sidecar::CurlBlock;
use super::{FileKind, InspectError, Report, WHAT, curl_block, file_name, invalid};
use crate::Result;
use crate::input::{self, Kind};
use glam::DVec3;
use std::path::{Path, PathBuf};

/// What inspect needs of an OBJ file: its `v` and `vn` lines in order, and its faces fanned
/// into triangles (indices into the `v` lines, 0-based).
pub(super) struct Obj {
    pub(super) positions: Vec<DVec3>,
    pub(super) normals: Vec<DVec3>,
    pub(super) triangles: Vec<[u32; 3]>,
}

/// Reads and parses an OBJ file.
pub(super) fn read(path: &Path) -> Result<Obj> {
    let bytes = super::read(path, Kind::Obj)?;
    parse(&bytes).map_err(|m| invalid(path, m))
}

fn numbers<'a>(
    tokens: impl Iterator<Item = &'a [u8]>,
    line: usize,
    what: &str,
) -> std::result::Result<DVec3, InspectError> {
    let mut v = [0.0; 3];
    let mut tokens = tokens;
    for slot in &mut v {
        let token = tokens
            .next()
            .ok_or_else(|| format!("line {line}: a '{what}' line needs 3 numbers"))?;
        *slot = std::str::from_utf8(token)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| {
                format!(
                    "line {line}: {:?} is not a number",
                    String::from_utf8_lossy(token)
                )
            })?;
    }
    Ok(DVec3::from_array(v))
}

/// Parses OBJ text: `v`, `vn` and `f` lines (with `\` line continuations and `#` comments);
/// everything else is ignored. What it holds is counted against inspect's memory budget as
/// it grows (a face of a few bytes makes a triangle of many).
pub(super) fn parse(bytes: &[u8]) -> std::result::Result<Obj, InspectError> {
    let mut obj = Obj {
        positions: Vec::new(),
        normals: Vec::new(),
        triangles: Vec::new(),
    };
    // The largest positive vertex reference and its line, checked once all `v` lines are in
    // (a face may come before the vertices it uses).
    let mut largest: Option<(usize, usize)> = None;
    let mut logical: Vec<u8> = Vec::new();
    let mut first_line = 1;
    let mut lines = bytes.split(|b| *b == b'\n').enumerate().peekable();
    while let Some((n, raw)) = lines.next() {
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if logical.is_empty() {
            first_line = n + 1;
        }
        if let Some(head) = raw.strip_suffix(b"\\")
            && lines.peek().is_some()
        {
            logical.extend_from_slice(head);
            logical.push(b' ');
            continue;
        }
        logical.extend_from_slice(raw);
        let text = std::mem::take(&mut logical);
        let line = first_line;
        let content = text.split(|b| *b == b'#').next().unwrap_or_default();
        let mut tokens = content
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        let counts = |obj: &Obj| {
            measure::check_memory(
                (obj.positions.len() + obj.normals.len()) as u64,
                obj.triangles.len() as u64,
                1,
            )
            .map_err(|m| format!("line {line}: {m}"))
        };
        match tokens.next() {
            Some(b"v") => {
                obj.positions.push(numbers(tokens, line, "v")?);
                counts(&obj)?;
            }
            Some(b"vn") => {
                obj.normals.push(numbers(tokens, line, "vn")?);
                counts(&obj)?;
            }
            Some(b"f") => {
                let mut corners: Vec<u32> = Vec::new();
                for token in tokens {
                    let field = token.split(|b| *b == b'/').next().unwrap_or_default();
                    let index: i64 = std::str::from_utf8(field)
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| {
                            format!(
                                "line {line}: {:?} is not a vertex index",
                                String::from_utf8_lossy(token)
                            )
                        })?;
                    let defined = obj.positions.len();
                    let too_large = || format!("line {line}: vertex index {index} is too large");
                    let index = match index {
                        0 => return Err(format!("line {line}: vertex index 0 (OBJ counts from 1)").into()),
                        i if i < 0 => usize::try_from(defined as i64 + i).map_err(|_| {
                            format!(
                                "line {line}: vertex index {i} reaches before the first vertex ({defined} defined so far)"
                            )
                        })?,
                        i => {
                            let i = usize::try_from(i - 1).map_err(|_| too_large())?;
                            if largest.is_none_or(|(l, _)| i > l) {
                                largest = Some((i, line));
                            }
                            i
                        }
                    };
                    // The message quotes the index as the file has it (1-based, or negative).
                    corners.push(u32::try_from(index).map_err(|_| too_large())?);
                }
                if corners.len() < 3 {
                    return Err(format!(
                        "line {line}: a face needs at least 3 vertices, this one has {}",
                        corners.len()
                    )
                    .into());
                }
                let first = corners.first().copied().unwrap_or_default();
                for pair in corners.get(1..).unwrap_or_default().windows(2) {
                    obj.triangles.push([first, pair[0], pair[1]]);
                }
                counts(&obj)?;
            }
            _ => {}
        }
    }
    if let Some((index, line)) = largest
        && index >= obj.positions.len()
    {
        return Err(format!(
            "line {line}: a face refers to vertex {}, but the file has {} vertices",
            index + 1,
            obj.positions.len()
        )
        .into());
    }
    Ok(obj)
}

/// The frame number of `name` if it is `PREFIX_<digits>.obj` with four digits or more.
fn frame_digits<'a>(name: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = name.strip_prefix(prefix)?.strip_prefix('_')?;
    let digits = rest.len().checked_sub(4).and_then(|cut| {
        rest.get(..cut)
            .filter(|_| rest.get(cut..).is_some_and(|e| e.eq_ignore_ascii_case(".obj")))
    })?;
    (digits.len() >= 4 && digits.bytes().all(|b| b.is_ascii_digit())).then_some(digits)
}

/// Sorts by numeric value (digit strings of any length).
fn numeric_key(digits: &str) -> (usize, &str) {
    let trimmed = digits.trim_start_matches('0');
    (trimmed.len(), trimmed)
}

/// The frames of the sequence `prefix` in `dir`, in numeric order.
fn sequence(dir: &Path, prefix: &str) -> Result<Vec<(String, PathBuf)>> {
    let entries = std::fs::read_dir(dir).map_err(|e| invalid(dir, format!("cannot list the folder: {e}")))?;
    let mut found: Vec<(String, String)> = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        if let Some(digits) = frame_digits(name, prefix) {
            found.push((digits.to_owned(), name.to_owned()));
        }
    }
    found.sort_by(|a, b| {
        numeric_key(&a.0)
            .cmp(&numeric_key(&b.0))
            .then_with(|| a.1.cmp(&b.1))
    });
    for pair in found.windows(2) {
        if numeric_key(&pair[0].0) == numeric_key(&pair[1].0) {
            return Err(invalid(
                &dir.join(&pair[1].1),
                format!("has the same frame number as {}", pair[0].1),
            ));
        }
    }
    Ok(found
        .into_iter()
        .map(|(digits, name)| (digits, dir.join(name)))
        .collect())
}

/// Inspects the OBJ sequence `path` belongs to (a frame, the sidecar, or the sequence's
/// `NAME.obj`), or a lone OBJ file.
pub(super) fn inspect(path: &Path) -> Result<Report> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let name = file_name(path);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let is_json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let numbered = stem
        .rsplit_once('_')
        .filter(|_| !is_json)
        .and_then(|(prefix, _)| frame_digits(&name, prefix).map(|_| prefix.to_owned()));
    // The file given must be one that can be read (it is read below, or is the sidecar); a
    // NAME.obj may also be missing, when only its numbered frames exist.
    let exists = std::fs::metadata(path).is_ok();
    if exists || numbered.is_some() || is_json {
        let kind = if is_json { Kind::Sidecar } else { Kind::Obj };
        input::open(path, WHAT, kind)?;
    }
    let lone = numbered.is_none() && !is_json && exists;
    let prefix = numbered.unwrap_or_else(|| stem.clone());
    let files = sequence(&dir, &prefix)?;
    let mut notes = Vec::new();
    let files: Vec<(String, PathBuf)> = if lone {
        if let (Some(first), Some(last)) = (files.first(), files.last()) {
            notes.push(format!(
                "{} … {} also exist: give one of them to inspect that sequence",
                file_name(&first.1),
                file_name(&last.1)
            ));
        }
        vec![(String::new(), path.to_owned())]
    } else if files.is_empty() {
        let missing = if is_json {
            String::new()
        } else {
            match std::fs::metadata(path) {
                Err(e) => format!("cannot read: {e}; "),
                Ok(_) => String::new(),
            }
        };
        return Err(invalid(
            path,
            format!("{missing}no {prefix}_<digits>.obj frames (four digits or more) beside it"),
        ));
    } else {
        files
    };
    let numbers: Vec<Option<u64>> = files.iter().map(|(d, _)| d.parse().ok()).collect();
    if let Some(w) = numbers
        .windows(2)
        .find(|w| matches!(w, [Some(a), Some(b)] if b.checked_sub(*a) != Some(1)))
    {
        notes.push(format!(
            "the numbering skips from {} to {}",
            w[0].unwrap_or_default(),
            w[1].unwrap_or_default()
        ));
    }

    let sidecar = if lone {
        None
    } else {
        read_sidecar(&dir, &prefix, &files, &mut notes)
    };
    let times = sidecar.as_ref().and_then(|s| s.times.clone());

    let mut frames: Option<(Frames, Obj)> = None;
    let mut has_normals = false;
    for (k, (_, file)) in files.iter().enumerate() {
        let obj = read(file)?;
        has_normals |= !obj.normals.is_empty();
        let normals = (!obj.normals.is_empty()).then_some(obj.normals.as_slice());
        let time = times.as_ref().and_then(|t| t.get(k).copied());
        match &mut frames {
            None => {
                if obj.positions.is_empty() {
                    return Err(invalid(file, "holds no vertices"));
                }
                // Every frame has as many vertices and faces as the first.
                measure::check_memory(
                    (obj.positions.len() + obj.normals.len()) as u64,
                    obj.triangles.len() as u64,
                    files.len() as u64,
                )
                .map_err(|m| {
                    invalid(
                        path,
                        m.within(format_args!("the sequence of {} files", files.len())),
                    )
                })?;
                let mut f = Frames::new(obj.positions.len(), &obj.triangles);
                if let Some(g) = sidecar.as_ref().and_then(|c| super::face_vertices(&c.report)) {
                    f.pair_faces(g);
                }
                f.push(file_name(file), time, &obj.positions, normals);
                frames = Some((f, obj));
            }
            Some((f, first)) => {
                let first_name = files.first().map(|(_, p)| file_name(p)).unwrap_or_default();
                same_topology(file, &obj, first, &first_name)?;
                f.push(file_name(file), time, &obj.positions, normals);
            }
        }
    }
    let Some((frames, first)) = frames else {
        return Err(invalid(path, "no frames"));
    };
    let source = source_line(&files, lone);
    let report = Report {
        has_normals,
        time_unit: times.as_ref().map(|_| "seconds"),
        curl: sidecar.as_ref().map(|s| s.report.clone()),
        ..Report::new(path, FileKind::Obj, source, first.triangles.len(), notes)
    };
    let curl_frames = sidecar.map(|s| s.frames).unwrap_or_default();
    Ok(report.measured(frames, 0, &curl_frames, false))
}

/// The sequence's sidecar `PREFIX.json` in `dir`, if there is one, read as a curl block for
/// `files`: its problems (and a file list that is not the files found) are notes, not errors.
fn read_sidecar(
    dir: &Path,
    prefix: &str,
    files: &[(String, PathBuf)],
    notes: &mut Vec<String>,
) -> Option<CurlBlock> {
    let sidecar_path = dir.join(format!("{prefix}.json"));
    let sidecar = if std::fs::metadata(&sidecar_path).is_err() {
        None
    } else {
        match input::read(&sidecar_path, "the sidecar", Kind::Sidecar)
            .map_err(|e| e.to_string())
            .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).map_err(|e| e.to_string()))
        {
            Ok(v) => Some(curl_block(&v, files.len(), notes)),
            Err(e) => {
                notes.push(format!("sidecar {prefix}.json left out: {e}"));
                None
            }
        }
    };
    if let Some(listed) = sidecar.as_ref().and_then(|s| s.files.as_ref()) {
        let names: Vec<String> = files.iter().map(|(_, f)| file_name(f)).collect();
        if *listed != names {
            notes.push(format!(
                "sidecar {prefix}.json lists {} files, which are not the {} found",
                listed.len(),
                names.len()
            ));
        }
    }
    sidecar
}

/// Checks that frame `obj` (read from `file`) has the vertices and faces of the first frame,
/// `first` (read from `first_name`).
fn same_topology(file: &Path, obj: &Obj, first: &Obj, first_name: &str) -> Result<()> {
    let differs = |how: String| {
        Err(invalid(
            file,
            format!("{how}: every frame of a sequence must have the same vertices and faces"),
        ))
    };
    if obj.positions.len() != first.positions.len() {
        return differs(format!(
            "{} vertices where {first_name} has {}",
            obj.positions.len(),
            first.positions.len()
        ));
    }
    if obj.triangles != first.triangles {
        let at = obj
            .triangles
            .iter()
            .zip(&first.triangles)
            .position(|(a, b)| a != b)
            .unwrap_or(obj.triangles.len().min(first.triangles.len()));
        return differs(format!(
            "its faces differ from {first_name}'s ({} triangles against {}, first difference at triangle {at})",
            obj.triangles.len(),
            first.triangles.len()
        ));
    }
    Ok(())
}

/// The report's source line: which files were read.
fn source_line(files: &[(String, PathBuf)], lone: bool) -> String {
    match (files.first(), files.last()) {
        _ if lone => "a single OBJ file (no NAME_<digits>.obj sequence): one frame".to_string(),
        (Some(a), Some(b)) if files.len() > 1 => format!(
            "OBJ sequence {} … {} ({} files)",
            file_name(&a.1),
            file_name(&b.1),
            files.len()
        ),
        _ => format!(
            "OBJ sequence of one file, {}",
            file_name(&files.first().map(|f| f.1.clone()).unwrap_or_default())
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_fan_and_negative_indices_count_back() {
        let obj = parse(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1/1/1 2//1 3 4\nf -4 -3 -2\n").unwrap();
        assert_eq!(obj.positions.len(), 4);
        assert_eq!(obj.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2]]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse(b"v 0 0 0\nv 1 0 0\nf 1 2 7\nv 0 1 0\n")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("line 3") && e.contains("vertex 7"), "{e}");
        let e = parse(b"v 0 zero 0\n").err().unwrap().to_string();
        assert!(e.contains("line 1") && e.contains("\"zero\""), "{e}");
        let e = parse(b"v 0 0 0\nf 1 1\n").err().unwrap().to_string();
        assert!(e.contains("at least 3"), "{e}");
    }

    #[test]
    fn frame_numbers_need_four_digits() {
        assert_eq!(frame_digits("page_0007.obj", "page"), Some("0007"));
        assert_eq!(frame_digits("page_12345.OBJ", "page"), Some("12345"));
        assert_eq!(frame_digits("page_007.obj", "page"), None);
        assert_eq!(frame_digits("page_00a7.obj", "page"), None);
        assert_eq!(frame_digits("pages_0007.obj", "page"), None);
        assert!(numeric_key("0010") > numeric_key("9"));
    }
}
