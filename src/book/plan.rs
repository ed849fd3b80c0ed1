//! The plan stage: a book checked and computed, everything its scene needs. The checks that
//! need no work come first ([`Book::check_options`]), then the refusal of a book too large
//! for its format or the memory budget, before any work and again once the keys are placed;
//! then the leaf's keys, shapes and figures, and the checks that play the book
//! ([`super::clearance`]).

use super::clearance::KeyFaces;
use super::layout::{Block, Layout};
use super::motion::{self, Spin, SpinKeys};
use super::packed::PackedLeaf;
use super::scene::views::{self, Counts};
use super::{Book, BookSummary, Cover, Flaw, OVERLAP_TOLERANCE_M, Pages, RIFFLE_SPACING};
use crate::curl::CurlParams;
use crate::files::images::{self, Image};
use crate::format::{Format, names};
use crate::keying::{self, Bound};
use crate::model::frame::{FrameBuf, FrameMetrics};
use crate::model::mesh::{self, Direction, MeshLayout, MeshSize, Part, Placement};
use crate::motion::sample::Animation;
use crate::options::Interpolation;
use crate::options::opt::message;
use crate::page::Page;
use crate::playback::{Blend, PlaybackError};
use crate::{Error, Opt, Result, limits};
use glam::{DVec3, Vec2, Vec3};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

/// A book, checked and computed: what the writer writes.
pub(crate) struct Plan<'a> {
    pub(crate) book: &'a Book,
    pub(crate) layout: Layout,
    /// +1 left to right, −1 right to left.
    pub(crate) sign: f64,
    pub(crate) spin: Spin,
    /// The leaf's mesh.
    pub(crate) mesh: MeshLayout,
    /// The curl's key times, turn time 0 to 1.
    pub(crate) keys: Vec<f64>,
    /// Each key's positions and normals, output coordinates, leaf mesh frame.
    pub(crate) shapes: Vec<(Vec<Vec3>, Vec<Vec3>)>,
    /// The rotation keys of a forward turn: evenly spaced, as many as keep the angle within a
    /// small share of the bound (their times serve the turn back too).
    pub(crate) spin_keys: SpinKeys,
    /// Leaves turned at rest.
    pub(crate) turned: usize,
    /// The pages' images, page 1 first (`None`: plain).
    pub(crate) page_images: Vec<Option<Image>>,
    /// The covers' images, in [`CoverImages`]' order.
    pub(crate) cover_images: [Option<Image>; 4],
    /// The figures the summary and the extras state (compressed: the decoded leaf's): the
    /// keyframes at their worst, playback against the exact motion, the rotation's angle
    /// error (radians), how deep a leaf goes into anything (metres).
    pub(crate) metrics: FrameMetrics,
    pub(crate) playback: PlaybackError,
    pub(crate) angle_error: f64,
    pub(crate) overlap: f64,
    /// The riffle's closest approach of two of its leaves' mid-surfaces, metres.
    pub(crate) riffle_gap: Option<f64>,
    /// With covers, the board's closing keys: evenly spaced, as many as keep its far edge
    /// within the bound's share (their times serve the spine and the opening too).
    pub(crate) cover_keys: Option<SpinKeys>,
    /// Under [`Book::compress`], the leaf as the file stores it.
    pub(crate) packed: Option<PackedLeaf>,
}

/// Checks a value against a range of metres, naming the option.
fn check_length(option: Opt, value: f64, range: &std::ops::RangeInclusive<f64>) -> Result<()> {
    if value.is_finite() && range.contains(&value) {
        return Ok(());
    }
    Err(Error::invalid(
        option,
        format!("{} mm", limits::short_number(value * 1e3)),
        format!(
            "{} to {} mm",
            limits::short_number(range.start() * 1e3),
            limits::short_number(range.end() * 1e3)
        ),
    ))
}

/// What [`Book::plan_to_write`] calls once a book's images are read: with the pages' images
/// (page 1 first), the covers' and the number of leaves.
pub(crate) type ImagesRead<'a> = dyn Fn(&[Option<Image>], &[Option<Image>; 4], usize) -> Result<()> + 'a;

