//! Images printed on the page: read once, checked, and handed to the writers.

use crate::mesh::Part;
use crate::{Error, Options, Result};
use std::path::{Path, PathBuf};

/// A PNG or JPEG image, as read from disk.
pub(crate) struct Image {
    /// The part of the page it is printed on.
    pub(crate) part: Part,
    pub(crate) bytes: Vec<u8>,
    /// `image/png` or `image/jpeg`.
    pub(crate) mime: &'static str,
    /// `png` or `jpg`: the extension of the copy written beside an output.
    pub(crate) extension: &'static str,
}

impl Image {
    /// The file name of this image's copy beside an output named `stem`.
    pub(crate) fn file_name(&self, stem: &str) -> String {
        format!("{stem}_{}.{}", self.part.name(), self.extension)
    }
}

/// The bytes `images` hold together.
pub(crate) fn bytes(images: &[Image]) -> u64 {
    images.iter().map(|i| i.bytes.len() as u64).sum()
}

/// Reads and checks the images `options` name.
pub(crate) fn load(options: &Options) -> Result<Vec<Image>> {
    let mut images = Vec::new();
    for (part, path) in [
        (Part::Front, &options.front_image),
        (Part::Back, &options.back_image),
    ] {
        if let Some(path) = path {
            images.push(read(part, path)?);
        }
    }
    Ok(images)
}

fn read(part: Part, path: &Path) -> Result<Image> {
    let invalid = |message: String| Error::InvalidInput {
        path: PathBuf::from(path),
        message,
    };
    let bytes =
        std::fs::read(path).map_err(|e| invalid(format!("cannot read the {} image: {e}", part.name())))?;
    let (mime, extension) = match imagesize::image_type(&bytes) {
        Ok(imagesize::ImageType::Png) => ("image/png", "png"),
        Ok(imagesize::ImageType::Jpeg) => ("image/jpeg", "jpg"),
        Ok(other) => return Err(invalid(format!("is a {other:?} image; use PNG or JPEG"))),
        Err(_) => return Err(invalid("is not a PNG or JPEG image".into())),
    };
    let size = imagesize::blob_size(&bytes).map_err(|e| invalid(format!("is not a readable image: {e}")))?;
    if size.width == 0 || size.height == 0 {
        return Err(invalid(format!(
            "has no pixels ({} × {})",
            size.width, size.height
        )));
    }
    Ok(Image {
        part,
        bytes,
        mime,
        extension,
    })
}
