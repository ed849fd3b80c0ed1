//! Everything that shapes an export, in one struct with public fields and defaults.
//!
//! The stages below take the plain values they need ([`Page`], [`Turn`], [`Placement`]);
//! only the entry points ([`crate::export()`], [`crate::preview`]) take [`Options`] whole.

pub(crate) mod opt;
mod timing;
pub mod values;

pub use timing::Timing;

use crate::Result;
use crate::model::mesh::{self, Direction, MeshLayout, Orientation, Placement};
use crate::motion::sample::Animation;
use crate::page::{Grid, Page, PageSize};
use crate::turn::Turn;

/// How playback blends between keyframes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Interpolation {
    /// A smooth curve through the key shapes (glTF `CUBICSPLINE`, with tangents from
    /// neighbouring keys: see [`crate::playback`]): every vertex follows a C¹ cubic through its
    /// keyframe positions, and the page starts and lands at rest. Fewer keys than
    /// [`Interpolation::Linear`] for the same bound, but played right only by some importers
    /// (three.js, Babylon.js, Blender 3.4 with `scripts/pagecurl_blender.py`): see
    /// `docs/engines.md`.
    Cubic,
    /// Blend linearly between neighbouring keys (glTF `LINEAR`): straight chords, along which
    /// the page's edges shrink, so keys are placed closer. The default: every importer tried
    /// (Blender 3.4 and 5, Godot 3, assimp, three.js, Babylon.js) plays it as the glTF
    /// specification says.
    #[default]
    Linear,
    /// Hold each key until the next (glTF `STEP`).
    Step,
}

impl Interpolation {
    /// The blend glTF's sampler makes with this interpolation.
    #[must_use]
    pub fn blend(self) -> crate::playback::Blend {
        match self {
            Interpolation::Cubic => crate::playback::Blend::Cubic,
            Interpolation::Linear => crate::playback::Blend::Linear,
            Interpolation::Step => crate::playback::Blend::Step,
        }
    }

    /// The glTF sampler's name for it: `CUBICSPLINE`, `LINEAR` or `STEP`.
    #[must_use]
    pub fn gltf_name(self) -> &'static str {
        match self {
            Interpolation::Cubic => "CUBICSPLINE",
            Interpolation::Linear => "LINEAR",
            Interpolation::Step => "STEP",
        }
    }

    /// The name `--interpolation` takes: cubic, linear or step.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Cubic => "cubic",
            Interpolation::Linear => "linear",
            Interpolation::Step => "step",
        }
    }
}

/// Where a glTF export puts its keys (OBJ sequences and point caches, which have no
/// playback of their own, always take [`Options::frames`] evenly spaced frames).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Keys {
    /// Where the turn needs them: the fewest keys (see [`crate::keying`]) for which what the
    /// interpolation shows at every instant of playback stays within `max_error` of the exact
    /// turn, both as a relative change of a paper edge's length and as a distance in page
    /// heights. [`Interpolation::Step`] shows each key until the next, so it cannot follow
    /// the turn between keys: it takes evenly spaced frames whatever this says.
    Fit {
        /// The bound, relative edge change and page heights; see [`crate::limits::MAX_ERROR`].
        /// A bound the grid's own chord error does not leave room for is refused. Default
        /// (`None`): 1e-3, or on a grid too coarse for that, the least stretch bound above
        /// its chord error ([`crate::keying::least_bound`]), with 1e-3 page heights still.
        max_error: Option<f64>,
        /// The most morph targets (keys less the base shape); see
        /// [`crate::limits::TARGETS`]. Default: 240 (three.js meshes with more than about 241
        /// targets do not draw on some phones; Bevy takes 256).
        max_targets: usize,
    },
    /// [`Options::frames`] evenly spaced keys, key k at k / fps.
    Even,
}

impl Default for Keys {
    fn default() -> Self {
        Keys::Fit {
            max_error: None,
            max_targets: 240,
        }
    }
}

