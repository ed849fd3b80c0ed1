//! A turn's timing as people give it: any of a number of evenly spaced frames, their rate and
//! the turn's length, from which the rest follows.

use crate::limits::short_number;
use crate::options::opt::message;
use crate::{Error, Opt, Result, limits};

/// How many evenly spaced frames a turn has and how fast they play, from what is given of
/// [`Timing::frames`], [`Timing::fps`] and [`Timing::duration`]: any two set the third;
/// alone, the length defaults to one second and the rate to 30 frames a second.
/// [`Timing::resolve`] works it out.
///
/// ```
/// let timing = pagecurl::Timing { fps: Some(60.0), duration: Some(2.0), ..Default::default() };
/// assert_eq!(timing.resolve()?, (121, 60.0));
/// # Ok::<(), pagecurl::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Evenly spaced frames, both ends included; see [`limits::FRAMES`]. Default: none.
    pub frames: Option<usize>,
    /// Their rate: frame k plays at k / fps seconds; see [`limits::FPS`]. Default: none.
    pub fps: Option<f64>,
    /// The turn's length in seconds; see [`limits::DURATION_S`]. Default: none.
    pub duration: Option<f64>,
}

/// The rate frames play at when neither it nor the count is given.
const DEFAULT_FPS: f64 = 30.0;
/// The turn's length when it is not given and does not follow from the others, seconds.
const DEFAULT_DURATION_S: f64 = 1.0;

impl Timing {
    /// Whether it asks for evenly spaced frames itself (a count or a rate), rather than
    /// leaving a glTF export's keys to be placed where the turn needs them.
    #[must_use]
    pub fn is_even(&self) -> bool {
        self.frames.is_some() || self.fps.is_some()
    }

    /// The number of evenly spaced frames and their rate, `(frames, fps)` for
    /// [`crate::Options::frames`] and [`crate::Options::fps`]:
    ///
    /// - frames and fps: as given (with a duration, it must be theirs, (frames − 1) / fps);
    /// - frames alone: over the duration, one second by default;
    /// - fps alone: over the duration, which must then hold a whole number of frames;
    /// - neither: 30 frames a second over the duration.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidOption`] naming [`Opt::Frames`], [`Opt::Fps`] or [`Opt::Duration`]
    /// for a value outside its range (named as given, before anything is worked out from it),
    /// for three values that disagree, for a rate that does not divide the duration into
    /// whole frames, and for a count or rate worked out of range.
    pub fn resolve(&self) -> Result<(usize, f64)> {
        let Timing {
            frames,
            fps,
            duration,
        } = *self;
        check_given(frames, fps, duration)?;
        let per_second = |n: usize, d: f64| (n - 1) as f64 / d;
        let (n, f) = match (frames, fps, duration) {
            (Some(n), Some(f), Some(d)) => {
                let lasts = (n - 1) as f64 / f;
                if (lasts - d).abs() > 1e-9 * d {
                    let (f, lasts, d) = (short_number(f), short_number(lasts), short_number(d));
                    return Err(Error::InvalidOption {
                        option: Opt::Duration,
                        message: message![
                            "{n} frames at {f} fps last {lasts} s, not {d} s: give two of ",
                            Frames,
                            ", ",
                            Fps,
                            " and ",
                            Duration
                        ],
                    });
                }
                (n, f)
            }
            (Some(n), Some(f), None) => (n, f),
            (Some(n), None, d) => (n, per_second(n, d.unwrap_or(DEFAULT_DURATION_S))),
            (None, Some(f), d) => {
                let d = d.unwrap_or(DEFAULT_DURATION_S);
                let exact = f * d;
                let whole = exact.round();
                if (exact - whole).abs() > 1e-6 * whole.max(1.0) || whole < 1.0 {
                    let (f, d, exact) = (short_number(f), short_number(d), short_number(exact));
                    return Err(Error::InvalidOption {
                        option: Opt::Fps,
                        message: message![
                            "{f} fps over {d} s is not a whole number of frames ({exact}): give ",
                            Frames,
                            " N, or a ",
                            Duration,
                            " it divides"
                        ],
                    });
                }
                (whole as usize + 1, f)
            }
            (None, None, d) => {
                let d = d.unwrap_or(DEFAULT_DURATION_S);
                let n = ((DEFAULT_FPS * d).round() as usize).max(1) + 1;
                (n, per_second(n, d))
            }
        };
        let lasts = (n - 1) as f64 / f;
        if !limits::FRAMES.contains(&n) {
            return Err(Error::option(
                Opt::Duration,
                format!(
                    "{lasts} s at {f} fps is {n} frames: must be {} to {}",
                    limits::FRAMES.start(),
                    limits::FRAMES.end()
                ),
            ));
        }
        if !limits::FPS.contains(&f) {
            return Err(Error::option(
                if fps.is_some() { Opt::Fps } else { Opt::Duration },
                format!(
                    "{n} frames over {lasts} s are {f} frames a second: must be {} to {}",
                    limits::FPS.start(),
                    limits::FPS.end()
                ),
            ));
        }
        Ok((n, f))
    }
}

