//! Nothing lost, nothing half-written: a cancelled, failed or killed export leaves the earlier
//! output exactly as it was, and a failure the program sees leaves no temporary file behind.

mod common;

use common::{Snapshot, snapshot, temp_dir};
use pagecurl::{Control, Error, Grid, Options};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

fn small(frames: usize) -> Options {
    Options {
        frames,
        grid: Grid { cols: 6, rows: 9 },
        ..Options::default()
    }
}

#[test]
fn a_cancelled_export_leaves_the_earlier_output_and_no_temporary_files() {
    for name in ["page.glb", "page.gltf", "page.obj"] {
        let dir = temp_dir();
        let path = dir.path().join(name);
        pagecurl::export(&path, &small(5)).unwrap();
        let before = snapshot(dir.path());
        let cancel = AtomicBool::new(false);
        let stop_at_frame_3 = |done: u64, _total: u64| {
            if done == 3 {
                cancel.store(true, Ordering::Relaxed);
            }
        };
        let control = Control {
            progress: Some(&stop_at_frame_3),
            cancel: Some(&cancel),
        };
        // Past the first pass (frames 0..8) for glTF, mid-sequence for OBJ.
        let options = small(8);
        let result = pagecurl::export_with(&path, &options, &control);
        assert!(matches!(result, Err(Error::Cancelled)), "{name}: {result:?}");
        assert_eq!(snapshot(dir.path()), before, "{name}: the earlier export changed");
    }
}

#[test]
fn a_failure_part_way_through_an_obj_sequence_keeps_the_earlier_sequence() {
    let dir = temp_dir();
    let path = dir.path().join("page.obj");
    pagecurl::export(&path, &small(3)).unwrap();
    std::fs::create_dir(dir.path().join("page_0005.obj")).unwrap();
    let before = snapshot(dir.path());
    let e = pagecurl::export(&path, &small(12)).unwrap_err();
    assert!(e.to_string().contains("page_0005.obj is a folder"), "{e}");
    assert_eq!(
        snapshot(dir.path()),
        before,
        "frames 1–4 must not have replaced the old ones"
    );
    let hidden: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "temporary files left: {hidden:?}");
}

#[test]
fn same_command_gives_the_same_bytes_for_every_format() {
    let (a, b) = (temp_dir(), temp_dir());
    for name in ["page.glb", "page.gltf", "page.obj"] {
        pagecurl::export(a.path().join(name), &small(9)).unwrap();
        pagecurl::export(b.path().join(name), &small(9)).unwrap();
    }
    let (sa, sb) = (snapshot(a.path()), snapshot(b.path()));
    // Nine frames, .mtl and .json; .glb; .gltf and .bin.
    assert_eq!(sa.len(), 9 + 2 + 1 + 2, "{:?}", sa.keys());
    assert_eq!(sa, sb);
}

/// Starts a long CLI export over an earlier `page.glb`, waits until its temporary file is
/// being written, sends `signal`, and returns the exit status and the folder afterwards.
fn kill_mid_export(signal: &str) -> (Option<i32>, Snapshot, Snapshot) {
    let dir = temp_dir();
    pagecurl::export(dir.path().join("page.glb"), &small(4)).unwrap();
    let before = snapshot(dir.path());
    let mut child = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
        .args([
            "export", "-o", "page.glb", "--grid", "300x450", "--frames", "120", "--quiet",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let writing = std::fs::read_dir(dir.path()).unwrap().any(|e| {
            let e = e.unwrap();
            e.file_name().to_string_lossy().starts_with(".pagecurl-") && e.metadata().unwrap().len() > 1 << 20
        });
        if writing {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the export finished before it could be killed"
        );
        assert!(Instant::now() < deadline, "no temporary file appeared");
        std::thread::sleep(Duration::from_millis(20));
    }
    let killed = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    let after = snapshot(dir.path());
    (status.code(), before, after)
}

#[test]
fn an_interrupted_cli_export_leaves_the_earlier_file_and_cleans_up() {
    let (code, before, after) = kill_mid_export("-TERM");
    assert_eq!(code, Some(130), "SIGTERM is reported as an interruption");
    assert_eq!(
        after, before,
        "the earlier page.glb is intact and no temporary file is left"
    );
}

#[test]
fn a_killed_cli_export_leaves_the_earlier_file_intact() {
    // SIGKILL cannot be seen, so the hidden temporary file stays; the output is untouched.
    let (code, before, after) = kill_mid_export("-KILL");
    assert_eq!(code, None, "killed by a signal");
    assert_eq!(after.get("page.glb"), before.get("page.glb"));
    for name in after.keys().filter(|n| *n != "page.glb") {
        assert!(
            name.starts_with(".pagecurl-") && name.ends_with(".tmp"),
            "unexpected file {name}"
        );
    }
}

#[test]
fn the_bytes_do_not_depend_on_the_number_of_threads() {
    // A grid big enough that frames are split across threads too (over 16384 vertices a side),
    // and enough frames for several batches.
    let mut outputs = Vec::new();
    for threads in ["1", "2", "3"] {
        let dir = temp_dir();
        for name in ["page.glb", "page.obj"] {
            let status = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
                .args([
                    "export", "-o", name, "--grid", "150x160", "--frames", "12", "--quiet",
                ])
                .env("RAYON_NUM_THREADS", threads)
                .current_dir(dir.path())
                .status()
                .unwrap();
            assert!(status.success());
        }
        outputs.push(snapshot(dir.path()));
    }
    assert_eq!(outputs[0].len(), 1 + 12 + 2);
    assert!(
        outputs[0] == outputs[1] && outputs[1] == outputs[2],
        "outputs differ between thread counts"
    );
}
