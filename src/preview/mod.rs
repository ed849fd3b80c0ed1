//! Pictures of a turn without a 3D program: a contact sheet of frames (PNG) or the whole turn
//! as an animated PNG, drawn by a small software rasterizer from the exported mesh itself.
//!
//! What is drawn is what an export holds: the same vertices, normals, texture coordinates,
//! parts and prints, frame by frame, seen through a perspective camera that keeps the whole
//! turn in view (the same camera for every frame). Back faces are culled, as engines do for
//! single-sided materials; surfaces are depth-tested and lit with the mesh's own normals (a
//! key light from above the reader's left shoulder, a fill light and an ambient term). The
//! book's resting pages are drawn as a grey bed on both sides of the binding, just below the
//! page, so the page is seen against the book it turns over. Pictures are rendered at twice
//! their size and filtered down.
//!
//! The camera works in the page frame (x away from the binding, y along it, z up out of the
//! book), whatever `--orientation` the export would use: orientation only changes how a file
//! stores the same book. See [`View`].

pub(crate) mod camera;
mod font;
pub(crate) mod raster;

use crate::files::Control;
use crate::model::frame::FrameBuf;
use crate::model::mesh::{MeshLayout, Part};
use crate::options::Options;
use crate::{Error, Opt, Result};
use camera::{Camera, Vertices};
use glam::{Vec2, Vec3};
use raster::srgb8_to_linear;
use std::path::{Path, PathBuf};

/// Where the camera looks at the book from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub enum View {
    /// From the reader's seat: in front of the book's bottom edge, 40° up, a little to the
    /// left (azimuth −20°).
    #[default]
    Reader,
    /// Straight down on the open book, the page's top edge at the top of the picture.
    Above,
    /// Straight up from under the book (through it: the bed is not drawn).
    Below,
    /// Along the binding from the bottom edge, 8° up: the turn's profile.
    Spine,
    /// Any direction: azimuth (degrees, 0 in front of the bottom edge, positive to the right,
    /// towards the page's start side) and elevation (degrees above the book, −90 to 90).
    Orbit {
        /// Degrees about the book's vertical axis; 0 faces the bottom edge.
        azimuth: f64,
        /// Degrees above the book's plane.
        elevation: f64,
    },
}

impl View {
    /// The named views, as [`View`]'s [`FromStr`](std::str::FromStr) takes them.
    pub const NAMES: [&'static str; 4] = ["reader", "above", "below", "spine"];
}

/// A view's name (case-insensitive, one of [`View::NAMES`]) or `AZ,EL` in degrees.
impl std::str::FromStr for View {
    type Err = crate::error::ParseError;

    fn from_str(s: &str) -> std::result::Result<View, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "reader" => return Ok(View::Reader),
            "above" => return Ok(View::Above),
            "below" => return Ok(View::Below),
            "spine" => return Ok(View::Spine),
            _ => {}
        }
        let bad = || {
            crate::error::ParseError(format!(
                "expected one of {} or AZIMUTH,ELEVATION in degrees (elevation -90 to 90), like 30,45 (got '{s}')",
                View::NAMES.join(", ")
            ))
        };
        let (az, el) = s.split_once(',').ok_or_else(bad)?;
        let (azimuth, elevation): (f64, f64) = (
            az.trim().parse().map_err(|_| bad())?,
            el.trim().parse().map_err(|_| bad())?,
        );
        if !(azimuth.is_finite() && elevation.is_finite() && (-90.0..=90.0).contains(&elevation)) {
            return Err(bad());
        }
        Ok(View::Orbit { azimuth, elevation })
    }
}

impl View {
    /// (azimuth, elevation) in degrees.
    pub(crate) fn angles(self) -> (f64, f64) {
        match self {
            View::Reader => (-20.0, 40.0),
            View::Above => (0.0, 90.0),
            View::Below => (0.0, -90.0),
            View::Spine => (0.0, 8.0),
            View::Orbit { azimuth, elevation } => (azimuth, elevation),
        }
    }
}

