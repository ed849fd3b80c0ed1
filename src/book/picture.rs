//! A picture of a book at one instant of one of its clips (`pagecurl book -o book.png`),
//! taken as a preview is (the preview's camera, light, palette and rasterizer,
//! [`crate::preview::camera`]) of what the asset holds: the leaf's key shapes blended as its
//! sampler blends them, turned by its rotation keys, every leaf at rest on its stack, the
//! boards and the spine, on a table.

use super::layout::Layout;
use super::{Book, Pages, Plan, motion};
use crate::format::palette;
use crate::model::mesh::Part;
use crate::preview::camera::{Camera, Vertices};
use crate::preview::{Picture, Texture, View};
use crate::{Error, Opt, Result, limits};
use glam::{DVec3, Vec2, Vec3};
use std::path::Path;

/// What a picture of a book shows.
#[derive(Clone, Debug, PartialEq)]
pub struct BookPicture {
    /// The clip (`turn_0001`, `back_0001`, `open`, `close`, `riffle`). Default: none, the turn of the
    /// first leaf not yet turned at [`Book::open_at`] (or the last one's turn back).
    pub clip: Option<String>,
    /// The instant of the clip, seconds. Default: none, half way through it.
    pub time: Option<f64>,
    /// Where the camera looks from. Default: [`View::Reader`].
    pub view: View,
    /// The picture's size in pixels. Default: 640 × 400.
    pub cell: (u32, u32),
}

impl Default for BookPicture {
    fn default() -> Self {
        BookPicture {
            clip: None,
            time: None,
            view: View::Reader,
            cell: (640, 400),
        }
    }
}

/// A part's triangles, with its colour or print.
type Paint<'t> = (Vec<[u32; 3]>, Vec3, Option<&'t Texture>);

/// Something to draw: vertices (book page frame), normals, UVs, and each part's triangles
/// with its colour or print.
struct Item<'t> {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    parts: Vec<Paint<'t>>,
}

/// The clip and instant a picture shows, checked against the book.
fn pick(plan: &Plan, picture: &BookPicture) -> Result<(String, f64)> {
    let names = plan.clip_names();
    let clip = match &picture.clip {
        Some(c) if names.contains(c) => c.clone(),
        Some(c) => {
            return Err(Error::option(
                Opt::Show,
                format!(
                    "the book has no clip {}: it has turn_{} … turn_{}, back_… {}",
                    crate::input::printable(c),
                    crate::files::names::frame_label(0, plan.layout.leaves),
                    crate::files::names::frame_label(plan.layout.leaves - 1, plan.layout.leaves),
                    if plan.layout.covers {
                        "and open, close"
                    } else {
                        "(no covers)"
                    }
                ),
            ));
        }
        None if plan.turned < plan.layout.leaves => {
            format!(
                "turn_{}",
                crate::files::names::frame_label(plan.turned, plan.layout.leaves)
            )
        }
        None => format!(
            "back_{}",
            crate::files::names::frame_label(plan.layout.leaves - 1, plan.layout.leaves)
        ),
    };
    let duration = clip_duration(plan, &clip);
    let time = picture.time.unwrap_or(0.5 * duration);
    if !(time.is_finite() && (0.0..=duration).contains(&time)) {
        return Err(Error::option(
            Opt::Show,
            format!(
                "{} s is not within the clip: give 0 to {} s",
                limits::short_number(time),
                limits::short_number(duration)
            ),
        ));
    }
    Ok((clip, time))
}

/// How long clip `clip` plays: a book's duration, and the riffle's spacing for each leaf
/// after its first.
fn clip_duration(plan: &Plan, clip: &str) -> f64 {
    let duration = plan.book.duration;
    if clip == "riffle" {
        duration + plan.book.riffle_spacing() * plan.book.riffle.saturating_sub(1) as f64
    } else {
        duration
    }
}

/// The book at `picture`'s instant, drawn.
pub fn draw_book(book: &Book, picture: &BookPicture) -> Result<Picture> {
    draw_stopping(book, picture, None)
}

