//! Hostile and unlucky input, from the command line: special files where a file is expected
//! (FIFOs, devices, folders), images that only look like images, counts that would allocate
//! far more than the file holds, URIs that lead out of an asset's folder, control characters
//! in what a file says, and a standard output that is closed or full.
//!
//! Every run is bounded: the binary is killed after [`PATIENCE`] and the test then fails,
//! so that a regression to a hang fails instead of hanging the suite. No assertion is about
//! time.
#![cfg(unix)]

use crate::common;

use common::{fixture, listing, small, temp_dir};
use pagecurl::Options;
use std::io::Read as _;
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long a run may take before it counts as hung. The slowest case here, a default
/// export, takes about a second of CPU time, many times that on a loaded machine; this only
/// has to tell "ended" from "never ends".
const PATIENCE: Duration = Duration::from_secs(120);

/// What a run of the binary gave.
struct Outcome {
    status: ExitStatus,
    stdout: Vec<u8>,
    stderr: String,
}

/// Runs pagecurl with `args` in `cwd`, its stdout going to `stdout` (captured when `None`),
/// and kills it if it has not ended after [`PATIENCE`], failing the test.
fn run_with(args: &[&str], cwd: &Path, stdout: Option<Stdio>) -> Outcome {
    let capture = stdout.is_none();
    let mut child = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(stdout.unwrap_or_else(Stdio::piped))
        .stderr(Stdio::piped())
        .spawn()
        .expect("run pagecurl");
    let out = capture.then(|| common::drain(child.stdout.take().unwrap()));
    let err = common::drain(child.stderr.take().unwrap());
    let status = common::wait_bounded(&mut child, PATIENCE, &format_args!("pagecurl {args:?}"));
    Outcome {
        status,
        stdout: out.map(|t| t.join().unwrap()).unwrap_or_default(),
        stderr: String::from_utf8_lossy(&err.join().unwrap()).into_owned(),
    }
}

fn run(args: &[&str], cwd: &Path) -> Outcome {
    run_with(args, cwd, None)
}

fn mkfifo(path: &Path) {
    let status = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(status.success(), "mkfifo {}", path.display());
}

/// A PNG chunk: length, type, data, CRC.
fn png_chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    let mut chunk = (data.len() as u32).to_be_bytes().to_vec();
    chunk.extend_from_slice(&body);
    chunk.extend_from_slice(&crc32(&body).to_be_bytes());
    chunk
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A PNG of `width` × `height` 8-bit RGB pixels whose IDAT holds `idat` (none: no IDAT).
fn png(width: u32, height: u32, idat: Option<&[u8]>) -> Vec<u8> {
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
    bytes.extend(png_chunk(b"IHDR", &ihdr));
    if let Some(idat) = idat {
        bytes.extend(png_chunk(b"IDAT", idat));
    }
    bytes.extend(png_chunk(b"IEND", b""));
    bytes
}

/// zlib data holding `raw` in stored (uncompressed) blocks.
fn zlib_stored(raw: &[u8]) -> Vec<u8> {
    let mut out = vec![0x78, 0x01];
    let mut blocks = raw.chunks(65535).peekable();
    if blocks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    while let Some(block) = blocks.next() {
        out.push(u8::from(blocks.peek().is_none()));
        let len = block.len() as u16;
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&(!len).to_le_bytes());
        out.extend_from_slice(block);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in raw {
        a = (a + u32::from(x)) % 65521;
        b = (b + a) % 65521;
    }
    out.extend_from_slice(&((b << 16) | a).to_be_bytes());
    out
}

