//! The names outputs take (companion files, frame labels) and the checks made on their
//! destinations before any work is done: the folder exists and is writable, the name holds
//! nothing but a regular file (no device, FIFO, socket or folder), is none of the command's
//! inputs, fits the file system, and is text the files written can refer to.

use crate::format::Format;
use crate::{Error, Opt, Result};
use std::io;
use std::path::{Path, PathBuf};

/// Checks the folder an output goes to: that it exists and that a file can be created in it,
/// and that `path` is not itself a folder; before any work is done.
pub(crate) fn check_destination_dir(path: &Path) -> Result<()> {
    refuse_folder(path)?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(Error::OutputFolder {
                path: dir,
                reason: "is not a folder".into(),
            });
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(Error::OutputFolder {
                path: dir,
                reason: "does not exist".into(),
            });
        }
        Err(e) => return Err(Error::io(&dir, e)),
    }
    // An unnamed file that vanishes on close: proves the folder is writable.
    if let Err(e) = tempfile::tempfile_in(&dir) {
        return Err(Error::OutputFolder {
            path: dir,
            reason: format!("is not writable: {e}"),
        });
    }
    Ok(())
}

/// Refuses an output name that holds something an output may not replace ([`unfit`]).
fn refuse_folder(path: &Path) -> Result<()> {
    match unfit(path) {
        Ok(Some(what)) => Err(Error::option(Opt::Output, format!("{} {what}", path.display()))),
        // Said by the checks after this one, with the folder's.
        Ok(None) | Err(_) => Ok(()),
    }
}

/// What is at `path`, said as "is a FIFO, not a regular file", when an output may not
/// replace it: an output replaces a regular file or takes a free name, and nothing else (a
/// device, a FIFO, a socket, a folder, or a symbolic link to any of these). A symbolic link to
/// a regular file, or to nothing, is itself replaced (what it points at is left alone). Looks
/// at the name only: nothing is opened, so a FIFO cannot make it wait.
pub(crate) fn unfit(path: &Path) -> io::Result<Option<String>> {
    let entry = match std::fs::symlink_metadata(path) {
        Ok(entry) => entry,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    let kind = entry.file_type();
    if kind.is_symlink() {
        return match std::fs::metadata(path) {
            Ok(target) if target.is_file() => Ok(None),
            Ok(target) => Ok(Some(format!(
                "is a symbolic link to {}, not a regular file",
                super::input::describe(&target)
            ))),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(e),
        };
    }
    Ok(if kind.is_dir() {
        Some("is a folder, not a file".into())
    } else if kind.is_file() {
        None
    } else {
        Some(format!(
            "is {}, not a regular file",
            super::input::describe(&entry)
        ))
    })
}

/// Checks that a file can be written at `path`: nothing is there that an output may not
/// replace ([`unfit`]), and the file system takes its name (not too long, for one).
pub(crate) fn check_destination(path: &Path) -> Result<()> {
    match unfit(path) {
        Ok(None) => Ok(()),
        Ok(Some(what)) => Err(Error::option(Opt::Output, format!("{} {what}", path.display()))),
        Err(e) => Err(Error::option(
            Opt::Output,
            format!(
                "cannot write {}: {e} (its name is {} bytes)",
                path.display(),
                path.file_name().map_or(0, |n| n.len())
            ),
        )),
    }
}

/// A file a command reads, and what it is read as ("the front image", "the image of page
/// 2"): no file the command writes may take its place.
pub(crate) struct Input {
    pub(crate) path: PathBuf,
    pub(crate) role: String,
}

impl Input {
    pub(crate) fn new(path: &Path, role: impl Into<String>) -> Input {
        Input {
            path: path.to_owned(),
            role: role.into(),
        }
    }
}

/// Checks every file an output at `output` writes (`files`: the output and its companions,
/// in the order they are put in place), before any work: each is a name [`check_destination`]
/// takes, and none is one of the command's `inputs`, whatever its spelling (the same file:
/// the same device and inode, or, where there are none, the same canonical path), nor a
/// link to one. The error names the first such file and the input it is.
pub(crate) fn check_outputs(output: &Path, files: &[PathBuf], inputs: &[Input]) -> Result<()> {
    for file in files {
        check_destination(file)?;
        let Some(input) = inputs.iter().find(|i| same_file(file, &i.path)) else {
            continue;
        };
        let same = if file.as_os_str() == input.path.as_os_str() {
            String::new()
        } else {
            format!(" ({}, the same file)", input.path.display())
        };
        let role = &input.role;
        let what = if file == output {
            format!("{} is an input, read as {role}{same}", output.display())
        } else {
            let name = file.file_name().unwrap_or(file.as_os_str());
            format!(
                "{} writes {} beside it, which is an input, read as {role}{same}",
                output.display(),
                Path::new(name).display()
            )
        };
        return Err(Error::option(
            Opt::Output,
            format!("{what}; give the output another name"),
        ));
    }
    Ok(())
}

/// Whether writing `output` would replace the file `input` reads, or a link to it.
fn same_file(output: &Path, input: &Path) -> bool {
    let Ok(read) = std::fs::metadata(input) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt as _;
        let id = |m: &std::fs::Metadata| (m.dev(), m.ino());
        let entry = std::fs::symlink_metadata(output);
        let target = std::fs::metadata(output);
        [entry, target].iter().flatten().any(|m| id(m) == id(&read))
    }
    #[cfg(not(unix))]
    {
        let _ = read;
        match (std::fs::canonicalize(output), std::fs::canonicalize(input)) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        }
    }
}

