//! `pagecurl inspect` of hostile books, from the command line: a book that shares one huge
//! sampler among many clips, books the Khronos validator rejects (loops, two parents,
//! dangling references, unordered or non-finite key times, non-finite values, zero
//! quaternions, a leaf showing a cover's mesh), pagecurl's own largest book, turns of ten
//! million seconds, and an interrupt in the middle of the measures.
//!
//! Every file is made here from a small book this build writes, edited as JSON and bytes.
//! Every run is a child with an address-space limit ([`MEMORY`], the target) and
//! limits of processor time ([`CPU_SECONDS`]) and wall-clock time ([`PATIENCE`]) past which
//! it ends and the test fails: a hang guard, not a measure of speed (figures are in BENCHMARKS.md). `PAGECURL_INSPECT_BIN` names
//! another binary to inspect with (the books are still written by this build's), so that the
//! cases can be tried on a build from before a fix.
#![cfg(unix)]

use crate::common::temp_dir;
use serde_json::{Value, json};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::time::Duration;

/// The address space an inspect may take: 1.5 GiB, the target for every case.
const MEMORY: u64 = 3 << 29;

/// The processor time an inspect may take before the system ends it (SIGXCPU): far more
/// than any case takes once bounded in a debug build (under a minute), less than the
/// unbounded ones took in a release build (the 10000-leaf book 197 s, turns of 1e7 s 89 s).
/// Processor time, not wall-clock time: a loaded machine (a whole `cargo test` on two cores)
/// made the debug build's bounded runs pass 120 s of wall-clock time.
const CPU_SECONDS: u64 = 300;

/// How long an inspect may run, in wall-clock time, before it counts as hung and is killed:
/// a guard for a run that waits rather than works, which [`CPU_SECONDS`] does not catch.
const PATIENCE: Duration = Duration::from_secs(900);

/// What a run gave.
struct Outcome {
    status: ExitStatus,
    stdout: String,
    stderr: String,
}

/// The binary whose `inspect` is tried.
fn inspector() -> PathBuf {
    std::env::var_os("PAGECURL_INSPECT_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_pagecurl")))
}