/// The broken images of the issue: a 68-byte PNG claiming 100000 × 100000 pixels, a PNG
/// without image data, one whose data stops half-way, and a truncated JPEG.
fn broken_images(dir: &Path) -> Vec<(&'static str, &'static str)> {
    let huge = png(100_000, 100_000, Some(&zlib_stored(&[])));
    assert_eq!(huge.len(), 68);
    std::fs::write(dir.join("huge.png"), huge).unwrap();
    std::fs::write(dir.join("no-idat.png"), png(4, 4, None)).unwrap();
    let row = [0u8; 1 + 4 * 3];
    std::fs::write(
        dir.join("short.png"),
        png(4, 4, Some(&zlib_stored(&row.repeat(2)))),
    )
    .unwrap();
    let jpeg = std::fs::read(fixture("back.jpg")).unwrap();
    std::fs::write(dir.join("truncated.jpg"), &jpeg[..jpeg.len() / 2]).unwrap();
    // The same bytes, whole, are accepted: the refusals are about the breakage.
    std::fs::write(
        dir.join("whole.png"),
        png(4, 4, Some(&zlib_stored(&row.repeat(4)))),
    )
    .unwrap();
    vec![
        (
            "huge.png",
            "is 100000 × 100000 pixels; images may have at most 16384 pixels a side",
        ),
        ("no-idat.png", "is not a readable PNG image"),
        ("short.png", "is not a readable PNG image"),
        ("truncated.jpg", "is not a readable JPEG image"),
    ]
}

/// A `.gltf` of 500-odd bytes whose only accessor, sparse and without a buffer view, claims
/// `count` vertices: it used to take 790 MB to inspect at 2^24.
fn sparse_bomb(count: u64) -> String {
    let data = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAAAAAA==";
    serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 16, "uri": data}],
        "bufferViews": [{"buffer": 0, "byteLength": 4}, {"buffer": 0, "byteOffset": 4, "byteLength": 12}],
        "accessors": [{"componentType": 5126, "count": count, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0],
            "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 1}}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]
    })
    .to_string()
}

/// One refused run: the arguments, the exit status and what stderr must say.
struct Case {
    args: Vec<String>,
    exit: i32,
    says: String,
}

fn case(args: &[&str], exit: i32, says: &str) -> Case {
    Case {
        args: args.iter().map(|a| a.to_string()).collect(),
        exit,
        says: says.to_owned(),
    }
}

