//! A small depth-tested triangle rasterizer: perspective-correct attributes, a depth buffer,
//! and back faces culled, as engines draw a closed or single-sided mesh by default.

use glam::{Vec2, Vec3};

/// One projected vertex: pixel position, view-space depth, and the attributes to interpolate.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projected {
    /// Pixel coordinates, x to the right, y down.
    pub(crate) pixel: Vec2,
    /// Distance along the view direction (positive in front of the camera).
    pub(crate) depth: f32,
    /// Unit normal, in the scene's frame.
    pub(crate) normal: Vec3,
    /// Texture coordinates (origin top-left).
    pub(crate) uv: Vec2,
}

/// What a drawn pixel needs to be shaded.
pub(crate) struct Fragment {
    pub(crate) normal: Vec3,
    pub(crate) uv: Vec2,
}

/// An RGB image with a depth buffer.
pub(crate) struct Canvas {
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// Linear RGB, row by row from the top.
    pub(crate) color: Vec<Vec3>,
    depth: Vec<f32>,
}

impl Canvas {
    /// A canvas filled with `background`, nothing drawn.
    pub(crate) fn new(width: u32, height: u32, background: impl Fn(f32) -> Vec3) -> Canvas {
        let mut color = Vec::with_capacity((width * height) as usize);
        for y in 0..height {
            let c = background(y as f32 / height.max(1) as f32);
            color.extend(std::iter::repeat_n(c, width as usize));
        }
        Canvas {
            width,
            height,
            color,
            depth: vec![f32::INFINITY; (width * height) as usize],
        }
    }

    /// Draws one triangle whose corners are counter-clockwise seen from its front (in pixel
    /// coordinates with y down, that is a negative signed area); a triangle seen from behind
    /// is culled. `shade` gives each covered pixel's colour from the interpolated normal and
    /// texture coordinates; the nearest surface wins.
    pub(crate) fn triangle(&mut self, v: [Projected; 3], shade: &impl Fn(&Fragment) -> Vec3) {
        let [a, b, c] = v;
        let area = edge(a.pixel, b.pixel, c.pixel);
        // y points down, so a front-facing (counter-clockwise on screen) triangle has a
        // negative area here.
        if area >= 0.0 || !area.is_finite() {
            return;
        }
        let lo = a.pixel.min(b.pixel).min(c.pixel).floor().max(Vec2::ZERO);
        let hi = a
            .pixel
            .max(b.pixel)
            .max(c.pixel)
            .ceil()
            .min(Vec2::new(self.width as f32 - 1.0, self.height as f32 - 1.0));
        if lo.x > hi.x || lo.y > hi.y {
            return;
        }
        // Perspective-correct interpolation: attributes over depth, and 1 / depth.
        let inv = [1.0 / a.depth, 1.0 / b.depth, 1.0 / c.depth];
        for y in lo.y as u32..=hi.y as u32 {
            for x in lo.x as u32..=hi.x as u32 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let (w0, w1, w2) = (
                    edge(b.pixel, c.pixel, p) / area,
                    edge(c.pixel, a.pixel, p) / area,
                    edge(a.pixel, b.pixel, p) / area,
                );
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let (p0, p1, p2) = (w0 * inv[0], w1 * inv[1], w2 * inv[2]);
                let one_over_depth = p0 + p1 + p2;
                let depth = 1.0 / one_over_depth;
                let i = (y * self.width + x) as usize;
                if depth >= self.depth[i] {
                    continue;
                }
                self.depth[i] = depth;
                let fragment = Fragment {
                    normal: ((a.normal * p0 + b.normal * p1 + c.normal * p2) * depth).normalize_or_zero(),
                    uv: (a.uv * p0 + b.uv * p1 + c.uv * p2) * depth,
                };
                self.color[i] = shade(&fragment);
            }
        }
    }

    /// The canvas shrunk by `factor` in each direction (box filter), as 8-bit sRGB.
    pub(crate) fn downsample_srgb(&self, factor: u32) -> Vec<u8> {
        let (w, h) = (self.width / factor, self.height / factor);
        let mut out = Vec::with_capacity((w * h * 3) as usize);
        let weight = 1.0 / (factor * factor) as f32;
        for y in 0..h {
            for x in 0..w {
                let mut sum = Vec3::ZERO;
                for dy in 0..factor {
                    let row = ((y * factor + dy) * self.width + x * factor) as usize;
                    for c in &self.color[row..row + factor as usize] {
                        sum += *c;
                    }
                }
                let c = sum * weight;
                out.extend(c.to_array().map(linear_to_srgb8));
            }
        }
        out
    }
}

/// Twice the signed area of (a, b, p).
#[inline]
fn edge(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

/// An 8-bit sRGB value for a linear one in [0, 1].
pub(crate) fn linear_to_srgb8(v: f32) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// The linear value of an 8-bit sRGB one.
pub(crate) fn srgb8_to_linear(v: u8) -> f32 {
    let s = f32::from(v) / 255.0;
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertex(x: f32, y: f32, depth: f32) -> Projected {
        Projected {
            pixel: Vec2::new(x, y),
            depth,
            normal: Vec3::Z,
            uv: Vec2::ZERO,
        }
    }

    #[test]
    fn front_faces_are_drawn_back_faces_culled_and_the_nearest_wins() {
        let mut canvas = Canvas::new(8, 8, |_| Vec3::ZERO);
        // Counter-clockwise on screen (y down): (0,0) → (0,8) → (8,0).
        let front = [
            vertex(0.0, 0.0, 2.0),
            vertex(0.0, 8.0, 2.0),
            vertex(8.0, 0.0, 2.0),
        ];
        canvas.triangle(front, &|_| Vec3::X);
        assert_eq!(canvas.color[0], Vec3::X);
        let back = [front[0], front[2], front[1]];
        canvas.triangle(back, &|_| Vec3::Y);
        assert_eq!(canvas.color[0], Vec3::X, "a back face was drawn");
        let nearer = front.map(|v| Projected { depth: 1.0, ..v });
        canvas.triangle(nearer, &|_| Vec3::Z);
        assert_eq!(canvas.color[0], Vec3::Z);
        let farther = front.map(|v| Projected { depth: 3.0, ..v });
        canvas.triangle(farther, &|_| Vec3::Y);
        assert_eq!(
            canvas.color[0],
            Vec3::Z,
            "a farther face was drawn over a nearer one"
        );
        // The far corner of the square is outside the triangle.
        assert_eq!(canvas.color[63], Vec3::ZERO);
    }

    #[test]
    fn srgb_round_trips() {
        for v in 0..=255u8 {
            assert_eq!(linear_to_srgb8(srgb8_to_linear(v)), v);
        }
    }
}
