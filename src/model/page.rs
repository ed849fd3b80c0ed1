//! The page: a two-sided grid of quads over W × H metres in the page frame.
//!
//! Vertices are laid out row by row (y outer, x inner): grid vertex (i, j) sits at
//! `(W·i/cols, H·j/rows)` and has index `j·(cols+1) + i`. The mesh has two copies of the grid:
//! the front (indices `0..G`) and the back (`G..2G`, with `G = (cols+1)(rows+1)`), so each side
//! gets its own UVs and a normal that points out of it.
//!
//! Each quad is split along its (+x, +y) diagonal. The cone's rulings run from the apex below
//! the page's bottom edge up and out across the page, close to that diagonal, and the surface
//! is straight along rulings, so this split follows the curl more closely than the other one.

use crate::{Error, Opt, Result, limits};
use glam::DVec2;

/// The page's size in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PageSize {
    /// Width W, away from the binding. Default: 0.108 (a mass-market paperback).
    pub width: f64,
    /// Height H, along the binding. Default: 0.175.
    pub height: f64,
}

impl Default for PageSize {
    fn default() -> Self {
        PageSize {
            width: 0.108,
            height: 0.175,
        }
    }
}

/// A named paper size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Paper {
    /// The name the command line takes (`--paper NAME`).
    pub name: &'static str,
    /// Its size, portrait.
    pub size: PageSize,
    /// What it is, for help texts.
    pub about: &'static str,
}

const fn mm(width: f64, height: f64) -> PageSize {
    PageSize {
        width: width / 1000.0,
        height: height / 1000.0,
    }
}

const fn inches(width: f64, height: f64) -> PageSize {
    PageSize {
        // As `Unit` converts: 254 × 10⁻⁴ metres an inch, rounded once.
        width: width * 254.0 / 1e4,
        height: height * 254.0 / 1e4,
    }
}

/// The named paper sizes, portrait (width × height).
pub const PAPERS: &[Paper] = &[
    Paper {
        name: "paperback",
        size: mm(108.0, 175.0),
        about: "mass-market paperback, 108 × 175 mm (the default)",
    },
    Paper {
        name: "a4",
        size: mm(210.0, 297.0),
        about: "ISO A4, 210 × 297 mm",
    },
    Paper {
        name: "a5",
        size: mm(148.0, 210.0),
        about: "ISO A5, 148 × 210 mm",
    },
    Paper {
        name: "a6",
        size: mm(105.0, 148.0),
        about: "ISO A6, 105 × 148 mm",
    },
    Paper {
        name: "b5",
        size: mm(176.0, 250.0),
        about: "ISO B5, 176 × 250 mm",
    },
    Paper {
        name: "b6-jis",
        size: mm(128.0, 182.0),
        about: "JIS B6, 128 × 182 mm (tankōbon manga)",
    },
    Paper {
        name: "letter",
        size: inches(8.5, 11.0),
        about: "US Letter, 8.5 × 11 in",
    },
    Paper {
        name: "legal",
        size: inches(8.5, 14.0),
        about: "US Legal, 8.5 × 14 in",
    },
    Paper {
        name: "trade",
        size: inches(6.0, 9.0),
        about: "trade paperback, 6 × 9 in",
    },
    Paper {
        name: "digest",
        size: inches(5.5, 8.5),
        about: "digest, 5.5 × 8.5 in",
    },
    Paper {
        name: "comic",
        size: inches(6.625, 10.25),
        about: "US comic book, 6.625 × 10.25 in",
    },
];

impl PageSize {
    /// The named paper size `name` (case-insensitive), if there is one. See [`PAPERS`].
    #[must_use]
    pub fn paper(name: &str) -> Option<PageSize> {
        PAPERS
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name))
            .map(|p| p.size)
    }
}

/// `WxH`, each a number with an optional unit: `mm`, `cm`, `m` or `in` (metres when there is
/// none): `0.108x0.175`, `148mmx210mm`, `6inx9in`, `21cmx29.7cm`. A unit after the pair alone
/// applies to both: `148x210mm` is 148 mm × 210 mm. Ranges are not checked here
/// ([`Page::new`] does).
impl std::str::FromStr for PageSize {
    type Err = crate::error::ParseError;