#[test]
fn special_files_broken_images_and_bombs_are_refused_without_hanging() {
    let dir = temp_dir();
    let d = dir.path();
    for name in [
        "fifo.png",
        "fifo.jpg",
        "fifo.toml",
        "fifo.json",
        "fifo.glb",
        "fifo.gltf",
        "fifo.pc2",
        "fifo.mdd",
        "fifo",
    ] {
        mkfifo(&d.join(name));
    }
    // An OBJ sequence whose second frame is a FIFO, and a point cache whose base OBJ is one.
    pagecurl::export(d.join("seq.obj"), &small(3)).unwrap();
    std::fs::remove_file(d.join("seq_0002.obj")).unwrap();
    mkfifo(&d.join("seq_0002.obj"));
    pagecurl::export(d.join("cache.pc2"), &small(3)).unwrap();
    std::fs::remove_file(d.join("cache.obj")).unwrap();
    mkfifo(&d.join("cache.obj"));
    std::fs::create_dir(d.join("folder.png")).unwrap();
    std::fs::create_dir(d.join("folder.toml")).unwrap();
    // A folder of pages whose second page is a FIFO.
    std::fs::create_dir(d.join("pages")).unwrap();
    std::fs::copy(fixture("front.png"), d.join("pages/1.png")).unwrap();
    mkfifo(&d.join("pages/2.png"));
    std::fs::write(d.join("bomb.gltf"), sparse_bomb(1 << 24)).unwrap();
    assert!(std::fs::metadata(d.join("bomb.gltf")).unwrap().len() < 600);
    // Many primitives, each with its own zero-filled POSITION: a few KB of them aborted on
    // allocation.
    let mut many: serde_json::Value = serde_json::from_str(&sparse_bomb(1 << 16)).unwrap();
    let accessor = many["accessors"][0].clone();
    many["accessors"] = serde_json::json!(vec![accessor; 64]);
    many["meshes"][0]["primitives"] = serde_json::json!(
        (0..64)
            .map(|i| serde_json::json!({"attributes": {"POSITION": i}}))
            .collect::<Vec<_>>()
    );
    std::fs::write(d.join("many.gltf"), many.to_string()).unwrap();
    let images = broken_images(d);

    let fifo = "it is a FIFO, not a regular file";
    let device = "it is a character device, not a regular file";
    let folder = "it is a folder, not a regular file";
    let mut cases = vec![
        case(
            &["book", "-o", "out.glb", "pages"],
            3,
            "2.png: cannot read the image of page 2: it is a FIFO",
        ),
        case(&["book", "-o", "out.glb", "fifo.toml"], 3, fifo),
        case(&["export", "-o", "out.glb", "--front", "fifo.png"], 3, fifo),
        case(&["export", "-o", "out.glb", "--back", "fifo.jpg"], 3, fifo),
        case(
            &["export", "-o", "out.glb", "--turn", "fifo.toml"],
            3,
            "fifo.toml: is a FIFO, not a keyframe file",
        ),
        case(
            &["export", "-o", "out.glb", "--turn", "fifo.json"],
            3,
            "is a FIFO, not a keyframe file",
        ),
        case(
            &["export", "-o", "out.glb", "--turn", "fifo"],
            3,
            "is a FIFO, not a keyframe file",
        ),
        case(&["export", "-o", "out.glb", "--front", "/dev/zero"], 3, device),
        case(&["export", "-o", "out.glb", "--back", "/dev/null"], 3, device),
        case(
            &["export", "-o", "out.glb", "--turn", "/dev/zero"],
            3,
            "is a character device, not a keyframe file",
        ),
        case(
            &["export", "-o", "out.glb", "--turn", "/dev/null"],
            3,
            "is a character device, not a keyframe file",
        ),
        case(&["export", "-o", "out.glb", "--front", "folder.png"], 3, folder),
        case(
            &["export", "-o", "out.glb", "--turn", "folder.toml"],
            3,
            "is a folder, not a keyframe file",
        ),
        case(&["inspect", "fifo.glb"], 3, fifo),
        case(&["inspect", "fifo.gltf"], 3, fifo),
        case(&["inspect", "fifo"], 3, fifo),
        case(&["inspect", "fifo.pc2"], 3, fifo),
        case(&["inspect", "fifo.mdd"], 3, fifo),
        case(
            &["inspect", "seq_0001.obj"],
            3,
            &format!("seq_0002.obj: cannot read the file: {fifo}"),
        ),
        case(&["inspect", "seq_0002.obj"], 3, fifo),
        case(
            &["inspect", "cache.pc2"],
            3,
            &format!("cache.obj: cannot read the file: {fifo}"),
        ),
        case(&["inspect", "/dev/zero"], 3, device),
        case(&["inspect", "/dev/null"], 3, device),
        case(&["inspect", "--json", "/dev/zero"], 3, device),
        case(&["inspect", "."], 3, folder),
        case(&["inspect", "folder.png"], 3, folder),
        case(
            &["inspect", "bomb.gltf"],
            3,
            "mesh 0 primitive 0 POSITION: accessor 0: a sparse accessor without a buffer view may have at most 65536 elements (count is 16777216)",
        ),
        case(
            &["inspect", "many.gltf"],
            3,
            "mesh 0 primitive 1 POSITION: accessor 1: a sparse accessor without a buffer view may have at most 65536 elements (count is 65536, 131072 with the others)",
        ),
    ];
    for (image, says) in &images {
        cases.push(case(&["export", "-o", "out.glb", "--front", image], 3, says));
        cases.push(case(&["export", "-o", "out.obj", "--back", image], 3, says));
    }

    let before = listing(d);
    let mut failures = Vec::new();
    for c in &cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let out = run(&args, d);
        let problems = [
            (out.status.code() != Some(c.exit))
                .then(|| format!("exit {:?}, expected {}", out.status.code(), c.exit)),
            (!out.stderr.contains(&c.says)).then(|| format!("stderr lacks `{}`", c.says)),
            (!out.stderr.starts_with("error: ")).then(|| "stderr does not start with 'error: '".to_string()),
            out.stderr.contains("panicked").then(|| "panicked".to_string()),
            (!out.stdout.is_empty()).then(|| "stdout is not empty".to_string()),
            (listing(d) != before).then(|| format!("files changed: {:?}", listing(d))),
        ];
        for p in problems.into_iter().flatten() {
            failures.push(format!("{}: {p}\n  stderr: {}", c.args.join(" "), out.stderr));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    // The check can pass: the whole PNG and the fixtures are accepted.
    for image in [
        "whole.png",
        fixture("back.jpg").to_str().unwrap(),
        fixture("front.png").to_str().unwrap(),
    ] {
        let out = run(&["export", "-q", "-o", "ok.glb", "--front", image], d);
        assert_eq!(out.status.code(), Some(0), "{image}: {}", out.stderr);
    }
    // A zero-filled POSITION within the limit is read.
    std::fs::write(d.join("small-bomb.gltf"), sparse_bomb(1 << 10)).unwrap();
    let out = run(&["inspect", "small-bomb.gltf"], d);
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
}

#[test]
fn a_fifo_sidecar_is_left_out_with_a_note() {
    let dir = temp_dir();
    pagecurl::export(dir.path().join("seq.obj"), &small(3)).unwrap();
    std::fs::remove_file(dir.path().join("seq.json")).unwrap();
    mkfifo(&dir.path().join("seq.json"));
    let out = run(&["inspect", "seq_0001.obj"], dir.path());
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("sidecar seq.json left out") && stdout.contains("it is a FIFO"),
        "{stdout}"
    );
}

