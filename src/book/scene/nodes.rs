//! The book's JSON on its planned views: the leaf's shape once, the materials (plain paper
//! shared, a printed page's its own), a mesh of one primitive for each part a leaf shows, a
//! pivot and a sheet node for every leaf in the text block, the covers on their hinges, every
//! clip, and the book's figures in the scene's extras. Every name is the format's
//! ([`crate::format::names`]).

use super::super::Cover;
use super::super::plan::Plan;
use super::views::{Board, PARTS, View, Way, slot};
use super::{Scene, image_at, views_and_accessors};
use crate::format::names;
use crate::gltf::animation::Clip;
use crate::gltf::json::extras;
use crate::gltf::material::{PAPER_ROUGHNESS, Textures, material};
use crate::gltf::write::{Companions, ImageCopy};
use crate::model::mesh::Part;
use gj::animation::Property::{MorphTargetWeights as Weights, Rotation};
use gj::validation::Checked::Valid;
use glam::{DVec3, DVec4, Vec3};
use gltf_json as gj;
use serde::Serialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// How rough the covers are (glTF `roughnessFactor`).
const COVER_ROUGHNESS: f32 = 0.7;

/// The book block of the scene's extras.
#[derive(Serialize)]
struct BookExtras {
    version: u32,
    leaves: usize,
    pages: usize,
    cover: &'static str,
    /// Metres.
    paper: f64,
    board: f64,
    margin: f64,
    spine: f64,
    axle: f64,
    direction: &'static str,
    orientation: &'static str,
    open_at: usize,
    turn: String,
    duration: f64,
    keys: usize,
    playback: PlaybackExtras,
    /// With a riffle clip: its first leaf, how many it turns, the seconds between their
    /// starts and the closest approach of two of them (metres).
    #[serde(skip_serializing_if = "Option::is_none")]
    riffle: Option<RiffleExtras>,
}

#[derive(Serialize)]
struct RiffleExtras {
    first: usize,
    leaves: usize,
    spacing: f64,
    closest: f64,
}

#[derive(Serialize)]
struct PlaybackExtras {
    interpolation: &'static str,
    rate_hz: f64,
    stretch: f64,
    position: f64,
    angle: f64,
}

#[derive(Serialize)]
struct SceneExtras {
    pagecurl: BookExtras,
}

#[derive(Serialize)]
struct MeshExtras {
    #[serde(rename = "targetNames")]
    target_names: Vec<String>,
}

/// The views' buffer views and accessors, by what they hold.
type Views = BTreeMap<View, (gj::Index<gj::buffer::View>, Option<gj::Index<gj::Accessor>>)>;

/// The accessor on `view`.
fn at(views: &Views, view: View) -> gj::Index<gj::Accessor> {
    views[&view].1.expect("an accessor on the view")
}

/// A mesh's shared vertex data: attributes and each part's indices.
struct Shape {
    attributes: BTreeMap<gj::validation::Checked<gj::mesh::Semantic>, gj::Index<gj::Accessor>>,
    /// Each part's indices, by its slot.
    parts: [Option<gj::Index<gj::Accessor>>; 3],
    targets: Vec<gj::mesh::MorphTarget>,
}

impl Shape {
    /// The attributes of `positions`, `normals` and `uvs`.
    fn attributes(views: &Views, positions: View, normals: View, uvs: View) -> Shape {
        let mut attributes = BTreeMap::new();
        attributes.insert(Valid(gj::mesh::Semantic::Positions), at(views, positions));
        attributes.insert(Valid(gj::mesh::Semantic::Normals), at(views, normals));
        attributes.insert(Valid(gj::mesh::Semantic::TexCoords(0)), at(views, uvs));
        Shape {
            attributes,
            parts: [None; 3],
            targets: Vec::new(),
        }
    }

    /// A primitive of `part` in `material`.
    fn primitive(&self, part: usize, material: gj::Index<gj::Material>) -> gj::mesh::Primitive {
        gj::mesh::Primitive {
            attributes: self.attributes.clone(),
            indices: Some(self.parts[part].expect("a part of the mesh")),
            material: Some(material),
            mode: Valid(gj::mesh::Mode::Triangles),
            targets: (!self.targets.is_empty()).then(|| self.targets.clone()),
            extensions: None,
            extras: None,
        }
    }

