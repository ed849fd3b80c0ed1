//! The built-in turns keep every invariant of DESIGN.md rules 1–6 over a dense sampling (the
//! suite of tests/it/invariants), and each check of the suite fails on curves that break its
//! invariant, so that a pass means something.

use crate::invariants;

use invariants::page;
use pagecurl::curl::CurlParams;
use pagecurl::{Options, PageSize, Turn};
use std::f64::consts::{FRAC_PI_2, PI};

keeps_every_invariant!(default, Turn::Default);
keeps_every_invariant!(flick, Turn::Flick);
keeps_every_invariant!(lazy, Turn::Lazy);

mod the_checks_can_fail {
    use super::*;

    #[test]
    fn on_a_page_that_lands_still_curled() {
        // Filament-style: the page lands curled, so its corner dips below the left page.
        let lands_curled = |t: f64| CurlParams {
            theta: FRAC_PI_2 - 0.4 * t,
            apex_y: -0.5,
            rotation: PI * t,
        };
        assert!(invariants::ends_are_flat(&page(), &lands_curled).is_err());
        assert!(invariants::min_height_over(&page(), &lands_curled, 101) < -1e-3);
        assert!(invariants::min_height(&page(), &lands_curled).is_err());
    }

    #[test]
    fn on_an_apex_in_the_page_or_one_that_does_not_scale() {
        let inside = |t: f64, size: PageSize| {
            let mut p = Turn::Default.params(t, size);
            if (0.4..0.6).contains(&t) {
                p.apex_y = 0.01;
            }
            p
        };
        assert!(invariants::apex_is_below_and_scales(inside).is_err());
        let in_metres = |t: f64, size: PageSize| CurlParams {
            apex_y: -1.0,
            ..Turn::Default.params(t, size)
        };
        assert!(invariants::apex_is_below_and_scales(in_metres).is_err());
    }

    #[test]
    fn on_a_tight_curl_near_the_apex() {
        let scroll = |t: f64| CurlParams {
            theta: 0.08,
            apex_y: -0.05,
            rotation: PI * t,
        };
        assert!(invariants::max_wrap(&page(), &scroll).is_err());
    }

    #[test]
    fn on_a_near_jump() {
        // ConeCurl's first phase, sin(π/2 · t^0.05), is nearly a jump at t = 0: the first
        // step does not shrink with more frames.
        let jumpy = |t: f64| CurlParams {
            theta: FRAC_PI_2 - 1.2 * (FRAC_PI_2 * t.powf(0.05)).sin(),
            apex_y: -0.3,
            rotation: PI * t,
        };
        assert!(invariants::never_jumps(&page(), &jumpy).is_err());
    }

    #[test]
    fn on_a_hand_tuned_curve_with_kinks_between_its_phases() {
        let phased = |t: f64| {
            if t < 0.3 {
                90.0 - 270.0 * t
            } else {
                9.0 - 2.0 * (t - 0.3)
            }
        };
        assert!(!invariants::is_c1(&phased));
    }

    #[test]
    fn on_a_page_rotated_before_it_curls() {
        // The whole outer edge rises together: the corner does not lead.
        let board = |t: f64| CurlParams {
            rotation: PI * t,
            ..CurlParams::REST
        };
        assert!(invariants::corner_lifts_first(&page(), &board).is_err());
    }
}