#[test]
fn a_file_that_exists_but_cannot_be_read_is_an_io_error_for_every_input() {
    // Reading /proc/self/mem from its start fails with EIO: a regular file that cannot be
    // read. An image, a turn file and a file to inspect all end with exit status 4.
    let dir = temp_dir();
    let d = dir.path();
    for name in ["mem.png", "mem.toml", "mem.glb"] {
        std::os::unix::fs::symlink("/proc/self/mem", d.join(name)).unwrap();
    }
    for args in [
        vec!["export", "-o", "out.glb", "--front", "mem.png"],
        vec!["export", "-o", "out.glb", "--turn", "mem.toml"],
        vec!["inspect", "mem.glb"],
    ] {
        let out = run(&args, d);
        assert_eq!(out.status.code(), Some(4), "{args:?}: {}", out.stderr);
        assert!(
            out.stderr.contains("cannot read") && out.stderr.contains("os error 5"),
            "{args:?}: {}",
            out.stderr
        );
    }
    // A missing file is an invalid input for both, as the README's refusals say.
    for args in [
        vec!["export", "-o", "out.glb", "--front", "missing.png"],
        vec!["export", "-o", "out.glb", "--turn", "missing.toml"],
    ] {
        let out = run(&args, d);
        assert_eq!(out.status.code(), Some(3), "{args:?}: {}", out.stderr);
    }
}

/// A `.gltf` + `.bin` asset in `dir`, and its JSON.
fn small_gltf(dir: &Path) -> serde_json::Value {
    pagecurl::export(dir.join("page.gltf"), &small(3)).unwrap();
    serde_json::from_slice(&std::fs::read(dir.join("page.gltf")).unwrap()).unwrap()
}

#[test]
fn buffer_uris_leading_out_of_the_folder_are_refused_unless_allowed() {
    let dir = temp_dir();
    let asset = dir.path().join("asset");
    std::fs::create_dir_all(asset.join("sub")).unwrap();
    let root = small_gltf(&asset);
    // The secret: the asset's own buffer, moved out of its folder, so that reading it would
    // give a full report.
    let secret = dir.path().join("secret.bin");
    std::fs::rename(asset.join("page.bin"), &secret).unwrap();
    std::os::unix::fs::symlink(&secret, asset.join("link.bin")).unwrap();
    let absolute = secret.to_str().unwrap().to_owned();
    let encoded_absolute = absolute.replace('/', "%2F");
    let uris = [
        ("../secret.bin", "leads out of the asset's folder"),
        ("sub/../../secret.bin", "leads out of the asset's folder"),
        ("%2E%2E/secret.bin", "leads out of the asset's folder"),
        (absolute.as_str(), "is an absolute path"),
        (encoded_absolute.as_str(), "is an absolute path"),
        ("link.bin", "through a symbolic link"),
    ];
    for (uri, why) in uris {
        let mut root = root.clone();
        root["buffers"][0]["uri"] = serde_json::json!(uri);
        std::fs::write(asset.join("page.gltf"), root.to_string()).unwrap();
        let out = run(&["inspect", "page.gltf"], &asset);
        assert_eq!(out.status.code(), Some(3), "{uri}: {}", out.stderr);
        assert!(out.stdout.is_empty(), "{uri}: the report was printed");
        for part in [why, "--allow-outside", &format!("{uri:?}")] {
            assert!(
                out.stderr.contains(part),
                "{uri}: stderr lacks {part:?}: {}",
                out.stderr
            );
        }
        // Asked for, the same file is read: the refusal above is what kept it out.
        let out = run(&["inspect", "--allow-outside", "page.gltf"], &asset);
        assert_eq!(out.status.code(), Some(0), "{uri} allowed: {}", out.stderr);
    }
    // Within the folder, `..` that stays inside is fine.
    std::fs::rename(&secret, asset.join("page.bin")).unwrap();
    let mut root = root.clone();
    root["buffers"][0]["uri"] = serde_json::json!("sub/../page.bin");
    std::fs::write(asset.join("page.gltf"), root.to_string()).unwrap();
    let out = run(&["inspect", "page.gltf"], &asset);
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
}

