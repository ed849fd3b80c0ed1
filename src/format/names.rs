//! The names glTF assets give their objects, which scripts find them by and the inspector
//! reads: the writers take every name from here, and the inspector parses them here.
//!
//! Labels are 1-based and zero-padded to at least four digits, more when there are more
//! ([`frame_label`]).
//!
//! Materials are named by their look, so that two assets imported into one project (Godot,
//! Unity and Unreal import materials by name) never take each other's: plain paper `paper
//! front`, `paper back`, `paper rim` (the same look in every asset); a print's material its
//! name and its image's fingerprint ([`printed_material`]: `paper front 3fa2c91e`); the
//! covers `cloth cover` or `card cover` and their edges `… edge`.
//!
//! A page's turn: scene `book`, node and mesh `page`, clip `turn`; materials `paper front`,
//! `paper back`, `paper rim`; a print's image and texture `page front` (`page back`); the
//! morph targets `key_0002` … (key 1 is the base shape), in `mesh.extras.targetNames`.
//!
//! A book: scene `book scene`, root node `book` (a scene and a node of one name are one
//! name too many for Godot, which renames the node `book 2`), node `text block` holding a pivot `leaf_0001` …
//! per leaf, each with a child `sheet_0001` … whose children `sheet_0001 front`, `sheet_0001
//! back` and `sheet_0001 rim` show the leaf's parts; `back cover`, `spine hinge` with
//! `spine`, and `front cover hinge` with `front cover`. Clips `turn_0001` … and `back_0001`
//! …, `open`, `close`, `riffle`. Meshes `leaf front` (`back`, `rim`: a plain part, shared by
//! every leaf), `leaf_0001 front` (a printed side's own), `back cover`, `spine`, `front
//! cover`. Materials `paper front` … (plain paper), `page_0001 3fa2c91e` … (a printed page; its
//! image and texture `page_0001`), `cloth cover`, `cloth cover edge` (or `card …`), and a
//! printed cover's own (`front cover 3fa2c91e`, its image and texture `front_cover`). The leaf's targets are named as a page's.

use crate::files::names::frame_label;
use crate::model::mesh::Part;

/// The scene of a page's asset, and a book's root node.
pub(crate) const SCENE: &str = "book";
/// A book's scene: not its root node's name, which an importer that names a scene's root
/// after the scene (Godot) would otherwise rename.
pub(crate) const BOOK_SCENE: &str = "book scene";
/// A page's node and mesh.
pub(crate) const PAGE: &str = "page";
/// A page's one clip.
pub(crate) const PAGE_CLIP: &str = "turn";
/// The prefix of a basis target's name (`basis_01`, `basis_01_neg`, …): a direction of the
/// keys' shapes rather than one key.
pub(crate) const BASIS: &str = "basis_";
/// The book's node at the axle, holding the leaves' pivots.
pub(crate) const TEXT_BLOCK: &str = "text block";
/// The covers' plain material: `cloth cover` for hard boards, `card cover` for soft card
/// (two looks, two names).
pub(crate) fn cover(hard: bool) -> &'static str {
    if hard { "cloth cover" } else { "card cover" }
}

/// The material of the covers' edges: `cloth cover edge`, `card cover edge`.
pub(crate) fn cover_edge(hard: bool) -> &'static str {
    if hard {
        "cloth cover edge"
    } else {
        "card cover edge"
    }
}
/// The back cover's node and mesh.
pub(crate) const BACK_COVER: &str = "back cover";
/// The front cover's node and mesh.
pub(crate) const FRONT_COVER: &str = "front cover";
/// The node the front cover turns about, and its child's hinge.
pub(crate) const FRONT_COVER_HINGE: &str = "front cover hinge";
/// The spine's node and mesh.
pub(crate) const SPINE: &str = "spine";
/// The node the spine turns about.
pub(crate) const SPINE_HINGE: &str = "spine hinge";
/// The clip that opens the cover.
pub(crate) const OPEN: &str = "open";
/// The clip that closes it.
pub(crate) const CLOSE: &str = "close";
/// The clip that flips through leaves.
pub(crate) const RIFFLE: &str = "riffle";

/// Where a book's sheet nodes' names start: `sheet_` and the leaf's label.
const SHEET: &str = "sheet_";
/// A turn's clip: `turn_` and the leaf's label.
const TURN: &str = "turn";
/// A turn back's clip: `back_` and the leaf's label.
const BACK: &str = "back";

/// Plain paper's material on `part`: `paper front`.
pub(crate) fn paper(part: Part) -> String {
    format!("paper {}", part.name())
}

/// The material of a print named `name` whose image file holds `bytes`: the name and the
/// image's fingerprint, `paper front 3fa2c91e`. Engines that import materials by name
/// (Godot, Unity, Unreal) then never give one file's print to another's: a material's name
/// is the same only when its look is (plain paper, a cover's cloth, or the same image).
pub(crate) fn printed_material(name: &str, bytes: &[u8]) -> String {
    format!("{name} {:08x}", fingerprint(bytes))
}

