//! The colours of the paper and the book, in one place, linear RGB(A): what the files'
//! materials say (glTF `baseColorFactor`, OBJ `Kd`) and what the pictures paint.
//!
//! The pictures ([`crate::preview`], the book's picture) paint plain paper and its rim in
//! shades of their own, darker than the materials'; the covers in the materials' colours.

use crate::model::mesh::Part;
use glam::Vec3;

/// Off-white paper (sRGB about 245, 241, 232).
pub(crate) const PAPER: [f32; 4] = [0.913, 0.879, 0.807, 1.0];
/// The edge of a thick page, a shade darker than its faces.
pub(crate) const RIM: [f32; 4] = [0.80, 0.77, 0.70, 1.0];
/// Under a printed image the paper is white, so that the image shows as it is.
pub(crate) const PRINTED: [f32; 4] = [1.0; 4];
/// Hard boards' cloth.
pub(crate) const CLOTH: [f32; 4] = [0.05, 0.09, 0.2, 1.0];
/// Soft covers' card.
pub(crate) const CARD: [f32; 4] = [0.85, 0.82, 0.74, 1.0];

/// The colour of a part of the page: white under a printed image, off-white paper otherwise,
/// its rim a shade darker.
#[must_use]
pub(crate) fn part_color(part: Part, printed: bool) -> [f32; 4] {
    match (part, printed) {
        (_, true) => PRINTED,
        (Part::Rim, false) => RIM,
        _ => PAPER,
    }
}

/// The covers' colour: cloth for hard boards (`hard`), card for soft covers.
#[must_use]
pub(crate) fn cover(hard: bool) -> [f32; 4] {
    if hard { CLOTH } else { CARD }
}

/// The colour of the covers' edges: the cloth for hard boards, a page's rim for soft card.
#[must_use]
pub(crate) fn cover_edge(hard: bool) -> [f32; 4] {
    if hard { CLOTH } else { RIM }
}

/// A colour's red, green and blue.
#[must_use]
pub(crate) fn rgb(c: [f32; 4]) -> Vec3 {
    Vec3::new(c[0], c[1], c[2])
}

/// Plain paper, as pictures paint it.
pub(crate) const PICTURE_PAPER: Vec3 = Vec3::new(0.86, 0.83, 0.76);
/// A page's rim, as pictures paint it.
pub(crate) const PICTURE_RIM: Vec3 = Vec3::new(0.62, 0.58, 0.50);
/// What a picture's scene stands on: the resting pages under a turning page, the table
/// under a book.
pub(crate) const GROUND: Vec3 = Vec3::new(0.30, 0.31, 0.33);
/// A picture's background, from its top to its bottom.
pub(crate) const SKY: (Vec3, Vec3) = (Vec3::new(0.80, 0.82, 0.86), Vec3::new(0.55, 0.57, 0.62));
