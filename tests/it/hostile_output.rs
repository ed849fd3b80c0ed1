//! The files around an export, under conditions an attacker or an unlucky user makes: a
//! commit that fails half-way, user files that look like frames, long, non-UTF-8 and
//! awkward names, grids too big for memory, and cancellation at every phase.

use crate::common;

use common::{Snapshot, fixture, small, snapshot, temp_dir};
use pagecurl::{CommitStep, inject_commit_fault};
use pagecurl::{Control, Error, Grid, Options};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// `small(frames)` with a printed front, so that an image copy is part of the set.
fn printed(frames: usize) -> Options {
    Options {
        front_image: Some(fixture("front.png")),
        ..small(frames)
    }
}

/// The files of `dir` that are not hidden.
fn visible(dir: &Path) -> Snapshot {
    snapshot(dir)
        .into_iter()
        .filter(|(name, _)| !name.starts_with('.'))
        .collect()
}

/// Asserts that two folders hold the same files, naming those that differ.
fn assert_same(got: &Snapshot, want: &Snapshot, context: &str) {
    let differ: Vec<&String> = got
        .keys()
        .chain(want.keys())
        .filter(|k| got.get(*k) != want.get(*k))
        .collect();
    assert!(differ.is_empty(), "{context}: these files differ: {differ:?}");
}

/// Every file the export of `name` with `options` writes, as a fresh export makes them.
fn fresh(name: &str, options: &Options) -> Snapshot {
    let dir = temp_dir();
    pagecurl::export(dir.path().join(name), options).unwrap();
    snapshot(dir.path())
}

#[test]
fn a_commit_that_fails_at_any_file_leaves_the_whole_earlier_set() {
    // The earlier set has three frames and no image; the new one has five frames (or, for the
    // OBJ sequence, two: stale frames are then removed as part of the set) and an image copy.
    let cases: [(&str, usize, &[&str]); 4] = [
        ("page.gltf", 5, &["page.bin", "page_front.png", "page.gltf"]),
        (
            "page.obj",
            5,
            &[
                "page_0001.obj",
                "page_0004.obj",
                "page.mtl",
                "page_front.png",
                "page.json",
            ],
        ),
        ("page.obj", 2, &["page_0002.obj", "page.json", "page_0003.obj"]),
        (
            "page.pc2",
            5,
            &["page.pc2", "page.obj", "page.mtl", "page_front.png", "page.json"],
        ),
    ];
    for (name, frames, failing) in cases {
        for file in failing {
            let dir = temp_dir();
            let path = dir.path().join(name);
            pagecurl::export(&path, &small(3)).unwrap();
            let before = snapshot(dir.path());
            inject_commit_fault(CommitStep::Install, file);
            let e = pagecurl::export(&path, &printed(frames)).unwrap_err();
            let message = e.to_string();
            assert!(
                message.contains(file) && message.contains("injected failure"),
                "{name}, failing at {file}: {message}"
            );
            assert!(matches!(e, Error::Io { .. }), "{e:?}");
            // The earlier set is back whole, with no temporary or backup file left.
            assert_same(
                &snapshot(dir.path()),
                &before,
                &format!("{name}, failing at {file}"),
            );
        }
    }
}

#[test]
fn without_hard_links_the_earlier_files_are_moved_aside_and_still_come_back() {
    // Every earlier file of the set is moved aside instead of linked; the commit then fails at
    // its last step, or succeeds.
    let cases: [(&str, usize, &[&str], &str); 3] = [
        ("page.gltf", 5, &["page.bin", "page.gltf"], "page.gltf"),
        (
            "page.obj",
            2,
            &[
                "page_0001.obj",
                "page_0002.obj",
                "page_0003.obj",
                "page.mtl",
                "page.json",
            ],
            "page.json",
        ),
        (
            "page.mdd",
            5,
            &["page.mdd", "page.obj", "page.mtl", "page.json"],
            "page.json",
        ),
    ];
    for (name, frames, earlier, last) in cases {
        for fail in [true, false] {
            let dir = temp_dir();
            let path = dir.path().join(name);
            pagecurl::export(&path, &small(3)).unwrap();
            let before = snapshot(dir.path());
            for file in earlier {
                inject_commit_fault(CommitStep::Link, file);
            }
            if fail {
                inject_commit_fault(CommitStep::Install, last);
                pagecurl::export(&path, &printed(frames)).unwrap_err();
                assert_same(
                    &snapshot(dir.path()),
                    &before,
                    &format!("{name}, failing at {last}"),
                );
            } else {
                pagecurl::export(&path, &printed(frames)).unwrap();
                assert_same(&snapshot(dir.path()), &fresh(name, &printed(frames)), name);
            }
        }
    }
}