/// What a preview draws. Override single fields with `Preview { shots: 6, ..Default::default() }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Preview {
    /// Where the camera looks from. Default: [`View::Reader`].
    pub view: View,
    /// Width × height of each picture in pixels; see [`crate::limits::PREVIEW_SIDE`].
    /// Default: 320 × 240.
    pub cell: (u32, u32),
    /// Frames on a contact sheet, evenly spread over the turn, both ends included; see
    /// [`crate::limits::PREVIEW_SHOTS`]. Default: 9.
    pub shots: usize,
    /// Pictures per row of a contact sheet. Default: none (as square a sheet as the shots
    /// allow).
    pub columns: Option<usize>,
    /// Write every frame of the export as an animated PNG (APNG) that plays at the export's
    /// fps, instead of a contact sheet. Default: false.
    pub animate: bool,
    /// Label each picture of a contact sheet with its playback time in seconds. Default: true.
    pub labels: bool,
}

impl Default for Preview {
    fn default() -> Self {
        Preview {
            view: View::default(),
            cell: (320, 240),
            shots: 9,
            columns: None,
            animate: false,
            labels: true,
        }
    }
}

/// An 8-bit RGB picture.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Rows from the top, three bytes (sRGB red, green, blue) a pixel.
    pub rgb: Vec<u8>,
}

impl Picture {
    /// The pixel at (x, y) from the top-left.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y * self.width + x) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// What a preview wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct PreviewSummary {
    /// The file written.
    pub path: PathBuf,
    /// Pictures drawn: shots on a sheet, or frames of an animation.
    pub pictures: usize,
    /// Whether the file is an animated PNG (else a contact sheet).
    pub animated: bool,
    /// The written image's width and height in pixels.
    pub size: (u32, u32),
    /// Bytes written.
    pub bytes: u64,
}

/// Pictures rendered at this many times their size in each direction, then filtered down.
pub(crate) const SUPERSAMPLE: u32 = 2;

/// Bytes a canvas holds for each of its samples: linear colour (three `f32`) and depth.
const CANVAS_SAMPLE_BYTES: u64 = 16;

/// Pixels between the pictures of a contact sheet, and around them.
const SHEET_GAP: u32 = 4;

/// A contact sheet's width and height in pixels, and its columns.
fn sheet_size(preview: &Preview) -> (u32, u32, usize) {
    let shots = preview.shots;
    let columns = preview
        .columns
        .unwrap_or_else(|| (shots as f64).sqrt().ceil() as usize);
    let rows = shots.div_ceil(columns);
    let (w, h) = preview.cell;
    (
        columns as u32 * (w + SHEET_GAP) + SHEET_GAP,
        rows as u32 * (h + SHEET_GAP) + SHEET_GAP,
        columns,
    )
}

/// The memory drawing a picture of `cell` pixels takes (its canvas and the picture), with
/// `written` more bytes of the image written (a contact sheet, which its encoder filters
/// into a copy of itself, or for an animation the frame being encoded), checked against
/// [`crate::limits::MEMORY_BUDGET`] before anything is drawn; `what` says what is drawn, and
/// `sheet` whether fewer shots would help.
pub(crate) fn check_memory(
    cell: (u32, u32),
    written: u64,
    sheet: bool,
    what: impl FnOnce() -> String,
) -> Result<()> {
    let pixels = u64::from(cell.0) * u64::from(cell.1);
    let canvas = pixels * u64::from(SUPERSAMPLE * SUPERSAMPLE) * CANVAS_SAMPLE_BYTES;
    let needed = canvas + 3 * pixels + 2 * written;
    let budget = crate::limits::MEMORY_BUDGET;
    if needed > budget {
        return Err(Error::option(
            Opt::Cell,
            format!(
                "{}: drawing it needs {} of memory, over the {} memory budget; give a smaller --cell{}",
                what(),
                crate::limits::human_bytes(needed),
                crate::limits::human_bytes(budget),
                if sheet { " or fewer --shots" } else { "" }
            ),
        ));
    }
    Ok(())
}

/// Draws the turn `options` describe as `preview` says and writes it to `path` (a `.png`;
/// with [`Preview::animate`] an animated PNG, `.png` or `.apng`). Written under a temporary
/// name and renamed into place, as exports are.
pub fn preview(path: impl AsRef<Path>, options: &Options, preview: &Preview) -> Result<PreviewSummary> {
    preview_with(path, options, preview, &Control::default())
}