    /// A mesh of one primitive: the leaf's `part`, in `material`.
    ///
    /// One primitive a mesh, so that the node showing it is itself the mesh in engines that
    /// make a group of a mesh's primitives: three.js names a shared mesh's primitives after
    /// the mesh, the same in every leaf, and binds a clip's weights by those names, so every
    /// clip would curl the first leaf that shows the mesh.
    fn part_mesh(
        &self,
        part: Part,
        name: String,
        material: gj::Index<gj::Material>,
        extras: &serde_json::value::RawValue,
    ) -> gj::Mesh {
        gj::Mesh {
            name: Some(name),
            primitives: vec![self.primitive(slot(part), material)],
            weights: (!self.targets.is_empty()).then(|| vec![0.0; self.targets.len()]),
            extensions: None,
            extras: Some(extras.to_owned()),
        }
    }
}

/// The node's rotation as glTF stores it, for a leaf at rest at `angle`.
fn rest_rotation(plan: &Plan, angle: f64) -> Option<gj::scene::UnitQuaternion> {
    if angle == 0.0 {
        return None;
    }
    let q: DVec4 = plan.spin.quaternion(angle);
    // cos(π/2) is 6e-17: a half turn is exactly the axis.
    let q = if angle == PI {
        plan.spin.quaternion(PI).truncate().extend(0.0)
    } else {
        q
    };
    Some(gj::scene::UnitQuaternion(q.as_vec4().to_array()))
}

fn translation(plan: &Plan, p: DVec3) -> Option<[f32; 3]> {
    let v = plan.place(p);
    (v != Vec3::ZERO).then(|| v.to_array())
}

/// A node named `name`.
fn node(name: impl Into<String>) -> gj::Node {
    gj::Node {
        name: Some(name.into()),
        ..Default::default()
    }
}

/// What the JSON is built from, and built with.
struct Builder<'s, 'p> {
    scene: &'s Scene<'p>,
    plan: &'p Plan<'p>,
    root: gj::Root,
    views: Views,
    textures: Textures,
    companions: Option<&'s Companions>,
    copies: Vec<ImageCopy<'p>>,
}

impl Builder<'_, '_> {
    /// The texture of print `print`.
    fn texture(&mut self, print: usize) -> gj::Index<gj::Texture> {
        let view = self.views.get(&View::Image(print)).map(|v| v.0);
        let at = image_at(self.scene, print, view, self.companions, &mut self.copies);
        let p = &self.scene.prints[print];
        self.textures.add(&mut self.root, p.name.clone(), p.image, at)
    }
}

/// The asset's JSON root, and the images a `.gltf` copies beside it.
pub(super) fn root<'p>(scene: &Scene<'p>, companions: Option<&Companions>) -> (gj::Root, Vec<ImageCopy<'p>>) {
    let plan = scene.plan;
    let mut root = crate::gltf::json::root();
    let views = views_and_accessors(scene, &mut root, companions);
    let mut b = Builder {
        scene,
        plan,
        root,
        views,
        textures: Textures::default(),
        companions,
        copies: Vec::new(),
    };
    let leaf_meshes = leaf_meshes(&mut b);
    let mut clips = Vec::new();
    let (pivots, leaf_parts) = leaves(&mut b, &leaf_meshes, &mut clips);
    let block = b.root.push(gj::Node {
        translation: translation(plan, plan.layout.axle_point()),
        children: Some(pivots.clone()),
        ..node(names::TEXT_BLOCK)
    });
    let mut scene_nodes = vec![block];
    if plan.layout.covers {
        scene_nodes.extend(covers(&mut b, &mut clips));
    }
    if plan.book.riffle > 0 {
        clips.push(riffle(&b, &pivots, &leaf_parts));
    }
    let root_node = b.root.push(gj::Node {
        children: Some(scene_nodes),
        ..node(names::SCENE)
    });
    let scene_index = b.root.push(gj::Scene {
        name: Some(names::BOOK_SCENE.into()),
        nodes: vec![root_node],
        extensions: None,
        extras: Some(extras(&scene_extras(plan))),
    });
    b.root.scene = Some(scene_index);
    for clip in clips {
        b.root.push(clip.into_json());
    }
    (b.root, b.copies)
}

