//! The pages of a book from a folder: its PNG and JPEG files in natural order, so that
//! `2.png` comes before `10.png`.

use crate::{Error, Result};
use std::cmp::Ordering;
use std::path::{Path, PathBuf};

/// Compares two names as people sort them: runs of digits by their value (`2` before `10`,
/// and `02` beside `2`), everything else letter by letter ignoring case; names that differ
/// only in leading zeros or case keep a fixed order (fewer zeros, then upper case, first).
#[must_use]
pub fn natural_order(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a, b);
    while !x.is_empty() && !y.is_empty() {
        let (run_x, rest_x) = split_run(x);
        let (run_y, rest_y) = split_run(y);
        let digits = |s: &str| s.starts_with(|c: char| c.is_ascii_digit());
        let order = match (digits(run_x), digits(run_y)) {
            (true, true) => {
                let (vx, vy) = (run_x.trim_start_matches('0'), run_y.trim_start_matches('0'));
                vx.len().cmp(&vy.len()).then_with(|| vx.cmp(vy))
            }
            _ => run_x.to_lowercase().cmp(&run_y.to_lowercase()),
        };
        if order != Ordering::Equal {
            return order;
        }
        (x, y) = (rest_x, rest_y);
    }
    x.len()
        .cmp(&y.len())
        .then_with(|| a.len().cmp(&b.len()))
        .then_with(|| a.cmp(b))
}

/// The first run of `s`: its leading digits, or everything up to the next digit.
fn split_run(s: &str) -> (&str, &str) {
    let digit = s.starts_with(|c: char| c.is_ascii_digit());
    let end = s.find(|c: char| c.is_ascii_digit() != digit).unwrap_or(s.len());
    s.split_at(end)
}

/// Whether `path` names a PNG or JPEG by its extension (any case).
fn is_image_name(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ["png", "jpg", "jpeg"].contains(&e.to_ascii_lowercase().as_str()))
}

/// The page images `paths` give, in order: each image as it is, each folder's images in
/// their order ([`images_in`]).
///
/// Errors: as [`images_in`], for a folder.
pub fn images_and_folders(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut images = Vec::new();
    for path in paths {
        if path.is_dir() {
            images.extend(images_in(path)?);
        } else {
            images.push(path.clone());
        }
    }
    Ok(images)
}

/// The PNG and JPEG files of `folder` (by their extension; hidden files and sub-folders left
/// out, and anything else with such a name kept, to be refused when read if it is not a
/// regular file), in [`natural_order`] of their names (names that are not UTF-8 and read
/// alike in it, in the order of their bytes): a book's pages, page 1 first.
///
/// Errors: [`Error::InvalidInput`] when `folder` is missing or holds no image,
/// [`Error::Io`] when it cannot be read.
pub fn images_in(folder: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(folder).map_err(|e| {
        if crate::input::is_missing(&e) {
            Error::InvalidInput {
                path: folder.to_owned(),
                message: format!("cannot read the folder of pages: {e}"),
            }
        } else {
            Error::io(folder, e)
        }
    })?;
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(folder, e))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        // Sub-folders are left out; anything else with an image's name is a page, so that a
        // FIFO or a device named 3.png is refused when it is read (it is a FIFO, not a
        // regular file) rather than quietly moving every later page up by one.
        let is_dir = entry.file_type().map_err(|e| Error::io(&path, e))?.is_dir()
            || std::fs::metadata(&path).is_ok_and(|m| m.is_dir());
        if !name.starts_with('.') && !is_dir && is_image_name(&path) {
            names.push((name, path));
        }
    }
    if names.is_empty() {
        return Err(Error::InvalidInput {
            path: folder.to_owned(),
            message: "holds no PNG or JPEG image (.png, .jpg, .jpeg) to make pages of".into(),
        });
    }
    // Names that are not UTF-8 can read alike (each bad byte shown as U+FFFD): they then
    // keep the order of their bytes, so the pages never follow how the folder lists them.
    names.sort_by(|a, b| natural_order(&a.0, &b.0).then_with(|| a.1.as_os_str().cmp(b.1.as_os_str())));
    Ok(names.into_iter().map(|(_, p)| p).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_sort_by_value_and_words_ignore_case() {
        let mut names = vec![
            "10.png",
            "2.png",
            "1.png",
            "page-11.jpg",
            "Page-3.png",
            "page-20.png",
            "b.png",
            "A.png",
            "01.png",
        ];
        names.sort_by(|a, b| natural_order(a, b));
        assert_eq!(
            names,
            [
                "1.png",
                "01.png",
                "2.png",
                "10.png",
                "A.png",
                "b.png",
                "Page-3.png",
                "page-11.jpg",
                "page-20.png"
            ]
        );
    }

    #[test]
    fn the_order_is_total_and_consistent() {
        let names = [
            "a", "A", "a1", "a01", "a001b", "a1b", "", "1", "x9y10", "x10y9", "x9y9",
        ];
        for a in names {
            assert_eq!(natural_order(a, a), Ordering::Equal);
            for b in names {
                assert_eq!(natural_order(a, b), natural_order(b, a).reverse(), "{a} {b}");
                if a != b {
                    assert_ne!(natural_order(a, b), Ordering::Equal, "{a} {b}");
                }
            }
        }
    }

    #[cfg(unix)]
    #[test]
    fn names_that_are_not_utf8_keep_the_order_of_their_bytes() {
        use std::os::unix::ffi::OsStrExt as _;
        let dir = tempfile::tempdir().unwrap();
        // Eight names that read alike (`\u{fffd}.png`) once their bad byte is replaced, made
        // out of order: the folder lists them in an order of its own.
        let firsts = [0xff_u8, 0x80, 0xfe, 0x81, 0xc0, 0xf8, 0x9f, 0xa0];
        for b in firsts {
            let name = [b, b'.', b'p', b'n', b'g'];
            std::fs::write(dir.path().join(std::ffi::OsStr::from_bytes(&name)), b"").unwrap();
        }
        let got: Vec<u8> = (images_in(dir.path()).unwrap().iter())
            .map(|p| p.file_name().unwrap().as_bytes()[0])
            .collect();
        let mut want = firsts.to_vec();
        want.sort_unstable();
        assert_eq!(got, want);
    }
}
