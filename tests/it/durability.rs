//! Durability seen at the system calls: every file an export puts in place is written under a
//! temporary name, fsynced, then renamed over its name, and the folder is fsynced after the
//! renames, so that a crash or a power cut leaves either the earlier files or the new ones.
//! The calls are read from `strace` (the library's own trace, `trace_durability`, says what the
//! code meant to do; this says what the system was asked to do).
//!
//! Without strace on the machine the tests say so and pass, unless `PAGECURL_REQUIRE_STRACE` is
//! set (CI sets it and installs strace), when they fail.

use crate::common;

use common::{fixture, temp_dir};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The `fsync` and `rename` calls of one run, in order, with the paths strace gives.
#[derive(Debug, PartialEq)]
enum Call {
    Fsync(PathBuf),
    Rename(PathBuf, PathBuf),
}

/// Whether strace runs here; `false` (a skip) only where it is not required.
fn have_strace() -> bool {
    let ok = Command::new("strace")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("PAGECURL_REQUIRE_STRACE").is_none(),
            "strace is required (PAGECURL_REQUIRE_STRACE) but does not run"
        );
        eprintln!("strace not found: the durability tests are skipped");
    }
    ok
}

/// Runs pagecurl with `args` in `dir` under strace and returns its fsync and rename calls.
fn traced(args: &[&str], dir: &Path) -> Vec<Call> {
    let log = dir.join("strace.log");
    let status = Command::new("strace")
        .args([
            "-f",
            "-y",
            "-qq",
            "-e",
            "trace=fsync,fdatasync,rename,renameat,renameat2",
            "-o",
        ])
        .arg(&log)
        .arg(env!("CARGO_BIN_EXE_pagecurl"))
        .args(args)
        .current_dir(dir)
        .status()
        .expect("run strace");
    assert!(status.success(), "pagecurl {args:?} failed under strace");
    let text = std::fs::read_to_string(&log).unwrap();
    std::fs::remove_file(&log).unwrap();
    text.lines().filter_map(parse).collect()
}

/// One line of strace's log (`PID call(args) = 0`), when it is a call that succeeded.
fn parse(line: &str) -> Option<Call> {
    let call = line.split_once(' ')?.1.trim_start();
    if !call.trim_end().ends_with("= 0") {
        return None;
    }
    // `-y` shows a descriptor's path in angle brackets, a name argument in quotes.
    let bracketed = |s: &str| {
        s.split_once('<')
            .and_then(|(_, r)| r.split_once('>'))
            .map(|(p, _)| PathBuf::from(p))
    };
    let quoted: Vec<PathBuf> = call.split('"').skip(1).step_by(2).map(PathBuf::from).collect();
    if call.starts_with("fsync(") || call.starts_with("fdatasync(") {
        return bracketed(call).map(Call::Fsync);
    }
    if call.starts_with("rename") && quoted.len() == 2 {
        return Some(Call::Rename(quoted[0].clone(), quoted[1].clone()));
    }
    None
}

/// Checks `calls` against the rule for the files `expected` (final names in `dir`).
fn check(calls: &[Call], dir: &Path, expected: &[&str]) {
    let dir = dir.canonicalize().unwrap();
    let absolute = |p: &Path| {
        if p.is_absolute() {
            p.to_owned()
        } else {
            dir.join(p)
        }
    };
    let mut renamed = Vec::new();
    for (i, call) in calls.iter().enumerate() {
        let Call::Rename(from, to) = call else { continue };
        let (from, to) = (absolute(from), absolute(to));
        if to.parent() != Some(dir.as_path()) || !expected.iter().any(|e| to.ends_with(e)) {
            continue;
        }
        let synced = calls[..i]
            .iter()
            .any(|c| matches!(c, Call::Fsync(p) if *p == from));
        assert!(
            synced,
            "{} was renamed over {} without an fsync before: {calls:#?}",
            from.display(),
            to.display()
        );
        renamed.push((i, to));
    }
    for name in expected {
        assert!(
            renamed.iter().any(|(_, to)| to.ends_with(name)),
            "{name} was not put in place by a rename: {calls:#?}"
        );
    }
    let last = renamed.iter().map(|(i, _)| *i).max().expect("renames");
    assert!(
        calls[last..]
            .iter()
            .any(|c| matches!(c, Call::Fsync(p) if *p == dir)),
        "the folder was not fsynced after its renames: {calls:#?}"
    );
}

#[test]
fn a_gltf_export_syncs_each_file_before_its_rename_and_the_folder_after() {
    if !have_strace() {
        return;
    }
    let dir = temp_dir();
    let front = fixture("front.png");
    let args = [
        "export",
        "-q",
        "-o",
        "page.gltf",
        "--frames",
        "3",
        "--front",
        front.to_str().unwrap(),
    ];
    let calls = traced(&args, dir.path());
    check(&calls, dir.path(), &["page.gltf", "page.bin", "page_front.png"]);
}

#[test]
fn an_obj_sequence_and_a_book_sync_each_file_before_its_rename_and_the_folder_after() {
    if !have_strace() {
        return;
    }
    let dir = temp_dir();
    let calls = traced(
        &["export", "-q", "-o", "page.obj", "--frames", "2", "--grid", "2x2"],
        dir.path(),
    );
    check(
        &calls,
        dir.path(),
        &["page_0001.obj", "page_0002.obj", "page.mtl", "page.json"],
    );
    let dir = temp_dir();
    let calls = traced(
        &["book", "-q", "-o", "book.gltf", "--pages", "2", "--grid", "2x2"],
        dir.path(),
    );
    check(&calls, dir.path(), &["book.gltf", "book.bin"]);
}

#[test]
fn the_strace_reading_finds_a_missing_sync() {
    // The rule itself, on calls made up: a file renamed without its fsync is caught.
    let dir = temp_dir();
    let d = dir.path().canonicalize().unwrap();
    let calls = vec![
        Call::Fsync(d.join(".a.tmp")),
        Call::Rename(d.join(".a.tmp"), d.join("a")),
        Call::Rename(d.join(".b.tmp"), d.join("b")),
        Call::Fsync(d.clone()),
    ];
    let caught = std::panic::catch_unwind(|| check(&calls, &d, &["a", "b"]));
    assert!(caught.is_err(), "a rename without its fsync passed");
    let good = vec![
        Call::Fsync(d.join(".a.tmp")),
        Call::Fsync(d.join(".b.tmp")),
        Call::Rename(d.join(".a.tmp"), d.join("a")),
        Call::Rename(d.join(".b.tmp"), d.join("b")),
        Call::Fsync(d.clone()),
    ];
    check(&good, &d, &["a", "b"]);
    assert_eq!(
        parse(r#"12  renameat(AT_FDCWD</t>, "/t/.x.tmp", AT_FDCWD</t>, "/t/x") = 0"#),
        Some(Call::Rename("/t/.x.tmp".into(), "/t/x".into()))
    );
    assert_eq!(
        parse("12  fsync(3</t/.x.tmp>) = 0"),
        Some(Call::Fsync("/t/.x.tmp".into()))
    );
    assert_eq!(
        parse("12  fsync(3</t/.x.tmp>) = -1 EIO (Input/output error)"),
        None
    );
}