impl Book {
    /// Leaves turned at rest: those before the spread [`Book::open_at`] shows.
    pub(super) fn turned(&self) -> usize {
        self.open_at / 2
    }

    /// The checks that need no work: counts, ranges and combinations.
    fn check_options(&self) -> Result<(Page, Layout)> {
        let leaves = self.pages.leaves();
        if !limits::BOOK_LEAVES.contains(&leaves) {
            let (option, got) = match &self.pages {
                Pages::Plain(n) => (Opt::Pages, format!("{n}")),
                Pages::Images(images) => (Opt::Pages, format!("{} images, {leaves} leaves", images.len())),
            };
            return Err(Error::invalid(
                option,
                got,
                limits::describe_range(&limits::BOOK_LEAVES, "leaves"),
            ));
        }
        let pages = 2 * leaves;
        if self.open_at == 0 || self.open_at > pages {
            let message = if self.open_at == 0 {
                format!("pages are numbered from 1: give 1 to {pages}")
            } else {
                format!(
                    "page {} is beyond the last page: the book has {pages} pages ({leaves} leaves); give 1 to {pages}",
                    self.open_at
                )
            };
            return Err(Error::option(Opt::OpenAt, message));
        }
        if self.riffle > 0 {
            let left = leaves - self.turned();
            let most = left.min(*limits::RIFFLE_LEAVES.end());
            if !limits::RIFFLE_LEAVES.contains(&self.riffle) || self.riffle > left {
                return Err(Error::option(
                    Opt::Riffle,
                    if left < 2 {
                        format!(
                            "a riffle flips 2 leaves at least, and the stack it starts on at page {} holds {left}: open the book at an earlier page",
                            self.open_at
                        )
                    } else {
                        format!(
                            "must be 0 (no riffle) or 2 to {most} leaves{} (got {})",
                            if left < *limits::RIFFLE_LEAVES.end() {
                                format!(
                                    ", the leaves left on the stack it starts on at page {}",
                                    self.open_at
                                )
                            } else {
                                String::new()
                            },
                            self.riffle
                        )
                    },
                ));
            }
        }
        if self.thickness == 0.0 {
            return Err(Error::option(
                Opt::Thickness,
                format!(
                    "a book's leaves stack by the paper's thickness, so it cannot be 0: give {} to {} mm (0.1 mm is common paper)",
                    limits::THICKNESS_MIN_M * 1e3,
                    limits::THICKNESS_M.end() * 1e3
                ),
            ));
        }
        if self.interpolation == Interpolation::Step {
            return Err(Error::option(
                Opt::Interpolation,
                "must be linear or cubic for a book (got step: its leaves would jump from key to key)",
            ));
        }
        let page = Page::new(self.size, self.grid)?;
        // The thickness's own range (and the curl's radius, later) as for a page.
        mesh::check_thickness(&self.turn, self.size, std::iter::empty(), self.thickness)?;
        let duration_range = &limits::DURATION_S;
        if !(self.duration.is_finite() && duration_range.contains(&self.duration)) {
            return Err(Error::invalid(
                Opt::Duration,
                limits::short_number(self.duration),
                limits::describe_range(duration_range, "s"),
            ));
        }
        if self.cover == Cover::None {
            let given = [
                (Opt::Board, self.board_thickness.is_some()),
                (Opt::Margin, self.margin.is_some()),
            ];
            let no_covers = || {
                message![
                    "the book has no covers (",
                    Cover,
                    " none): give ",
                    Cover,
                    " hard or soft"
                ]
            };
            if let Some(&(option, _)) = given.iter().find(|g| g.1) {
                return Err(Error::InvalidOption {
                    option,
                    message: no_covers(),
                });
            }
            if let Some((name, _)) = self.cover_images.named().iter().find(|c| c.1.is_some()) {
                return Err(Error::InvalidOption {
                    option: cover_option(name),
                    message: no_covers(),
                });
            }
        }
        let block = leaves as f64 * self.thickness;
        if block > self.size.width {
            return Err(Error::option(
                Opt::Pages,
                format!(
                    "a block of {leaves} leaves of {} mm ({} mm) is thicker than the page is wide ({} mm): a turning leaf swings its binding edge about the axle at up to 0.7 times the block's thickness, farther than the page reaches; give at most {} leaves, thinner paper or a wider page",
                    limits::short_number(self.thickness * 1e3),
                    limits::short_number((block * 1e3 * 1e6).round() / 1e6),
                    limits::short_number((self.size.width * 1e3 * 1e6).round() / 1e6),
                    (self.size.width / self.thickness * (1.0 + 1e-12)).floor()
                ),
            ));
        }
        let board = self.board_thickness.unwrap_or(self.cover.default_thickness());
        let margin = self.margin.unwrap_or(self.cover.default_margin());
        if self.cover != Cover::None {
            check_length(Opt::Board, board, &limits::BOARD_M)?;
            check_length(Opt::Margin, margin, &limits::MARGIN_M)?;
        }
        let mut layout = Layout::new(leaves, self.size, self.thickness, board, margin);
        match self.flaw() {
            Some(Flaw::AxleDrop(d)) => {
                layout.axle -= d;
                layout.lift = d;
            }
            Some(Flaw::Gutter(f)) => layout.gap *= f,
            Some(Flaw::RiffleTogether) | None => {}
        }
        Ok((page, layout))
    }

