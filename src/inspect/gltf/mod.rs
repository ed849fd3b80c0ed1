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
//!
//! This reader is the inspector's own, apart from the writers' glTF layer
//! ([`crate::gltf`]) on purpose: it measures what a file holds, whoever wrote it, and so
//! shares none of the code whose mistakes it is there to find (a writer's wrong offset or
//! sampler would otherwise be read back as right). What it shares with the writers is the
//! contract alone: the names a book's objects take ([`crate::format::names`]).
//!
//! Memory is counted as it is committed ([`Asset::charge`]): the parsed JSON, the values of
//! every accessor the animations use (each read once, however many channels share it), the
//! mesh as rebuilt, the targets' deltas kept to play the animation and the leaves' shapes,
//! all together against the one budget.
//!
//! The rooms: [`container`] (GLB chunks, the JSON's budget), [`buffers`], [`accessors`],
//! [`scene`] (the nodes and the animations' channels, checked as the validator does, and
//! read), [`mesh`] (primitives, triangles, the report), [`animation`] (the weights on the
//! mesh), [`playback`] (what a sampler shows between keys) and [`leaves`] (a book's leaf gap).

mod accessors;
mod animation;
mod buffers;
mod container;
mod leaves;
mod mesh;
mod playback;
mod scene;

use accessors::size;
use container::{check_json, split_glb};

use super::measure::{self, Frames};
use super::{AnimationReport, FileKind, InspectError, InspectOptions, Report, curl_block, invalid};
use crate::input::{self, Kind};
use crate::{Error, Result};
use base64::Engine as _;
use glam::DVec3;
use gltf::json;
use json::accessor::{ComponentType, Type};
use json::validation::Checked::{self, Valid};
use std::cell::{Cell, OnceCell, RefCell};
use std::collections::HashMap;
use std::io::Read as _;
use std::path::Path;
use std::sync::Arc;

/// Sparse accessors without a buffer view start from zeros, backed by no data. Where no
/// other count fixes their size (a base POSITION, indices, an animation's times), all of
/// them together may have at most this many elements.
pub(super) const MAX_ZERO_FILLED: u64 = 1 << 16;

/// Extensions that move vertex data out of accessors, which this reader cannot decode.
const COMPRESSION: &[&str] = &["KHR_draco_mesh_compression", "EXT_meshopt_compression"];

type Fallible<T> = std::result::Result<T, InspectError>;

/// `n` of `items`, evenly spread, the first and the last among them (all if there are no
/// more than `n`; at least 2).
pub(super) fn spread<T: Copy>(items: &[T], n: usize) -> Vec<T> {
    let len = items.len();
    let n = n.max(2);
    if len <= n {
        return items.to_vec();
    }
    (0..n).map(|k| items[k * (len - 1) / (n - 1)]).collect()
}

/// `budget` shared out among tasks that would take `costs`: a task that needs less than an
/// even share of what is left takes what it needs, the others an even share of the rest.
pub(super) fn share(costs: &[u64], budget: u64) -> Vec<u64> {
    let mut order: Vec<usize> = (0..costs.len()).collect();
    order.sort_by_key(|&i| costs[i]);
    let mut shares = vec![0; costs.len()];
    let mut left = budget;
    for (rank, &i) in order.iter().enumerate() {
        let even = left / (costs.len() - rank) as u64;
        shares[i] = costs[i].min(even);
        left -= shares[i];
    }
    shares
}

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
    let json_memory = check_json(json_bytes).map_err(|m| invalid(path, m))?;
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
        values: RefCell::new(HashMap::new()),
        used: Cell::new(json_memory),
    };
    let kind = if glb { FileKind::Glb } else { FileKind::Gltf };
    asset
        .report(path, kind, notes)
        .map_err(|m| asset.io_error.take().unwrap_or_else(|| invalid(path, m)))
}

/// A glTF asset being read: its JSON, its buffers as they are loaded, and how much of
/// inspect's budget the reading has used.
pub(super) struct Asset<'a> {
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
    /// The values of the accessors the animations use, read once each.
    values: RefCell<HashMap<usize, Arc<Vec<f64>>>>,
    /// Working memory committed so far, bytes (see [`Asset::charge`]).
    used: Cell<u64>,
}

impl Asset<'_> {
    /// Counts `bytes` of working memory for `what` against inspect's budget
    /// ([`crate::limits::INSPECT_MEMORY_BYTES`]) with everything committed so far, before
    /// they are allocated: refused ([`InspectError::OverBudget`]) when the total would pass it.
    pub(super) fn charge(&self, bytes: u64, what: impl FnOnce() -> String) -> Fallible<()> {
        self.fits(bytes, what)?;
        self.used.set(self.used.get().saturating_add(bytes));
        Ok(())
    }

    /// [`Asset::charge`]'s check alone: whether `bytes` more fit beside what is committed,
    /// for memory that is given back before the next is taken.
    pub(super) fn fits(&self, bytes: u64, what: impl FnOnce() -> String) -> Fallible<()> {
        let held = self.used.get();
        measure::check_bytes(held.saturating_add(bytes), &{
            let what = what();
            if held > 0 {
                format!(
                    "{what}, with the {} already held,",
                    crate::limits::human_bytes(held)
                )
            } else {
                what
            }
        })
    }
}
