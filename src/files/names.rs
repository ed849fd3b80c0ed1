//! The names outputs take (companion files, frame labels) and the checks made on their
//! destinations before any work is done: the folder exists and is writable, the name is no
//! folder and fits the file system, and it is text the files written can refer to.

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

/// Refuses an output file name that is an existing folder.
fn refuse_folder(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::option(
            Opt::Output,
            format!("{} is a folder, not a file", path.display()),
        ));
    }
    Ok(())
}

/// Checks that a file can be written at `path`: it is not a folder, and the file system
/// takes its name (not too long, for one).
pub(crate) fn check_destination(path: &Path) -> Result<()> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(Error::option(
            Opt::Output,
            format!("{} is a folder, not a file", path.display()),
        )),
        Ok(_) => Ok(()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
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

/// [`check_destination`] for every file an export is about to write, before it does any work.
pub(crate) fn check_destinations<'a>(paths: impl IntoIterator<Item = &'a Path>) -> Result<()> {
    paths.into_iter().try_for_each(check_destination)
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