    /// The leaf's key times: placed where the curl needs them for the book's blend.
    fn place_keys(&self, page: &Page, stop: Option<&AtomicBool>) -> Result<Vec<f64>> {
        crate::options::check_fit(self.max_error, self.max_targets)?;
        crate::turn::check(&self.turn, page)?;
        let (turn, size, duration) = (&self.turn, page.size(), self.duration);
        let curl = move |u: f64| motion::curl_at(turn, size, u);
        let (keys, _) = keying::fit(
            page,
            curl,
            duration,
            self.interpolation.blend(),
            self.max_error,
            self.max_targets,
            keying::Fitted::Leaf,
            stop,
        )?;
        Ok(keys)
    }

    /// Checks the book and computes everything a picture of it needs; once `stop` is raised,
    /// it ends with [`Error::Cancelled`] within a few measures.
    pub(crate) fn plan(&self, stop: Option<&AtomicBool>) -> Result<Plan<'_>> {
        self.plan_with(None, stop)
    }

    /// Checks the book and computes everything the writer needs: a book too large for its
    /// format or the memory budget is refused before any work (on the smallest book these
    /// options make), and again once its keys are placed, before its shapes are computed.
    /// `images_read` is called once the images are read (their kinds name their copies
    /// beside a `.gltf`), with the pages' and the covers' images and the number of leaves,
    /// before any shape or key is computed: there the files the writer will put in place are
    /// checked.
    /// Once `stop` is raised, the planning ends with [`Error::Cancelled`] within a few
    /// measures.
    pub(crate) fn plan_to_write(
        &self,
        images_read: &ImagesRead,
        stop: Option<&AtomicBool>,
    ) -> Result<Plan<'_>> {
        self.plan_with(Some(images_read), stop)
    }

    fn plan_with(&self, write: Option<&ImagesRead>, stop: Option<&AtomicBool>) -> Result<Plan<'_>> {
        // The measures below stop short once `stop` is raised; their figures are then of no use.
        let go_on = || {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                Err(Error::Cancelled)
            } else {
                Ok(())
            }
        };
        let (page, layout) = self.check_options()?;
        let leaf = MeshSize::of(&page, self.thickness);
        if write.is_some() {
            self.check_budget(&Counts::least(self, leaf, layout.covers))?;
        }
        let page_images = self.load_page_images(&go_on)?;
        let cover_images = self.load_cover_images()?;
        if let Some(images_read) = write {
            images_read(&page_images, &cover_images, layout.leaves)?;
        }
        let size = page.size();
        let sign = match self.direction {
            Direction::Ltr => 1.0,
            Direction::Rtl => -1.0,
        };
        let spin = Spin::new(self.orientation, sign);
        let reach = motion::leaf_reach(&layout);
        let bound = self.max_error.unwrap_or(Bound::default().position);
        // The rotation's keys keep its angle well within the bound; blended cubically, also
        // within a fraction of the tolerance at the leaf's far edge, where a leaf settles onto
        // a stack (a cubic errs either way; a chord of the angle, which speeds up from the
        // stack it leaves and slows onto the one it lands on, lags behind it there, away from
        // both: the checks below play it).
        let blend = self.interpolation.blend();
        let spin_keys = motion::spin_keys(&spin, &self.turn, size, self.duration, blend, |angle| {
            let far = angle * reach;
            match blend {
                Blend::Cubic => {
                    far <= (motion::ROTATION_SHARE * bound * size.height).min(0.25 * OVERLAP_TOLERANCE_M)
                }
                _ => far <= motion::LINEAR_ROTATION_SHARE * bound * size.height,
            }
        });
        let placed = self.place_keys(&page, stop)?;
        let keys = motion::keep_above(
            &page,
            &self.turn,
            self.duration,
            &placed,
            blend,
            |time| spin.angle(spin_keys.shown(time)),
            0.5 * OVERLAP_TOLERANCE_M,
            self.max_targets + 2,
            stop,
        )
        .map_err(|depth| {
            let targets = self.max_targets;
            Error::InvalidOption {
                option: Opt::MaxTargets,
                message: message![
                    "{targets} morph targets do not keep the leaf out of the stack it lands on in playback (it would dip {depth:.1e} m into it); give more ",
                    MaxTargets
                ],
            }
        })?;
        go_on()?;
        // The turn's rules at the keys, and the thickness against the curl's radius.
        let animation = Animation::keyed(page, &self.turn, &keys, self.duration, false)?;
        let key_times = animation.frames().iter().map(|f| f.t);
        mesh::check_thickness(&self.turn, size, key_times, self.thickness)?;
        let cover_keys = layout.covers.then(|| self.cover_keys(&layout, &spin));
        if write.is_some() {
            let counts = Counts::placed(
                self,
                leaf,
                keys.len(),
                spin_keys.times.len(),
                cover_keys.as_ref().map(|k| k.times.len()),
                &page_images,
                &cover_images,
                true,
            );
            self.check_budget(&counts)?;
        }
        let mesh = MeshLayout::new(
            page,
            Placement {
                orientation: self.orientation,
                direction: self.direction,
                thickness: self.thickness,
            },
        );
        let params: Vec<CurlParams> = keys
            .iter()
            .map(|&u| motion::curl_at(&self.turn, size, u))
            .collect();
        let rest: Vec<Vec2> = page.rest_points().iter().map(|p| p.as_vec2()).collect();
        let mut metrics: Option<FrameMetrics> = None;
        let shapes = params
            .iter()
            .map(|&params| {
                let mut frame = FrameBuf {
                    positions: vec![Vec3::ZERO; rest.len()],
                    normals: vec![Vec3::ZERO; rest.len()],
                };
                crate::kernel::FrameKernel::new(params).deform_all(
                    &rest,
                    &mut frame.positions,
                    &mut frame.normals,
                );
                let mut m = crate::model::frame::measure(&page, &frame.positions, params);
                m.max_face_edge_error = mesh.face_edge_error(&frame).unwrap_or(m.max_edge_error);
                metrics = Some(metrics.map_or(m, |w| w.worst(m)));
                let n = mesh.vertex_count();
                let (mut p, mut q) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
                mesh.fill(&frame, &mut p, &mut q);
                (p, q)
            })
            .collect::<Vec<_>>();
        let (mut playback, angle_error) = motion::leaf_playback(
            &page,
            &self.turn,
            &keys,
            self.duration,
            blend,
            &spin,
            &spin_keys,
            reach,
            stop,
        );
        go_on()?;
        let mut metrics = metrics.expect("two keys at least");
        // Compressed, every figure is the file's as decoded: the keyframes' metrics, the
        // playback (its keys moved to where the file has them) and the leaves' clearance.
        let (faces, mid, packed) = if self.compress {
            let (packed, decoded) = PackedLeaf::new(&page, &mesh, &shapes, &params, self);
            metrics = decoded.metrics;
            let turn = &self.turn;
            let mut keyed =
                crate::playback::Keyed::new(&page, |u| motion::curl_at(turn, size, u), self.duration, &keys)
                    .stopping_on(stop);
            for (k, error) in decoded.paper_errors.iter().enumerate() {
                keyed.shift(k, error);
            }
            let morph = keyed.playback_error(blend);
            playback = PlaybackError {
                position: morph.position + angle_error * reach / size.height,
                ..morph
            };
            let faces = KeyFaces::decoded(&keys, self.duration, blend, decoded.faces);
            let mid = (self.riffle > 0).then(|| faces.mid());
            (faces, mid, Some(packed))
        } else {
            let faces = KeyFaces::new(self, &page, &keys, 0.5 * layout.paper);
            let mid = (self.riffle > 0).then(|| KeyFaces::new(self, &page, &keys, 0.0));
            (faces, mid, None)
        };
        go_on()?;
        let overlap = self.check_clearance(&page, &layout, &faces, &spin, &spin_keys, stop);
        go_on()?;
        let overlap = overlap?;
        let riffle_gap = self.check_riffle(&page, &layout, mid.as_ref(), &spin, &spin_keys, stop);
        go_on()?;
        let riffle_gap = riffle_gap?;
        Ok(Plan {
            book: self,
            layout,
            sign,
            spin,
            mesh,
            keys,
            shapes,
            spin_keys,
            turned: self.turned(),
            page_images,
            cover_images,
            metrics,
            playback,
            angle_error,
            overlap,
            riffle_gap,
            cover_keys,
            packed,
        })
    }

    /// The board's closing keys, as many as keep its far edge within the rotation's share of
    /// the bound: cubic, evenly spaced; linear, placed where the hinges bend (the spine's
    /// and the board's errors together, as the board hangs from the spine).
    fn cover_keys(&self, layout: &Layout, spin: &Spin) -> SpinKeys {
        let (w, _) = layout.board_size();
        let reach = layout.gap + w;
        let bound = self.max_error.unwrap_or(Bound::default().position);
        let blend = self.interpolation.blend();
        if blend != Blend::Cubic {
            let share = motion::LINEAR_ROTATION_SHARE * bound * self.size.height;
            let keys = motion::reach_keys(self.duration, |a, b| {
                let spine = motion::chord_error(|u| motion::hinges(u).0, a, b);
                let board = motion::chord_error(|u| motion::hinges(u).1, a, b);
                (spine + board) * reach <= share
            });
            return SpinKeys::new(
                spin,
                &keys,
                self.duration,
                |u| motion::hinges(u).1,
                |u| motion::hinge_rates(u).1,
                blend,
            );
        }
        let good = |e: f64| e * reach / self.size.height <= motion::ROTATION_SHARE * bound;
        motion::even_keys(
            spin,
            self.duration,
            |u| motion::hinges(u).1,
            |u| motion::hinge_rates(u).1,
            self.interpolation.blend(),
            good,
        )
    }

    /// Refuses a book of `counts` larger than a glTF asset may be ([`Error::TooLarge`]) or
    /// needing more memory than [`limits::MEMORY_BUDGET`] ([`Error::MemoryBudget`]).
    fn check_budget(&self, counts: &Counts) -> Result<()> {
        let needs = views::Estimate::of(counts, self.compress);
        crate::gltf::write::check_size(Format::Glb, needs.bytes)?;
        if needs.memory > limits::MEMORY_BUDGET {
            // The images the book embeds or copies may be what does not fit: then they are
            // named, not the grid.
            let plain = Counts {
                prints: vec![0; counts.prints.len()],
                ..counts.clone()
            };
            if views::Estimate::of(&plain, self.compress).memory <= limits::MEMORY_BUDGET {
                const MIB: f64 = (1u64 << 20) as f64;
                let images: u64 = counts.prints.iter().sum();
                return Err(Error::option(
                    Opt::Pages,
                    format!(
                        "the book's images ({:.1} MiB in their files) with its meshes need at least {:.1} MiB of memory, over the {:.1} MiB memory budget; use smaller or fewer images",
                        images as f64 / MIB,
                        needs.memory as f64 / MIB,
                        limits::MEMORY_BUDGET as f64 / MIB
                    ),
                ));
            }
            return Err(Error::MemoryBudget {
                format: Format::Glb.name(),
                grid: self.grid,
                frames: counts.keys,
                needed: needs.memory,
                budget: limits::MEMORY_BUDGET,
            });
        }
        Ok(())
    }

    /// The time between two leaves of the riffle starting their turns, seconds.
    pub(crate) fn riffle_spacing(&self) -> f64 {
        if self.flaw() == Some(Flaw::RiffleTogether) {
            0.0
        } else {
            RIFFLE_SPACING * self.duration
        }
    }

    /// The leaves the riffle clip turns, first to last (none without one).
    pub(crate) fn riffle_leaves(&self) -> std::ops::RangeInclusive<usize> {
        let first = self.turned() + 1;
        first..=first + self.riffle - 1
    }

    /// The pages' images, read in order; `go_on` is asked before each (a cancellation).
    fn load_page_images(&self, go_on: &dyn Fn() -> Result<()>) -> Result<Vec<Option<Image>>> {
        let Pages::Images(paths) = &self.pages else {
            return Ok(Vec::new());
        };
        let mut total = 0u64;
        let mut out = Vec::with_capacity(paths.len());
        for (k, path) in paths.iter().enumerate() {
            go_on()?;
            let part = if k % 2 == 0 { Part::Front } else { Part::Back };
            let image = images::read_as(part, path, &format!("the image of page {}", k + 1))?;
            total += image.bytes.len() as u64;
            check_image_bytes(total)?;
            out.push(Some(image));
        }
        Ok(out)
    }

    fn load_cover_images(&self) -> Result<[Option<Image>; 4]> {
        let mut out: [Option<Image>; 4] = Default::default();
        for (slot, (name, path)) in out.iter_mut().zip(self.cover_images.named()) {
            if let Some(path) = path {
                *slot = Some(images::read_as(Part::Front, path, &format!("the {name} image"))?);
            }
        }
        Ok(out)
    }
}