/// Raw terminal controls: ESC (a colour and a clear-screen), BEL, a C1 CSI, DEL.
const CONTROLS: &str = "\u{1b}[31m\u{1b}]0;pwned\u{7}\u{9b}2J\u{7f}";

fn has_controls(text: &[u8]) -> bool {
    String::from_utf8_lossy(text)
        .chars()
        .any(|c| c.is_control() && c != '\n')
}

#[test]
fn text_from_files_reaches_the_terminal_escaped() {
    let dir = temp_dir();
    let d = dir.path();
    // targetNames in a glTF: the report lists them.
    let mut root = small_gltf(d);
    root["meshes"][0]["extras"]["targetNames"] =
        serde_json::json!([format!("a{CONTROLS}"), format!("c{CONTROLS}")]);
    root["meshes"][0]["name"] = serde_json::json!(format!("mesh{CONTROLS}"));
    std::fs::write(d.join("page.gltf"), root.to_string()).unwrap();
    let out = run(&["inspect", "page.gltf"], d);
    assert_eq!(out.status.code(), Some(0), "{}", out.stderr);
    assert!(
        !has_controls(&out.stdout),
        "{}",
        String::from_utf8_lossy(&out.stdout).escape_debug()
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("a\\x1b[31m\\x1b]0;pwned\\x07\\u{9b}2J\\x7f"),
        "{stdout}"
    );
    // JSON keeps the names as they are, escaped by the serialiser.
    let out = run(&["inspect", "--json", "page.gltf"], d);
    assert!(
        !has_controls(&out.stdout),
        "{}",
        String::from_utf8_lossy(&out.stdout).escape_debug()
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["per_frame"][1]["label"], format!("a{CONTROLS}"));

    // A GLB chunk's tag, in an error.
    let mut glb = b"glTF".to_vec();
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&28u32.to_le_bytes());
    glb.extend_from_slice(&100u32.to_le_bytes());
    glb.extend_from_slice(b"\x1b[2J");
    glb.extend_from_slice(b"{}      ");
    std::fs::write(d.join("tag.glb"), &glb).unwrap();
    let out = run(&["inspect", "tag.glb"], d);
    assert_eq!(out.status.code(), Some(3), "{}", out.stderr);
    assert!(!has_controls(out.stderr.as_bytes()), "{:?}", out.stderr);
    assert!(
        out.stderr.contains("chunk 0 (\\x1b[2J) says 100 bytes"),
        "{}",
        out.stderr
    );

    // Unknown keyframe fields, in TOML and JSON, and a name in a file name.
    let toml = format!(
        "[[key]]\nt = 0.0\ntheta_deg = 90.0\napex = -6.0\nrotation_deg = 0.0\n\"x{}\" = 1\n",
        CONTROLS
            .replace('\u{1b}', "\\u001b")
            .replace('\u{7}', "\\u0007")
            .replace('\u{9b}', "\\u009b")
            .replace('\u{7f}', "\\u007f")
    );
    std::fs::write(d.join("keys.toml"), toml).unwrap();
    let json = serde_json::json!({"keys": [{"t": 0, "theta_deg": 90, "apex": -6, "rotation_deg": 0, format!("x{CONTROLS}"): 1}]});
    std::fs::write(d.join("keys.json"), json.to_string()).unwrap();
    let odd = format!("odd{CONTROLS}.toml");
    for turn in ["keys.toml", "keys.json", odd.as_str()] {
        let out = run(&["export", "-o", "out.glb", "--turn", turn], d);
        assert_eq!(out.status.code(), Some(3), "{turn:?}: {}", out.stderr);
        assert!(!has_controls(out.stderr.as_bytes()), "{turn:?}: {:?}", out.stderr);
        assert!(out.stderr.contains("\\x1b[31m"), "{turn:?}: {}", out.stderr);
    }
}

