//! Images printed on the page: read once, checked by decoding them in full, and handed to the
//! writers as the file's own bytes.
//!
//! An image is accepted only when its decoder reads every pixel of it: a header that claims
//! more than the file holds, a PNG without image data, a truncated or corrupt JPEG are all
//! refused. The sizes are checked before any pixel is decoded: at most
//! [`limits::IMAGE_MAX_SIDE`] pixels a side and [`limits::IMAGE_MAX_PIXELS`] in all (see
//! there for the memory that takes); the file itself at most [`limits::IMAGE_MAX_BYTES`].
//! The decoded pixels are thrown away: what is embedded or copied is the file as it is.

use crate::input::{self, Kind};
use crate::limits;
use crate::model::mesh::Part;
use crate::{Error, Result};
use std::path::Path;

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
    /// The image's pixels as 8-bit RGB rows from the top: (width, height, bytes). The image
    /// was checked when it was read, so this decodes within the same limits.
    pub(crate) fn rgb(&self) -> std::result::Result<(u32, u32, Vec<u8>), String> {
        if self.mime == "image/png" {
            let bad = |e: png::DecodingError| format!("is not a readable PNG image: {e}");
            let mut decoder = png::Decoder::new(std::io::Cursor::new(&self.bytes));
            decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
            let mut reader = decoder.read_info().map_err(bad)?;
            let (width, height) = (reader.info().width, reader.info().height);
            let (color, _) = reader.output_color_type();
            let mut rgb = Vec::with_capacity(3 * width as usize * height as usize);
            while let Some(row) = reader.next_row().map_err(bad)? {
                let row = row.data();
                match color {
                    png::ColorType::Rgb => rgb.extend_from_slice(row),
                    png::ColorType::Rgba => rgb.extend(row.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]])),
                    png::ColorType::Grayscale => rgb.extend(row.iter().flat_map(|&g| [g, g, g])),
                    png::ColorType::GrayscaleAlpha => rgb.extend(row.chunks_exact(2).flat_map(|p| [p[0]; 3])),
                    png::ColorType::Indexed => return Err("has a palette that was not expanded".into()),
                }
            }
            Ok((width, height, rgb))
        } else {
            use zune_jpeg::zune_core::bytestream::ZCursor;
            use zune_jpeg::zune_core::colorspace::ColorSpace;
            use zune_jpeg::zune_core::options::DecoderOptions;
            let bad = |e: zune_jpeg::errors::DecodeErrors| format!("is not a readable JPEG image: {e}");
            let options = DecoderOptions::default().jpeg_set_out_colorspace(ColorSpace::RGB);
            let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(&self.bytes), options);
            let rgb = decoder.decode().map_err(bad)?;
            let info = decoder
                .info()
                .ok_or("is not a readable JPEG image: no frame header")?;
            Ok((u32::from(info.width), u32::from(info.height), rgb))
        }
    }

    /// The file name of this image's copy beside an output named `stem`.
    pub(crate) fn file_name(&self, stem: &str) -> String {
        format!("{stem}_{}.{}", self.part.name(), self.extension)
    }
}

/// The bytes `images` hold together.
pub(crate) fn bytes(images: &[Image]) -> u64 {
    images.iter().map(|i| i.bytes.len() as u64).sum()
}

/// Reads and checks the images printed on the `front` and the `back`, where there are any.
pub(crate) fn load(front: Option<&Path>, back: Option<&Path>) -> Result<Vec<Image>> {
    let mut images = Vec::new();
    for (part, path) in [(Part::Front, front), (Part::Back, back)] {
        if let Some(path) = path {
            images.push(read(part, path)?);
        }
    }
    Ok(images)
}

fn read(part: Part, path: &Path) -> Result<Image> {
    read_as(part, path, &format!("the {} image", part.name()))
}

