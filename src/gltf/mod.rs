//! The glTF layer: what every glTF asset pagecurl writes (a page's turn, a whole book) is
//! written through, so that each rule of the format has one home.
//!
//! An asset describes its one binary buffer as a list of views ([`plan::ViewSpec`]: what a
//! view holds in the asset's own terms, its length, how `--compress` stores it, its target
//! and stride), and [`plan::BufferPlan`] lays them out once. Everything else reads that
//! plan: [`json::views`] writes the buffers and buffer views (a compressed view's place in
//! the fallback buffer and its `EXT_meshopt_compression` object), [`bin::write_bin`] writes
//! the bytes, asking the asset for each view's ([`bin::Buffer`]) or the bitstream it packed,
//! and the asset's size estimate is the plan's length. So an asset is sized before any work
//! (from its counts), and can be compressed, whatever it holds.
//!
//! The rooms: [`plan`] (the layout), [`json`] (root, buffer views, accessors, extras, URIs),
//! [`bin`] (the buffer's bytes), [`glb`] (the container), [`meshopt`] (the codecs) and
//! [`pack`] (a page's mesh rounded and ordered for them, a book's leaf as a page's),
//! [`material`] (materials, textures and their sampler), [`animation`] (clips, channels
//! sharing samplers), [`write`] (companion files' names, the size limit, the files put in
//! place). The names the objects take are the format's ([`crate::format::names`]).

pub(crate) mod animation;
pub(crate) mod bin;
pub(crate) mod glb;
pub(crate) mod json;
pub(crate) mod material;
pub(crate) mod meshopt;
pub(crate) mod pack;
pub(crate) mod plan;
pub(crate) mod write;