/// [`preview`] with cancellation: once [`Control::cancel`] is raised it stops before the next
/// picture, removes its temporary file and returns [`Error::Cancelled`].
pub fn preview_with(
    path: impl AsRef<Path>,
    options: &Options,
    preview: &Preview,
    control: &Control,
) -> Result<PreviewSummary> {
    let path = path.as_ref();
    check(preview)?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let animate = preview.animate || ext.as_deref() == Some("apng");
    if !matches!(ext.as_deref(), Some("png" | "apng")) {
        return Err(Error::option(
            Opt::Output,
            format!(
                "a preview is a PNG picture: use a .png or .apng extension (got {})",
                path.display()
            ),
        ));
    }
    crate::files::names::check_destination_dir(path)?;
    crate::files::names::check_outputs(path, &[path.to_owned()], &options.inputs())?;
    let mut staging = crate::files::staging::Staging::default();
    let (size, count, bytes) = if animate {
        let (w, h) = preview.cell;
        check_memory(preview.cell, 3 * u64::from(w) * u64::from(h), false, || {
            format!("{w}x{h} frames")
        })?;
        // Drawn as they are written: one frame at a time, however many.
        let renderer = Renderer::new(options, preview)?;
        let count = renderer.frames();
        let frames = (0..count).map(|k| control.check().map(|()| renderer.draw(k)));
        let bytes = staging.write(path, |w| {
            write_png(w, preview.cell, count, frames, Some(options.fps))
        })?;
        (preview.cell, count, bytes)
    } else {
        let sheet = sheet_with(options, preview, control)?;
        let size = (sheet.width, sheet.height);
        let bytes = staging.write(path, |w| write_png(w, size, 1, std::iter::once(Ok(sheet)), None))?;
        (size, preview.shots, bytes)
    };
    staging.commit()?;
    Ok(PreviewSummary {
        path: path.to_owned(),
        pictures: count,
        animated: animate,
        size,
        bytes,
    })
}

fn check(preview: &Preview) -> Result<()> {
    let side = &crate::limits::PREVIEW_SIDE;
    for (name, value) in [("width", preview.cell.0), ("height", preview.cell.1)] {
        if !side.contains(&value) {
            return Err(Error::invalid(
                Opt::Cell,
                format!("{value} px"),
                format!("a {name} of {} to {} px", side.start(), side.end()),
            ));
        }
    }
    let shots = &crate::limits::PREVIEW_SHOTS;
    if !shots.contains(&preview.shots) {
        return Err(Error::invalid(
            Opt::Shots,
            preview.shots,
            crate::limits::describe_range(shots, ""),
        ));
    }
    if let Some(columns) = preview.columns
        && !(1..=preview.shots).contains(&columns)
    {
        return Err(Error::invalid(
            Opt::Columns,
            columns,
            format!("1 to the number of shots ({})", preview.shots),
        ));
    }
    Ok(())
}

/// `preview.shots` frames of the turn, evenly spread, on one sheet.
pub fn contact_sheet(options: &Options, preview: &Preview) -> Result<Picture> {
    sheet_with(options, preview, &Control::default())
}

/// [`contact_sheet`], stopping with [`Error::Cancelled`] before the next shot once `control`
/// is cancelled.
fn sheet_with(options: &Options, preview: &Preview, control: &Control) -> Result<Picture> {
    check(preview)?;
    let (width, height, _) = sheet_size(preview);
    check_memory(
        preview.cell,
        3 * u64::from(width) * u64::from(height),
        true,
        || {
            let (w, h) = preview.cell;
            format!(
                "{w}x{h} with {} shots: the contact sheet is {width} × {height} pixels",
                preview.shots
            )
        },
    )?;
    let shots = Options {
        frames: preview.shots.max(2),
        ..options.clone()
    };
    let renderer = Renderer::new(&shots, preview)?;
    let count = preview.shots.min(renderer.frames());
    // Shot k of S is at k / (S − 1) of the turn, which lasts (frames − 1) / fps seconds.
    let duration = (options.frames - 1) as f64 / options.fps;
    let time = |k: usize| k as f64 / (shots.frames - 1) as f64 * duration;
    let (width, height, columns) = sheet_size(preview);
    let (w, h) = preview.cell;
    let gap = SHEET_GAP;
    let mut sheet = Picture {
        width,
        height,
        rgb: vec![255; (width as usize) * (height as usize) * 3],
    };
    for k in 0..count {
        control.check().map_err(|e| crate::files::io_error_at(None, e))?;
        let frame = renderer.draw(k);
        let (x0, y0) = (
            gap + (k % columns) as u32 * (w + gap),
            gap + (k / columns) as u32 * (h + gap),
        );
        for y in 0..h {
            let src = 3 * (y * w) as usize;
            let dst = 3 * ((y0 + y) * width + x0) as usize;
            sheet.rgb[dst..dst + 3 * w as usize].copy_from_slice(&frame.rgb[src..src + 3 * w as usize]);
        }
        if preview.labels {
            let label = format!("{:.2} s", time(k));
            let scale = (h / 120).max(1);
            let (lx, ly) = (x0 + w - font::width(&label, scale) - 4 * scale, y0 + 4 * scale);
            font::draw(&label, lx, ly, scale, |x, y| {
                let i = 3 * (y * width + x) as usize;
                sheet.rgb[i..i + 3].copy_from_slice(&[40, 40, 40]);
            });
        }
    }
    Ok(sheet)
}