#[test]
fn a_failed_commit_of_a_first_export_leaves_nothing() {
    for (name, file) in [("page.gltf", "page.gltf"), ("page.obj", "page.json")] {
        let dir = temp_dir();
        inject_commit_fault(CommitStep::Install, file);
        pagecurl::export(dir.path().join(name), &printed(3)).unwrap_err();
        assert!(
            snapshot(dir.path()).is_empty(),
            "{name}: {:?}",
            snapshot(dir.path()).keys()
        );
    }
}

#[test]
fn a_destination_turned_into_a_folder_before_the_commit_changes_nothing() {
    // A real failure, not an injected one: while the export runs, a folder (not empty) takes
    // the name of a frame the earlier sequence did not have.
    let dir = temp_dir();
    let path = dir.path().join("page.obj");
    pagecurl::export(&path, &small(3)).unwrap();
    let before = snapshot(dir.path());
    let squatter = dir.path().join("page_0004.obj");
    let squat = |done: u64, total: u64| {
        if done == total {
            std::fs::create_dir_all(squatter.join("inside")).unwrap();
        }
    };
    let control = Control {
        progress: Some(&squat),
        cancel: None,
    };
    let e = pagecurl::export_with(&path, &small(5), &control).unwrap_err();
    assert!(e.to_string().contains("page_0004.obj"), "{e}");
    assert_eq!(
        snapshot(dir.path()),
        before,
        "frames 1 to 3 must not have been replaced"
    );
}

#[test]
fn a_commit_that_fails_only_at_clean_up_leaves_the_whole_new_set() {
    // Once every new file is in place the export has succeeded; a backup that cannot be
    // deleted stays behind, hidden, holding the earlier file.
    let dir = temp_dir();
    let path = dir.path().join("page.gltf");
    pagecurl::export(&path, &small(3)).unwrap();
    let old_gltf = std::fs::read(&path).unwrap();
    inject_commit_fault(CommitStep::Cleanup, "page.gltf");
    pagecurl::export(&path, &printed(5)).unwrap();
    assert_same(&visible(dir.path()), &fresh("page.gltf", &printed(5)), "new set");
    let hidden: Vec<(String, Vec<u8>)> = snapshot(dir.path())
        .into_iter()
        .filter(|(name, _)| name.starts_with('.'))
        .collect();
    assert_eq!(
        hidden.len(),
        1,
        "{:?}",
        hidden.iter().map(|h| &h.0).collect::<Vec<_>>()
    );
    assert!(hidden[0].0.starts_with(".pagecurl-") && hidden[0].0.ends_with(".bak"));
    assert_eq!(hidden[0].1, old_gltf, "the backup holds the earlier .gltf");
}

#[test]
fn a_successful_commit_replaces_the_whole_set_and_leaves_nothing_else() {
    for name in ["page.gltf", "page.obj", "page.mdd"] {
        let dir = temp_dir();
        let path = dir.path().join(name);
        pagecurl::export(&path, &printed(6)).unwrap();
        pagecurl::export(&path, &small(3)).unwrap();
        let mut expected = fresh(name, &small(3));
        // The image copy of the earlier export is not part of the new set: it stays.
        expected.insert(
            "page_front.png".into(),
            std::fs::read(fixture("front.png")).unwrap(),
        );
        assert_same(&snapshot(dir.path()), &expected, name);
    }
}

