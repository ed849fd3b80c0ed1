//! Opening the files pagecurl reads, and showing what came from them.
//!
//! Every file pagecurl reads (the images printed on a page, keyframe files, and everything
//! `inspect` reads) is opened here, the same way:
//!
//! - **without blocking**: on Unix with `O_NONBLOCK`, so that opening a FIFO nobody writes to
//!   returns at once (it is then refused, below) instead of waiting for a writer forever;
//! - **as a regular file only**: the opened handle is checked (`fstat`), so a FIFO, a device
//!   such as `/dev/zero` or `/dev/null`, a folder or a socket is refused with a message that
//!   says what it is ("it is a FIFO, not a regular file");
//! - **with a size limit that fits its kind** (the limits are in [`crate::limits`]):
//!   the length of the opened file is compared with the limit before anything is read, and a
//!   file that grows while it is read is cut off at the limit and refused.
//!
//! Errors follow one rule, whatever the file: a file that does not exist, is not a regular
//! file, or is too large is an invalid input ([`Error::InvalidInput`]); a file that exists but
//! cannot be opened or read (no permission, a failing disk) is an I/O error ([`Error::Io`]).
//!
//! Text that came from a file (names, tags, field names, paths) goes through [`printable`]
//! before it reaches a terminal.

use crate::limits;
use crate::{Error, Result};
use std::borrow::Cow;
use std::fs::File;
use std::io::{self, Read as _, Seek as _};
use std::path::Path;

/// The kinds of file pagecurl reads; each has its own size limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// A PNG or JPEG printed on the page ([`limits::IMAGE_MAX_BYTES`]).
    Image,
    /// A TOML or JSON keyframe file ([`limits::KEYFRAMES_MAX_BYTES`]).
    Keyframes,
    /// A book file, TOML ([`limits::KEYFRAMES_MAX_BYTES`], as a keyframe file).
    BookFile,
    /// A `.glb`, or a file `inspect` has yet to tell the kind of
    /// ([`limits::INSPECT_GLB_MAX_BYTES`]).
    Glb,
    /// glTF JSON: a `.gltf` ([`limits::INSPECT_JSON_MAX_BYTES`]).
    GltfJson,
    /// A glTF buffer in a file of its own ([`limits::INSPECT_BUFFERS_MAX_BYTES`]).
    Buffer,
    /// An OBJ file: a frame of a sequence, or a point cache's base
    /// ([`limits::INSPECT_OBJ_MAX_BYTES`]).
    Obj,
    /// An OBJ sequence's JSON sidecar ([`limits::INSPECT_SIDECAR_MAX_BYTES`]).
    Sidecar,
    /// A PC2 or MDD point cache, read as a stream ([`limits::INSPECT_CACHE_MAX_BYTES`]).
    PointCache,
}

impl Kind {
    /// The most bytes a file of this kind may have.
    pub(crate) fn limit(self) -> u64 {
        match self {
            Kind::Image => limits::IMAGE_MAX_BYTES,
            Kind::Keyframes | Kind::BookFile => limits::KEYFRAMES_MAX_BYTES,
            Kind::Glb => limits::INSPECT_GLB_MAX_BYTES,
            Kind::GltfJson => limits::INSPECT_JSON_MAX_BYTES,
            Kind::Buffer => limits::INSPECT_BUFFERS_MAX_BYTES,
            Kind::Obj => limits::INSPECT_OBJ_MAX_BYTES,
            Kind::Sidecar => limits::INSPECT_SIDECAR_MAX_BYTES,
            Kind::PointCache => limits::INSPECT_CACHE_MAX_BYTES,
        }
    }

    /// The kind as the size limit's message names it.
    fn noun(self) -> &'static str {
        match self {
            Kind::Image => "an image",
            Kind::Keyframes => "a keyframe file",
            Kind::BookFile => "a book file",
            Kind::Glb => "a GLB",
            Kind::GltfJson => "glTF JSON",
            Kind::Buffer => "a glTF buffer",
            Kind::Obj => "an OBJ file",
            Kind::Sidecar => "a sidecar",
            Kind::PointCache => "a point cache",
        }
    }
}

/// An opened regular file, its length checked against its kind's limit.
pub(crate) struct Input {
    file: File,
    len: u64,
    kind: Kind,
}

/// Opens `path` as an input of `kind`, as the [module docs](self) say. `what` names the file
/// in messages: "the front image", "a keyframe file", "the file".
pub(crate) fn open(path: &Path, what: &str, kind: Kind) -> Result<Input> {
    let file = match open_nonblocking(path) {
        Ok(file) => file,
        Err(e) => {
            // Some special files refuse to be opened at all (a Unix socket: ENXIO); say what
            // they are rather than what the open said.
            if let Ok(meta) = std::fs::metadata(path)
                && !meta.is_file()
            {
                return Err(not_regular(path, what, &meta));
            }
            return Err(cannot_read(path, what, e));
        }
    };
    let meta = file.metadata().map_err(|e| cannot_read(path, what, e))?;
    if !meta.is_file() {
        return Err(not_regular(path, what, &meta));
    }
    let input = Input {
        file,
        len: meta.len(),
        kind,
    };
    input.check_len(path, what, input.len)?;
    Ok(input)
}

