//! What every command does with what sits at the names it writes: a FIFO, a socket, a device,
//! a folder or a link to one at the output's name or at any of its companions' (a `.gltf`'s
//! `.bin`, image copies, OBJ frames, the `.mtl`, the sidecar) is refused before any work,
//! naming it; an output or companion that would take the name of one of the command's own
//! inputs is refused, naming the input. Nothing is replaced, and nothing is left behind.
//!
//! Every run is bounded (a writer that opened a FIFO would wait for a reader forever): the
//! binary is killed after [`PATIENCE`] and the test then fails. No assertion is about time.
#![cfg(unix)]

use crate::common;

use common::{fixture, listing, run_bounded, snapshot, temp_dir};
use std::os::unix::fs::FileTypeExt as _;
use std::path::Path;
use std::time::Duration;

/// How long a refused run may take before it counts as hung: these end in milliseconds.
const PATIENCE: Duration = Duration::from_secs(20);

/// Something other than a regular file, put where an output goes.
#[derive(Clone, Copy, Debug)]
enum Special {
    Fifo,
    Socket,
    /// A character device (`mknod`, which needs root: skipped, saying so, without it).
    Device,
    Folder,
    /// A symbolic link to a FIFO beside it.
    LinkToFifo,
    /// A symbolic link to `/dev/null`.
    LinkToDevice,
}

const SPECIALS: [Special; 6] = [
    Special::Fifo,
    Special::Socket,
    Special::Device,
    Special::Folder,
    Special::LinkToFifo,
    Special::LinkToDevice,
];

impl Special {
    /// What the refusal says it is.
    fn says(self) -> &'static str {
        match self {
            Special::Fifo => "is a FIFO, not a regular file",
            Special::Socket => "is a socket, not a regular file",
            Special::Device => "is a character device, not a regular file",
            Special::Folder => "is a folder, not a file",
            Special::LinkToFifo => "is a symbolic link to a FIFO, not a regular file",
            Special::LinkToDevice => "is a symbolic link to a character device, not a regular file",
        }
    }

    /// Makes one at `path`; `Err` says why it cannot be made here (then the case is skipped).
    fn make(self, path: &Path) -> Result<(), String> {
        match self {
            Special::Fifo => mkfifo(path),
            Special::Socket => {
                // The socket file stays once the listener is dropped.
                std::os::unix::net::UnixListener::bind(path).map_err(|e| format!("bind: {e}"))?;
            }
            Special::Device => mknod_null(path)?,
            Special::Folder => std::fs::create_dir(path).unwrap(),
            Special::LinkToFifo => {
                let target = path.with_file_name(".fifo-target");
                mkfifo(&target);
                std::os::unix::fs::symlink(&target, path).unwrap();
            }
            Special::LinkToDevice => std::os::unix::fs::symlink("/dev/null", path).unwrap(),
        }
        Ok(())
    }

    /// Whether `path` is still one of these.
    fn is_at(self, path: &Path) -> bool {
        let Ok(entry) = std::fs::symlink_metadata(path) else {
            return false;
        };
        let kind = entry.file_type();
        match self {
            Special::Fifo => kind.is_fifo(),
            Special::Socket => kind.is_socket(),
            Special::Device => kind.is_char_device(),
            Special::Folder => kind.is_dir(),
            Special::LinkToFifo | Special::LinkToDevice => kind.is_symlink(),
        }
    }
}

fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo");
    assert!(status.success(), "mkfifo {}", path.display());
}

/// A copy of the `/dev/null` device node at `path`, if this process may make one (root).
fn mknod_null(path: &Path) -> Result<(), String> {
    use std::os::unix::ffi::OsStrExt as _;
    let name = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a NUL-terminated path and a plain mode and device number.
    let made = unsafe { libc::mknod(name.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, 3)) };
    if made != 0 {
        return Err(format!("mknod: {}", std::io::Error::last_os_error()));
    }
    Ok(())
}

/// A folder holding the inputs the cases read: `front.png`, `back.jpg`.
fn inputs() -> tempfile::TempDir {
    let dir = temp_dir();
    std::fs::copy(fixture("front.png"), dir.path().join("front.png")).unwrap();
    std::fs::copy(fixture("back.jpg"), dir.path().join("back.jpg")).unwrap();
    dir
}