    fn from_str(s: &str) -> std::result::Result<PageSize, Self::Err> {
        use crate::error::ParseError;
        let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(|| {
            ParseError(format!(
                "expected WIDTHxHEIGHT, like 0.108x0.175, 148x210mm or 6inx9in (got '{s}')"
            ))
        })?;
        let (w, h) = (w.trim(), h.trim());
        let bad = |side: &str, what: &str| {
            ParseError(format!(
                "page {what} must be a length from {} to {} m: a number with an optional unit mm, cm, m or in (got '{side}')",
                crate::limits::PAGE_SIDE_M.start(),
                crate::limits::PAGE_SIDE_M.end()
            ))
        };
        let (width, width_unit) = split_unit(w).ok_or_else(|| bad(w, "width"))?;
        let (height, height_unit) = split_unit(h).ok_or_else(|| bad(h, "height"))?;
        // A bare number before a unit takes that unit: 148x210mm.
        let width_unit = width_unit.or(height_unit);
        Ok(PageSize {
            width: width_unit
                .unwrap_or(Unit::METRE)
                .of(width)
                .ok_or_else(|| bad(w, "width"))?,
            height: height_unit
                .unwrap_or(Unit::METRE)
                .of(height)
                .ok_or_else(|| bad(h, "height"))?,
        })
    }
}

/// A length unit: `factor × 10^exponent` metres. A decimal number of a decimal unit converts
/// by moving its decimal point, so 14.8 cm, 148 mm and 0.148 m are the same metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    factor: f64,
    exponent: i32,
}

impl Unit {
    /// The metre.
    pub const METRE: Unit = Unit {
        factor: 1.0,
        exponent: 0,
    };
    /// The millimetre.
    pub const MILLIMETRE: Unit = Unit {
        factor: 1.0,
        exponent: -3,
    };

    /// The number written `number` (as Rust parses an `f64`) of this unit, in metres.
    #[must_use]
    pub fn of(self, number: &str) -> Option<f64> {
        let number = number.trim();
        let value: f64 = number.parse().ok()?;
        if number.contains(['e', 'E']) || !value.is_finite() {
            return Some(value * self.factor * 10f64.powi(self.exponent));
        }
        // Correctly rounded once: "14.8e-2" is the double nearest 0.148. An inch's 254 goes
        // in first (exactly, for the lengths people write), as the paper presets do.
        let digits = if self.factor == 1.0 {
            number.to_owned()
        } else {
            (value * self.factor).to_string()
        };
        format!("{digits}e{}", self.exponent).parse().ok()
    }
}

/// Length units a command line may use.
const UNITS: [(&str, Unit); 6] = [
    ("mm", Unit::MILLIMETRE),
    (
        "cm",
        Unit {
            factor: 1.0,
            exponent: -2,
        },
    ),
    (
        "in",
        Unit {
            factor: 254.0,
            exponent: -4,
        },
    ),
    (
        "um",
        Unit {
            factor: 1.0,
            exponent: -6,
        },
    ),
    (
        "µm",
        Unit {
            factor: 1.0,
            exponent: -6,
        },
    ),
    ("m", Unit::METRE),
];

/// Splits a length into its number's text and its unit (`None`: no unit), checking that the
/// number parses. Units are matched in any case (`MM`, `In`).
fn split_unit(s: &str) -> Option<(&str, Option<Unit>)> {
    let s = s.trim();
    let (number, unit) = UNITS
        .iter()
        .find_map(|(name, unit)| {
            let cut = s.len().checked_sub(name.len())?;
            (s.is_char_boundary(cut) && s[cut..].to_lowercase() == *name).then(|| (&s[..cut], Some(*unit)))
        })
        .unwrap_or((s, None));
    let number = number.trim();
    number.parse::<f64>().ok()?;
    Some((number, unit))
}

/// A length in metres from a number with an optional unit (`mm`, `cm`, `m`, `in`, `um` or
/// `µm`, in any case), in `default` units when it has none: `parse_length("1.5mm",
/// Unit::MILLIMETRE)` and `parse_length("1.5", Unit::MILLIMETRE)` are both 0.0015. `None`
/// when it is not a number.
#[must_use]
pub fn parse_length(s: &str, default: Unit) -> Option<f64> {
    let (number, unit) = split_unit(s)?;
    unit.unwrap_or(default).of(number)
}

/// How many quads the page is split into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    /// Quads across the page (along x). Default: 24.
    pub cols: u32,
    /// Quads along the binding (along y). Default: 36.
    pub rows: u32,
}

impl Default for Grid {
    fn default() -> Self {
        Grid { cols: 24, rows: 36 }
    }
}

/// Which side of the page a vertex or triangle belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The side facing up (+z) while the page lies on the right-hand side.
    Front,
    /// The side facing up once the page has been turned onto the left-hand side.
    Back,
}

/// A validated page grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Page {
    size: PageSize,
    grid: Grid,
}