/// FNV-1a over `bytes`, 32 bits: a short name for an image's content (not a check of it).
fn fingerprint(bytes: &[u8]) -> u32 {
    bytes.iter().fold(0x811c_9dc5_u32, |h, &b| {
        (h ^ u32::from(b)).wrapping_mul(0x0100_0193)
    })
}

/// A page's print on `part`, its image and texture: `page front`.
pub(crate) fn page_print(part: Part) -> String {
    format!("page {}", part.name())
}

/// The names of `targets` morph targets among `keys` keys whose first is the base shape
/// (target k is key k + 1): `key_0002` ….
pub(crate) fn target_names(targets: usize, keys: usize) -> Vec<String> {
    (1..=targets)
        .map(|k| format!("key_{}", frame_label(k, keys)))
        .collect()
}

/// Leaf `i`'s (1-based) pivot of `leaves`: `leaf_0001`.
pub(crate) fn leaf(i: usize, leaves: usize) -> String {
    format!("leaf_{}", frame_label(i - 1, leaves))
}

/// Leaf `i`'s sheet node: `sheet_0001`.
pub(crate) fn sheet(i: usize, leaves: usize) -> String {
    format!("{SHEET}{}", frame_label(i - 1, leaves))
}

/// The node showing `part` of the sheet named `sheet`: `sheet_0001 front`.
pub(crate) fn sheet_part(sheet: &str, part: Part) -> String {
    format!("{sheet} {}", part.name())
}

/// The leaf's number if `name` is a sheet node's (`sheet_` and digits).
pub(crate) fn sheet_number(name: &str) -> Option<u64> {
    number(name.strip_prefix(SHEET)?)
}

/// The mesh every plain leaf shows `part` with: `leaf front`.
pub(crate) fn plain_leaf(part: Part) -> String {
    format!("leaf {}", part.name())
}

/// A printed side's own mesh of leaf `i`: `leaf_0001 front`.
pub(crate) fn printed_leaf(i: usize, leaves: usize, part: Part) -> String {
    format!("{} {}", leaf(i, leaves), part.name())
}

/// Printed page `p` (1-based) of `pages`, its material, image and texture: `page_0001`.
pub(crate) fn printed_page(p: usize, pages: usize) -> String {
    format!("page_{}", frame_label(p - 1, pages))
}

/// A printed cover's image and texture, from its material's name (`front cover`):
/// `front_cover`.
pub(crate) fn cover_print(cover: &str) -> String {
    cover.replace(' ', "_")
}

/// Leaf `i`'s turn: `turn_0001`.
pub(crate) fn turn(i: usize, leaves: usize) -> String {
    format!("{TURN}_{}", frame_label(i - 1, leaves))
}

/// Leaf `i`'s turn back: `back_0001`.
pub(crate) fn back(i: usize, leaves: usize) -> String {
    format!("{BACK}_{}", frame_label(i - 1, leaves))
}

/// The clip's leaf if it is named `turn_K` or `back_K`, and whether it turns back.
pub(crate) fn turn_number(name: &str) -> Option<(u64, bool)> {
    let (kind, label) = name.split_once('_')?;
    let back = match kind {
        TURN => false,
        BACK => true,
        _ => return None,
    };
    number(label).map(|n| (n, back))
}

/// Digits as a number (none: not a label).
fn number(digits: &str) -> Option<u64> {
    (!digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()))
        .then(|| digits.parse().ok())
        .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_are_named_by_their_images() {
        let (a, b) = (b"an image".as_slice(), b"another image".as_slice());
        assert_eq!(
            printed_material("paper front", a),
            printed_material("paper front", a)
        );
        assert_ne!(
            printed_material("paper front", a),
            printed_material("paper front", b)
        );
        // FNV-1a's published value for "a".
        assert_eq!(printed_material("p", b"a"), "p e40c292c");
        assert_ne!(cover(true), cover(false));
        assert_ne!(cover_edge(true), cover_edge(false));
    }

    #[test]
    fn the_names_written_are_the_names_read() {
        for leaves in [1, 20, 10_000] {
            for i in [1, leaves] {
                let sheet = sheet(i, leaves);
                assert_eq!(sheet_number(&sheet), Some(i as u64), "{sheet}");
                assert_eq!(turn_number(&turn(i, leaves)), Some((i as u64, false)));
                assert_eq!(turn_number(&back(i, leaves)), Some((i as u64, true)));
            }
        }
        assert_eq!(sheet(3, 20), "sheet_0003");
        assert_eq!(sheet_part(&sheet(3, 20), Part::Rim), "sheet_0003 rim");
        assert_eq!(turn(12, 10_000), "turn_00012");
        assert_eq!(printed_page(40, 40), "page_0040");
        assert_eq!(target_names(2, 3), ["key_0002", "key_0003"]);
        assert_eq!(target_names(1, 3), ["key_0002"]);
        for name in ["sheet_", "sheet_1a", "leaf_0001", "sheet_0001 front"] {
            assert_eq!(sheet_number(name), None, "{name}");
        }
        for name in ["turn_", "open", "riffle", "turns_0001", "back_x1"] {
            assert_eq!(turn_number(name), None, "{name}");
        }
    }
}