/// The leaf's shape, its materials, and the meshes each leaf shows its parts with: a plain
/// part's shared by every leaf, a printed side's its own.
fn leaf_meshes(b: &mut Builder) -> Vec<Vec<(Part, gj::Index<gj::Mesh>)>> {
    let plan = b.plan;
    let mesh = &plan.mesh;
    let mut shape = Shape::attributes(&b.views, View::LeafPositions, View::LeafNormals, View::LeafUvs);
    for part in mesh.parts() {
        shape.parts[slot(part)] = Some(at(&b.views, View::LeafIndices(slot(part))));
    }
    let targets = plan.keys.len() - 2;
    shape.targets = (0..targets)
        .map(|k| gj::mesh::MorphTarget {
            positions: Some(at(&b.views, View::TargetPositions(k))),
            normals: Some(at(&b.views, View::TargetNormals(k))),
            tangents: None,
        })
        .collect();
    let mesh_extras = extras(&MeshExtras {
        target_names: names::target_names(targets, plan.keys.len()),
    });
    // Materials: plain paper shared, a printed page's its own.
    let paper = PARTS.map(|part| {
        let color = crate::format::part_color(part, false);
        b.root
            .push(material(names::paper(part), color, None, PAPER_ROUGHNESS))
    });
    let leaves = plan.layout.leaves;
    // Print index of each printed page, page 1 first.
    let mut next = 0;
    let page_prints: Vec<Option<usize>> = (plan.page_images.iter())
        .map(|image| {
            image.as_ref().map(|_| {
                next += 1;
                next - 1
            })
        })
        .collect();
    let printed = |b: &mut Builder, p: usize| -> Option<gj::Index<gj::Material>> {
        let print = (*page_prints.get(p - 1)?)?;
        let texture = b.texture(print);
        let print = &b.scene.prints[print];
        let name = names::printed_material(&print.name, &print.image.bytes);
        Some(
            b.root
                .push(material(name, [1.0; 4], Some(texture), PAPER_ROUGHNESS)),
        )
    };
    let mut plain: [Option<gj::Index<gj::Mesh>>; 3] = [None; 3];
    (1..=leaves)
        .map(|i| {
            let prints = [printed(b, 2 * i - 1), printed(b, 2 * i), None];
            (mesh.parts().into_iter())
                .map(|part| {
                    let slot = slot(part);
                    let mesh = match prints[slot] {
                        Some(material) => {
                            let name = names::printed_leaf(i, leaves, part);
                            b.root.push(shape.part_mesh(part, name, material, &mesh_extras))
                        }
                        None => *plain[slot].get_or_insert_with(|| {
                            let name = names::plain_leaf(part);
                            b.root
                                .push(shape.part_mesh(part, name, paper[slot], &mesh_extras))
                        }),
                    };
                    (part, mesh)
                })
                .collect()
        })
        .collect()
}