/// How a glTF export stores its keys as morph targets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Targets {
    /// A few targets for all the keys where that applies (the keys' principal directions,
    /// each key a mix of them; see [`Options::basis_applies`]), one target a key elsewhere.
    /// The default: the default page takes 14 targets and 0.9 MB instead of 85 and 4.9 MB,
    /// within the same playback bound.
    #[default]
    Basis,
    /// One target a key, whose weights are one-hot: at key k, target k alone, with weight 1
    /// (none at the first key, the base shape).
    Keys,
}

impl Targets {
    /// The name `--targets` takes: basis or keys.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Targets::Basis => "basis",
            Targets::Keys => "keys",
        }
    }
}

/// The default page thickness in metres: 0.1 mm, common 80 g/m² office and book paper.
pub const DEFAULT_THICKNESS_M: f64 = 1e-4;

/// Everything that shapes an export. Override single fields with
/// `Options { frames: 61, ..Default::default() }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Page size in metres. Default: 0.108 × 0.175 (a mass-market paperback).
    pub size: PageSize,
    /// Quads across × along the page. Default: 24 × 36.
    pub grid: Grid,
    /// Evenly spaced frames, both ends included: those of OBJ sequences, point caches and
    /// previews, and the keys of a glTF export with [`Keys::Even`]. See
    /// [`crate::limits::FRAMES`]. Default: 31.
    pub frames: usize,
    /// The rate of those frames: frame k plays at k / fps seconds, so the turn lasts
    /// (frames − 1) / fps seconds ([`Options::duration`]) whatever the keys. See
    /// [`crate::limits::FPS`]. Default: 30 (so the default turn lasts one second).
    pub fps: f64,
    /// Where a glTF export puts its keys. Default: [`Keys::Fit`] within 1e-3.
    pub keys: Keys,
    /// How glTF playback blends between keys. Default: [`Interpolation::Linear`].
    pub interpolation: Interpolation,
    /// Where the book lies in the output's coordinates. Default: [`Orientation::Flat`].
    pub orientation: Orientation,
    /// The turn's curves. Default: [`Turn::Default`].
    pub turn: Turn,
    /// The book's reading direction. Default: [`Direction::Ltr`].
    pub direction: Direction,
    /// Play the turn backwards: turning back a page. Default: false.
    pub reverse: bool,
    /// Page thickness in metres: the page is a thin closed solid, its two faces offset
    /// ±h/2 from the mid-surface and joined by a rim, so it renders right in every renderer
    /// (culling or not, ray traced or not). 0 gives the bare sheet: two coincident
    /// single-sided faces. See [`crate::limits::THICKNESS_M`]. Default: [`DEFAULT_THICKNESS_M`],
    /// 0.1 mm.
    pub thickness: f64,
    /// An image (PNG or JPEG) printed on the front: embedded in a `.glb`, copied beside a
    /// `.gltf` or an OBJ sequence. Its top-left is the page's top-left as the front is read.
    /// Default: none (plain paper).
    pub front_image: Option<std::path::PathBuf>,
    /// An image printed on the back, read after the turn. Default: none (plain paper).
    pub back_image: Option<std::path::PathBuf>,
    /// Write a glTF export compressed (`EXT_meshopt_compression`, which the file then
    /// requires): positions and normals rounded to fixed steps, texture coordinates to 16-bit
    /// integers, every buffer view through meshoptimizer's codecs. The playback error then
    /// reported is that of the file as decoded. glTF only: other formats refuse it. Default:
    /// false.
    pub compress: bool,
    /// How a glTF export stores its keys as morph targets. Default: [`Targets::Basis`].
    pub targets: Targets,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            size: PageSize::default(),
            grid: Grid::default(),
            frames: 31,
            fps: 30.0,
            keys: Keys::default(),
            interpolation: Interpolation::default(),
            orientation: Orientation::default(),
            turn: Turn::default(),
            direction: Direction::default(),
            reverse: false,
            thickness: DEFAULT_THICKNESS_M,
            front_image: None,
            back_image: None,
            compress: false,
            targets: Targets::default(),
        }
    }
}