/// Every command that writes, and every name each writes with these arguments.
const WRITERS: &[(&[&str], &[&str])] = &[
    (&["export", "-o", "page.glb"], &["page.glb"]),
    (
        &["export", "-o", "page.gltf", "--front", "front.png"],
        &["page.gltf", "page.bin", "page_front.png"],
    ),
    (
        &[
            "export",
            "-o",
            "page.obj",
            "--frames",
            "3",
            "--front",
            "front.png",
        ],
        &[
            "page_0001.obj",
            "page_0002.obj",
            "page_0003.obj",
            "page.mtl",
            "page_front.png",
            "page.json",
        ],
    ),
    (
        &["export", "-o", "page.mdd", "--frames", "3", "--back", "back.jpg"],
        &["page.mdd", "page.obj", "page.mtl", "page_back.jpg", "page.json"],
    ),
    (&["book", "-o", "book.glb", "--pages", "2"], &["book.glb"]),
    (
        &[
            "book",
            "-o",
            "book.gltf",
            "front.png",
            "back.jpg",
            "--front-cover",
            "front.png",
        ],
        &[
            "book.gltf",
            "book.bin",
            "book_page_0001.png",
            "book_page_0002.jpg",
            "book_front_cover.png",
        ],
    ),
    (&["book", "-o", "book.png", "--pages", "2"], &["book.png"]),
    (&["preview", "-o", "turn.png"], &["turn.png"]),
    (&["preview", "-o", "turn.apng"], &["turn.apng"]),
    (&["shader", "--lang", "glsl", "-o", "lib.glsl"], &["lib.glsl"]),
];