/// A CSI and a carriage return, which would clear the screen and rewrite the line.
const CSI_CR: &str = "ha\u{9b}2J\rX";

#[test]
fn the_argument_parsers_messages_reach_the_terminal_escaped() {
    let dir = temp_dir();
    let d = dir.path();
    let escaped = "ha\\u{9b}2J\\x0dX";
    let unknown = format!("--{CSI_CR}");
    let frames = format!("3{CSI_CR}");
    let cases: [&[&str]; 4] = [
        // A value not in the list, a value that is not a number, an unknown argument.
        &["book", "-o", "out.glb", "--cover", CSI_CR],
        &["export", "-o", "out.glb", "--frames", &frames],
        &["export", "-o", "out.glb", &unknown],
        // The same value from a book file.
        &["book", "-o", "out.glb", "book.toml"],
    ];
    std::fs::write(d.join("book.toml"), "cover = \"ha\\u009b2J\\rX\"\n").unwrap();
    for args in cases {
        let out = run(args, d);
        assert!(
            matches!(out.status.code(), Some(2 | 3)),
            "{args:?}: {}",
            out.stderr
        );
        assert!(
            !has_controls(out.stderr.as_bytes()),
            "{args:?}: {}",
            out.stderr.escape_debug()
        );
        assert!(out.stderr.contains(escaped), "{args:?}: {}", out.stderr);
        assert!(!d.join("out.glb").exists(), "{args:?}");
    }
}

/// A pipe whose reading end is already closed: writing to it fails with EPIPE.
fn closed_pipe() -> Stdio {
    use std::os::fd::{FromRawFd as _, OwnedFd};
    let mut fds = [0; 2];
    // SAFETY: `fds` has room for the two descriptors pipe(2) writes; each is owned once.
    let (read, write) = unsafe {
        assert_eq!(libc::pipe(fds.as_mut_ptr()), 0);
        (OwnedFd::from_raw_fd(fds[0]), OwnedFd::from_raw_fd(fds[1]))
    };
    drop(read);
    Stdio::from(write)
}

fn dev_full() -> Stdio {
    Stdio::from(std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap())
}

#[test]
fn a_closed_or_full_stdout_ends_the_program_without_a_panic() {
    let dir = temp_dir();
    let d = dir.path();
    pagecurl::export(d.join("page.glb"), &small(3)).unwrap();
    // Closed pipe (`| head -1`): quietly, 141, as a command ended by SIGPIPE.
    for args in [
        vec!["inspect", "page.glb", "--json"],
        vec!["inspect", "page.glb"],
        vec!["export", "-o", "out.glb", "--frames", "3"],
    ] {
        let out = run_with(&args, d, Some(closed_pipe()));
        assert_eq!(out.status.code(), Some(141), "{args:?}: {}", out.stderr);
        assert!(out.stderr.is_empty(), "{args:?}: {}", out.stderr);
    }
    // A full disk: a message and exit status 4.
    for args in [vec!["inspect", "page.glb", "--json"], vec!["inspect", "page.glb"]] {
        let out = run_with(&args, d, Some(dev_full()));
        assert_eq!(out.status.code(), Some(4), "{args:?}: {}", out.stderr);
        assert!(!out.stderr.contains("panicked"), "{args:?}: {}", out.stderr);
        assert!(
            out.stderr
                .starts_with("error: cannot write the report to standard output: No space left on device"),
            "{args:?}: {}",
            out.stderr
        );
    }
    // The export's file is written before its summary: the message says so.
    let out = run_with(
        &["export", "-o", "full.glb", "--frames", "3"],
        d,
        Some(dev_full()),
    );
    assert_eq!(out.status.code(), Some(4), "{}", out.stderr);
    assert!(
        out.stderr
            .starts_with("error: wrote full.glb, but cannot write the summary to standard output"),
        "{}",
        out.stderr
    );
    assert!(d.join("full.glb").is_file());
}

