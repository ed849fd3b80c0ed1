//! The scene stage: a planned book as a glTF asset on the glTF layer ([`crate::gltf`]). Its
//! buffer's views come from its counts ([`views`]); the layer lays them out, writes their
//! buffer views, and asks this scene for each view's bytes ([`Buffer`]) or, compressed, the
//! bitstream it packed. On those views the JSON places a node pair on the axle for every leaf
//! ([`nodes`]), the covers and their hinges, and names a clip for every turn, from the few
//! key outputs every clip shares ([`keys`]).
//!
//! The leaf's data is a page's worth (about a megabyte on the default grid) whatever the
//! number of leaves; the images, checked against the memory budget when read, are the rest.
//! The whole is sized, and refused if too large, before any work ([`views::Estimate`]).

mod keys;
mod nodes;
pub(crate) mod views;

use super::boards::{BoardMesh, board_mesh};
use super::plan::Plan;
use crate::files::Control;
use crate::files::images::Image;
use crate::gltf::bin::{self, Buffer};
use crate::gltf::json::{self, Bounds, ZeroOffset, accessor, bounds_of, uri_escape};
use crate::gltf::meshopt::{self, Compressed};
use crate::gltf::plan::{BufferPlan, wide_indices};
use crate::gltf::write::{Companions, ImageCopy};
use gj::accessor::{ComponentType as C, Type as T};
use glam::Vec3;
use gltf_json as gj;
use keys::Keys;
use std::collections::BTreeMap;
use std::io::{self, Write};
use views::{Board, Counts, PARTS, View};

/// The covers' print slots ([`super::CoverImages`]' order) in the order their prints are
/// written: the inside front, the front, the inside back, the back (as their boards' top and
/// bottom are made).
pub(crate) const COVER_PRINTS: [usize; 4] = [1, 0, 2, 3];

/// Every print of the book in the order written: the pages', page 1 first, then the covers'
/// in [`COVER_PRINTS`] order.
pub(crate) fn prints<'a>(
    pages: &'a [Option<Image>],
    covers: &'a [Option<Image>; 4],
) -> impl Iterator<Item = &'a Image> {
    pages
        .iter()
        .flatten()
        .chain(COVER_PRINTS.iter().filter_map(|&slot| covers[slot].as_ref()))
}

/// One printed image: its name in the asset, and the image.
struct Print<'a> {
    name: String,
    image: &'a Image,
}

/// The book as a glTF asset: its buffer's plan, the data its views are written from, and
/// its JSON.
pub(crate) struct Scene<'p> {
    plan: &'p Plan<'p>,
    buffer: BufferPlan<View>,
    keys: Keys,
    /// The boards: the back cover, the spine, the front cover (with covers).
    boards: Vec<BoardMesh>,
    prints: Vec<Print<'p>>,
    /// Under [`super::Book::compress`], every view's bitstream.
    packed: Option<BTreeMap<View, Compressed>>,
    /// The asset's JSON.
    pub(crate) json: Vec<u8>,
    /// The images a `.gltf` copies beside it.
    pub(crate) copies: Vec<ImageCopy<'p>>,
}

impl Scene<'_> {
    /// The counts of `plan`'s book, its prints embedded or not.
    pub(crate) fn counts(plan: &Plan, embed: bool) -> Counts {
        Counts::placed(
            plan.book,
            plan.mesh.size(),
            plan.keys.len(),
            plan.spin_keys.times.len(),
            plan.cover_keys.as_ref().map(|k| k.times.len()),
            &plan.page_images,
            &plan.cover_images,
            embed,
        )
    }
}

/// The prints of `book` of `leaves` leaves, named, in the order written: the pages' images
/// (page 1 first) and then the covers' (in [`COVER_PRINTS`] order).
fn named_prints<'a>(
    book: &super::Book,
    leaves: usize,
    pages: &'a [Option<Image>],
    covers: &'a [Option<Image>; 4],
) -> Vec<Print<'a>> {
    let mut prints: Vec<Print> = (pages.iter().enumerate())
        .filter_map(|(k, image)| {
            let name = crate::format::names::printed_page(k + 1, 2 * leaves);
            Some(Print {
                name,
                image: image.as_ref()?,
            })
        })
        .collect();
    let named = book.cover_images.named();
    prints.extend(COVER_PRINTS.iter().filter_map(|&slot| {
        Some(Print {
            name: crate::format::names::cover_print(named[slot].0),
            image: covers[slot].as_ref()?,
        })
    }));
    prints
}