#[test]
fn no_command_replaces_anything_but_a_regular_file_at_any_name_it_writes() {
    let mut skipped = Vec::new();
    let mut failures = Vec::new();
    for (args, names) in WRITERS {
        for name in *names {
            for special in SPECIALS {
                let dir = inputs();
                let at = dir.path().join(name);
                if let Err(why) = special.make(&at) {
                    skipped.push(format!("{special:?} ({why})"));
                    continue;
                }
                let before = listing(dir.path());
                let (status, stdout, stderr) = run_bounded(args, dir.path(), PATIENCE);
                let says = format!("error: --output: {name} {}", special.says());
                let problems = [
                    (status.code() != Some(2)).then(|| format!("exit {:?}, not 2", status.code())),
                    (!stderr.starts_with(&says)).then(|| format!("stderr does not start `{says}`")),
                    (!stdout.is_empty()).then(|| format!("stdout: {stdout}")),
                    (!special.is_at(&at)).then(|| "it was replaced".to_string()),
                    (listing(dir.path()) != before)
                        .then(|| format!("files changed: {:?}", listing(dir.path()))),
                ];
                failures.extend(problems.into_iter().flatten().map(|p| {
                    format!(
                        "{special:?} at {name}, `pagecurl {}`: {p}\n  stderr: {stderr}",
                        args.join(" ")
                    )
                }));
            }
        }
    }
    if !skipped.is_empty() {
        skipped.dedup();
        println!("skipped: {}", skipped.join("; "));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A file of a case's folder: a copy of a fixture, or text.
enum Content {
    Fixture(&'static str),
    Text(&'static str),
}

/// A case: the files of its folder, the arguments, what stderr starts with.
type Case = (
    &'static [(&'static str, Content)],
    &'static [&'static str],
    &'static str,
);

#[test]
fn an_output_or_companion_that_is_one_of_the_commands_inputs_is_refused_naming_it() {
    use Content::{Fixture, Text};
    // Each case: the files of the folder, the arguments, what stderr says.
    let cases: &[Case] = &[
        (
            &[("scan.png", Fixture("front.png"))],
            &["book", "-o", "scan.png", "scan.png"],
            "error: --output: scan.png is an input, read as the image of page 1; give the output another name",
        ),
        (
            &[("scan.png", Fixture("front.png"))],
            &["preview", "-o", "scan.png", "--front", "scan.png"],
            "error: --output: scan.png is an input, read as the front image; give the output another name",
        ),
        (
            // A PNG named like a .glb is still the image read.
            &[("scan.glb", Fixture("front.png"))],
            &["export", "-o", "scan.glb", "--back", "./scan.glb"],
            "error: --output: scan.glb is an input, read as the back image (./scan.glb, the same file)",
        ),
        (
            &[
                ("book_page_0001.png", Fixture("front.png")),
                ("book_page_0002.png", Fixture("front.png")),
            ],
            &[
                "book",
                "-o",
                "book.gltf",
                "book_page_0002.png",
                "book_page_0001.png",
            ],
            "error: --output: book.gltf writes book_page_0001.png beside it, which is an input, read as the image of page 2",
        ),
        (
            &[("book_front_cover.jpg", Fixture("back.jpg"))],
            &[
                "book",
                "-o",
                "book.gltf",
                "--pages",
                "2",
                "--front-cover",
                "book_front_cover.jpg",
            ],
            "error: --output: book.gltf writes book_front_cover.jpg beside it, which is an input, read as the front cover image",
        ),
        (
            &[("page_front.png", Fixture("front.png"))],
            &["export", "-o", "page.gltf", "--front", "page_front.png"],
            "error: --output: page.gltf writes page_front.png beside it, which is an input, read as the front image",
        ),
        (
            &[("page_back.jpg", Fixture("back.jpg"))],
            &[
                "export",
                "-o",
                "page.obj",
                "--frames",
                "3",
                "--back",
                "page_back.jpg",
            ],
            "error: --output: page.obj writes page_back.jpg beside it, which is an input, read as the back image",
        ),
        (
            // The sidecar of an OBJ sequence over the keyframe file it is made from.
            &[("page.json", Fixture("turn-example.json"))],
            &["export", "-o", "page.obj", "--frames", "3", "--turn", "page.json"],
            "error: --output: page.obj writes page.json beside it, which is an input, read as the keyframe file",
        ),
        (
            &[("page.json", Fixture("turn-example.json"))],
            &["export", "-o", "page.pc2", "--frames", "3", "--turn", "page.json"],
            "error: --output: page.pc2 writes page.json beside it, which is an input, read as the keyframe file",
        ),
        (
            // A book file's pages are taken from its folder.
            &[
                ("scan.png", Fixture("front.png")),
                ("book.toml", Text("pages = [\"scan.png\"]\n")),
            ],
            &["book", "-o", "scan.png", "book.toml"],
            "error: --output: scan.png is an input, read as the image of page 1",
        ),
    ];
    let mut failures = Vec::new();
    for (files, args, says) in cases {
        let dir = temp_dir();
        for (name, content) in *files {
            let at = dir.path().join(name);
            match content {
                Fixture(from) => std::fs::copy(fixture(from), at).map(drop).unwrap(),
                Text(text) => std::fs::write(at, text).unwrap(),
            }
        }
        let before = snapshot(dir.path());
        let (status, _, stderr) = run_bounded(args, dir.path(), PATIENCE);
        let kept = snapshot(dir.path()) == before;
        if status.code() != Some(2) || !stderr.starts_with(says) || !kept {
            failures.push(format!(
                "`pagecurl {}`: exit {:?}, files kept: {kept}\n  stderr: {stderr}  expected: {says}",
                args.join(" "),
                status.code(),
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn an_input_hard_linked_at_the_outputs_name_is_the_same_file() {
    let dir = temp_dir();
    std::fs::copy(fixture("front.png"), dir.path().join("scan.png")).unwrap();
    std::fs::hard_link(dir.path().join("scan.png"), dir.path().join("other.png")).unwrap();
    let (status, _, stderr) = run_bounded(
        &["preview", "-o", "other.png", "--front", "scan.png"],
        dir.path(),
        PATIENCE,
    );
    assert_eq!(status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--output: other.png is an input, read as the front image (scan.png, the same file)"),
        "{stderr}"
    );
}

#[test]
fn a_companion_replaces_a_regular_file_of_its_name_that_is_not_an_input() {
    // The documented rule: the names a command writes are its own, as the output's is.
    let dir = inputs();
    std::fs::write(dir.path().join("page_front.png"), "the user's own file").unwrap();
    let (status, _, stderr) = run_bounded(
        &["export", "-o", "page.gltf", "--front", "front.png", "-q"],
        dir.path(),
        PATIENCE,
    );
    assert_eq!(status.code(), Some(0), "{stderr}");
    assert_eq!(
        std::fs::read(dir.path().join("page_front.png")).unwrap(),
        std::fs::read(fixture("front.png")).unwrap()
    );
}

#[test]
fn a_fifo_that_takes_a_name_while_the_export_runs_is_not_replaced() {
    // Checked before any work, and again the instant before the set goes in: here a FIFO takes
    // the name of a frame already written, after every check before the commit.
    let dir = temp_dir();
    let path = dir.path().join("page.obj");
    let squatter = dir.path().join("page_0002.obj");
    let squat = |done: u64, total: u64| {
        if done == total {
            mkfifo(&squatter);
        }
    };
    let control = pagecurl::Control {
        progress: Some(&squat),
        cancel: None,
    };
    let e = pagecurl::export_with(&path, &common::small(3), &control).unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("page_0002.obj") && message.contains("it is a FIFO, not a regular file"),
        "{message}"
    );
    assert!(Special::Fifo.is_at(&squatter), "the FIFO was replaced");
    assert_eq!(
        listing(dir.path()),
        ["page_0002.obj".to_string()].into_iter().collect(),
        "nothing else is left"
    );
}