impl Options {
    /// The files these options read (the printed images, the keyframe file), with what each
    /// is read as: no output may take their place.
    pub(crate) fn inputs(&self) -> Vec<crate::files::names::Input> {
        use crate::files::names::Input;
        let images = [
            (self.front_image.as_deref(), "the front image"),
            (self.back_image.as_deref(), "the back image"),
        ];
        let turn = self.turn.file().map(|f| Input::new(f, "the keyframe file"));
        (images.into_iter())
            .filter_map(|(path, role)| Some(Input::new(path?, role)))
            .chain(turn)
            .collect()
    }

    /// The turn's length in seconds: (frames − 1) / fps.
    #[must_use]
    pub fn duration(&self) -> f64 {
        (self.frames.max(2) - 1) as f64 / self.fps
    }

    /// Validates the options and samples the turn they describe at [`Options::frames`]
    /// evenly spaced frames.
    pub fn animation(&self) -> Result<Animation> {
        let page = Page::new(self.size, self.grid)?;
        let animation = Animation::new(page, &self.turn, self.frames, self.fps, self.reverse)?;
        self.check_thickness(&animation)?;
        Ok(animation)
    }

    /// Whether a glTF export places its keys where the turn needs them ([`Keys::Fit`], with
    /// an interpolation that blends between keys), rather than taking evenly spaced frames.
    #[must_use]
    pub fn places_keys(&self) -> bool {
        matches!(self.keys, Keys::Fit { .. }) && self.interpolation != Interpolation::Step
    }

    /// Whether a glTF export with these options stores its keys on a basis of a few
    /// targets ([`Targets::Basis`]): with keys placed for `LINEAR` playback.
    /// (It then takes one target a key if no basis of at most 48 targets keeps within the
    /// bound, or if the keys are too many to fit one to.)
    #[must_use]
    pub fn basis_applies(&self) -> bool {
        self.targets == Targets::Basis && self.interpolation == Interpolation::Linear && self.places_keys()
    }

    /// Validates the options and samples the turn they describe at the keys a glTF export
    /// writes: placed as [`Options::keys`] says for the interpolation, or evenly spaced.
    pub fn keyed_animation(&self) -> Result<Animation> {
        self.keyed_animation_stopping(None)
    }

    /// [`Options::keyed_animation`], ending with [`crate::Error::Cancelled`] soon after `stop`
    /// is raised.
    pub(crate) fn keyed_animation_stopping(
        &self,
        stop: Option<&std::sync::atomic::AtomicBool>,
    ) -> Result<Animation> {
        Ok(self
            .placed_animation(stop, None)?
            .expect("keys placed for the whole bound"))
    }

    /// The keys of a file that stores them on a basis ([`Options::basis_applies`]): placed
    /// within `share` of the bound, at most `max_keys`, recorded as placed for the whole
    /// bound; `None` if no keys that many meet it.
    pub(crate) fn basis_animation(
        &self,
        stop: Option<&std::sync::atomic::AtomicBool>,
        share: f64,
        max_keys: usize,
    ) -> Result<Option<Animation>> {
        self.placed_animation(stop, Some((share, max_keys)))
    }