#[test]
fn only_frames_the_earlier_sidecar_lists_are_removed() {
    let dir = temp_dir();
    let path = dir.path().join("scan.obj");
    let mine = [
        "scan_20240101.obj",
        "scan_9999.obj",
        "scan_0007.obj",
        "scan_12.obj",
        "scan_notes.obj",
    ];
    for name in mine {
        std::fs::write(dir.path().join(name), format!("the user's own {name}")).unwrap();
    }
    pagecurl::export(&path, &small(5)).unwrap();
    pagecurl::export(&path, &small(2)).unwrap();
    let left = visible(dir.path());
    for name in mine {
        assert_eq!(
            left.get(name).map(Vec::as_slice),
            Some(format!("the user's own {name}").as_bytes()),
            "{name} must be left alone"
        );
    }
    for k in 3..=5 {
        assert!(
            !left.contains_key(&format!("scan_000{k}.obj")),
            "frame {k} of the earlier, longer export must be gone: {:?}",
            left.keys()
        );
    }
    assert!(left.contains_key("scan_0002.obj") && left.contains_key("scan.json"));
}

#[test]
fn a_forged_sidecar_cannot_make_the_export_remove_other_files() {
    let dir = temp_dir();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let outside = dir.path().join("victim_0001.obj");
    let nested = sub.join("scan_0009.obj");
    let odd = dir.path().join("scan_0008.txt");
    for f in [&outside, &nested, &odd] {
        std::fs::write(f, "keep").unwrap();
    }
    // The sidecar of an export in `sub/` lists files beside it and elsewhere.
    let sidecar = serde_json::json!({
        "version": 1,
        "files": ["../victim_0001.obj", "/etc/hostname", "sub/scan_0009.obj", "scan_0008.txt", "scan_0001.obj", 7],
        "frames": {}
    });
    std::fs::write(sub.join("scan.json"), sidecar.to_string()).unwrap();
    std::fs::write(sub.join("scan_0001.obj"), "written by an earlier export").unwrap();
    let nested_in_sub = sub.join("sub");
    std::fs::create_dir(&nested_in_sub).unwrap();
    std::fs::write(nested_in_sub.join("scan_0009.obj"), "keep").unwrap();
    pagecurl::export(sub.join("scan.obj"), &small(2)).unwrap();
    for f in [&outside, &nested, &odd, &nested_in_sub.join("scan_0009.obj")] {
        assert_eq!(std::fs::read_to_string(f).unwrap(), "keep", "{}", f.display());
    }
    assert!(
        std::fs::read_to_string(sub.join("scan_0001.obj"))
            .unwrap()
            .contains("pagecurl frame")
    );
}

/// A file name of exactly `len` bytes ending in `ext` (which includes the dot).
fn name_of_len(len: usize, ext: &str) -> String {
    format!("{}{ext}", "n".repeat(len - ext.len()))
}

#[test]
fn long_file_names_work_up_to_the_file_systems_limit() {
    for (len, ext) in [
        (250, ".gltf"),
        (250, ".obj"),
        (250, ".glb"),
        (255, ".glb"),
        (255, ".gltf"),
    ] {
        let dir = temp_dir();
        let name = name_of_len(len, ext);
        let summary = pagecurl::export(dir.path().join(&name), &small(3))
            .unwrap_or_else(|e| panic!("{len}-byte {ext}: {e}"));
        assert!(dir.path().join(&name).exists() || ext == ".obj");
        assert_eq!(visible(dir.path()).len(), summary.files.len(), "{len}-byte {ext}");
    }
}

