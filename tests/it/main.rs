//! pagecurl's integration tests, one binary: each file a module, the shared helpers
//! ([`common`], [`invariants`]) built once for all of them.

mod common;
#[macro_use]
mod invariants;

mod atomic;
mod book;
mod cli;
mod compress;
mod curves;
mod docs;
mod durability;
mod features;
mod gltf;
mod hostile_input;
mod hostile_inspect;
mod hostile_output;
mod hostile_outputs;
mod inspect;
mod inspect_cli;
mod isometry;
mod keyframe_fuzz;
mod keyframes;
mod obj;
mod oracle;
mod playback;
mod preview;
mod refusals;
mod shader;
mod turn;
mod web;