/// Checks each value given against its range.
fn check_given(frames: Option<usize>, fps: Option<f64>, duration: Option<f64>) -> Result<()> {
    let duration_range = &limits::DURATION_S;
    if let Some(d) = duration
        && !(d.is_finite() && duration_range.contains(&d))
    {
        return Err(Error::option(
            Opt::Duration,
            format!(
                "must be a number of seconds from {} to {} (got {})",
                duration_range.start(),
                duration_range.end(),
                short_number(d)
            ),
        ));
    }
    let (frames_range, fps_range) = (&limits::FRAMES, &limits::FPS);
    if let Some(n) = frames
        && !frames_range.contains(&n)
    {
        return Err(Error::invalid(
            Opt::Frames,
            n,
            format!("{} to {}", frames_range.start(), frames_range.end()),
        ));
    }
    if let Some(f) = fps
        && !(f.is_finite() && fps_range.contains(&f))
    {
        return Err(Error::invalid(
            Opt::Fps,
            short_number(f),
            format!("{} to {}", fps_range.start(), fps_range.end()),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(frames: Option<usize>, fps: Option<f64>, duration: Option<f64>) -> Result<(usize, f64)> {
        Timing {
            frames,
            fps,
            duration,
        }
        .resolve()
    }

    /// The option an error is about, and its message with options spelt `--name`.
    fn refusal(result: Result<(usize, f64)>) -> (Opt, String) {
        match result {
            Err(e @ Error::InvalidOption { option, .. }) => {
                (option, e.named(&|o| format!("--{}", o.name())).to_string())
            }
            other => panic!("not refused as an option: {other:?}"),
        }
    }

    #[test]
    fn any_two_set_the_third() {
        assert_eq!(timing(None, None, None).unwrap(), (31, 30.0));
        assert_eq!(timing(Some(61), Some(60.0), None).unwrap(), (61, 60.0));
        assert_eq!(timing(Some(61), None, Some(2.0)).unwrap(), (61, 30.0));
        assert_eq!(timing(None, Some(24.0), Some(2.0)).unwrap(), (49, 24.0));
        assert_eq!(timing(Some(49), Some(24.0), Some(2.0)).unwrap(), (49, 24.0));
        // Alone, a count plays over one second, a rate fills one second.
        assert_eq!(timing(Some(11), None, None).unwrap(), (11, 10.0));
        assert_eq!(timing(None, Some(60.0), None).unwrap(), (61, 60.0));
        // A length alone takes 30 frames a second.
        assert_eq!(timing(None, None, Some(0.5)).unwrap(), (16, 30.0));
        assert!(Timing::default().resolve().is_ok());
        assert!(!Timing::default().is_even());
        assert!(
            Timing {
                fps: Some(24.0),
                ..Timing::default()
            }
            .is_even()
        );
    }

    #[test]
    fn a_value_out_of_range_is_named_as_given() {
        assert_eq!(
            refusal(timing(Some(1), None, None)),
            (Opt::Frames, "--frames: must be 2 to 10000 (got 1)".into())
        );
        assert_eq!(
            refusal(timing(None, Some(f64::NAN), None)),
            (Opt::Fps, "--fps: must be 0.001 to 1000 (got NaN)".into())
        );
        assert_eq!(
            refusal(timing(Some(31), None, Some(0.0))),
            (
                Opt::Duration,
                "--duration: must be a number of seconds from 0.001 to 100000 (got 0)".into()
            )
        );
    }

    #[test]
    fn values_that_disagree_say_which_two_to_give() {
        assert_eq!(
            refusal(timing(Some(31), Some(30.0), Some(2.0))),
            (
                Opt::Duration,
                "--duration: 31 frames at 30 fps last 1 s, not 2 s: give two of --frames, --fps and --duration"
                    .into()
            )
        );
        let (option, message) = refusal(timing(None, Some(29.97), None));
        assert_eq!(option, Opt::Fps);
        assert!(
            message.starts_with("--fps: 29.97 fps over 1 s is not a whole number of frames")
                && message.ends_with("give --frames N, or a --duration it divides"),
            "{message}"
        );
    }

    #[test]
    fn what_is_worked_out_is_checked_too() {
        // 30 fps over 1000 s is 30001 frames.
        let (option, message) = refusal(timing(None, None, Some(1000.0)));
        assert_eq!(option, Opt::Duration);
        assert!(
            message.contains("is 30001 frames: must be 2 to 10000"),
            "{message}"
        );
        // 10000 frames over 0.001 s would be 9999000 a second: the length is named.
        let (option, message) = refusal(timing(Some(10_000), None, Some(0.001)));
        assert_eq!(option, Opt::Duration);
        assert!(
            message.contains("frames a second: must be 0.001 to 1000"),
            "{message}"
        );
    }
}
