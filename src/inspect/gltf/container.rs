//! The GLB container and the JSON: chunks split with every length checked, and the JSON
//! refused before it is parsed when it would not fit inspect's memory budget.

use super::*;

/// Working memory per byte of glTF JSON once parsed, in bytes: numbers in `min`, `max` and
/// extras become 32-byte values (a number may take two bytes: `0,`), their vectors may
/// have twice the room they need, and the mesh's extras are parsed a second time.
pub(super) const JSON_BYTE_COST: u64 = 48;

/// Working memory per JSON object or array once parsed, in bytes: the largest of glTF's
/// structures (a node, an accessor, a primitive with its attribute map) with room to spare;
/// `{}` is a whole node.
pub(super) const JSON_OBJECT_COST: u64 = 320;

/// Refuses glTF JSON that is larger than [`crate::limits::INSPECT_JSON_MAX_BYTES`] or whose
/// objects and arrays would need more than inspect's memory budget once parsed; else the
/// working memory it is counted for.
pub(super) fn check_json(json: &[u8]) -> Fallible<u64> {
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
    let bytes = len
        .saturating_mul(JSON_BYTE_COST)
        .saturating_add(objects.saturating_mul(JSON_OBJECT_COST));
    measure::check_bytes(
        bytes,
        &format!("the glTF JSON ({objects} objects and arrays in {len} bytes)"),
    )?;
    Ok(bytes)
}

pub(super) fn le_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let b = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes(b.try_into().ok()?))
}

/// Splits a GLB into its JSON chunk and its BIN chunk, checking every length against the
/// data. Unknown chunk types are skipped, as the specification asks.
pub(super) fn split_glb<'a>(
    bytes: &'a [u8],
    notes: &mut Vec<String>,
) -> Fallible<(&'a [u8], Option<&'a [u8]>)> {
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