/// [`draw_book`], ending with [`Error::Cancelled`] soon after `stop` is raised.
fn draw_stopping(
    book: &Book,
    picture: &BookPicture,
    stop: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Picture> {
    let side = &crate::limits::PREVIEW_SIDE;
    for value in [picture.cell.0, picture.cell.1] {
        if !side.contains(&value) {
            return Err(Error::invalid(
                Opt::Cell,
                format!("{value} px"),
                format!("{} to {} px a side", side.start(), side.end()),
            ));
        }
    }
    let (w, h) = picture.cell;
    crate::preview::check_memory(picture.cell, 3 * u64::from(w) * u64::from(h), false, || {
        format!("a {w}x{h} picture")
    })?;
    let plan = book.plan(stop)?;
    let (clip, time) = pick(&plan, picture)?;
    let layout = &plan.layout;
    let (sign, duration) = (plan.sign, book.duration);
    let unmap = |v: Vec3| book.orientation.unmap(v);
    let mirror = |p: DVec3| Layout::mirror(p, sign);
    // The leaves the clip moves, each with the turn time whose shape it shows (a turn back
    // is a turn played back; a riffle's leaves each start a spacing after the one before).
    let back = clip.starts_with("back_");
    let moving: Vec<(usize, f64)> = match clip.split_once('_') {
        Some((_, n)) => vec![(
            n.parse::<usize>().expect("a leaf's clip"),
            if back { duration - time } else { time },
        )],
        None if clip == "riffle" => book
            .riffle_leaves()
            .enumerate()
            .map(|(j, leaf)| {
                let start = j as f64 * book.riffle_spacing();
                (leaf, (time - start).clamp(0.0, duration))
            })
            .collect(),
        None => Vec::new(),
    };
    let shown_at = |leaf: usize| moving.iter().find(|m| m.0 == leaf).map(|m| m.1);

    // Prints: on the moving leaf and on the top of each stack, and the covers.
    let paths: Vec<&Path> = match &book.pages {
        Pages::Images(p) => p.iter().map(|p| p.as_path()).collect(),
        Pages::Plain(_) => Vec::new(),
    };
    let turned_before = |leaf: usize| match moving.first() {
        Some(&(i, forward)) => leaf < i || (leaf == i && back && forward >= duration),
        None => false,
    };
    let landed: Vec<bool> = (1..=layout.leaves).map(turned_before).collect();
    let top_left = landed.iter().rposition(|&l| l).map(|k| k + 1);
    let top_right = (1..=layout.leaves).find(|&l| !landed[l - 1] && shown_at(l).is_none());
    let wanted = |page: usize| -> bool {
        let leaf = page.div_ceil(2);
        shown_at(leaf).is_some()
            || (top_left == Some(leaf) && page.is_multiple_of(2))
            || (top_right == Some(leaf) && page % 2 == 1)
    };
    let mut textures: Vec<Option<Texture>> = Vec::new();
    for (k, image) in plan.page_images.iter().enumerate() {
        textures.push(match image {
            Some(image) if wanted(k + 1) => Some(Texture::decode(image, paths[k])?),
            _ => None,
        });
    }
    let cover_paths = book.cover_images.named();
    let mut cover_textures: Vec<Option<Texture>> = Vec::new();
    for (image, (_, path)) in plan.cover_images.iter().zip(cover_paths) {
        cover_textures.push(match (image, path) {
            (Some(image), Some(path)) => Some(Texture::decode(image, path)?),
            _ => None,
        });
    }

    let mut items: Vec<Item> = Vec::new();
    // The leaves.
    let keys: Vec<f64> = plan.keys.iter().map(|u| u * duration).collect();
    let mesh = &plan.mesh;
    let uvs: Vec<Vec2> = mesh.uvs().into_iter().map(Vec2::from).collect();
    for leaf in 1..=layout.leaves {
        let (shape, angle) = if let Some(forward) = shown_at(leaf) {
            let mut p = vec![Vec3::ZERO; mesh.vertex_count()];
            let mut n = p.clone();
            for (k, w) in crate::playback::weights(&keys, plan.book.interpolation.blend(), forward) {
                for (i, (a, b)) in plan.shapes[k].0.iter().zip(&plan.shapes[k].1).enumerate() {
                    p[i] += w as f32 * *a;
                    n[i] += w as f32 * *b;
                }
            }
            (Some((p, n)), plan.spin.angle(plan.spin_keys.shown(forward)))
        } else {
            (
                None,
                if landed[leaf - 1] {
                    std::f64::consts::PI
                } else {
                    0.0
                },
            )
        };
        let (p, n) = shape.as_ref().unwrap_or(&plan.shapes[0]);
        let offset = mirror(layout.binding(leaf) - DVec3::new(0.0, 0.0, 0.5 * layout.paper));
        let axle = mirror(layout.axle_point());
        let place =
            |v: Vec3| (axle + crate::curl::rotate(offset + unmap(v).as_dvec3(), sign * angle)).as_vec3();
        let turn_normal = |v: Vec3| crate::curl::rotate(unmap(v).as_dvec3(), sign * angle).as_vec3();
        let print = |page: usize| textures.get(page - 1).and_then(Option::as_ref);
        let parts = mesh
            .parts()
            .into_iter()
            .map(|part| {
                let (colour, texture) = match part {
                    Part::Front => (palette::PICTURE_PAPER, print(2 * leaf - 1)),
                    Part::Back => (palette::PICTURE_PAPER, print(2 * leaf)),
                    Part::Rim => (palette::PICTURE_RIM, None),
                };
                (mesh.triangles(part).to_vec(), colour, texture)
            })
            .collect();
        items.push(Item {
            positions: p.iter().map(|&v| place(v)).collect(),
            normals: n.iter().map(|&v| turn_normal(v).normalize_or_zero()).collect(),
            uvs: uvs.clone(),
            parts,
        });
    }

    // The boards and the spine, hinged as the cover's clips move them.
    if layout.covers {
        let (w, h) = layout.board_size();
        let (t, m) = (layout.board, layout.margin);
        let closing = match clip.as_str() {
            "close" => time / duration,
            "open" => 1.0 - time / duration,
            _ => 0.0,
        };
        let (spine_angle, board_angle) = motion::hinges(closing);
        let cloth = palette::rgb(palette::cover(book.cover == super::Cover::Hard));
        let hinge = mirror(layout.spine_hinge());
        let cover_hinge = mirror(layout.cover_hinge());
        let lay = mirror(DVec3::new(0.0, -m, -t));
        let back_at = mirror(DVec3::new(0.5 * layout.gap, -m, 0.0));
        let cover = |k: usize| cover_textures[k].as_ref();
        let (s, g) = (sign * spine_angle, sign * board_angle);
        let board = |width: f64, extends: f64| super::boards::board_mesh(width, h, t, extends * sign, &plan);
        items.push(board_item(
            board(w, 1.0),
            cloth,
            [cover(2), cover(3)],
            unmap,
            &|v| back_at + v,
            0.0,
        ));
        items.push(board_item(
            board(layout.gap, -1.0),
            cloth,
            [None, None],
            unmap,
            &|v| hinge + crate::curl::rotate(lay + v, s),
            s,
        ));
        items.push(board_item(
            board(w, -1.0),
            cloth,
            [cover(1), cover(0)],
            unmap,
            &|v| hinge + crate::curl::rotate(cover_hinge + crate::curl::rotate(lay + v, g), s),
            s + g,
        ));
    }
    Ok(render(&items, picture))
}

/// A board to draw: `mesh` placed by `place` (page frame) and turned by `turn` (its normals),
/// its top and bottom printed with `faces` where they are.
fn board_item<'t>(
    mesh: super::boards::BoardMesh,
    colour: Vec3,
    faces: [Option<&'t Texture>; 2],
    unmap: impl Fn(Vec3) -> Vec3,
    place: &dyn Fn(DVec3) -> DVec3,
    turn: f64,
) -> Item<'t> {
    let [(_, top), (_, bottom), (_, edges)] = mesh.parts;
    Item {
        positions: mesh
            .positions
            .iter()
            .map(|&v| place(unmap(v).as_dvec3()).as_vec3())
            .collect(),
        normals: mesh
            .normals
            .iter()
            .map(|&v| crate::curl::rotate(unmap(v).as_dvec3(), turn).as_vec3())
            .collect(),
        uvs: mesh.uvs.iter().map(|&uv| Vec2::from(uv)).collect(),
        parts: vec![
            (top, colour, faces[0]),
            (bottom, colour, faces[1]),
            (edges, colour, None),
        ],
    }
}