impl Page {
    /// Checks the size and grid against [`limits`] and builds the page.
    pub fn new(size: PageSize, grid: Grid) -> Result<Page> {
        for (side, value) in [("width", size.width), ("height", size.height)] {
            if !(value.is_finite() && limits::PAGE_SIDE_M.contains(&value)) {
                return Err(Error::option(
                    Opt::Size,
                    format!(
                        "page {side} must be {} (got {} m)",
                        limits::describe_range(&limits::PAGE_SIDE_M, "m"),
                        limits::short_number(value)
                    ),
                ));
            }
        }
        for (side, value) in [("columns", grid.cols), ("rows", grid.rows)] {
            if !limits::GRID_QUADS.contains(&value) {
                return Err(Error::option(
                    Opt::Grid,
                    format!(
                        "{side} must be {} (got {value})",
                        limits::describe_range(&limits::GRID_QUADS, "")
                    ),
                ));
            }
        }
        Ok(Page { size, grid })
    }

    /// The page size in metres.
    #[must_use]
    pub fn size(&self) -> PageSize {
        self.size
    }

    /// The grid.
    #[must_use]
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// Vertices on one side: `(cols + 1) · (rows + 1)`.
    #[must_use]
    pub fn grid_vertex_count(&self) -> usize {
        (self.grid.cols as usize + 1) * (self.grid.rows as usize + 1)
    }