/// The leaves' nodes (pivots on the axle, each with its sheet showing its parts) and each
/// leaf's clips, turn and back; returns the pivots and each leaf's part nodes.
fn leaves(
    b: &mut Builder,
    leaf_meshes: &[Vec<(Part, gj::Index<gj::Mesh>)>],
    clips: &mut Vec<Clip>,
) -> (Vec<gj::Index<gj::Node>>, Vec<Vec<gj::Index<gj::Node>>>) {
    let plan = b.plan;
    let (layout, leaves) = (&plan.layout, plan.layout.leaves);
    let weights = |way| b.views.get(&View::CurlWeights(way)).and_then(|v| v.1);
    // A way's own rotation times, or the turn's where both are the same.
    let spin_times = |way| b.views.get(&View::SpinTimes(way)).and_then(|v| v.1);
    let outputs = [Way::Turn, Way::Back].map(|way| {
        (
            at(&b.views, View::CurlTimes(way)),
            spin_times(way).unwrap_or_else(|| at(&b.views, View::SpinTimes(Way::Turn))),
            at(&b.views, View::Spin(way)),
            weights(way),
        )
    });
    let mut pivots = Vec::with_capacity(leaves);
    let mut leaf_parts = Vec::with_capacity(leaves);
    for (i, meshes) in (1..=leaves).zip(leaf_meshes) {
        let sheet_name = names::sheet(i, leaves);
        let parts: Vec<gj::Index<gj::Node>> = (meshes.iter())
            .map(|&(part, mesh)| {
                b.root.push(gj::Node {
                    mesh: Some(mesh),
                    ..node(names::sheet_part(&sheet_name, part))
                })
            })
            .collect();
        let sheet = b.root.push(gj::Node {
            children: Some(parts.clone()),
            translation: translation(plan, layout.binding(i) - DVec3::new(0.0, 0.0, 0.5 * layout.paper)),
            ..node(sheet_name)
        });
        let turned = i <= plan.turned;
        let pivot = b.root.push(gj::Node {
            rotation: rest_rotation(plan, if turned { PI } else { 0.0 }),
            children: Some(vec![sheet]),
            ..node(names::leaf(i, leaves))
        });
        pivots.push(pivot);
        for (name, (input, spin_input, rotation, weights)) in [names::turn(i, leaves), names::back(i, leaves)]
            .into_iter()
            .zip(outputs)
        {
            let mut clip = Clip::new(name, plan.book.interpolation);
            clip.channel(pivot, Rotation, spin_input, rotation);
            if let Some(w) = weights {
                for &part in &parts {
                    clip.channel(part, Weights, input, w);
                }
            }
            clips.push(clip);
        }
        leaf_parts.push(parts);
    }
    (pivots, leaf_parts)
}

/// The covers and the spine: their materials, meshes and nodes on their hinges, and the
/// clips that open and close them; returns the nodes the book's root holds.
fn covers(b: &mut Builder, clips: &mut Vec<Clip>) -> [gj::Index<gj::Node>; 2] {
    let plan = b.plan;
    let (layout, book) = (&plan.layout, plan.book);
    let t = layout.board;
    let hard = book.cover == Cover::Hard;
    let (cover_color, cover_rim) = (
        crate::format::palette::cover(hard),
        crate::format::palette::cover_edge(hard),
    );
    let plain = b.root.push(material(
        names::cover(hard).into(),
        cover_color,
        None,
        COVER_ROUGHNESS,
    ));
    let edge = b.root.push(material(
        names::cover_edge(hard).into(),
        cover_rim,
        None,
        COVER_ROUGHNESS,
    ));
    // A printed side's material, in the order the prints are written.
    let named = book.cover_images.named();
    let page_prints = plan.page_images.iter().flatten().count();
    let mut sides = [plain; 4];
    let mut print = page_prints;
    for slot in super::COVER_PRINTS {
        if plan.cover_images[slot].is_some() {
            let texture = b.texture(print);
            let image = b.scene.prints[print].image;
            sides[slot] = b.root.push(material(
                names::printed_material(named[slot].0, &image.bytes),
                [1.0; 4],
                Some(texture),
                COVER_ROUGHNESS,
            ));
            print += 1;
        }
    }
    // Slots: front, inside front, inside back, back (as CoverImages).
    let [front_bottom, front_top, back_top, back_bottom] = sides;
    let board = |b: &mut Builder, which: Board, name: &str, top, bottom| {
        let mut shape = Shape::attributes(
            &b.views,
            View::BoardPositions(which),
            View::BoardNormals(which),
            View::BoardUvs(which),
        );
        shape.parts = [0, 1, 2].map(|part| Some(at(&b.views, View::BoardIndices(which, part))));
        let materials = [top, bottom, edge];
        b.root.push(gj::Mesh {
            name: Some(name.into()),
            primitives: (0..3)
                .map(|part| shape.primitive(part, materials[part]))
                .collect(),
            weights: None,
            extensions: None,
            extras: None,
        })
    };
    let back_mesh = board(b, Board::BackCover, names::BACK_COVER, back_top, back_bottom);
    let spine_mesh = board(b, Board::Spine, names::SPINE, plain, plain);
    let front_mesh = board(b, Board::FrontCover, names::FRONT_COVER, front_top, front_bottom);
    let m = layout.margin;
    let mut place = |name: &str, at: DVec3, mesh, children: Vec<gj::Index<gj::Node>>| {
        b.root.push(gj::Node {
            mesh,
            translation: translation(plan, at),
            children: (!children.is_empty()).then_some(children),
            ..node(name)
        })
    };
    let board_offset = DVec3::new(0.0, -m, -t);
    let back = place(
        names::BACK_COVER,
        DVec3::new(0.5 * layout.gap, -m, 0.0),
        Some(back_mesh),
        vec![],
    );
    let front = place(names::FRONT_COVER, board_offset, Some(front_mesh), vec![]);
    let front_hinge = place(names::FRONT_COVER_HINGE, layout.cover_hinge(), None, vec![front]);
    let spine = place(names::SPINE, board_offset, Some(spine_mesh), vec![]);
    let spine_hinge = place(
        names::SPINE_HINGE,
        layout.spine_hinge(),
        None,
        vec![spine, front_hinge],
    );
    // Closing: the board lifts, the spine follows; opening is closing backwards.
    let opening = at(&b.views, View::CoverTimes { closing: false });
    for (name, closing) in [(names::OPEN, false), (names::CLOSE, true)] {
        let input = (b.views.get(&View::CoverTimes { closing }).and_then(|v| v.1)).unwrap_or(opening);
        let mut clip = Clip::new(name.into(), book.interpolation);
        let hinge = |board| at(&b.views, View::Hinge { closing, board });
        clip.channel(spine_hinge, Rotation, input, hinge(false));
        clip.channel(front_hinge, Rotation, input, hinge(true));
        clips.push(clip);
    }
    [back, spine_hinge]
}