/// Opens and reads the whole of `path`, an input of `kind`.
pub(crate) fn read(path: &Path, what: &str, kind: Kind) -> Result<Vec<u8>> {
    open(path, what, kind)?.read_all(path, what)
}

/// What a file that is not a regular file is, for messages: "a FIFO", "a folder", …
pub(crate) fn describe(meta: &std::fs::Metadata) -> &'static str {
    let kind = meta.file_type();
    if kind.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if kind.is_fifo() {
            return "a FIFO";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    "a special file"
}

impl Input {
    /// The file's length when it was opened, in bytes (at most its kind's limit).
    pub(crate) fn len(&self) -> u64 {
        self.len
    }

    /// Refuses `len` bytes when they are more than the kind allows.
    fn check_len(&self, path: &Path, what: &str, len: u64) -> Result<()> {
        let limit = self.kind.limit();
        if len > limit {
            return Err(Error::InvalidInput {
                path: path.to_owned(),
                message: format!(
                    "cannot read {what}: it has {len} bytes ({}), over the {} limit for {}",
                    limits::human_bytes(len),
                    limits::human_bytes(limit),
                    self.kind.noun()
                ),
            });
        }
        Ok(())
    }

    /// The first bytes of the file (up to `n`), leaving the file where it was opened.
    pub(crate) fn peek(&mut self, path: &Path, what: &str, n: usize) -> Result<Vec<u8>> {
        let mut head = Vec::with_capacity(n);
        (&mut self.file)
            .take(n as u64)
            .read_to_end(&mut head)
            .and_then(|_| self.file.rewind())
            .map_err(|e| cannot_read(path, what, e))?;
        Ok(head)
    }

    /// Reads the whole file, refusing it if it has grown past its kind's limit meanwhile.
    pub(crate) fn read_all(self, path: &Path, what: &str) -> Result<Vec<u8>> {
        let limit = self.kind.limit();
        // The length was checked against the limit, so the capacity is bounded.
        let mut bytes = Vec::with_capacity(usize::try_from(self.len).unwrap_or(0));
        (&self.file)
            .take(limit.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(|e| cannot_read(path, what, e))?;
        self.check_len(path, what, bytes.len() as u64)?;
        Ok(bytes)
    }

    /// Re-checks a kind with a smaller limit than the one the file was opened for (a file
    /// whose kind its first bytes tell).
    pub(crate) fn narrow(mut self, path: &Path, what: &str, kind: Kind) -> Result<Input> {
        self.kind = kind;
        self.check_len(path, what, self.len)?;
        Ok(self)
    }

    /// The opened file, to read as a stream (at most [`Input::len`] bytes are expected).
    pub(crate) fn into_file(self) -> File {
        self.file
    }
}

#[cfg(unix)]
fn open_nonblocking(path: &Path) -> io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt as _;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_nonblocking(path: &Path) -> io::Result<File> {
    File::open(path)
}

/// A file that cannot be opened or read: missing is an invalid input, anything else an I/O
/// error.
fn cannot_read(path: &Path, what: &str, e: io::Error) -> Error {
    if is_missing(&e) {
        Error::InvalidInput {
            path: path.to_owned(),
            message: format!("cannot read {what}: {e}"),
        }
    } else {
        Error::io(path, io::Error::new(e.kind(), format!("cannot read {what}: {e}")))
    }
}

/// How a path a file names leads out of the folder it is taken from ([`outside`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Outside {
    /// An absolute path.
    Absolute,
    /// `..` climbs above the folder.
    Up,
    /// Within the folder by name, but a symbolic link on the way leads out of it.
    Link,
}

/// Whether `name` (a path as a file gives it, taken from the folder `dir`, where it is
/// `file`) leads out of `dir`, and how. A file that does not exist is left to its read to
/// report.
pub(crate) fn outside(dir: &Path, name: &Path, file: &Path) -> Option<Outside> {
    use std::path::Component;
    let mut depth = 0usize;
    for part in name.components() {
        match part {
            Component::Prefix(_) | Component::RootDir => return Some(Outside::Absolute),
            Component::CurDir => {}
            Component::ParentDir => match depth.checked_sub(1) {
                Some(d) => depth = d,
                None => return Some(Outside::Up),
            },
            Component::Normal(_) => depth += 1,
        }
    }
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    match (dir.canonicalize(), file.canonicalize()) {
        (Ok(dir), Ok(target)) if !target.starts_with(&dir) => Some(Outside::Link),
        _ => None,
    }
}

