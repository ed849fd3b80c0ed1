//! Nothing lost, nothing half-written: a cancelled, failed or killed export leaves the earlier
//! output exactly as it was, and a failure the program sees leaves no temporary file behind.

use crate::common;

use common::{Snapshot, small, snapshot, temp_dir};
use pagecurl::{Control, Error, Options};
use pagecurl::{Durable, trace_durability};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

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
fn every_file_is_on_disk_before_its_name_and_the_names_before_success() {
    // Each temporary file is synced before it is renamed over its destination (a crash can
    // then leave the old file or the new one, never a new name over unwritten data), and the
    // folder is synced after the last rename, before the export reports success.
    let printed = Options {
        front_image: Some(common::fixture("front.png")),
        ..small(5)
    };
    for (name, files) in [
        ("page.glb", 1),
        ("page.gltf", 3),
        ("page.obj", 5 + 3),
        ("page.pc2", 5),
    ] {
        let dir = temp_dir();
        let path = dir.path().join(name);
        pagecurl::export(&path, &small(3)).unwrap();
        let (result, steps) = trace_durability(|| pagecurl::export(&path, &printed));
        result.unwrap();
        let renamed: Vec<usize> = (0..steps.len())
            .filter(|&i| matches!(steps[i], Durable::Renamed(_)))
            .collect();
        assert_eq!(renamed.len(), files, "{name}: {steps:?}");
        for &i in &renamed {
            let Durable::Renamed(file) = &steps[i] else {
                unreachable!()
            };
            assert!(
                steps[..i].contains(&Durable::Synced(file.clone())),
                "{name}: {file:?} renamed before it was synced: {steps:?}"
            );
        }
        assert_eq!(
            steps.last(),
            Some(&Durable::FolderSynced),
            "{name}: the folder is synced last: {steps:?}"
        );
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

/// The CLI export the kill tests interrupt: a few hundred milliseconds in a test build, most
/// of it spent writing a 12 MB file.
const LONG_EXPORT: [&str; 8] = [
    "export", "-o", "page.glb", "--grid", "60x90", "--frames", "40", "--quiet",
];

fn signal(signal: &str, pid: u32) {
    let sent = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(sent.success(), "kill {signal}");
}

/// The temporary file of an export in `dir` and its size, if there is one.
fn temporary_file(dir: &Path) -> Option<u64> {
    std::fs::read_dir(dir).unwrap().find_map(|e| {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        (name.starts_with(".pagecurl-") && name.ends_with(".tmp"))
            .then(|| e.metadata().map_or(0, |m| m.len()))
    })
}

/// Starts [`LONG_EXPORT`] over an earlier `page.glb`, stops it (SIGSTOP) while its temporary
/// file is part-written, sends `sig`, lets it go on (SIGCONT) and returns its exit status
/// with the folder before and after. A file shorter than the finished one means the writer
/// had not finished, so the export cannot have reached its commit; a run that finished before
/// it could be stopped there is tried again.
fn kill_mid_export(sig: &str) -> (Option<i32>, Snapshot, Snapshot) {
    let probe = temp_dir();
    let (status, _, _) = common::run(&LONG_EXPORT, probe.path());
    assert!(status.success());
    let finished = std::fs::metadata(probe.path().join("page.glb")).unwrap().len();
    for _attempt in 0..20 {
        let dir = temp_dir();
        pagecurl::export(dir.path().join("page.glb"), &small(4)).unwrap();
        let before = snapshot(dir.path());
        let mut child = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
            .args(LONG_EXPORT)
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let caught = loop {
            if child.try_wait().unwrap().is_some() {
                break false;
            }
            if temporary_file(dir.path()).is_some_and(|len| len < finished) {
                signal("-STOP", child.id());
                // Stopped: the file cannot grow any more, so this look is final.
                if temporary_file(dir.path()).is_some_and(|len| len < finished) {
                    break true;
                }
                signal("-CONT", child.id());
                child.wait().unwrap();
                break false;
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        if caught {
            signal(sig, child.id());
            signal("-CONT", child.id());
            let status = child.wait().unwrap();
            return (status.code(), before, snapshot(dir.path()));
        }
    }
    panic!("the export never stayed in its write phase long enough to be stopped there");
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
    // and enough frames for two batches on one thread. One thread against three: an uneven
    // split, where a piece's result would show if it depended on where the piece starts.
    let mut outputs = Vec::new();
    for threads in ["1", "3"] {
        let dir = temp_dir();
        for name in ["page.glb", "page.obj"] {
            let status = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
                .args([
                    "export", "-o", name, "--grid", "150x160", "--frames", "6", "--quiet",
                ])
                .env("RAYON_NUM_THREADS", threads)
                .current_dir(dir.path())
                .status()
                .unwrap();
            assert!(status.success());
        }
        outputs.push(snapshot(dir.path()));
    }
    assert_eq!(outputs[0].len(), 1 + 6 + 2);
    assert!(outputs[0] == outputs[1], "outputs differ between thread counts");
}
