//! Where the page sits in the output: the book's orientation in the output's coordinates, its
//! reading direction, and the page's thickness. Every writer and the preview place the page
//! the same way, through [`super::MeshLayout`].

use crate::page::PageSize;
use crate::turn::{self, Turn};
use crate::{Error, Opt, Result, limits};
use glam::Vec3;

/// Where the book lies in the output's coordinates (Y-up, right-handed, metres).
///
/// The page frame has x away from the binding, y along the binding, z out of the page.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Orientation {
    /// On the ground (the XZ plane), page facing +Y, binding along the Z axis, the page
    /// starting on +X and landing on −X: page (x, y, z) → (x, z, −y).
    #[default]
    Flat,
    /// On a reading stand: page in the XY plane facing +Z, binding along the Y axis:
    /// page (x, y, z) → (x, y, z).
    Upright,
}

impl Orientation {
    /// Maps a page-frame point or normal into output coordinates.
    #[inline]
    #[must_use]
    pub fn map(self, v: Vec3) -> Vec3 {
        match self {
            Orientation::Flat => Vec3::new(v.x, v.z, -v.y),
            Orientation::Upright => v,
        }
    }

    /// Maps an output point or normal back into the page frame: the inverse of
    /// [`Orientation::map`].
    #[inline]
    #[must_use]
    pub fn unmap(self, v: Vec3) -> Vec3 {
        match self {
            Orientation::Flat => Vec3::new(v.x, -v.z, v.y),
            Orientation::Upright => v,
        }
    }

    /// The short name: `flat` or `upright`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Orientation::Flat => "flat",
            Orientation::Upright => "upright",
        }
    }
}

/// The reading direction of the book.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Direction {
    /// Left to right (Latin scripts): pages start on the right and turn to the left.
    #[default]
    Ltr,
    /// Right to left (Arabic, Hebrew, manga): pages start on the left and turn to the right.
    Rtl,
}

impl Direction {
    /// The short name: `ltr` or `rtl`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Direction::Ltr => "ltr",
            Direction::Rtl => "rtl",
        }
    }
}

/// How one page is placed: orientation, reading direction and thickness.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Placement {
    /// Where the book lies. Default: [`Orientation::Flat`].
    pub orientation: Orientation,
    /// The reading direction. Default: [`Direction::Ltr`].
    pub direction: Direction,
    /// Page thickness in metres; 0 is the bare sheet (see [`crate::limits::THICKNESS_M`]).
    pub thickness: f64,
}

/// Checks a page thickness (metres) against [`limits::THICKNESS_M`] and
/// [`limits::THICKNESS_MIN_M`], and against the turn: the faces sit h/2 either side of the
/// mid-surface, so they stay apart only while h/2 is below the tightest radius of curvature of
/// the curl, `|Ay| tan θ` (at the page point nearest the apex), at every instant of the turn
/// ([`turn::tightest_radius`]) and at the sampled `times`.
pub fn check_thickness(
    turn: &Turn,
    size: PageSize,
    times: impl IntoIterator<Item = f64>,
    thickness: f64,
) -> Result<()> {
    check_thickness_range(thickness)?;
    if thickness == 0.0 {
        return Ok(());
    }
    if let Some((radius, t)) = turn::tightest_radius(turn, size, times)
        && 0.5 * thickness >= radius
    {
        return Err(Error::option(
            Opt::Thickness,
            format!(
                "{} mm is too thick for this turn: at t = {t:.3} the curl's tightest radius is {:.2} mm, and the faces would cross unless the thickness is under twice that",
                thickness * 1e3,
                radius * 1e3
            ),
        ));
    }
    Ok(())
}

/// Checks a page thickness (metres) against [`limits::THICKNESS_M`] and
/// [`limits::THICKNESS_MIN_M`] alone, for what has no turn to check it against (a shader).
#[cfg_attr(not(feature = "shader"), allow(dead_code))]
pub fn check_thickness_range(thickness: f64) -> Result<()> {
    let in_range = thickness == 0.0 || thickness >= limits::THICKNESS_MIN_M;
    if !(thickness.is_finite() && limits::THICKNESS_M.contains(&thickness) && in_range) {
        return Err(Error::invalid(
            Opt::Thickness,
            format!("{} mm", limits::short_number(thickness * 1e3)),
            format!(
                "0 (no thickness) or {} to {} mm",
                limits::THICKNESS_MIN_M * 1e3,
                limits::THICKNESS_M.end() * 1e3
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_orientation_is_a_rotation() {
        let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
        let m = |v| Orientation::Flat.map(v);
        assert_eq!(m(x).cross(m(y)), m(z)); // right-handed stays right-handed
        assert_eq!(m(z), Vec3::Y); // the page faces up
    }

    #[test]
    fn unmap_undoes_map() {
        let v = Vec3::new(1.0, 2.0, 3.0);
        for o in [Orientation::Flat, Orientation::Upright] {
            assert_eq!(o.unmap(o.map(v)), v, "{o:?}");
        }
    }
}