    /// [`Options::keyed_animation_stopping`], or with `closer`, [`Options::basis_animation`].
    fn placed_animation(
        &self,
        stop: Option<&std::sync::atomic::AtomicBool>,
        closer: Option<(f64, usize)>,
    ) -> Result<Option<Animation>> {
        let Keys::Fit {
            max_error,
            max_targets,
        } = self.keys
        else {
            return self.animation().map(Some);
        };
        if !self.places_keys() {
            return self.animation().map(Some);
        }
        check_fit(max_error, max_targets)?;
        let page = Page::new(self.size, self.grid)?;
        crate::motion::sample::check_sampling(self.frames, self.fps)?;
        // The rules first, on the whole curves: keys are placed only on a valid turn.
        crate::turn::check(&self.turn, &page)?;
        let (size, reverse) = (page.size(), self.reverse);
        let turn = &self.turn;
        let params = move |u: f64| turn.params(if reverse { 1.0 - u } else { u }, size);
        let blend = self.interpolation.blend();
        let duration = self.duration();
        let (keys, bound) = match closer {
            Some((share, max_keys)) => {
                let placed = crate::keying::fit_within_share(
                    &page, params, duration, blend, max_error, share, max_keys, stop,
                );
                if stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed)) {
                    return Err(crate::Error::Cancelled);
                }
                let Some(placed) = placed else {
                    return Ok(None);
                };
                placed
            }
            None => crate::keying::fit(
                &page,
                params,
                duration,
                blend,
                max_error,
                max_targets,
                crate::keying::Fitted::Page,
                stop,
            )?,
        };
        let animation =
            Animation::keyed(page, &self.turn, &keys, duration, self.reverse)?.placed_for(bound.stretch);
        self.check_thickness(&animation)?;
        Ok(Some(animation))
    }

    /// What glTF playback of `animation`'s frames as keys shows with these options'
    /// interpolation, against the exact turn (see [`crate::playback`]): the paper's (the
    /// mid-surface's) edge stretch and the distance from the exact turn in page heights, at
    /// [`crate::playback::rate_hz`] instants a second and halfway between keys.
    #[must_use]
    pub fn playback_error(&self, animation: &Animation) -> crate::playback::PlaybackError {
        self.keyed(animation).playback_error(self.interpolation.blend())
    }

    /// `animation`'s frames as the keys of glTF playback, on the exact turn these options
    /// describe (see [`Options::playback_error`]).
    pub(crate) fn keyed<'a>(
        &'a self,
        animation: &'a Animation,
    ) -> crate::playback::Keyed<'a, impl Fn(f64) -> crate::curl::CurlParams + Sync + 'a> {
        self.keyed_probing(animation, crate::playback::PROBES)
    }

    /// [`Options::keyed`] following about `probes` grid vertices at most (see
    /// [`crate::playback::PROBES`]).
    pub(crate) fn keyed_probing<'a>(
        &'a self,
        animation: &'a Animation,
        probes: usize,
    ) -> crate::playback::Keyed<'a, impl Fn(f64) -> crate::curl::CurlParams + Sync + 'a> {
        let page = animation.page();
        let (size, reverse, turn) = (page.size(), self.reverse, &self.turn);
        let params = move |u: f64| turn.params(if reverse { 1.0 - u } else { u }, size);
        let frames = animation.frames();
        let duration = frames.last().expect("two frames").time;
        let keys: Vec<f64> = frames.iter().map(|f| f.time / duration).collect();
        crate::playback::Keyed::probing(page, params, duration, &keys, probes)
    }

    fn check_thickness(&self, animation: &Animation) -> Result<()> {
        let times = animation.frames().iter().map(|f| f.t);
        mesh::check_thickness(&self.turn, animation.page().size(), times, self.thickness)
    }

    /// How these options place the page: orientation, direction and thickness.
    #[must_use]
    pub fn placement(&self) -> Placement {
        Placement {
            orientation: self.orientation,
            direction: self.direction,
            thickness: self.thickness,
        }
    }

    /// The exported mesh these options describe (see [`MeshLayout`]).
    #[must_use]
    pub fn layout(&self, animation: &Animation) -> MeshLayout {
        MeshLayout::new(*animation.page(), self.placement())
    }
}

/// Checks [`Keys::Fit`]'s values against their ranges.
pub(crate) fn check_fit(max_error: Option<f64>, max_targets: usize) -> Result<()> {
    use crate::limits::{MAX_ERROR, TARGETS, describe_range, short_number};
    if let Some(max_error) = max_error
        && !(max_error.is_finite() && MAX_ERROR.contains(&max_error))
    {
        let range = format!(
            "{} to {}",
            short_number(*MAX_ERROR.start()),
            short_number(*MAX_ERROR.end())
        );
        return Err(crate::Error::invalid(
            crate::Opt::MaxError,
            short_number(max_error),
            range,
        ));
    }
    if !TARGETS.contains(&max_targets) {
        return Err(crate::Error::invalid(
            crate::Opt::MaxTargets,
            max_targets,
            describe_range(&TARGETS, ""),
        ));
    }
    Ok(())
}