/// The names of the image copies a `.gltf` of `book` (`companions`) writes beside it, for
/// these images of its pages and covers.
pub(crate) fn copy_names(
    book: &super::Book,
    leaves: usize,
    pages: &[Option<Image>],
    covers: &[Option<Image>; 4],
    companions: &Companions,
) -> Vec<String> {
    (named_prints(book, leaves, pages, covers).iter())
        .map(|p| companions.image(&p.name, p.image))
        .collect()
}

/// Builds the scene of `plan`: `companions` for a `.gltf` (images become files beside it),
/// none for a `.glb`.
pub(crate) fn build<'p>(plan: &'p Plan<'p>, companions: Option<&Companions>) -> Scene<'p> {
    let layout = &plan.layout;
    let prints = named_prints(plan.book, layout.leaves, &plan.page_images, &plan.cover_images);
    let (w, h) = layout.board_size();
    let board = |width: f64, extends: f64| board_mesh(width, h, layout.board, extends * plan.sign, plan);
    let boards = if layout.covers {
        vec![board(w, 1.0), board(layout.gap, -1.0), board(w, -1.0)]
    } else {
        Vec::new()
    };
    let mut scene = Scene {
        plan,
        buffer: BufferPlan::new(Vec::new(), None),
        keys: Keys::new(plan),
        boards,
        prints,
        packed: None,
        json: Vec::new(),
        copies: Vec::new(),
    };
    let counts = Scene::counts(plan, companions.is_none());
    let specs = counts.specs();
    scene.buffer = if plan.packed.is_some() {
        let packed: BTreeMap<View, Compressed> = (specs.iter())
            .filter_map(|s| Some((s.content, scene.pack(s.content, s.packed?))))
            .collect();
        let len = |view, _| packed[&view].bytes.len() as u64;
        let buffer = BufferPlan::new(specs, Some(&len));
        scene.packed = Some(packed);
        buffer
    } else {
        BufferPlan::new(specs, None)
    };
    let (root, copies) = nodes::root(&scene, companions);
    scene.json = json::to_bytes(&root);
    scene.copies = copies;
    scene
}

