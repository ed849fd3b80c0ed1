//! How a picture is taken: a perspective camera fitted to a box, the light, the sky behind
//! and the ground below, and the paint of each surface (see [`crate::format::palette`]). The
//! page's previews and the book's pictures are taken alike.

use super::raster::{Canvas, Fragment, Projected};
use super::{Picture, SUPERSAMPLE, Texture, View};
use crate::format::palette;
use glam::{Vec2, Vec3};

/// A perspective camera, 30° high, fitted to a box, with its lights.
pub(crate) struct Camera {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// Pixels per unit of tan(angle off axis).
    focal: f32,
    centre: Vec2,
    /// The canvas's size: the picture's, [`SUPERSAMPLE`] times over.
    size: (u32, u32),
    /// Whether the camera is above the ground (and so sees it).
    above: bool,
    light: Vec3,
    fill: Vec3,
}

/// Vertices to draw: positions and unit normals (the scene's frame, z up) and texture
/// coordinates (origin top-left), by index.
pub(crate) struct Vertices<'a> {
    pub(crate) positions: &'a [Vec3],
    pub(crate) normals: &'a [Vec3],
    pub(crate) uvs: &'a [Vec2],
}

impl Camera {
    /// A camera looking from `view` at the box `lo`…`hi` (the scene's frame, z up) for a
    /// picture of `cell` pixels: aimed at the box's centre, as near as keeps all of the box
    /// within 92% of the picture, and the picture then centred on the box.
    pub(crate) fn fit(view: View, cell: (u32, u32), lo: Vec3, hi: Vec3) -> Camera {
        let corners: Vec<Vec3> = (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let target = 0.5 * (lo + hi);
        let (az, el) = view.angles();
        let (az, el) = (az.to_radians() as f32, el.to_radians() as f32);
        // From the target towards the eye: azimuth 0 is in front of the bottom edge (−y).
        let back = Vec3::new(az.sin() * el.cos(), -az.cos() * el.cos(), el.sin());
        let forward = -back;
        // Screen up: the scene's up (+z), or +y looking straight down or up.
        let world_up = if el.abs() > 89f32.to_radians() {
            Vec3::Y
        } else {
            Vec3::Z
        };
        let right = forward.cross(world_up).normalize();
        let up = right.cross(forward);
        let (sw, sh) = (cell.0 * SUPERSAMPLE, cell.1 * SUPERSAMPLE);
        let fov = 30f32.to_radians();
        let focal = 0.5 * sh as f32 / (0.5 * fov).tan();
        let half = Vec2::new(0.5 * sw as f32, 0.5 * sh as f32);
        let mut camera = Camera {
            eye: target,
            right,
            up,
            forward,
            focal,
            centre: half,
            size: (sw, sh),
            above: el > 0.0,
            light: Vec3::new(-0.35, -0.45, 0.82).normalize(),
            fill: Vec3::new(0.6, 0.2, 0.4).normalize(),
        };
        // The nearest distance at which the box's projection fits, by bisection (the
        // projection shrinks as the camera backs away) from just outside the box's sphere.
        let extent = (0.5 * (hi - lo)).length();
        let margin = 0.04 * sw.min(sh) as f32;
        let fits = |camera: &Camera| {
            let (lo, hi) = camera.bounds(&corners);
            hi.x - lo.x <= sw as f32 - 2.0 * margin && hi.y - lo.y <= sh as f32 - 2.0 * margin
        };
        let (mut near, mut far) = (1.01 * extent, 100.0 * extent);
        for _ in 0..40 {
            let mid = 0.5 * (near + far);
            camera.eye = target + back * mid;
            if fits(&camera) {
                far = mid;
            } else {
                near = mid;
            }
        }
        camera.eye = target + back * far;
        let (lo, hi) = camera.bounds(&corners);
        camera.centre += half - 0.5 * (lo + hi);
        camera
    }

    /// The pixel bounding box of `points`.
    fn bounds(&self, points: &[Vec3]) -> (Vec2, Vec2) {
        points
            .iter()
            .map(|&p| self.project(p, Vec3::Z, Vec2::ZERO).pixel)
            .fold(
                (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                |(lo, hi), p| (lo.min(p), hi.max(p)),
            )
    }

    fn project(&self, p: Vec3, normal: Vec3, uv: Vec2) -> Projected {
        let d = p - self.eye;
        let depth = d.dot(self.forward);
        let pixel = Vec2::new(
            self.centre.x + self.focal * d.dot(self.right) / depth,
            self.centre.y - self.focal * d.dot(self.up) / depth,
        );
        Projected {
            pixel,
            depth,
            normal,
            uv,
        }
    }

    /// `base` lit: a key light from above the reader's left shoulder, a fill light and an
    /// ambient term, on the side the camera sees (back faces are culled, so that is the
    /// normal's).
    fn shade(&self, base: Vec3, normal: Vec3) -> Vec3 {
        let key = normal.dot(self.light).max(0.0);
        let fill = normal.dot(self.fill).max(0.0);
        base * (0.28 + 0.72 * key + 0.18 * fill)
    }

    /// A canvas of the picture's size (supersampled) with the sky behind, nothing drawn.
    pub(crate) fn canvas(&self) -> Canvas {
        let (top, bottom) = palette::SKY;
        Canvas::new(self.size.0, self.size.1, |y| top.lerp(bottom, y))
    }

    /// Draws the quad `corners` (counter-clockwise from above, facing +z) as the ground,
    /// when the camera is above it.
    pub(crate) fn ground(&self, canvas: &mut Canvas, corners: [Vec3; 4]) {
        if !self.above {
            return;
        }
        let v = corners.map(|c| self.project(c, Vec3::Z, Vec2::ZERO));
        let shade = |f: &Fragment| self.shade(palette::GROUND, f.normal);
        canvas.triangle([v[0], v[1], v[2]], &shade);
        canvas.triangle([v[0], v[2], v[3]], &shade);
    }

    /// Draws `triangles` of `vertices` (counter-clockwise seen from their front), painted
    /// `colour`, or `print` where there is one, lit.
    pub(crate) fn paint(
        &self,
        canvas: &mut Canvas,
        vertices: &Vertices,
        triangles: &[[u32; 3]],
        colour: Vec3,
        print: Option<&Texture>,
    ) {
        let shade = |f: &Fragment| self.shade(print.map_or(colour, |t| t.sample(f.uv)), f.normal);
        for tri in triangles {
            let v = tri.map(|i| {
                let i = i as usize;
                self.project(vertices.positions[i], vertices.normals[i], vertices.uvs[i])
            });
            canvas.triangle(v, &shade);
        }
    }

    /// What was drawn on `canvas`, filtered down to the picture's size.
    pub(crate) fn picture(&self, canvas: &Canvas) -> Picture {
        Picture {
            width: self.size.0 / SUPERSAMPLE,
            height: self.size.1 / SUPERSAMPLE,
            rgb: canvas.downsample_srgb(SUPERSAMPLE),
        }
    }
}