/// Every frame of the export `options` describe, drawn as `preview` says (its `shots` and
/// `columns` aside).
pub fn render_frames(options: &Options, preview: &Preview) -> Result<Vec<Picture>> {
    let renderer = Renderer::new(options, preview)?;
    Ok((0..renderer.frames()).map(|k| renderer.draw(k)).collect())
}

/// Draws the frames of an export one at a time, so that a preview holds one frame (and its
/// canvas) at once, however many it draws.
struct Renderer<'a> {
    options: &'a Options,
    animation: crate::Animation,
    layout: MeshLayout,
    prints: Prints,
    uvs: Vec<Vec2>,
    page: (f32, f32),
    camera: Camera,
}

impl<'a> Renderer<'a> {
    fn new(options: &'a Options, preview: &Preview) -> Result<Renderer<'a>> {
        check(preview)?;
        let animation = options.animation()?;
        let layout = options.layout(&animation);
        let prints = Prints::load(options)?;
        let uvs: Vec<Vec2> = layout.uvs().into_iter().map(Vec2::from).collect();
        let size = animation.page().size();
        let page = (size.width as f32, size.height as f32);
        // The turn sweeps a half cylinder over the binding: x in [−W, W], y in [0, H],
        // z in [0, W]. The camera keeps all of that box in view in every frame.
        let camera = Camera::fit(
            preview.view,
            preview.cell,
            Vec3::new(-page.0, 0.0, 0.0),
            Vec3::new(page.0, page.1, page.0),
        );
        Ok(Renderer {
            options,
            animation,
            layout,
            prints,
            uvs,
            page,
            camera,
        })
    }

    /// The number of frames.
    fn frames(&self) -> usize {
        self.animation.frames().len()
    }

    /// Frame `k`, drawn.
    fn draw(&self, k: usize) -> Picture {
        let n = self.layout.vertex_count();
        let (mut positions, mut normals) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        let mut frame = FrameBuf::default();
        self.animation.sample_into(k, &mut frame);
        self.layout.fill(&frame, &mut positions, &mut normals);
        let to_page = |v: Vec3| self.options.orientation.unmap(v);
        for (p, nrm) in positions.iter_mut().zip(normals.iter_mut()) {
            *p = to_page(*p);
            *nrm = to_page(*nrm);
        }
        let vertices = Vertices {
            positions: &positions,
            normals: &normals,
            uvs: &self.uvs,
        };
        draw(&self.camera, self.page, &self.layout, &vertices, &self.prints)
    }
}

/// The decoded prints, by part.
struct Prints {
    front: Option<Texture>,
    back: Option<Texture>,
}

impl Prints {
    /// The prints `options` name, read and checked as an export reads them, then decoded.
    fn load(options: &Options) -> Result<Prints> {
        let mut prints = Prints {
            front: None,
            back: None,
        };
        let (front, back) = (options.front_image.as_deref(), options.back_image.as_deref());
        for image in crate::files::images::load(front, back)? {
            let path = match image.part {
                Part::Back => &options.back_image,
                _ => &options.front_image,
            };
            let texture = Some(Texture::decode(&image, path.as_deref().unwrap_or(Path::new("")))?);
            match image.part {
                Part::Back => prints.back = texture,
                _ => prints.front = texture,
            }
        }
        Ok(prints)
    }