/// The option that prints the cover named `name`.
fn cover_option(name: &str) -> Opt {
    match name {
        "front cover" => Opt::FrontCover,
        "inside front cover" => Opt::InsideFrontCover,
        "inside back cover" => Opt::InsideBackCover,
        _ => Opt::BackCover,
    }
}

/// Refuses page images that would not fit in memory together.
fn check_image_bytes(total: u64) -> Result<()> {
    if total > limits::MEMORY_BUDGET {
        return Err(Error::option(
            Opt::Pages,
            format!(
                "the page images hold {} together, over the {} memory budget they are embedded within; use smaller images",
                limits::human_bytes(total),
                limits::human_bytes(limits::MEMORY_BUDGET)
            ),
        ));
    }
    Ok(())
}

impl Plan<'_> {
    /// The summary of this book written as `format`: `bytes` in `files`.
    pub(super) fn summary(&self, format: Format, bytes: u64, files: Vec<PathBuf>) -> BookSummary {
        BookSummary {
            format,
            leaves: self.layout.leaves,
            pages: 2 * self.layout.leaves,
            clips: self.clip_names(),
            keys: self.keys.len(),
            targets: self.keys.len() - 2,
            vertices: self.mesh.vertex_count(),
            bytes,
            files,
            metrics: self.metrics,
            playback: self.playback,
            angle_error: self.angle_error,
            overlap: self.overlap,
            riffle_gap: self.riffle_gap,
        }
    }

    /// The clips' names: each leaf's turn and turn back, then the cover's.
    pub(crate) fn clip_names(&self) -> Vec<String> {
        let n = self.layout.leaves;
        let mut clips: Vec<String> = (1..=n)
            .flat_map(|i| [names::turn(i, n), names::back(i, n)])
            .collect();
        if self.layout.covers {
            clips.extend([names::OPEN.to_string(), names::CLOSE.to_string()]);
        }
        if self.book.riffle > 0 {
            clips.push(names::RIFFLE.to_string());
        }
        clips
    }

    /// Where a page-frame point of the book (mirrored for right to left) lies in the
    /// output's coordinates.
    pub(crate) fn place(&self, p: DVec3) -> Vec3 {
        self.book.orientation.map(Layout::mirror(p, self.sign).as_vec3())
    }

    /// The stacks and boards at rest, for checks.
    #[allow(dead_code)]
    pub(crate) fn blocks(&self) -> Vec<Block> {
        let mut blocks = vec![
            self.layout.right_stack(self.turned + 1),
            self.layout.left_stack(self.turned),
        ];
        blocks.extend(self.layout.boards_open());
        blocks
    }
}