/// Starts `inspect ARGS` in `cwd` within [`MEMORY`], on two threads (a many-core machine's
/// thread stacks would otherwise eat the address space).
fn spawn(args: &[&str], cwd: &Path) -> std::process::Child {
    let mut command = Command::new(inspector());
    command
        .arg("inspect")
        .args(args)
        .current_dir(cwd)
        .env("RAYON_NUM_THREADS", "2")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    // SAFETY: setrlimit is async-signal-safe and touches nothing of the parent's.
    unsafe {
        command.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: MEMORY as libc::rlim_t,
                rlim_max: MEMORY as libc::rlim_t,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            let cpu = libc::rlimit {
                rlim_cur: CPU_SECONDS as libc::rlim_t,
                rlim_max: CPU_SECONDS as libc::rlim_t + 10,
            };
            if libc::setrlimit(libc::RLIMIT_CPU, &cpu) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    command.spawn().expect("run the inspector")
}

/// Waits for `child` (killing it and failing after [`PATIENCE`]) and collects what it printed.
fn finish(mut child: std::process::Child, what: &str) -> Outcome {
    let out = crate::common::drain(child.stdout.take().expect("stdout"));
    let err = crate::common::drain(child.stderr.take().expect("stderr"));
    let status = crate::common::wait_bounded(&mut child, PATIENCE, &format_args!("inspect {what}"));
    let text = |t: std::thread::JoinHandle<Vec<u8>>| {
        String::from_utf8_lossy(&t.join().expect("output")).into_owned()
    };
    Outcome {
        status,
        stdout: text(out),
        stderr: text(err),
    }
}

fn inspect(args: &[&str], cwd: &Path) -> Outcome {
    finish(spawn(args, cwd), &format!("{args:?}"))
}

/// Runs this build's `pagecurl` (to write books), failing on an error.
fn pagecurl(args: &[&str], cwd: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run pagecurl");
    assert!(
        out.status.success(),
        "pagecurl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A book written by this build as `.gltf`, held as JSON and one buffer, to be edited and
/// written back as a `.glb`.
struct Book {
    root: Value,
    bin: Vec<u8>,
}

impl Book {
    /// A book of `pages` leaves with a `grid` per leaf.
    fn new(dir: &Path, pages: &str, grid: &str) -> Book {
        pagecurl(
            &["book", "-o", "src.gltf", "--pages", pages, "--grid", grid, "-q"],
            dir,
        );
        let mut root: Value = serde_json::from_slice(&std::fs::read(dir.join("src.gltf")).unwrap()).unwrap();
        let bin = std::fs::read(dir.join("src.bin")).unwrap();
        root["buffers"] = json!([{"byteLength": bin.len()}]);
        Book { root, bin }
    }

    fn node(&self, name: &str) -> usize {
        let nodes = self.root["nodes"].as_array().unwrap();
        nodes
            .iter()
            .position(|n| n["name"] == name)
            .unwrap_or_else(|| panic!("no node {name:?}"))
    }

    fn mesh(&self, name: &str) -> usize {
        let meshes = self.root["meshes"].as_array().unwrap();
        meshes
            .iter()
            .position(|m| m["name"] == name)
            .unwrap_or_else(|| panic!("no mesh {name:?}"))
    }

    fn animation(&self, name: &str) -> usize {
        let animations = self.root["animations"].as_array().unwrap();
        animations
            .iter()
            .position(|a| a["name"] == name)
            .unwrap_or_else(|| panic!("no animation {name:?}"))
    }

    /// Animation `a`'s sampler (its index and its input and output accessors) for the
    /// channel on `path`.
    fn sampler(&self, a: usize, path: &str) -> (usize, usize, usize) {
        let anim = &self.root["animations"][a];
        let channel = anim["channels"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["target"]["path"] == path)
            .unwrap_or_else(|| panic!("animation {a} has no {path} channel"));
        let s = channel["sampler"].as_u64().unwrap() as usize;
        let input = anim["samplers"][s]["input"].as_u64().unwrap() as usize;
        let output = anim["samplers"][s]["output"].as_u64().unwrap() as usize;
        (s, input, output)
    }

    /// Where float accessor `i`'s values start in the buffer, and how many there are.
    fn floats(&self, i: usize) -> (usize, usize) {
        let a = &self.root["accessors"][i];
        assert_eq!(a["componentType"], 5126, "accessor {i} holds floats");
        let view = &self.root["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        assert!(view.get("byteStride").is_none(), "accessor {i} is packed");
        let offset = view["byteOffset"].as_u64().unwrap_or(0) + a["byteOffset"].as_u64().unwrap_or(0);
        let width = match a["type"].as_str().unwrap() {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            other => panic!("{other}"),
        };
        (offset as usize, width * a["count"].as_u64().unwrap() as usize)
    }

    fn get(&self, i: usize, k: usize) -> f32 {
        let (at, n) = self.floats(i);
        assert!(k < n);
        f32::from_le_bytes(self.bin[at + 4 * k..at + 4 * k + 4].try_into().unwrap())
    }

    fn set(&mut self, i: usize, k: usize, value: f32) {
        let (at, n) = self.floats(i);
        assert!(k < n);
        self.bin[at + 4 * k..at + 4 * k + 4].copy_from_slice(&value.to_le_bytes());
    }

    /// Appends `values` as a float accessor of `ty` (with `min` and `max` for a SCALAR).
    fn push(&mut self, values: &[f32], ty: &str) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        for v in values {
            self.bin.extend_from_slice(&v.to_le_bytes());
        }
        let views = self.root["bufferViews"].as_array_mut().unwrap();
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": 4 * values.len()}));
        let view = views.len() - 1;
        let width = if ty == "VEC4" { 4 } else { 1 };
        let mut accessor = json!({"bufferView": view, "componentType": 5126, "type": ty,
            "count": values.len() / width});
        if ty == "SCALAR" {
            let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            accessor["min"] = json!([lo]);
            accessor["max"] = json!([hi]);
        }
        let accessors = self.root["accessors"].as_array_mut().unwrap();
        accessors.push(accessor);
        accessors.len() - 1
    }

    /// Another accessor on accessor `i`'s data.
    fn alias(&mut self, i: usize) -> usize {
        let copy = self.root["accessors"][i].clone();
        let accessors = self.root["accessors"].as_array_mut().unwrap();
        accessors.push(copy);
        accessors.len() - 1
    }

    fn write(&mut self, path: &Path) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.root["buffers"][0]["byteLength"] = json!(self.bin.len());
        std::fs::write(path, crate::common::glb_bytes(&self.root, &self.bin)).unwrap();
    }
}

/// Adds `clips` animations that turn `node` by one sampler of `keys` keys: the same two
/// accessors for all (`aliased`: an accessor of its own on the same rotations for each).
fn spin_clips(book: &mut Book, node: usize, clips: usize, keys: usize, aliased: bool) {
    let times: Vec<f32> = (0..keys).map(|k| k as f32 / 1000.0).collect();
    let mut rotations = Vec::with_capacity(4 * keys);
    for k in 0..keys {
        let half = 0.25 * std::f32::consts::PI * k as f32 / keys as f32;
        rotations.extend([half.sin(), 0.0, 0.0, half.cos()]);
    }
    let input = book.push(&times, "SCALAR");
    let output = book.push(&rotations, "VEC4");
    for c in 0..clips {
        let output = if aliased { book.alias(output) } else { output };
        book.root["animations"].as_array_mut().unwrap().push(json!({
            "name": format!("spin_{c}"),
            "samplers": [{"input": input, "output": output}],
            "channels": [{"sampler": 0, "target": {"node": node, "path": "rotation"}}],
        }));
    }
}

#[test]
fn a_sampler_shared_by_many_clips_is_read_once_within_the_budget() {
    // 150 clips turning leaf 1 by one sampler of a million keys: 20 MB, valid. Read for each
    // channel, its values (40 MB as f64) took 6 GB.
    let dir = temp_dir();
    let mut book = Book::new(dir.path(), "3", "2x2");
    let leaf = book.node("leaf_0001");
    spin_clips(&mut book, leaf, 150, 1_000_000, false);
    book.write(&dir.path().join("shared.glb"));
    let out = inspect(&["--json", "shared.glb"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    let report: Value = serde_json::from_str(&out.stdout).expect("a JSON report");
    assert_eq!(report["animation"]["clips"].as_array().unwrap().len(), 158);
    let gap = &report["leaf_gap"];
    assert_eq!(gap["moving_clips"], 156, "{gap}");
    assert_eq!(gap["measured_clips"], 24, "{gap}");
}

#[test]
fn samplers_over_the_memory_budget_are_refused_before_they_are_read() {
    // The same, but every clip's output an accessor of its own on the same data: 150 × 40 MB
    // of values from a 20 MB file, over inspect's 4 GiB budget. Refused, naming what, before
    // any is read (the limit here is far below the budget).
    let dir = temp_dir();
    let mut book = Book::new(dir.path(), "3", "2x2");
    let leaf = book.node("leaf_0001");
    spin_clips(&mut book, leaf, 150, 1_000_000, true);
    book.write(&dir.path().join("aliased.glb"));
    let out = inspect(&["aliased.glb"], dir.path());
    assert_eq!(out.status.code(), Some(3), "{}", out.stderr);
    assert!(out.stdout.is_empty(), "{}", out.stdout);
    for part in [
        "aliased.glb: the animations' samplers (",
        "accessors read by 178 channels)",
        "would need about 4.5 GiB of memory, over inspect's budget of 4.0 GiB",
    ] {
        assert!(out.stderr.contains(part), "{:?} lacks {part:?}", out.stderr);
    }
}

/// Why `inspect NAME` in `dir` was not refused with exit 3, one line on stderr naming the
/// file and saying each of `parts`, nothing on stdout; `None` if it was.
fn not_refused(dir: &Path, name: &str, parts: &[&str]) -> Option<String> {
    let out = inspect(&[name], dir);
    let code = out.status.code();
    let gap = out
        .stdout
        .lines()
        .find(|l| l.starts_with("leaf gap"))
        .unwrap_or("");
    let why = if code != Some(3) {
        format!("exit {code:?}, not 3 (stderr {:?}; {gap})", out.stderr.trim_end())
    } else if !out.stdout.is_empty() {
        format!("a report on stdout: {:?}", out.stdout)
    } else if out.stderr.lines().count() != 1 || !out.stderr.starts_with(&format!("error: {name}: ")) {
        format!("not one line naming the file: {:?}", out.stderr)
    } else if let Some(part) = parts.iter().find(|p| !out.stderr.contains(*p)) {
        format!("{:?} lacks {part:?}", out.stderr.trim_end())
    } else {
        return None;
    };
    Some(format!("{name}: {why}"))
}

#[test]
fn what_the_validator_calls_an_error_is_refused_naming_the_object() {
    let dir = temp_dir();
    let book = Book::new(dir.path(), "3", "2x2");
    let sheet = book.node("sheet_0001");
    let leaf = book.node("leaf_0001");
    let block = book.node("text block");
    let top = book.node("book");
    let front = book.node("sheet_0001 front");
    let second = book.node("sheet_0002");
    let second_front = book.node("sheet_0002 front");
    let cover = book.mesh("back cover");
    let turn = book.animation("turn_0001");
    let turn2 = book.animation("turn_0002");
    let (rotation, times, rotations) = book.sampler(turn, "rotation");
    let (weights, _, weight_values) = book.sampler(turn, "weights");
    let keys = book.root["accessors"][times]["count"].as_u64().unwrap() as usize;
    let nodes = book.root["nodes"].as_array().unwrap().len();
    type Edit = Box<dyn Fn(&mut Book)>;
    let cases: Vec<(&str, Edit, Vec<String>)> = vec![
        (
            "loop",
            Box::new(move |b| {
                b.root["nodes"][sheet]["children"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!(top))
            }),
            vec![format!(
                "node {sheet} \"sheet_0001\" is part of a node loop (child to parent: {sheet} → {leaf} → {block} → {top} → {sheet}; the validator's NODE_LOOP)"
            )],
        ),
        (
            "own-child",
            Box::new(move |b| {
                b.root["nodes"][sheet]["children"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!(sheet))
            }),
            vec![format!("node {sheet} \"sheet_0001\" is its own child")],
        ),
        (
            "two-parents",
            Box::new(move |b| {
                b.root["nodes"][second]["children"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!(front))
            }),
            vec![format!(
                "node {front} \"sheet_0001 front\" has two parents, node {sheet} and node {second} (the validator's NODE_PARENT_OVERRIDE)"
            )],
        ),
        (
            "dangling-channel",
            Box::new(move |b| b.root["animations"][turn]["channels"][0]["target"]["node"] = json!(999_999)),
            vec![format!(
                "animation {turn} channel 0: node 999999 does not exist (the file has {nodes} nodes"
            )],
        ),
        (
            "dangling-child",
            Box::new(move |b| {
                b.root["nodes"][sheet]["children"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!(999_999))
            }),
            vec![format!(
                "node {sheet} \"sheet_0001\": child 999999 does not exist"
            )],
        ),
        (
            "child-twice",
            Box::new(move |b| {
                b.root["nodes"][sheet]["children"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!(front))
            }),
            vec![format!(
                "node {sheet} \"sheet_0001\" lists node {front} \"sheet_0001 front\" among its children twice (the validator's DUPLICATE_ELEMENTS)"
            )],
        ),
        (
            "dangling-sampler",
            Box::new(move |b| b.root["animations"][turn]["channels"][0]["sampler"] = json!(999_999)),
            vec![format!(
                "animation {turn} channel 0: sampler 999999 does not exist (the animation has"
            )],
        ),
        (
            "duplicate-target",
            Box::new(move |b| {
                let channel = b.root["animations"][turn]["channels"][0].clone();
                b.root["animations"][turn]["channels"]
                    .as_array_mut()
                    .unwrap()
                    .push(channel)
            }),
            vec!["as channel 0 does (the validator's ANIMATION_DUPLICATE_TARGETS)".into()],
        ),
        (
            "unordered-times",
            Box::new(move |b| {
                let (t3, t4) = (b.get(times, 3), b.get(times, 4));
                b.set(times, 3, t4);
                b.set(times, 4, t3);
            }),
            vec![
                format!("animation {turn} sampler {rotation}: input accessor {times}: key 4's time"),
                "is not after key 3's".into(),
                "ACCESSOR_ANIMATION_INPUT_NON_INCREASING".into(),
            ],
        ),
        (
            "nan-time",
            Box::new(move |b| b.set(times, 3, f32::NAN)),
            vec![format!(
                "animation {turn} sampler {rotation}: input accessor {times}: key 3's time is NaN (the validator's ACCESSOR_INVALID_FLOAT)"
            )],
        ),
        (
            "infinite-time",
            Box::new(move |b| b.set(times, keys - 1, f32::INFINITY)),
            vec![format!(
                "input accessor {times}: key {}'s time is infinite",
                keys - 1
            )],
        ),
        (
            "negative-time",
            Box::new(move |b| b.set(times, 0, -1.5e-9)),
            vec![format!(
                "input accessor {times}: key 0's time -1.5e-9 s is negative (the validator's ACCESSOR_ANIMATION_INPUT_NEGATIVE)"
            )],
        ),
        (
            "nan-weight",
            Box::new(move |b| b.set(weight_values, 20, f32::NAN)),
            vec![format!(
                "animation {turn} sampler {weights}: output accessor {weight_values}: value 20 is NaN"
            )],
        ),
        (
            "zero-quaternion",
            // LINEAR, the book's default: a quaternion a key; key 1's.
            Box::new(move |b| (4..8).for_each(|k| b.set(rotations, k, 0.0))),
            vec![format!(
                "animation {turn} sampler {rotation}: output accessor {rotations}: key 1's rotation has length 0, not 1"
            )],
        ),
        (
            "leaf-shows-the-cover",
            Box::new(move |b| b.root["nodes"][second_front]["mesh"] = json!(cover)),
            vec![format!(
                "animation {turn2} channel 1 drives the morph weights of node {second_front} \"sheet_0002 front\", whose mesh {cover} \"back cover\" has no morph targets"
            )],
        ),
    ];
    let mut failed = Vec::new();
    for (name, edit, parts) in &cases {
        let mut edited = Book {
            root: book.root.clone(),
            bin: book.bin.clone(),
        };
        edit(&mut edited);
        let file = format!("{name}.glb");
        edited.write(&dir.path().join(&file));
        let parts: Vec<&str> = parts.iter().map(String::as_str).collect();
        failed.extend(not_refused(dir.path(), &file, &parts));
    }
    // Every case is tried, and every one that was not refused as it should be is told.
    assert!(
        failed.is_empty(),
        "{} of {} cases not refused as they should be:\n{}",
        failed.len(),
        cases.len(),
        failed.join("\n")
    );
    // The book itself is fine: the edits are what is refused.
    let mut same = Book {
        root: book.root.clone(),
        bin: book.bin.clone(),
    };
    same.write(&dir.path().join("unedited.glb"));
    let out = inspect(&["unedited.glb"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    assert!(out.stdout.contains("leaf gap"), "{}", out.stdout);
}

#[test]
fn a_leaf_without_its_faces_is_left_out_and_said_so() {
    // A valid book whose leaf 2 has lost its front's name: the leaf gap cannot place it. It
    // was left out without a word (leaf 1 then measured against leaf 3 as if next to it).
    let dir = temp_dir();
    let mut book = Book::new(dir.path(), "3", "2x2");
    let front = book.node("sheet_0002 front");
    book.root["nodes"][front]["name"] = json!("renamed");
    book.write(&dir.path().join("faceless.glb"));
    let out = inspect(&["--json", "faceless.glb"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    let report: Value = serde_json::from_str(&out.stdout).expect("a JSON report");
    let notes = report["notes"].to_string();
    assert!(
        notes.contains("leaf gap: sheet_0002 has no front and back child showing a mesh; left out"),
        "{notes}"
    );
}

#[test]
fn pagecurl_s_largest_book_is_inspected_within_bounds() {
    // 10000 leaves, 20002 clips: 11 MB written in a second or two; inspecting it took 230 s.
    let dir = temp_dir();
    pagecurl(
        &[
            "book",
            "-o",
            "big.glb",
            "--pages",
            "10000",
            "--thickness",
            "0.01",
            "-q",
        ],
        dir.path(),
    );
    let out = inspect(&["--json", "big.glb"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    let report: Value = serde_json::from_str(&out.stdout).expect("a JSON report");
    assert_eq!(report["clips"].as_array().unwrap().len(), 20_002);
    let gap = &report["leaf_gap"];
    assert_eq!(gap["moving_clips"], 20_000, "{gap}");
    assert_eq!(gap["measured_clips"], 24, "{gap}");
    // Leaves lying on each other are a paper apart, and none passes through the next.
    let closest = gap["closest"].as_f64().unwrap();
    assert!((closest - 1e-5).abs() < 1e-7, "{gap}");
}

#[test]
fn turns_of_ten_million_seconds_are_played_at_a_bounded_number_of_instants() {
    // A 3-leaf book whose key times are 1e7 times pagecurl's (the tangents, per second,
    // 1e7 times smaller): the same shapes, ten million times slower. At 240 Hz that was
    // 2.4e9 instants a clip (cut at a million).
    let dir = temp_dir();
    let mut book = Book::new(dir.path(), "3", "24x36");
    let mut inputs = std::collections::BTreeSet::new();
    let mut cubic = std::collections::BTreeSet::new();
    for a in book.root["animations"].as_array().unwrap() {
        for s in a["samplers"].as_array().unwrap() {
            let (i, o) = (
                s["input"].as_u64().unwrap() as usize,
                s["output"].as_u64().unwrap() as usize,
            );
            inputs.insert(i);
            if s["interpolation"] == "CUBICSPLINE" {
                cubic.insert((i, o));
            }
        }
    }
    let mut keys = 0;
    for &i in &inputs {
        let n = book.floats(i).1;
        keys = keys.max(n);
        for k in 0..n {
            let t = book.get(i, k);
            book.set(i, k, t * 1e7);
        }
        book.root["accessors"][i]["min"] = json!([book.get(i, 0)]);
        book.root["accessors"][i]["max"] = json!([book.get(i, n - 1)]);
    }
    for &(i, o) in &cubic {
        let n = book.floats(i).1;
        let width = book.floats(o).1 / (3 * n);
        for k in 0..n {
            for block in [0, 2] {
                for j in 0..width {
                    let e = (3 * k + block) * width + j;
                    let v = book.get(o, e);
                    book.set(o, e, v / 1e7);
                }
            }
        }
    }
    book.write(&dir.path().join("slow.glb"));
    let out = inspect(&["--json", "slow.glb"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    let report: Value = serde_json::from_str(&out.stdout).expect("a JSON report");
    // At most 1024 instants an interval, its midpoint and the last key (the docs' bound).
    let bound = (keys - 1) * (1024 + 1) + 1;
    let playback = &report["playback"];
    let instants = playback["instants"].as_u64().unwrap() as usize;
    assert!(instants <= bound, "{instants} instants, over {bound}: {playback}");
    for clip in report["clips"].as_array().unwrap() {
        if let Some(n) = clip["playback"]["instants"].as_u64() {
            assert!(n as usize <= bound, "{clip}");
        }
    }
    // The shapes are a 1 s turn's: the paper keeps its length within pagecurl's bound.
    assert!(playback["stretch"].as_f64().unwrap() < 3e-3, "{playback}");
    let notes = report["notes"].to_string();
    assert!(notes.contains("played at 1024 instants each"), "{notes}");
}

#[test]
fn sigterm_and_ctrl_c_end_inspect_at_once_while_it_measures() {
    // A riffle of 16 leaves takes seconds to measure: an interrupt then ends inspect with
    // 130 and no report, whichever signal and whenever it comes.
    let dir = temp_dir();
    pagecurl(
        &[
            "book",
            "-o",
            "riffle.glb",
            "--pages",
            "40",
            "--riffle",
            "16",
            "-q",
        ],
        dir.path(),
    );
    for (signal, after) in [
        (libc::SIGTERM, Duration::from_millis(100)),
        (libc::SIGINT, Duration::from_millis(100)),
        (libc::SIGTERM, Duration::from_millis(1500)),
        (libc::SIGINT, Duration::from_millis(1500)),
    ] {
        let child = spawn(&["riffle.glb"], dir.path());
        std::thread::sleep(after);
        // SAFETY: a signal to the child this test started and has not yet reaped.
        assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
        let out = finish(child, "riffle.glb");
        assert_eq!(
            out.status.code(),
            Some(130),
            "signal {signal} after {after:?}: {:?} {}",
            out.status,
            out.stderr
        );
        assert!(out.stdout.is_empty(), "{}", out.stdout);
    }
}