/// Reads and checks one image printed on `part`, named `what` in messages ("the image of
/// page 3").
pub(crate) fn read_as(part: Part, path: &Path, what: &str) -> Result<Image> {
    let bytes = input::read(path, what, Kind::Image)?;
    let (mime, extension) = check(&bytes).map_err(|message| Error::InvalidInput {
        path: path.to_owned(),
        message,
    })?;
    Ok(Image {
        part,
        bytes,
        mime,
        extension,
    })
}

/// The pixel size of a decodable image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Dimensions {
    width: u32,
    height: u32,
}

/// Checks that `bytes` are a PNG or JPEG image that decodes in full within the limits, and
/// returns its MIME type and file extension; otherwise says what is wrong.
fn check(bytes: &[u8]) -> std::result::Result<(&'static str, &'static str), String> {
    match imagesize::image_type(bytes) {
        Ok(imagesize::ImageType::Png) => decode_png(bytes).map(|_| ("image/png", "png")),
        Ok(imagesize::ImageType::Jpeg) => decode_jpeg(bytes).map(|_| ("image/jpeg", "jpg")),
        Ok(other) => Err(format!("is a {other:?} image; use PNG or JPEG")),
        Err(_) => Err("is not a PNG or JPEG image".into()),
    }
}

/// Refuses sizes over the limits, before any pixel is decoded.
fn check_size(width: u32, height: u32) -> std::result::Result<Dimensions, String> {
    let side = limits::IMAGE_MAX_SIDE;
    if width == 0 || height == 0 {
        return Err(format!("has no pixels ({width} × {height})"));
    }
    if width > side || height > side {
        return Err(format!(
            "is {width} × {height} pixels; images may have at most {side} pixels a side"
        ));
    }
    if u64::from(width) * u64::from(height) > limits::IMAGE_MAX_PIXELS {
        return Err(format!(
            "is {width} × {height} pixels; images may have at most {} pixels (8192 × 8192)",
            limits::IMAGE_MAX_PIXELS
        ));
    }
    Ok(Dimensions { width, height })
}

/// Decodes every row of a PNG, one row at a time, and reads it to its end (`IEND`), checking
/// every chunk's CRC and the image data's checksum.
fn decode_png(bytes: &[u8]) -> std::result::Result<Dimensions, String> {
    let bad = |e: png::DecodingError| format!("is not a readable PNG image: {e}");
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let header = decoder.read_header_info().map_err(bad)?;
    let size = check_size(header.width, header.height)?;
    // Allocations of the decoder itself (a row, the text chunks): far below the image.
    decoder.set_limits(png::Limits { bytes: 64 << 20 });
    let mut reader = decoder.read_info().map_err(bad)?;
    while reader.next_row().map_err(bad)?.is_some() {}
    reader.finish().map_err(bad)?;
    Ok(size)
}