/// Checks the output's file name: it is written into the files themselves (URIs, `mtllib`,
/// `map_Kd`, the sidecar's file list), so it must be UTF-8 (two names that differ only in
/// bytes that are not would otherwise name the same companion files), and for the OBJ-based
/// formats it must not hold what OBJ and MTL syntax cannot (see [`obj_name_problem`]).
pub(crate) fn check_output_name(path: &Path, format: Format) -> Result<()> {
    let Some(name) = path.file_name() else {
        return Ok(());
    };
    let Some(name) = name.to_str() else {
        return Err(Error::option(
            Opt::Output,
            format!(
                "the file name {name:?} is not valid UTF-8; pagecurl writes the name into the files it names, so it must be UTF-8 text"
            ),
        ));
    };
    if matches!(format, Format::Obj | Format::Pc2 | Format::Mdd)
        && let Some(problem) = obj_name_problem(name)
    {
        return Err(Error::option(
            Opt::Output,
            format!(
                "the file name {name:?} holds {problem}, which OBJ and MTL files cannot refer to ('#' starts a comment in them, and white space or a control character ends a file name); rename the output"
            ),
        ));
    }
    Ok(())
}

/// What in `name` OBJ and MTL syntax cannot hold, described: '#' (a comment), white space
/// (a separator) and control characters (line breaks among them).
fn obj_name_problem(name: &str) -> Option<String> {
    let c = name
        .chars()
        .find(|c| *c == '#' || c.is_whitespace() || c.is_control())?;
    Some(match c {
        '#' => "'#'".to_string(),
        ' ' => "a space".to_string(),
        c if c.is_control() => format!("U+{:04X} (a control character)", u32::from(c)),
        c => format!("U+{:04X} (white space)", u32::from(c)),
    })
}

/// `stem` of an output path, as a UTF-8 string where possible.
pub(crate) fn file_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "page".into())
}

/// Zero-padded 1-based frame labels: at least four digits, more when there are more frames.
pub(crate) fn frame_label(index: usize, frames: usize) -> String {
    let width = frames.to_string().len().max(4);
    format!("{:0width$}", index + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_labels_pad_to_four_digits_or_more() {
        assert_eq!(frame_label(0, 31), "0001");
        assert_eq!(frame_label(9999, 10_000), "10000");
        assert_eq!(frame_label(41, 10_000), "00042");
    }
}