/// Sends `signal` to `child` and waits for it to end (failing the test after [`PATIENCE`]):
/// its status, and how long it took after the signal. `what` names it in a failure.
fn signal_and_wait(
    child: &mut std::process::Child,
    signal: libc::c_int,
    what: &str,
) -> (std::process::ExitStatus, Duration) {
    // SAFETY: kill(2) on the child's own process id.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, signal) }, 0);
    let start = Instant::now();
    let status = common::wait_bounded(child, PATIENCE, &what);
    (status, start.elapsed())
}

#[test]
fn inspect_ends_with_130_on_sigterm_sighup_and_sigint() {
    let dir = temp_dir();
    let d = dir.path();
    // A report larger than a pipe holds: inspect blocks writing it once it has read the
    // first bytes, long after its signal handling is in place.
    let options = Options {
        frames: 400,
        keys: pagecurl::Keys::Even,
        ..small(3)
    };
    pagecurl::export(d.join("page.glb"), &options).unwrap();
    for signal in [libc::SIGTERM, libc::SIGHUP, libc::SIGINT] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
            .args(["inspect", "--json", "page.glb"])
            .current_dir(d)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut stdout = child.stdout.take().unwrap();
        let mut first = [0u8; 1];
        stdout.read_exact(&mut first).unwrap();
        let (status, _) = signal_and_wait(&mut child, signal, &format!("signal {signal}: inspect"));
        assert_eq!(status.code(), Some(130), "signal {signal}: {status:?}");
    }
}

#[test]
fn a_json_turn_may_start_with_a_byte_order_mark_as_a_toml_one_may() {
    let dir = temp_dir();
    for name in ["turn-example.json", "turn-example.toml"] {
        let mut text = "\u{feff}".to_string();
        text.push_str(&std::fs::read_to_string(fixture(name)).unwrap());
        std::fs::write(dir.path().join(name), text).unwrap();
        let out = run(
            &["export", "-q", "-o", "out.glb", "--frames", "3", "--turn", name],
            dir.path(),
        );
        assert_eq!(out.status.code(), Some(0), "{name}: {}", out.stderr);
    }
}

#[test]
fn an_obj_index_too_large_is_quoted_as_the_file_has_it() {
    let dir = temp_dir();
    std::fs::write(
        dir.path().join("big.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967297\n",
    )
    .unwrap();
    let out = run(&["inspect", "big.obj"], dir.path());
    assert_eq!(out.status.code(), Some(3), "{}", out.stderr);
    assert!(
        out.stderr
            .contains("line 4: vertex index 4294967297 is too large"),
        "{}",
        out.stderr
    );
}

#[test]
fn sigterm_ends_a_preview_and_a_book_picture_with_130_and_no_file() {
    // An animated preview draws and writes a frame at a time; a book's picture places the
    // book's keys first (seconds in a test build). A SIGTERM part-way must end either within
    // a moment, with the status the docs give and no temporary file left.
    for args in [
        &[
            "preview",
            "-o",
            "turn.apng",
            "--frames",
            "240",
            "--cell",
            "256x256",
        ][..],
        &["book", "-o", "book.png", "--pages", "300", "--duration", "60"][..],
    ] {
        let dir = temp_dir();
        let mut child = Command::new(env!("CARGO_BIN_EXE_pagecurl"))
            .args(args)
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(800));
        let (status, waited) = signal_and_wait(&mut child, libc::SIGTERM, &format!("{args:?}"));
        assert_eq!(status.code(), Some(130), "{args:?}: {status:?}");
        assert!(waited < Duration::from_secs(3), "{args:?} went on for {waited:?}");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(left.is_empty(), "{args:?} left {left:?}");
    }
}
