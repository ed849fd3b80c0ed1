//! The GLB container: a 12-byte header, the JSON chunk (padded with spaces) and the BIN
//! chunk (the buffer, streamed). It is written here rather than through
//! `gltf::binary::Glb`, which needs the whole BIN chunk in memory at once.

use super::bin::Buffer;
use super::plan::pad4;
use crate::files::Control;
use std::io::{self, Write};

/// GLB header: magic, version, length.
pub(crate) const HEADER: u64 = 12;
/// A chunk's header: length, type.
pub(crate) const CHUNK_HEADER: u64 = 8;

/// The length of a GLB holding `json` bytes of JSON and a buffer of `bin` bytes.
pub(crate) fn len(json: u64, bin: u64) -> u64 {
    HEADER + CHUNK_HEADER + pad4(json) + CHUNK_HEADER + bin
}

/// Writes everything of a GLB before its buffer's bytes: the header, the JSON chunk (padded
/// with spaces) and the BIN chunk's header, for a buffer of `bin` bytes that the caller
/// writes next.
pub(crate) fn write_head(w: &mut dyn Write, json: &[u8], bin: u64) -> io::Result<()> {
    let json_len = pad4(json.len() as u64);
    w.write_all(b"glTF")?;
    w.write_all(&2u32.to_le_bytes())?;
    w.write_all(&(len(json.len() as u64, bin) as u32).to_le_bytes())?;
    w.write_all(&(json_len as u32).to_le_bytes())?;
    w.write_all(b"JSON")?;
    w.write_all(json)?;
    w.write_all(&b"   "[..(json_len as usize - json.len())])?;
    w.write_all(&(bin as u32).to_le_bytes())?;
    w.write_all(b"BIN\0")
}

/// Writes a whole `.glb` of `json` and `buffer`: header, JSON chunk, then the BIN chunk.
pub(crate) fn write(
    json: &[u8],
    buffer: &impl Buffer,
    w: &mut dyn Write,
    control: &Control,
) -> io::Result<()> {
    write_head(w, json, buffer.plan().len())?;
    super::bin::write_bin(buffer, w, control)
}