    /// Vertices of the two-sided mesh: twice [`Page::grid_vertex_count`].
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        2 * self.grid_vertex_count()
    }

    /// Triangles of the two-sided mesh: `4 · cols · rows`.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        4 * self.grid.cols as usize * self.grid.rows as usize
    }

    /// The grid vertex index of column `i`, row `j` (front side).
    #[inline]
    #[must_use]
    pub fn index(&self, i: u32, j: u32) -> u32 {
        j * (self.grid.cols + 1) + i
    }

    /// The rest position (page frame, metres) of grid vertex (i, j).
    #[inline]
    #[must_use]
    pub fn rest_point(&self, i: u32, j: u32) -> DVec2 {
        DVec2::new(
            self.size.width * f64::from(i) / f64::from(self.grid.cols),
            self.size.height * f64::from(j) / f64::from(self.grid.rows),
        )
    }

    /// Rest positions of one side's grid vertices, in index order.
    #[must_use]
    pub fn rest_points(&self) -> Vec<DVec2> {
        let mut out = Vec::with_capacity(self.grid_vertex_count());
        for j in 0..=self.grid.rows {
            for i in 0..=self.grid.cols {
                out.push(self.rest_point(i, j));
            }
        }
        out
    }

    /// Texture coordinates of one side, in index order, with the glTF/OBJ convention of the
    /// target format applied by the caller.
    ///
    /// The origin is the image's top-left corner, u to the right, v down (glTF's convention).
    /// The front reads with the binding on its left: page point (0, H) is its top-left. The
    /// back reads with the binding on its right once turned: (W, H) is its top-left. Neither
    /// is mirrored.
    #[must_use]
    pub fn uvs(&self, side: Side) -> Vec<[f32; 2]> {
        let (cols, rows) = (self.grid.cols as f32, self.grid.rows as f32);
        let mut out = Vec::with_capacity(self.grid_vertex_count());
        for j in 0..=self.grid.rows {
            for i in 0..=self.grid.cols {
                let u = i as f32 / cols;
                let v = 1.0 - j as f32 / rows;
                out.push(match side {
                    Side::Front => [u, v],
                    Side::Back => [1.0 - u, v],
                });
            }
        }
        out
    }

    /// The far ends `(column, row)` of the grid edges leaving vertex (i, j): towards its right
    /// (+x), up (+y) and diagonal (+x, +y) neighbours, those the grid has. Over every vertex,
    /// these are the unique edges of the page's triangles, each once.
    ///
    /// See also [`Page::edges`].
    #[inline]
    pub fn edges_from(&self, i: u32, j: u32) -> impl Iterator<Item = (u32, u32)> + use<> {
        let Grid { cols, rows } = self.grid;
        [(i + 1, j), (i, j + 1), (i + 1, j + 1)]
            .into_iter()
            .filter(move |&(a, b)| a <= cols && b <= rows)
    }

    /// Every unique edge of one side's triangles, as pairs of grid vertex indices: vertex by
    /// vertex in index order, each with its [`Page::edges_from`].
    pub fn edges(&self) -> impl Iterator<Item = (u32, u32)> + use<> {
        let page = *self;
        (0..=page.grid.rows).flat_map(move |j| {
            (0..=page.grid.cols).flat_map(move |i| {
                let here = page.index(i, j);
                page.edges_from(i, j).map(move |(a, b)| (here, page.index(a, b)))
            })
        })
    }

    /// Triangles of the two-sided mesh, counter-clockwise seen from outside their side: the
    /// front's first (indices into the front copy), then the back's (into the back copy).
    #[must_use]
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        let back = self.grid_vertex_count() as u32;
        let mut out = Vec::with_capacity(self.triangle_count());
        for side in [Side::Front, Side::Back] {
            for j in 0..self.grid.rows {
                for i in 0..self.grid.cols {
                    let a = self.index(i, j);
                    let b = self.index(i + 1, j);
                    let c = self.index(i + 1, j + 1);
                    let d = self.index(i, j + 1);
                    match side {
                        Side::Front => {
                            out.push([a, b, c]);
                            out.push([a, c, d]);
                        }
                        Side::Back => {
                            out.push([back + a, back + c, back + b]);
                            out.push([back + a, back + d, back + c]);
                        }
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn page() -> Page {
        Page::new(
            PageSize {
                width: 0.6,
                height: 0.9,
            },
            Grid { cols: 3, rows: 4 },
        )
        .unwrap()
    }

    #[test]
    fn counts_agree_with_buffers() {
        let p = page();
        assert_eq!(p.rest_points().len(), 20);
        assert_eq!(p.vertex_count(), 40);
        assert_eq!(p.triangles().len(), p.triangle_count());
        // Every triangle edge is one of the page's edges, each listed once.
        let g = p.grid_vertex_count() as u32;
        let edges: std::collections::HashSet<(u32, u32)> = p.edges().collect();
        // 3 × 5 horizontal, 4 × 4 vertical, 3 × 4 diagonal.
        assert_eq!(edges.len(), 15 + 16 + 12);
        assert_eq!(p.edges().count(), edges.len());
        for t in p.triangles() {
            for k in 0..3 {
                let (a, b) = (t[k] % g, t[(k + 1) % 3] % g);
                assert!(edges.contains(&(a.min(b), a.max(b))), "{a}-{b}");
            }
        }
    }

    #[test]
    fn triangles_face_their_own_side() {
        let p = page();
        let rest = p.rest_points();
        let g = p.grid_vertex_count() as u32;
        for t in p.triangles() {
            let [a, b, c] = t.map(|k| rest[(k % g) as usize]);
            let z = (b - a).perp_dot(c - a);
            if t[0] < g {
                assert!(z > 0.0, "front triangle {t:?} is not counter-clockwise from +z");
            } else {
                assert!(z < 0.0, "back triangle {t:?} is not counter-clockwise from -z");
            }
        }
    }

    #[test]
    fn uv_corners_read_the_right_way_round() {
        let p = page();
        let (front, back) = (p.uvs(Side::Front), p.uvs(Side::Back));
        let top_left_front = p.index(0, 4) as usize; // binding, top
        let top_left_back = p.index(3, 4) as usize; // outer edge, top
        let bottom_right_back = p.index(0, 0) as usize;
        assert_eq!(front[top_left_front], [0.0, 0.0]);
        assert_eq!(back[top_left_back], [0.0, 0.0]);
        assert_eq!(back[bottom_right_back], [1.0, 1.0]);
    }

    #[test]
    fn sizes_parse_with_units_and_presets_are_portrait() {
        let close = |a: PageSize, w: f64, h: f64| (a.width - w).abs() < 1e-12 && (a.height - h).abs() < 1e-12;
        let parse = |s: &str| s.parse::<PageSize>();
        assert!(close(parse("148mmx210mm").unwrap(), 0.148, 0.210));
        assert!(close(parse("6inx9in").unwrap(), 0.1524, 0.2286));
        assert!(close(parse("21cm x 29.7cm").unwrap(), 0.21, 0.297));
        assert!(close(parse("0.108x0.175").unwrap(), 0.108, 0.175));
        assert!(close(parse("0.2mx300mm").unwrap(), 0.2, 0.3));
        let refused = |s: &str| parse(s).unwrap_err().to_string();
        assert!(refused("6ftx9ft").contains("mm, cm, m or in"));
        assert!(refused("6in").contains("WIDTHxHEIGHT"));
        assert!(close(PageSize::paper("A4").unwrap(), 0.21, 0.297));
        assert_eq!(PageSize::paper("paperback"), Some(PageSize::default()));
        for p in PAPERS {
            assert!(p.size.width < p.size.height, "{} is portrait", p.name);
            Page::new(p.size, Grid::default()).unwrap();
        }
    }

    #[test]
    fn refuses_bad_sizes_and_grids() {
        for (w, h) in [(0.0, 1.0), (1.0, -1.0), (f64::NAN, 1.0), (1.0, f64::INFINITY)] {
            let e = Page::new(PageSize { width: w, height: h }, Grid::default()).unwrap_err();
            assert!(e.to_string().starts_with("size: page "), "{e}");
        }
        let e = Page::new(PageSize::default(), Grid { cols: 0, rows: 4 }).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("grid: columns must be 1 to 4096 (got 0)"),
            "{e}"
        );
    }
}