#[test]
fn a_name_too_long_for_a_companion_file_is_refused_up_front() {
    // 255 bytes is the longest name; the frames of `NAME.obj` are 5 bytes longer.
    let dir = temp_dir();
    let name = name_of_len(255, ".obj");
    let e = pagecurl::export(dir.path().join(&name), &small(3)).unwrap_err();
    let message = e.to_string();
    assert!(
        matches!(
            e,
            Error::InvalidOption {
                option: pagecurl::Opt::Output,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        message.contains("_0001.obj") && message.contains("260 bytes"),
        "{message}"
    );
    assert!(snapshot(dir.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn non_utf8_output_names_are_refused_and_never_collide() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let dir = temp_dir();
    for bytes in [&b"a\xff.gltf"[..], b"a\xfe.gltf", b"p\xff.obj"] {
        let path = dir.path().join(OsStr::from_bytes(bytes));
        let e = pagecurl::export(&path, &small(3)).unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidOption {
                    option: pagecurl::Opt::Output,
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("UTF-8"), "{e}");
    }
    assert!(
        snapshot(dir.path()).is_empty(),
        "{:?}",
        snapshot(dir.path()).keys()
    );
    // A non-UTF-8 folder is fine: only the file name is written into the files.
    let folder = dir.path().join(OsStr::from_bytes(b"f\xff"));
    std::fs::create_dir(&folder).unwrap();
    pagecurl::export(folder.join("page.gltf"), &small(3)).unwrap();
}

#[cfg(unix)]
#[test]
fn the_command_line_refuses_a_non_utf8_name_as_a_usage_error() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let dir = temp_dir();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pagecurl"))
        .arg("export")
        .arg("-o")
        .arg(OsStr::from_bytes(b"page\xff.glb"))
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: --output: the file name \"page\\xFF.glb\" is not valid UTF-8"),
        "{stderr}"
    );
    assert!(snapshot(dir.path()).is_empty());
}

#[test]
fn names_that_break_obj_syntax_are_refused_naming_the_character() {
    for (name, says) in [
        ("my page.obj", "a space"),
        ("page#1.obj", "'#'"),
        ("tab\tpage.pc2", "U+0009"),
        ("line\npage.mdd", "U+000A"),
    ] {
        let dir = temp_dir();
        let e = pagecurl::export(dir.path().join(name), &small(3)).unwrap_err();
        assert!(
            matches!(
                e,
                Error::InvalidOption {
                    option: pagecurl::Opt::Output,
                    ..
                }
            ),
            "{name}: {e:?}"
        );
        assert!(e.to_string().contains(says), "{name}: {e}");
        assert!(snapshot(dir.path()).is_empty());
    }
}

#[test]
fn gltf_names_with_spaces_and_hashes_become_valid_uris() {
    let dir = temp_dir();
    let path = dir.path().join("my page#1 100%.gltf");
    pagecurl::export(&path, &printed(3)).unwrap();
    let json = common::read_json(&path);
    assert_eq!(json["buffers"][0]["uri"], "my%20page%231%20100%25.bin");
    assert_eq!(json["images"][0]["uri"], "my%20page%231%20100%25_front.png");
    // The gltf crate resolves the URIs to the files beside the asset.
    let asset = common::load_gltf(&path);
    assert_eq!(asset.keys(), 3);
    let (doc, _, images) = gltf::import(&path).unwrap();
    assert_eq!((doc.images().count(), images.len()), (1, 1));
}

/// Reports of an export, and how many came after the cancel flag was raised.
struct Watch {
    reports: Mutex<Vec<(u64, u64)>>,
    after_cancel: AtomicU64,
}

#[test]
fn cancelling_at_any_report_of_any_phase_stops_the_export_and_changes_nothing() {
    for name in ["page.glb", "page.gltf", "page.obj", "page.pc2"] {
        let dir = temp_dir();
        let path = dir.path().join(name);
        pagecurl::export(&path, &small(3)).unwrap();
        let before = snapshot(dir.path());
        // How many reports a whole export makes.
        let count = Mutex::new(0u64);
        let counting = |_: u64, _: u64| *count.lock().unwrap() += 1;
        let control = Control {
            progress: Some(&counting),
            cancel: None,
        };
        let options = printed(6);
        let probe = temp_dir();
        pagecurl::export_with(probe.path().join(name), &options, &control).unwrap();
        let reports = *count.lock().unwrap();
        assert!(reports >= 6, "{name}: {reports} reports");
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
        for stop_at in 0..=reports {
            let cancel = AtomicBool::new(stop_at == 0);
            let watch = Watch {
                reports: Mutex::new(Vec::new()),
                after_cancel: AtomicU64::new(0),
            };
            let report = |done: u64, total: u64| {
                if cancel.load(Ordering::Relaxed) {
                    watch.after_cancel.fetch_add(1, Ordering::Relaxed);
                }
                let mut seen = watch.reports.lock().unwrap();
                seen.push((done, total));
                if seen.len() as u64 == stop_at {
                    cancel.store(true, Ordering::Relaxed);
                }
            };
            let control = Control {
                progress: Some(&report),
                cancel: Some(&cancel),
            };
            let result = pagecurl::export_with(&path, &options, &control);
            assert!(
                matches!(result, Err(Error::Cancelled)),
                "{name}, cancelled at report {stop_at} of {reports}: {result:?}"
            );
            // A thread that had checked the flag just before it was raised may still report
            // the unit it finished; none starts another.
            assert!(
                watch.after_cancel.load(Ordering::Relaxed) < threads,
                "{name}: work went on after the cancel at report {stop_at}: {:?}",
                watch.reports.lock().unwrap()
            );
            assert_eq!(
                snapshot(dir.path()),
                before,
                "{name}, cancelled at report {stop_at}"
            );
        }
    }
}

/// What `work` gives when another thread cancels it after `ms` milliseconds, and how long it
/// went on after the cancel.
fn cancelled_after<T: Send>(ms: u64, work: impl FnOnce(&Control) -> T + Send) -> (T, std::time::Duration) {
    let cancel = AtomicBool::new(false);
    let cancelled_at = Mutex::new(None);
    let control = Control {
        progress: None,
        cancel: Some(&cancel),
    };
    let result = std::thread::scope(|scope| {
        scope.spawn(|| {
            std::thread::sleep(std::time::Duration::from_millis(ms));
            *cancelled_at.lock().unwrap() = Some(std::time::Instant::now());
            cancel.store(true, Ordering::Relaxed);
        });
        work(&control)
    });
    let waited = cancelled_at.lock().unwrap().expect("cancelled").elapsed();
    (result, waited)
}

#[test]
fn a_cancel_during_the_preparation_of_a_large_export_is_acted_on_promptly() {
    // The largest grid an OBJ sequence or a point cache fits in the memory budget, whose
    // preparation (the text every frame shares, the base frame) and frames take minutes in a
    // test build. The cancel comes from another thread, part-way into that preparation.
    for name in ["page.obj", "page.pc2"] {
        let dir = temp_dir();
        let options = Options {
            grid: Grid {
                cols: 2048,
                rows: 2048,
            },
            frames: 2,
            keys: pagecurl::Keys::Even,
            ..Options::default()
        };
        let (result, waited) = cancelled_after(500, |control| {
            pagecurl::export_with(dir.path().join(name), &options, control)
        });
        assert!(matches!(result, Err(Error::Cancelled)), "{name}: {result:?}");
        assert!(snapshot(dir.path()).is_empty(), "{name}: files left");
        // Only catches a cancel that waits for a whole phase: the checks are far more often.
        assert!(
            waited < std::time::Duration::from_secs(10),
            "{name}: the export went on for {waited:?} after the cancel"
        );
    }
}

#[test]
fn a_cancel_while_keys_are_placed_and_playback_checked_is_acted_on_promptly() {
    // A long turn's key placing and its playback checks (the book's clearance too) are
    // measures of the exact turn at thousands of instants, seconds of work in a test build
    // before any file is opened. A cancel from another thread part-way must end each well
    // before that work would.
    let page = Options {
        frames: 61,
        fps: 1.0,
        ..Options::default()
    };
    let book = pagecurl::Book {
        duration: 60.0,
        ..pagecurl::Book::default()
    };
    for (name, wait_ms) in [
        ("page.glb", 100),
        ("page.glb", 1500),
        ("book.glb", 100),
        ("book.glb", 1500),
    ] {
        let dir = temp_dir();
        let path = dir.path().join(name);
        let (result, waited) = cancelled_after(wait_ms, |control| {
            if name == "book.glb" {
                pagecurl::export_book_with(&path, &book, control).map(|_| ())
            } else {
                pagecurl::export_with(&path, &page, control).map(|_| ())
            }
        });
        assert!(matches!(result, Err(Error::Cancelled)), "{name}: {result:?}");
        assert!(snapshot(dir.path()).is_empty(), "{name}: files left");
        // A loaded machine's measure takes a few tenths of a second; the whole placing or
        // check, many seconds.
        assert!(
            waited < std::time::Duration::from_secs(3),
            "{name}: went on for {waited:?} after a cancel at {wait_ms} ms"
        );
    }
}