    fn of(&self, part: Part) -> Option<&Texture> {
        match part {
            Part::Front => self.front.as_ref(),
            Part::Back => self.back.as_ref(),
            Part::Rim => None,
        }
    }
}

/// A print, decoded to linear RGB.
pub(crate) struct Texture {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl Texture {
    /// A print decoded to linear RGB; `path` names it in an error.
    pub(crate) fn decode(image: &crate::files::images::Image, path: &Path) -> Result<Texture> {
        let (width, height, rgb) = image.rgb().map_err(|message| Error::InvalidInput {
            path: path.to_owned(),
            message,
        })?;
        let texels = rgb
            .chunks_exact(3)
            .map(|c| {
                Vec3::new(
                    srgb8_to_linear(c[0]),
                    srgb8_to_linear(c[1]),
                    srgb8_to_linear(c[2]),
                )
            })
            .collect();
        Ok(Texture {
            width,
            height,
            texels,
        })
    }

    /// Bilinear sample at `uv` (origin top-left), clamped at the edges.
    pub(crate) fn sample(&self, uv: Vec2) -> Vec3 {
        let x = (uv.x * self.width as f32 - 0.5).clamp(0.0, (self.width - 1) as f32);
        let y = (uv.y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor() as u32, y.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let at = |x: u32, y: u32| self.texels[(y * self.width + x) as usize];
        let top = at(x0, y0).lerp(at(x1, y0), fx);
        let bottom = at(x0, y1).lerp(at(x1, y1), fx);
        top.lerp(bottom, fy)
    }
}

/// One frame of the page (`vertices`, page frame) on the resting pages of a book of pages
/// `page` (width, height) wide and high, through `camera`.
fn draw(
    camera: &Camera,
    page: (f32, f32),
    layout: &MeshLayout,
    vertices: &Vertices,
    prints: &Prints,
) -> Picture {
    use crate::format::palette;
    let mut canvas = camera.canvas();
    // The resting pages, both sides of the binding, a hair below the page.
    let (w, h) = page;
    let z = -2e-3 * h;
    camera.ground(
        &mut canvas,
        [
            Vec3::new(-w, 0.0, z),
            Vec3::new(w, 0.0, z),
            Vec3::new(w, h, z),
            Vec3::new(-w, h, z),
        ],
    );
    for part in layout.parts() {
        let colour = if part == Part::Rim {
            palette::PICTURE_RIM
        } else {
            palette::PICTURE_PAPER
        };
        // Counter-clockwise seen from outside: on screen too, when it faces the camera.
        camera.paint(
            &mut canvas,
            vertices,
            layout.triangles(part),
            colour,
            prints.of(part),
        );
    }
    camera.picture(&canvas)
}

/// Writes `count` pictures of `size` pixels, as they come from `pictures` (which may fail,
/// when cancelled): one as a PNG, or as an animated PNG at `fps` when `fps` is given.
pub(crate) fn write_png(
    w: &mut dyn std::io::Write,
    size: (u32, u32),
    count: usize,
    pictures: impl Iterator<Item = std::io::Result<Picture>>,
    fps: Option<f64>,
) -> std::io::Result<()> {
    let mut encoder = png::Encoder::new(w, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::High);
    let to_io = |e: png::EncodingError| match e {
        png::EncodingError::IoError(e) => e,
        e => std::io::Error::other(e),
    };
    if let Some(fps) = fps {
        encoder.set_animated(count as u32, 0).map_err(to_io)?;
        // The frame delay as a fraction: milliseconds over 1000, which every player reads.
        let ms = (1000.0 / fps).round().clamp(1.0, f64::from(u16::MAX)) as u16;
        encoder.set_frame_delay(ms, 1000).map_err(to_io)?;
    }
    let mut writer = encoder.write_header().map_err(to_io)?;
    for picture in pictures {
        let picture = picture?;
        debug_assert_eq!((picture.width, picture.height), size);
        writer.write_image_data(&picture.rgb).map_err(to_io)?;
    }
    writer.finish().map_err(to_io)
}
