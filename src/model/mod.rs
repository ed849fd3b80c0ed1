//! The model: the cone curl and its kernel, the page and its mesh, the turn's curves and the
//! rules they keep, and the geometry of two surfaces' closest approach. Nothing here knows
//! of time keys, files or formats.

pub mod curl;
pub(crate) mod frame;
pub mod kernel;
pub(crate) mod mesh;
pub mod page;
pub(crate) mod surface;
pub mod turn;