/// Decodes a JPEG in full, strictly: a truncated or corrupt stream is an error, not grey
/// pixels.
fn decode_jpeg(bytes: &[u8]) -> std::result::Result<Dimensions, String> {
    use zune_jpeg::zune_core::bytestream::ZCursor;
    use zune_jpeg::zune_core::options::DecoderOptions;
    let bad = |e: zune_jpeg::errors::DecodeErrors| format!("is not a readable JPEG image: {e}");
    let side = limits::IMAGE_MAX_SIDE as usize;
    let options = DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(side)
        .set_max_height(side);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    decoder.decode_headers().map_err(bad)?;
    let info = decoder
        .info()
        .ok_or("is not a readable JPEG image: no frame header")?;
    let size = check_size(u32::from(info.width), u32::from(info.height))?;
    decoder.decode().map_err(bad)?;
    Ok(size)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64*: seeded, to pick mutations.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }

        fn below(&mut self, n: usize) -> usize {
            (self.next() % n.max(1) as u64) as usize
        }
    }

    /// Sizes that break assumptions when they replace a 32-bit word (a PNG's width or
    /// height, a chunk's length) or, as 16 bits, a JPEG's.
    const NASTY: &[u32] = &[
        0,
        1,
        2,
        95,
        96,
        16_384,
        16_385,
        65_535,
        100_000,
        0x7fff_ffff,
        0xffff_ffff,
    ];

    fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) {
        for _ in 0..1 + rng.below(3) {
            let len = bytes.len();
            match rng.below(5) {
                0 => {
                    let i = rng.below(len);
                    if let Some(b) = bytes.get_mut(i) {
                        *b ^= 1 << rng.below(8);
                    }
                }
                1 => bytes.truncate(rng.below(len + 1)),
                2 => {
                    let at = rng.below(len + 1);
                    let end = (at + 1 + rng.below(64)).min(len);
                    if at < end {
                        bytes.drain(at..end);
                    }
                }
                3 => {
                    let at = rng.below(len + 1);
                    let insert: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
                    bytes.splice(at..at, insert);
                }
                _ => {
                    // A nasty size over a header word, mostly in the first bytes.
                    let at = rng.below(len.min(200));
                    let word = NASTY[rng.below(NASTY.len())];
                    let word = if rng.below(2) == 0 {
                        word.to_be_bytes().to_vec()
                    } else {
                        (word as u16).to_be_bytes().to_vec()
                    };
                    for (k, b) in word.into_iter().enumerate() {
                        if let Some(slot) = bytes.get_mut(at + k) {
                            *slot = b;
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_fixtures_decode_in_full() {
        let front = include_bytes!("../../fixtures/front.png");
        let back = include_bytes!("../../fixtures/back.jpg");
        assert_eq!(check(front), Ok(("image/png", "png")));
        assert_eq!(check(back), Ok(("image/jpeg", "jpg")));
        assert_eq!(
            decode_png(front),
            Ok(Dimensions {
                width: 64,
                height: 96
            })
        );
        assert_eq!(
            decode_jpeg(back),
            Ok(Dimensions {
                width: 64,
                height: 96
            })
        );
    }

    #[test]
    fn sizes_over_the_limits_are_refused_before_decoding() {
        assert!(check_size(16_384, 4096).is_ok());
        assert!(
            check_size(16_385, 1)
                .unwrap_err()
                .contains("at most 16384 pixels a side")
        );
        assert!(
            check_size(8193, 8192)
                .unwrap_err()
                .contains("at most 67108864 pixels")
        );
        assert!(check_size(0, 5).unwrap_err().contains("has no pixels"));
    }

    /// Mutated PNGs and JPEGs never panic the check, and every one it accepts decodes in
    /// full with another decoder (the `image` crate), to the same size.
    #[test]
    fn mutated_images_never_panic_and_are_accepted_only_when_they_decode() {
        const ROUNDS: usize = 3000;
        let seeds: [&[u8]; 2] = [
            include_bytes!("../../fixtures/front.png"),
            include_bytes!("../../fixtures/back.jpg"),
        ];
        let mut rng = Rng(0x5eed_1a6e);
        let (mut accepted, mut refused) = (0, 0);
        for round in 0..ROUNDS {
            let mut bytes = seeds[round % seeds.len()].to_vec();
            mutate(&mut rng, &mut bytes);
            let ours = match imagesize::image_type(&bytes) {
                Ok(imagesize::ImageType::Png) => decode_png(&bytes),
                Ok(imagesize::ImageType::Jpeg) => decode_jpeg(&bytes),
                _ => {
                    assert!(check(&bytes).is_err(), "round {round}: accepted a non-image");
                    refused += 1;
                    continue;
                }
            };
            match ours {
                Ok(size) => {
                    accepted += 1;
                    let theirs = image::load_from_memory(&bytes)
                        .unwrap_or_else(|e| panic!("round {round}: accepted, but the image crate says {e}"));
                    assert_eq!(
                        (theirs.width(), theirs.height()),
                        (size.width, size.height),
                        "round {round}"
                    );
                }
                Err(_) => refused += 1,
            }
        }
        // Both outcomes are exercised.
        assert!(
            accepted > ROUNDS / 20 && refused > ROUNDS / 4,
            "{accepted} accepted, {refused} refused"
        );
    }
}