impl Scene<'_> {
    /// The accessor on the view holding `view`, `None` for an image.
    fn accessor(
        &self,
        root: &mut gj::Root,
        at: gj::Index<gj::buffer::View>,
        view: View,
    ) -> Option<gj::Index<gj::Accessor>> {
        let plan = self.plan;
        let verts = plan.mesh.vertex_count();
        let packed = plan.packed.as_ref();
        let vec3s =
            |root: &mut gj::Root, count, bounds| accessor(root, at, 0, count, C::F32, T::Vec3, bounds);
        let keys = |root: &mut gj::Root, type_: T, bounded: bool| {
            let values = self.keys.floats(view);
            let per = if type_ == T::Vec4 { 4 } else { 1 };
            let bounds = bounded.then(|| {
                let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
                let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
                (vec![lo], vec![hi])
            });
            accessor(root, at, 0, values.len() / per, C::F32, type_, bounds)
        };
        let index = |wide: bool| if wide { C::U32 } else { C::U16 };
        Some(match view {
            View::LeafIndices(part) => {
                let count = 3 * plan.mesh.triangles(PARTS[part]).len();
                accessor(root, at, 0, count, index(wide_indices(verts)), T::Scalar, None)
            }
            View::LeafPositions => {
                let bounds = match packed {
                    Some(p) => p.base_bounds.clone(),
                    None => bounds_of(plan.shapes[0].0.iter().copied()),
                };
                vec3s(root, verts, Some(bounds))
            }
            View::LeafNormals | View::TargetNormals(_) => vec3s(root, verts, None),
            View::LeafUvs => {
                // Compressed, 16-bit normalized integers (which glTF allows for TEXCOORD_n).
                let component = if packed.is_some() { C::U16 } else { C::F32 };
                let uvs = accessor(root, at, 0, verts, component, T::Vec2, None);
                root.accessors[uvs.value()].normalized = packed.is_some();
                uvs
            }
            View::TargetPositions(k) => {
                let bounds = match packed {
                    Some(p) => p.targets[k].2.clone(),
                    None => bounds_of(self.deltas(k, true)),
                };
                vec3s(root, verts, Some(bounds))
            }
            View::Image(_) => return None,
            View::CurlTimes(_)
            | View::SpinTimes(_)
            | View::CoverTimes { .. }
            | View::RiffleSpin(_)
            | View::RiffleCurl(_) => keys(root, T::Scalar, true),
            View::CurlWeights(_) => keys(root, T::Scalar, false),
            View::Spin(_) | View::Hinge { .. } => keys(root, T::Vec4, false),
            View::BoardPositions(b) => {
                let bounds: Bounds = bounds_of(self.board(b).positions.iter().copied());
                vec3s(root, views::BOARD_VERTICES, Some(bounds))
            }
            View::BoardNormals(_) => vec3s(root, views::BOARD_VERTICES, None),
            View::BoardUvs(_) => accessor(root, at, 0, views::BOARD_VERTICES, C::F32, T::Vec2, None),
            View::BoardIndices(b, part) => {
                let count = 3 * self.board(b).parts[part].1.len();
                accessor(root, at, 0, count, C::U16, T::Scalar, None)
            }
        })
    }

    /// Target `k`'s POSITION (or NORMAL) deltas from the base, mesh order.
    fn deltas(&self, k: usize, positions: bool) -> impl Iterator<Item = Vec3> + '_ {
        let (base, shape) = (&self.plan.shapes[0], &self.plan.shapes[k + 1]);
        let (a, b) = if positions {
            (&shape.0, &base.0)
        } else {
            (&shape.1, &base.1)
        };
        a.iter().zip(b).map(|(a, b)| *a - *b)
    }

    fn board(&self, board: Board) -> &BoardMesh {
        &self.boards[board as usize]
    }

    /// The bitstream of `view` stored as `layout`: the leaf's shapes as the plan packed
    /// them, its triangles and UVs in the packer's vertex order, everything else exactly.
    fn pack(&self, view: View, layout: meshopt::Layout) -> Compressed {
        let plan = self.plan;
        let leaf = plan.packed.as_ref().expect("a packed leaf");
        let mesh = &plan.mesh;
        let packed = match view {
            View::LeafIndices(part) => {
                let wide = wide_indices(mesh.vertex_count());
                leaf.packer.triangles(mesh, PARTS[part], 0, wide)
            }
            View::LeafPositions => leaf.positions.clone(),
            View::LeafNormals => leaf.normals.clone(),
            View::LeafUvs => leaf.packer.uvs(&mesh.uvs()),
            View::TargetPositions(k) => leaf.targets[k].0.clone(),
            View::TargetNormals(k) => leaf.targets[k].1.clone(),
            _ => {
                let mut bytes = Vec::new();
                self.write_view(view, &mut bytes, &Control::default())
                    .expect("a view written into memory");
                meshopt::compress(&bytes, layout)
            }
        };
        debug_assert_eq!(packed.layout, layout, "{view:?}");
        packed
    }
}

impl Buffer for Scene<'_> {
    type Content = View;

    fn plan(&self) -> &BufferPlan<View> {
        &self.buffer
    }

    fn packed(&self, view: View) -> Option<&Compressed> {
        self.packed.as_ref()?.get(&view)
    }

    fn write_view(&self, view: View, w: &mut dyn Write, control: &Control) -> io::Result<()> {
        let (mesh, shapes) = (&self.plan.mesh, &self.plan.shapes);
        match view {
            View::LeafIndices(part) => {
                let wide = wide_indices(mesh.vertex_count());
                bin::write_indices(mesh.triangles(PARTS[part]), 0, wide, w, control)
            }
            View::LeafPositions => bin::write_pieces(&shapes[0].0, w, control),
            View::LeafNormals => bin::write_pieces(&shapes[0].1, w, control),
            View::LeafUvs => bin::write_uvs(&mesh.uvs(), w, control),
            View::TargetPositions(k) | View::TargetNormals(k) => {
                let deltas: Vec<Vec3> = self.deltas(k, matches!(view, View::TargetPositions(_))).collect();
                bin::write_pieces(&deltas, w, control)
            }
            View::Image(i) => w.write_all(&self.prints[i].image.bytes),
            View::BoardPositions(b) => bin::write_vec3s(w, &self.board(b).positions),
            View::BoardNormals(b) => bin::write_vec3s(w, &self.board(b).normals),
            View::BoardUvs(b) => bin::write_uvs(&self.board(b).uvs, w, control),
            View::BoardIndices(b, part) => {
                bin::write_indices(&self.board(b).parts[part].1, 0, false, w, control)
            }
            keys => bin::write_floats(w, &self.keys.floats(keys)),
        }
    }
}