/// Draws `items` through a camera that keeps all of them in view, on a table.
fn render(items: &[Item], picture: &BookPicture) -> Picture {
    let (lo, hi) = items.iter().flat_map(|i| i.positions.iter()).fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let camera = Camera::fit(picture.view, picture.cell, lo, hi);
    let mut canvas = camera.canvas();
    // The table, under everything.
    let (c, r) = (0.5 * (lo + hi), 2.0 * (hi - lo).max_element());
    let z = lo.z - 1e-4 * r;
    camera.ground(
        &mut canvas,
        [
            Vec3::new(c.x - r, c.y - r, z),
            Vec3::new(c.x + r, c.y - r, z),
            Vec3::new(c.x + r, c.y + r, z),
            Vec3::new(c.x - r, c.y + r, z),
        ],
    );
    for item in items {
        let vertices = Vertices {
            positions: &item.positions,
            normals: &item.normals,
            uvs: &item.uvs,
        };
        for (triangles, colour, texture) in &item.parts {
            camera.paint(&mut canvas, &vertices, triangles, *colour, *texture);
        }
    }
    camera.picture(&canvas)
}

/// Draws `book` as `picture` says and writes it to `path` (a `.png`), put in place as
/// exports are.
pub fn picture_book(path: impl AsRef<Path>, book: &Book, picture: &BookPicture) -> Result<u64> {
    picture_book_with(path, book, picture, &crate::Control::default())
}

/// [`picture_book`] with cancellation: once [`crate::Control::cancel`] is raised it stops
/// within a few measures, writes nothing and returns [`Error::Cancelled`].
pub fn picture_book_with(
    path: impl AsRef<Path>,
    book: &Book,
    picture: &BookPicture,
    control: &crate::Control,
) -> Result<u64> {
    let path = path.as_ref();
    if book.compress {
        return Err(Error::option(
            Opt::Compress,
            "applies to glTF output only (.glb, .gltf), whose buffer views EXT_meshopt_compression compresses; a .png picture has none",
        ));
    }
    crate::files::names::check_destination_dir(path)?;
    crate::files::names::check_outputs(path, &[path.to_owned()], &book.inputs())?;
    let drawn = draw_stopping(book, picture, control.cancel)?;
    control.check().map_err(|e| crate::files::io_error(path, e))?;
    let mut staging = crate::files::staging::Staging::default();
    let size = (drawn.width, drawn.height);
    let bytes = staging.write(path, |w| {
        crate::preview::write_png(w, size, 1, std::iter::once(Ok(drawn)), None)
    })?;
    staging.commit()?;
    Ok(bytes)
}
