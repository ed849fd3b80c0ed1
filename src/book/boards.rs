//! The covers' geometry and colours: each board (the covers and the spine) a box the writer
//! and the picture both draw.

use super::plan::Plan;
use crate::model::mesh::Part;
use glam::{DVec3, Vec3};

/// A board: a box from its binding edge (x = 0) to `extends` × its width (x positive or
/// negative), y from 0 to its height, z from 0 to its thickness; its top face reads as a
/// page's front does, its bottom as a page's back. Vertices: top, bottom, then the four
/// sides; positions and normals in output coordinates.
pub(super) struct BoardMesh {
    pub(super) positions: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
    pub(super) uvs: Vec<[f32; 2]>,
    pub(super) parts: [(Part, Vec<[u32; 3]>); 3],
}

pub(super) fn board_mesh(width: f64, height: f64, thickness: f64, extends: f64, plan: &Plan) -> BoardMesh {
    let map = |p: DVec3| plan.book.orientation.map(p.as_vec3());
    let (w, h, t) = (width * extends, height, thickness);
    let corner = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    // Each face's corners counter-clockwise seen from outside (for `extends` 1), with its
    // outward normal.
    let faces: [([DVec3; 4], DVec3); 6] = [
        (
            [
                corner(0.0, 0.0, t),
                corner(w, 0.0, t),
                corner(w, h, t),
                corner(0.0, h, t),
            ],
            DVec3::Z,
        ),
        (
            [
                corner(0.0, 0.0, 0.0),
                corner(0.0, h, 0.0),
                corner(w, h, 0.0),
                corner(w, 0.0, 0.0),
            ],
            DVec3::NEG_Z,
        ),
        (
            [
                corner(0.0, 0.0, 0.0),
                corner(w, 0.0, 0.0),
                corner(w, 0.0, t),
                corner(0.0, 0.0, t),
            ],
            DVec3::NEG_Y,
        ),
        (
            [
                corner(w, 0.0, 0.0),
                corner(w, h, 0.0),
                corner(w, h, t),
                corner(w, 0.0, t),
            ],
            DVec3::X * extends,
        ),
        (
            [
                corner(w, h, 0.0),
                corner(0.0, h, 0.0),
                corner(0.0, h, t),
                corner(w, h, t),
            ],
            DVec3::Y,
        ),
        (
            [
                corner(0.0, h, 0.0),
                corner(0.0, 0.0, 0.0),
                corner(0.0, 0.0, t),
                corner(0.0, h, t),
            ],
            DVec3::NEG_X * extends,
        ),
    ];
    let mut mesh = BoardMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        parts: [
            (Part::Front, Vec::new()),
            (Part::Back, Vec::new()),
            (Part::Rim, Vec::new()),
        ],
    };
    for (f, (corners, normal)) in faces.iter().enumerate() {
        let first = mesh.positions.len() as u32;
        for c in corners {
            mesh.positions.push(map(*c));
            mesh.normals.push(map(*normal));
            // Distance from the binding edge as a fraction of the width, and up the board.
            let (across, up) = ((c.x / w) as f32, (c.y / h) as f32);
            // The top reads as a page's front, the bottom as its back once turned over; a
            // board reaching the other way (a mirror image) reads from its other edge.
            let from_binding = (f == 0) == (extends > 0.0);
            let u = match f {
                0 | 1 if from_binding => across,
                0 | 1 => 1.0 - across,
                _ => 0.0,
            };
            mesh.uvs.push([u, 1.0 - up]);
        }
        let (a, b, c, d) = (first, first + 1, first + 2, first + 3);
        let mut tris = [[a, b, c], [a, c, d]];
        if extends < 0.0 {
            // Mirrored: the same corners wind the other way.
            for t in &mut tris {
                t.swap(1, 2);
            }
        }
        mesh.parts[f.min(2)].1.extend(tris);
    }
    mesh
}