/// Whether `e` says that a path names no file (it, or a folder on the way, does not exist).
pub(crate) fn is_missing(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::NotFound | io::ErrorKind::NotADirectory)
}

fn not_regular(path: &Path, what: &str, meta: &std::fs::Metadata) -> Error {
    Error::InvalidInput {
        path: path.to_owned(),
        message: format!("cannot read {what}: it is {}, not a regular file", describe(meta)),
    }
}

/// `text` with every control character escaped, so that what came from a file (a name, a
/// tag, a path) shows as text on a terminal and cannot move the cursor, change colours,
/// ring the bell or rewrite the title.
///
/// Escaped: the C0 controls (newline and tab included), DEL and the C1 controls, as `\x1b`
/// or `\u{9b}`, and the Unicode bidirectional overrides and isolates (U+202A–U+202E,
/// U+2066–U+2069), which reorder what follows them, as `\u{202e}`. Everything else, other
/// scripts and backslashes included, is unchanged. Escaping twice changes nothing more: an
/// escaped text has no control characters left.
#[must_use]
pub fn printable(text: &str) -> Cow<'_, str> {
    escape_with(text, |c, out| {
        if (c as u32) < 0x80 {
            out.push_str(&format!("\\x{:02x}", c as u32));
        } else {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        }
    })
}

/// JSON text with the characters [`printable`] escapes written as `\uXXXX` escapes, which
/// stand for the same characters in JSON. For JSON that a serialiser wrote: it escapes the
/// C0 controls in strings itself (the newlines left are the layout's), but leaves DEL, the
/// C1 controls and the bidirectional controls raw; outside strings JSON has none of these.
#[must_use]
pub fn printable_json(json: &str) -> Cow<'_, str> {
    escape_with(json, |c, out| {
        if c < '\u{7f}' {
            out.push(c);
        } else {
            out.push_str(&format!("\\u{:04x}", c as u32));
        }
    })
}

/// Whether [`printable`] escapes `c`.
fn is_escaped(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

fn escape_with(text: &str, escape: impl Fn(char, &mut String)) -> Cow<'_, str> {
    if !text.chars().any(is_escaped) {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if is_escaped(c) {
            escape(c, &mut out);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(printable("page_0001.obj"), "page_0001.obj");
        assert_eq!(printable("θ → ρ \\x1b"), "θ → ρ \\x1b");
        assert_eq!(printable("a\u{1b}[31mred\u{7}"), "a\\x1b[31mred\\x07");
        assert_eq!(printable("two\nlines\ttab\u{7f}"), "two\\x0alines\\x09tab\\x7f");
        assert_eq!(printable("c1\u{9b}2J"), "c1\\u{9b}2J");
        assert_eq!(printable("abc\u{202e}fed"), "abc\\u{202e}fed");
        let once = printable("\u{1b}]0;title\u{7}").into_owned();
        assert_eq!(printable(&once), once);
    }

    #[test]
    fn json_escapes_stand_for_the_same_text() {
        let text = "a\u{7f}b\u{9b}c\u{202e}d";
        let json = serde_json::to_string(text).unwrap();
        assert!(
            json.contains('\u{9b}'),
            "serde_json leaves C1 controls raw: {json}"
        );
        let escaped = printable_json(&json);
        assert_eq!(escaped, "\"a\\u007fb\\u009bc\\u202ed\"");
        assert_eq!(serde_json::from_str::<String>(&escaped).unwrap(), text);
    }

    #[test]
    fn special_files_are_refused_as_what_they_are() {
        let dir = tempfile::tempdir().unwrap();
        let e = read(dir.path(), "the file", Kind::Obj).unwrap_err().to_string();
        assert!(e.contains("it is a folder, not a regular file"), "{e}");
        #[cfg(unix)]
        {
            let e = read(Path::new("/dev/zero"), "the file", Kind::Obj)
                .unwrap_err()
                .to_string();
            assert!(e.contains("it is a character device, not a regular file"), "{e}");
        }
        let missing = dir.path().join("missing.png");
        let e = read(&missing, "the front image", Kind::Image).unwrap_err();
        assert!(matches!(e, Error::InvalidInput { .. }), "{e}");
        assert!(e.to_string().contains("cannot read the front image"), "{e}");
    }

    #[test]
    fn a_file_over_its_limit_is_refused_before_it_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.toml");
        let file = File::create(&path).unwrap();
        file.set_len(limits::KEYFRAMES_MAX_BYTES + 1).unwrap();
        let e = read(&path, "a keyframe file", Kind::Keyframes)
            .unwrap_err()
            .to_string();
        assert!(e.contains("over the 1.0 MiB limit for a keyframe file"), "{e}");
        file.set_len(limits::KEYFRAMES_MAX_BYTES).unwrap();
        assert_eq!(
            read(&path, "a keyframe file", Kind::Keyframes).unwrap().len() as u64,
            limits::KEYFRAMES_MAX_BYTES
        );
    }
}
