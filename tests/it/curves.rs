//! `pagecurl curves`: a turn's curves as data (checked against what the turn evaluates to in
//! src/model/turn/curves.rs, and against web/pagecurl.js by scripts/web_check/js_check.mjs).

use crate::common;

use common::{fixture, run, temp_dir};
use pagecurl::Turn;

#[test]
fn the_json_is_the_turns_curves() {
    let dir = temp_dir();
    let example = fixture("turn-example.toml");
    let example = example.to_str().unwrap();
    for name in ["default", "flick", "lazy", example] {
        let (status, stdout, stderr) = run(&["curves", "--turn", name, "--json"], dir.path());
        assert!(status.success(), "{stderr}");
        let printed: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let want = serde_json::to_value(Turn::from_arg(name).unwrap().curves()).unwrap();
        assert_eq!(printed, want, "{name}");
    }
    let (_, text, _) = run(&["curves"], dir.path());
    assert_eq!(
        text,
        "turn default: built in (pagecurl::turn::DefaultTurn) with lead 0.6, curl 0.8, apex_far 6 and apex_near 1.2 page heights\n"
    );
    let (_, text, _) = run(&["curves", "--turn", example], dir.path());
    assert!(
        text.starts_with("turn example: 7 keys joined by monotone cubics"),
        "{text}"
    );
}

#[test]
fn a_turn_that_is_not_there_is_refused_as_export_refuses_it() {
    let dir = temp_dir();
    let (status, stdout, stderr) = run(&["curves", "--turn", "missing.toml"], dir.path());
    assert_eq!(status.code(), Some(3));
    assert!(stdout.is_empty());
    assert_eq!(
        stderr,
        "error: missing.toml: no such keyframe file; the built-in turns are default, flick, lazy\n"
    );
}