/// The riffle: its leaves turn as their turn_ clips do, each a spacing later than the one
/// before, on the turn's own outputs with its times shifted.
fn riffle(b: &Builder, pivots: &[gj::Index<gj::Node>], leaf_parts: &[Vec<gj::Index<gj::Node>>]) -> Clip {
    let book = b.plan.book;
    let rotation = at(&b.views, View::Spin(Way::Turn));
    let weights = b.views.get(&View::CurlWeights(Way::Turn)).and_then(|v| v.1);
    let mut clip = Clip::new(names::RIFFLE.into(), book.interpolation);
    for (j, leaf) in book.riffle_leaves().enumerate() {
        clip.channel(
            pivots[leaf - 1],
            Rotation,
            at(&b.views, View::RiffleSpin(j)),
            rotation,
        );
        if let Some(w) = weights {
            let curl = at(&b.views, View::RiffleCurl(j));
            for &part in &leaf_parts[leaf - 1] {
                clip.channel(part, Weights, curl, w);
            }
        }
    }
    clip
}

/// The book's figures, as the scene's extras.
fn scene_extras(plan: &Plan) -> SceneExtras {
    let (book, layout) = (plan.book, &plan.layout);
    SceneExtras {
        pagecurl: BookExtras {
            version: 1,
            leaves: layout.leaves,
            pages: 2 * layout.leaves,
            cover: book.cover.name(),
            paper: layout.paper,
            board: layout.board,
            margin: layout.margin,
            spine: layout.gap,
            axle: layout.axle,
            direction: book.direction.name(),
            orientation: book.orientation.name(),
            open_at: book.open_at,
            turn: book.turn.label(),
            duration: book.duration,
            keys: plan.keys.len(),
            playback: PlaybackExtras {
                interpolation: book.interpolation.gltf_name(),
                rate_hz: crate::playback::rate_hz(book.duration),
                stretch: plan.playback.stretch,
                position: plan.playback.position,
                angle: plan.angle_error,
            },
            riffle: (book.riffle > 0).then(|| RiffleExtras {
                first: *book.riffle_leaves().start(),
                leaves: book.riffle,
                spacing: book.riffle_spacing(),
                closest: plan.riffle_gap.unwrap_or(f64::NAN),
            }),
        },
    }
}