/// Where image `print` is: embedded in its view, or (`companions` given) a copy beside the
/// `.gltf`, which is added to `copies`.
fn image_at<'p>(
    scene: &Scene<'p>,
    print: usize,
    view: Option<gj::Index<gj::buffer::View>>,
    companions: Option<&Companions>,
    copies: &mut Vec<ImageCopy<'p>>,
) -> crate::gltf::material::ImageAt {
    use crate::gltf::material::ImageAt;
    let p = &scene.prints[print];
    match (view, companions) {
        (Some(view), _) => ImageAt::View(view),
        (None, Some(c)) => {
            let file = c.image(&p.name, p.image);
            copies.push((file.clone(), p.image));
            ImageAt::File(file)
        }
        (None, None) => unreachable!("a .glb embeds its images"),
    }
}

/// The buffer's URI beside a `.gltf`.
fn buffer_uri(companions: Option<&Companions>) -> Option<String> {
    companions.map(|c| uri_escape(&c.bin()))
}

/// The buffer views of `scene` in the root, and an accessor on each but the images'.
fn views_and_accessors(
    scene: &Scene,
    root: &mut gj::Root,
    companions: Option<&Companions>,
) -> BTreeMap<View, (gj::Index<gj::buffer::View>, Option<gj::Index<gj::Accessor>>)> {
    let views = json::views(root, &scene.buffer, buffer_uri(companions), ZeroOffset::Omitted);
    (scene.buffer.views().iter().zip(views))
        .map(|(planned, at)| (planned.content, (at, scene.accessor(root, at, planned.content))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::{Book, Pages};
    use super::*;

    #[test]
    fn the_estimate_bounds_what_is_written_and_the_least_stays_below_it() {
        let fixture = |name: &str| {
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("fixtures")
                .join(name)
        };
        let printed = Book {
            pages: Pages::Images((0..7).map(|_| fixture("front.png")).collect()),
            cover_images: super::super::CoverImages {
                back: Some(fixture("back.jpg")),
                ..Default::default()
            },
            max_error: Some(2e-4),
            ..Book::default()
        };
        let riffle = Book {
            pages: Pages::Plain(40),
            riffle: 16,
            grid: crate::Grid { cols: 3, rows: 2 },
            cover: super::super::Cover::None,
            ..Book::default()
        };
        for plain in [Book::default(), printed, riffle] {
            for compress in [false, true] {
                let book = Book {
                    compress,
                    ..plain.clone()
                };
                let plan = book.plan_to_write(&|_, _, _| Ok(()), None).unwrap();
                let scene = build(&plan, None);
                let mut written = Vec::new();
                crate::gltf::glb::write(&scene.json, &scene, &mut written, &Control::default()).unwrap();
                let counts = Scene::counts(&plan, true);
                let what = format!(
                    "{} leaves, {} keys, compress {compress}",
                    counts.leaves, counts.keys
                );
                let most = views::Estimate::of(&counts, compress);
                assert!(
                    written.len() as u64 <= most.bytes,
                    "{what}: {} bytes",
                    written.len()
                );
                assert!(
                    scene.json.len() as u64 <= counts.json_bound(),
                    "{what}: {} bytes of JSON",
                    scene.json.len()
                );
                let least = Counts {
                    least: true,
                    ..counts.clone()
                };
                let least = views::Estimate::of(&least, compress);
                assert!(
                    least.bytes <= written.len() as u64 && least.memory <= most.memory,
                    "{what}"
                );
                for view in scene.buffer.views() {
                    if let Some(unpacked) = view.compressed {
                        assert!(view.bytes <= unpacked.layout.bound(), "{what}: {view:?}");
                    }
                }
            }
        }
    }
}
