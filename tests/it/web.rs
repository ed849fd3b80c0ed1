//! The files the web example (web/example/) reads that pagecurl writes: the GLSL library and
//! the default turn's curves must be what pagecurl writes now. Regenerate them with
//!
//! ```sh
//! pagecurl shader --lang glsl -o web/pagecurl.glsl
//! pagecurl curves --json > web/example/turn.json
//! ```

#![cfg(feature = "shader")]

use crate::common;

use common::{run, temp_dir};
use std::path::Path;

fn committed(path: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

#[test]
fn the_example_reads_the_library_pagecurl_writes() {
    let (status, printed, stderr) = run(&["shader", "--lang", "glsl"], temp_dir().path());
    assert!(status.success(), "{stderr}");
    assert!(
        committed("web/pagecurl.glsl") == printed,
        "web/pagecurl.glsl is out of date: pagecurl shader --lang glsl -o web/pagecurl.glsl"
    );
}

#[test]
fn the_example_reads_the_curves_pagecurl_prints() {
    let (status, printed, stderr) = run(&["curves", "--json"], temp_dir().path());
    assert!(status.success(), "{stderr}");
    assert!(
        committed("web/example/turn.json") == printed,
        "web/example/turn.json is out of date: pagecurl curves --json > web/example/turn.json"
    );
}
