//! Keyframed and built-in turns: the example files load and keep every invariant the default
//! turn keeps, so do `flick` and `lazy`; the interpolation passes through every key and is
//! monotone between keys; every broken file is refused with a message that says what broke;
//! and the command line does the same.

use crate::common;
use crate::invariants;

use common::{fixture, listing, run, temp_dir};
use invariants::{page, page_of, samples};
use pagecurl::curl::CurlParams;
use pagecurl::turn::{self, Key, KeyframeError, Keyframes, MonotoneCubic, Rule};
use pagecurl::{Error, Options, PageSize, Turn};
use std::f64::consts::FRAC_PI_2;

fn fixture_arg(name: &str) -> String {
    fixture(name).to_str().unwrap().to_owned()
}

fn load(name: &str) -> Turn {
    Turn::from_arg(&fixture_arg(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn keyframes(name: &str) -> Keyframes {
    Keyframes::load(fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

keeps_every_invariant!(example_toml, load("turn-example.toml"));
keeps_every_invariant!(example_json, load("turn-example.json"));
// The built-in turns run the same suite in tests/it/turn.rs.

/// The checks of the suite fail on keyframed turns that break their invariants (tests/it/turn.rs
/// shows each check failing on hand-made curves).
mod the_checks_can_fail {
    use super::*;

    fn curves(turn: Turn) -> impl Fn(f64) -> CurlParams {
        move |t| turn.params(t, PageSize::default())
    }

    #[test]
    fn on_a_scroll() {
        // Loads (what it breaks depends on the page), and winds into a scroll.
        let turn = load("bad-turns/scroll.toml");
        assert!(invariants::max_wrap(&page(), &curves(turn)).is_err());
    }

    #[test]
    fn on_a_page_that_passes_below_the_book() {
        let turn = load("bad-turns/below-book.toml");
        let lowest = invariants::min_height_over(&page(), &curves(turn.clone()), 201);
        assert!(lowest < -1e-3, "min z = {lowest}");
        assert!(invariants::min_height(&page(), &curves(turn)).is_err());
    }

    #[test]
    fn on_the_example_keys_joined_by_straight_lines() {
        // The same keys as the example, linearly interpolated: kinks at every key.
        let keys = keyframes("turn-example.toml").keys().to_vec();
        let linear = move |t: f64| {
            let k = keys.partition_point(|key| key.t <= t).clamp(1, keys.len() - 1);
            let (a, b) = (keys[k - 1], keys[k]);
            let s = (t - a.t) / (b.t - a.t);
            let lerp = |x: f64, y: f64| x + (y - x) * s;
            CurlParams {
                theta: lerp(a.theta_deg, b.theta_deg).to_radians(),
                apex_y: lerp(a.apex, b.apex) * PageSize::default().height,
                rotation: lerp(a.rotation_deg, b.rotation_deg).to_radians(),
            }
        };
        assert!(invariants::curves_are_c1(&linear).is_err());
        // … which the monotone cubic through the same keys is not.
        invariants::curves_are_c1(&curves(load("turn-example.toml"))).unwrap();
    }

    #[test]
    fn on_a_page_lifted_flat_like_a_board() {
        // Rotated before it curls: the whole outer edge rises together.
        let board = Keyframes::new(
            None,
            vec![
                key(0.0, 90.0, -4.0, 0.0),
                key(0.4, 90.0, -4.0, 70.0),
                key(0.7, 30.0, -2.0, 150.0),
                key(1.0, 90.0, -4.0, 180.0),
            ],
        )
        .unwrap();
        let turn = Turn::Keyframed(board);
        assert!(invariants::corner_lifts_first(&page(), &curves(turn)).is_err());
    }
}

fn key(t: f64, theta_deg: f64, apex: f64, rotation_deg: f64) -> Key {
    Key {
        t,
        theta_deg,
        apex,
        rotation_deg,
    }
}

#[test]
fn the_toml_and_json_examples_give_identical_curves() {
    let (toml, json) = (keyframes("turn-example.toml"), keyframes("turn-example.json"));
    assert_eq!(toml.name(), Some("example"));
    assert_eq!(toml.name(), json.name());
    assert_eq!(toml.keys(), json.keys());
    assert_eq!(toml.keys().len(), 7);
    for t in samples(10_001) {
        let (a, b) = (
            toml.params(t, PageSize::default()),
            json.params(t, PageSize::default()),
        );
        assert_eq!(
            (a.theta.to_bits(), a.apex_y.to_bits(), a.rotation.to_bits()),
            (b.theta.to_bits(), b.apex_y.to_bits(), b.rotation.to_bits()),
            "t = {t}"
        );
    }
    assert_eq!(load("turn-example.toml"), Turn::Keyframed(toml));
}

#[test]
fn the_example_and_the_built_in_turns_keep_the_rules_on_every_paper_size() {
    let example = load("turn-example.toml");
    for paper in pagecurl::PAPERS {
        let page = page_of(paper.size);
        for turn in [&example, &Turn::Default, &Turn::Flick, &Turn::Lazy] {
            turn::check(turn, &page).unwrap_or_else(|e| panic!("{}: {turn:?}: {e}", paper.name));
        }
    }
}

#[test]
fn the_example_keeps_the_rules_on_portrait_and_square_pages_and_is_refused_on_a_wide_one() {
    let turn = load("turn-example.toml");
    for (width, height) in [
        (0.108, 0.175),
        (0.210, 0.297),
        (0.2159, 0.2794),
        (0.2, 0.2),
        (1.0, 1.5),
    ] {
        let page = page_of(PageSize { width, height });
        turn::check(&turn, &page).unwrap_or_else(|e| panic!("{width} × {height}: {e}"));
    }
    // A 3:2 landscape page curls further round the same cone (Ay is in page heights, the
    // corner's angle about the apex grows with W/H): its corner dips under the left pages.
    let wide = page_of(PageSize {
        width: 0.3,
        height: 0.2,
    });
    let e = turn::check(&turn, &wide).unwrap_err();
    assert_eq!(e.rule, Rule::BelowBook, "{e}");
}

/// Deterministic pseudo-random numbers in [0, 1) (a 64-bit LCG, top bits).
fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Points with uneven spacing and values that run up, down, flat and up again.
fn wiggly_points(seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut next = lcg(seed);
    let mut xs = vec![0.0];
    for _ in 0..11 {
        xs.push(xs.last().unwrap() + 0.01 + next());
    }
    let mut ys = vec![next()];
    for k in 1..xs.len() {
        let step = match k {
            1..=4 => 0.1 + 3.0 * next(), // a monotone rise with uneven steps
            5..=6 => -(0.1 + next()),    // a fall
            7 => 0.0,                    // a flat stretch
            _ => 10.0 * next() * next(), // a rise, some steps tiny
        };
        ys.push(ys.last().unwrap() + step);
    }
    (xs, ys)
}

#[test]
fn every_piece_is_monotone_and_stays_between_its_keys() {
    for seed in 1..=50 {
        let (xs, ys) = wiggly_points(seed);
        let curve = MonotoneCubic::new(xs.clone(), ys.clone()).unwrap();
        for k in 0..xs.len() - 1 {
            let (lo, hi) = (ys[k].min(ys[k + 1]), ys[k].max(ys[k + 1]));
            let rising = ys[k + 1] >= ys[k];
            let mut previous = ys[k];
            for i in 0..=500 {
                let x = xs[k] + (xs[k + 1] - xs[k]) * i as f64 / 500.0;
                let y = curve.eval(x.min(xs[k + 1]));
                assert!(
                    y >= lo && y <= hi,
                    "seed {seed}, piece {k}: {y} outside [{lo}, {hi}]"
                );
                let ordered = if rising { y >= previous } else { y <= previous };
                assert!(ordered, "seed {seed}, piece {k}: not monotone at x = {x}");
                previous = y;
            }
        }
        // A flat stretch between equal keys (the 7th step is 0) is exactly flat.
        assert_eq!(ys[6], ys[7]);
        for i in 1..100 {
            let x = xs[6] + (xs[7] - xs[6]) * f64::from(i) / 100.0;
            assert_eq!(curve.eval(x), ys[6], "seed {seed}");
        }
    }
}

#[test]
fn the_interpolant_is_c1_through_keys_that_are_not_monotone() {
    let (xs, ys) = wiggly_points(7);
    let (x0, x1) = (xs[0], *xs.last().unwrap());
    let curve = MonotoneCubic::new(xs, ys).unwrap();
    assert!(invariants::is_c1(&|u: f64| curve.eval(x0 + (x1 - x0) * u)));
    // A curve with a kink, for comparison.
    assert!(!invariants::is_c1(&|u: f64| (u - 0.5).abs()));
}

#[test]
fn the_curves_pass_through_every_key_exactly() {
    let example = keyframes("turn-example.toml");
    let mut next = lcg(99);
    let mut random = vec![key(0.0, 90.0, -3.0, 0.0)];
    for k in 1..9 {
        random.push(key(
            k as f64 / 10.0 + 0.05 * next(),
            1.0 + 89.0 * next(),
            -0.5 - 8.0 * next(),
            180.0 * next(),
        ));
    }
    random.push(key(1.0, 90.0, -3.0, 180.0));
    let random = Keyframes::new(Some("random".into()), random).unwrap();
    let size = PageSize::default();
    for turn in [example, random] {
        for key in turn.keys() {
            assert_eq!(turn.at(key.t), *key);
            let p = turn.params(key.t, size);
            assert_eq!(p.theta, key.theta_deg.to_radians(), "θ at t = {}", key.t);
            assert_eq!(p.apex_y, key.apex * size.height, "Ay at t = {}", key.t);
            assert_eq!(p.rotation, key.rotation_deg.to_radians(), "ρ at t = {}", key.t);
        }
    }
}

/// One curve of a key, in the file's units.
type Field = fn(&Key) -> f64;

/// Asserts that `curve` is monotone over every run of keys `(t, value)` that is: rising
/// wherever the keys rise and falling wherever they fall, over 20 001 instants.
fn assert_monotone_over_monotone_runs(what: &str, keys: &[(f64, f64)], curve: impl Fn(f64) -> f64) {
    let mut start = 0;
    let mut runs = 0;
    while start + 1 < keys.len() {
        let rising = keys[start + 1].1 >= keys[start].1;
        let mut end = start + 1;
        while end + 1 < keys.len() && (keys[end + 1].1 >= keys[end].1) == rising {
            end += 1;
        }
        let (t0, t1) = (keys[start].0, keys[end].0);
        let values: Vec<f64> = samples(20_001).map(|u| curve(t0 + (t1 - t0) * u)).collect();
        for w in values.windows(2) {
            let ordered = if rising { w[1] >= w[0] } else { w[1] <= w[0] };
            assert!(
                ordered,
                "{what}: not monotone over keys {start}..={end}: {} then {}",
                w[0], w[1]
            );
        }
        runs += 1;
        start = end;
    }
    assert!(runs >= 1);
}

#[test]
fn the_example_is_monotone_between_its_monotone_keys() {
    let turn = keyframes("turn-example.toml");
    let keys = turn.keys();
    let fields: [(&str, Field); 3] = [
        ("theta_deg", |k| k.theta_deg),
        ("apex", |k| k.apex),
        ("rotation_deg", |k| k.rotation_deg),
    ];
    for (what, value) in fields {
        let points: Vec<(f64, f64)> = keys.iter().map(|k| (k.t, value(k))).collect();
        assert_monotone_over_monotone_runs(what, &points, |t| value(&turn.at(t)));
    }
    // ρ rises at every key, so it rises over the whole turn: one run.
    assert!(keys.windows(2).all(|w| w[1].rotation_deg > w[0].rotation_deg));
    // The same over uneven, wiggly keys.
    for seed in 1..=20 {
        let (xs, ys) = wiggly_points(seed);
        let curve = MonotoneCubic::new(xs.clone(), ys.clone()).unwrap();
        let points: Vec<(f64, f64)> = xs.into_iter().zip(ys).collect();
        assert_monotone_over_monotone_runs(&format!("seed {seed}"), &points, |x| curve.eval(x));
    }
}

#[test]
fn theta_never_passes_flat_and_the_apex_never_reaches_the_page_between_keys() {
    // Keys that touch the limits again and again, unevenly spaced.
    let keys = vec![
        key(0.0, 90.0, -1e-3, 0.0),
        key(0.1, 30.0, -6.0, 10.0),
        key(0.13, 90.0, -1e-3, 20.0),
        key(0.5, 89.9, -1e-9, 90.0),
        key(0.51, 90.0, -3.0, 91.0),
        key(0.52, 90.0, -1e-3, 120.0),
        key(0.9, 0.5, -2.0, 130.0),
        key(1.0, 90.0, -1e-3, 180.0),
    ];
    let turn = Keyframes::new(None, keys).unwrap();
    for t in samples(200_001) {
        let p = turn.params(t, PageSize::default());
        assert!(p.theta > 0.0 && p.theta <= FRAC_PI_2, "t = {t}: θ = {}", p.theta);
        assert!(p.apex_y < 0.0, "t = {t}: Ay = {}", p.apex_y);
        if (0.51..=0.52).contains(&t) {
            assert_eq!(p.theta, FRAC_PI_2, "flat between two flat keys, t = {t}");
        }
    }
}

#[test]
fn rounding_never_carries_a_value_past_its_keys() {
    // Unclamped, the cubic's rounding lands values a few ulps beyond a key that is reached
    // steeply; near an apex key just below 0 that would be an apex in the page.
    for (y0, y1, h) in [
        (-0.74, -4e-10, 7e-4),
        (-2.9, -4e-18, 0.11),
        (-0.07, -5e-300, 0.14),
    ] {
        let curve = MonotoneCubic::new(vec![0.0, h, 1.0], vec![y0, y1, y0]).unwrap();
        for i in 0..200_000 {
            let x = h * (1.0 - 1e-6 * f64::from(i) / 200_000.0);
            let y = curve.eval(x);
            assert!(y <= y1 && y < 0.0, "x = {x:e}: {y:e} above the key {y1:e}");
        }
    }
}

#[test]
fn the_curves_start_and_end_at_rest() {
    // The one-sided difference quotient over h falls in proportion to h (the rate is 0 at
    // the ends), rather than settling at a nonzero rate.
    let turn = keyframes("turn-example.toml");
    let rates = |h: f64| {
        [(0.0, h), (1.0, 1.0 - h)].map(|(t, neighbour)| {
            let (a, b) = (turn.at(t), turn.at(neighbour));
            [
                b.theta_deg - a.theta_deg,
                b.apex - a.apex,
                b.rotation_deg - a.rotation_deg,
            ]
            .map(|d| (d / h).abs())
        })
    };
    let (coarse, fine) = (rates(1e-3), rates(1e-6));
    for end in 0..2 {
        for curve in 0..3 {
            let (c, f) = (coarse[end][curve], fine[end][curve]);
            assert!(f < c / 200.0, "end {end}, curve {curve}: rates {c} then {f}");
        }
    }
}

/// What a broken fixture must produce.
enum Expect {
    /// Refused when the file is read: the message contains all of these.
    Load(&'static [&'static str]),
    /// Read, then refused by the rules for the default page: the rule, and the message
    /// contains all of these.
    Check(Rule, &'static [&'static str]),
}

const BAD_TURNS: &[(&str, Expect)] = &[
    (
        "below-book.toml",
        Expect::Check(
            Rule::BelowBook,
            &["page passes below the book at t = 0.", "vertex ", " m)"],
        ),
    ),
    (
        "scroll.toml",
        Expect::Check(
            Rule::Scroll,
            &["page winds into a scroll at t = 0.", "vertex ", "> 180°"],
        ),
    ),
    (
        "between-samples.toml",
        Expect::Check(
            Rule::BelowBook,
            &["page passes below the book at t = 0.500 (", "vertex "],
        ),
    ),
    (
        "apex-too-far.toml",
        Expect::Load(&["key 2: apex must be negative and at least -1000", "got -1e308"]),
    ),
    (
        "apex-in-page.toml",
        Expect::Load(&["key 3: apex must be negative", "got 0.2"]),
    ),
    (
        "theta-range.toml",
        Expect::Load(&["key 2: theta_deg must be more than 0 and at most 90", "got 95"]),
    ),
    (
        "not-flat-start.toml",
        Expect::Load(&["key 1: rotation_deg must be 0 (a turn must start flat on the right), got 10"]),
    ),
    (
        "not-flat-end.toml",
        Expect::Load(&["key 4: theta_deg must be 90 (a turn must end flat on the left), got 70"]),
    ),
    (
        "unsorted.toml",
        Expect::Load(&[
            "key 3: t = 0.4 must be greater than key 2's t = 0.6",
            "strictly increasing",
        ]),
    ),
    (
        "late-start.toml",
        Expect::Load(&["key 1: t must be 0", "got 0.1"]),
    ),
    (
        "early-end.toml",
        Expect::Load(&["key 3: t must be 1 in the last key", "got 0.9"]),
    ),
    (
        "t-out-of-range.toml",
        Expect::Load(&["key 2: t must be from 0 to 1, got 1.5"]),
    ),
    ("too-few-keys.toml", Expect::Load(&["at least 2 keys", "found 1"])),
    (
        "not-finite.toml",
        Expect::Load(&["key 2: theta_deg must be a finite number, got NaN"]),
    ),
    (
        "unknown-field.toml",
        Expect::Load(&["line 11, column 1: unknown field `theta`, expected one of `t`, `theta_deg`"]),
    ),
    (
        "unknown-field.json",
        Expect::Load(&["line 4, column ", "unknown field `ease`"]),
    ),
    (
        "missing-field.toml",
        Expect::Load(&["line 9, column 1: missing field `apex`"]),
    ),
    (
        "syntax.toml",
        Expect::Load(&["line 3, column ", "unclosed array table"]),
    ),
    (
        "syntax.json",
        Expect::Load(&["line 5, column ", "trailing comma"]),
    ),
    ("turn.yaml", Expect::Load(&["use a .toml or .json extension"])),
];

#[test]
fn every_broken_file_is_refused_saying_what_broke() {
    let found = std::fs::read_dir(fixture("bad-turns")).unwrap().count();
    assert_eq!(
        found,
        BAD_TURNS.len(),
        "a fixture in bad-turns/ is not in BAD_TURNS"
    );
    for (name, expect) in BAD_TURNS {
        let arg = fixture_arg(&format!("bad-turns/{name}"));
        let message = match (Turn::from_arg(&arg), expect) {
            (Err(e @ (Error::InvalidInput { .. } | Error::Keyframes { .. })), Expect::Load(_)) => {
                let message = e.to_string();
                assert!(
                    message.starts_with(&arg),
                    "{name}: the file is not named: {message}"
                );
                message
            }
            (Ok(turn), Expect::Check(rule, _)) => {
                let options = Options {
                    turn,
                    ..Default::default()
                };
                match options.animation() {
                    Err(Error::Turn(v)) => {
                        assert_eq!(v.rule, *rule, "{name}: {v}");
                        assert!(v.vertex.is_some() && v.t > 0.0 && v.t < 1.0, "{name}: {v:?}");
                        v.to_string()
                    }
                    other => panic!("{name}: expected a broken rule, got {other:?}"),
                }
            }
            (other, _) => panic!("{name}: unexpected {other:?}"),
        };
        let (Expect::Load(parts) | Expect::Check(_, parts)) = expect;
        for part in *parts {
            assert!(message.contains(part), "{name}: '{message}' lacks '{part}'");
        }
    }
}

/// A change that breaks a list of keys.
type Change = fn(&mut Vec<Key>);

#[test]
fn keyframe_errors_name_the_key_and_the_field() {
    let good = || {
        vec![
            key(0.0, 90.0, -4.0, 0.0),
            key(0.5, 30.0, -2.0, 90.0),
            key(1.0, 90.0, -4.0, 180.0),
        ]
    };
    let cases: [(Change, usize, &str); 6] = [
        (|k| k[1].apex = 0.0, 2, "apex"),
        (|k| k[1].apex = f64::NEG_INFINITY, 2, "apex"),
        (|k| k[1].theta_deg = 0.0, 2, "theta_deg"),
        (|k| k[1].rotation_deg = f64::NAN, 2, "rotation_deg"),
        (|k| k[2].rotation_deg = 179.0, 3, "rotation_deg"),
        (|k| k[1].t = 0.0, 2, "t"),
    ];
    for (change, number, name) in cases {
        let mut keys = good();
        change(&mut keys);
        match Keyframes::new(None, keys) {
            Err(KeyframeError::Key { key, field, message }) => {
                assert_eq!((key, field), (number, name), "{message}");
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    assert_eq!(
        Keyframes::new(None, vec![]).unwrap_err(),
        KeyframeError::TooFewKeys { found: 0 }
    );
    // An empty file has no keys; a misspelt table is an unknown field.
    assert!(matches!(
        Keyframes::from_toml(""),
        Err(KeyframeError::TooFewKeys { found: 0 })
    ));
    let e = Keyframes::from_toml("[[keys]]\nt = 0\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 1, column 3: unknown field `keys`, expected `name` or `key`"
    );
}

#[test]
fn names_that_are_neither_built_in_nor_files_are_refused_listing_the_built_ins() {
    for arg in ["floppy", "Default", "missing.toml", "no/such/turn"] {
        let e = Turn::from_arg(arg).unwrap_err();
        assert!(matches!(e, Error::InvalidInput { .. }), "{arg}: {e:?}");
        assert!(e.to_string().contains("default, flick, lazy"), "{arg}: {e}");
    }
    let folder = Turn::from_arg(&fixture_arg("bad-turns")).unwrap_err();
    assert!(
        folder.to_string().contains("a folder, not a keyframe file"),
        "{folder}"
    );
    assert_eq!(Turn::from_arg("flick").unwrap(), Turn::Flick);
    assert_eq!(Turn::from_arg("lazy").unwrap(), Turn::Lazy);
    assert_eq!(Turn::from_arg("default").unwrap(), Turn::Default);
}

// The command line.

#[test]
fn cli_exports_the_example_files_and_the_built_in_turns() {
    let dir = temp_dir();
    let example = fixture_arg("turn-example.toml");
    let json = fixture_arg("turn-example.json");
    for (turn, output) in [
        (example.as_str(), "page.glb"),
        (json.as_str(), "json.glb"),
        ("flick", "flick.glb"),
        ("lazy", "lazy.glb"),
    ] {
        let (status, stdout, stderr) = run(&["export", "-o", output, "--turn", turn], dir.path());
        assert!(status.success(), "{turn}: {stderr}");
        assert!(dir.path().join(output).is_file(), "{turn}: {stdout}");
        assert!(stdout.contains("lowest point"), "{turn}: {stdout}");
    }
    // The two example files give the same bytes.
    let (a, b) = (
        std::fs::read(dir.path().join("page.glb")).unwrap(),
        std::fs::read(dir.path().join("json.glb")).unwrap(),
    );
    assert!(a == b, "the TOML and JSON examples export differently");
}

#[test]
fn cli_refuses_a_bad_turn_file_with_exit_3_and_writes_nothing() {
    let dir = temp_dir();
    for (name, expect) in [
        (
            "below-book.toml",
            vec!["passes below the book at t = 0.", "vertex "],
        ),
        (
            "apex-in-page.toml",
            vec!["apex-in-page.toml: key 3: apex must be negative"],
        ),
        (
            "unknown-field.toml",
            vec!["line 11, column 1: unknown field `theta`"],
        ),
        ("turn.yaml", vec!["use a .toml or .json extension"]),
    ] {
        let turn = fixture_arg(&format!("bad-turns/{name}"));
        let (status, _, stderr) = run(&["export", "-o", "page.glb", "--turn", &turn], dir.path());
        assert_eq!(status.code(), Some(3), "{name}: {stderr}");
        for part in expect {
            assert!(stderr.contains(part), "{name}: stderr lacks '{part}': {stderr}");
        }
        assert_eq!(stderr.lines().count(), 1, "{name}: one message: {stderr}");
        assert_eq!(listing(dir.path()).len(), 0, "{name} left files behind");
    }
}

#[test]
fn cli_refuses_an_unknown_turn_listing_the_built_ins() {
    let dir = temp_dir();
    let (status, _, stderr) = run(&["export", "-o", "page.glb", "--turn", "floppy"], dir.path());
    assert_eq!(status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("floppy") && stderr.contains("default, flick, lazy"),
        "{stderr}"
    );
    assert_eq!(listing(dir.path()).len(), 0);
}

/// A valid turn with one more key at `t` (between keys at 0.5 and 0.5001, which hold the
/// page still), with the values given.
fn with_bad_key(t: f64, theta_deg: f64, apex: f64, rotation_deg: f64) -> Turn {
    let keys = vec![
        key(0.0, 90.0, -6.0, 0.0),
        key(0.25, 60.0, -3.0, 45.0),
        key(0.5, 60.0, -3.0, 90.0),
        key(t, theta_deg, apex, rotation_deg),
        key(0.5001, 60.0, -3.0, 90.0),
        key(0.75, 60.0, -3.0, 135.0),
        key(1.0, 90.0, -6.0, 180.0),
    ];
    Turn::Keyframed(Keyframes::new(None, keys).unwrap())
}

/// An instant in (0.5, 0.5001), a stretch that the 1024 instants at which turns used to be
/// checked miss (the nearest are 0.49951 and 0.50049).
const BETWEEN: f64 = 0.500_037;

#[test]
fn a_rule_broken_between_the_sampled_instants_is_found() {
    let page = page();
    let past_left = with_bad_key(BETWEEN, 60.0, -3.0, 400.0);
    let scroll = with_bad_key(BETWEEN, 4.0, -0.05, 90.0);
    for (turn, rule) in [(&past_left, Rule::BelowBook), (&scroll, Rule::Scroll)] {
        // Sampled at 1024 instants, as the turn used to be checked, the break is missed:
        // the spike is narrower than the spacing.
        turn::check_at(turn, &page, samples(1024)).unwrap();
        let e = turn::check(turn, &page).unwrap_err();
        assert_eq!(e.rule, rule, "{e}");
        assert!(e.t <= BETWEEN && e.t > 0.5, "{e}");
    }
    let e = turn::check(&past_left, &page).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("page passes below the book at t = 0.500 (vertex "),
        "{e}"
    );
}

#[test]
fn whether_a_turn_is_valid_does_not_depend_on_how_many_frames_it_has() {
    let page = page();
    for turn in [
        with_bad_key(BETWEEN, 60.0, -3.0, 400.0),
        with_bad_key(BETWEEN, 4.0, -0.05, 90.0),
    ] {
        let refusals: Vec<String> = [2, 31, 10_000]
            .into_iter()
            .map(|frames| {
                let options = Options {
                    turn: turn.clone(),
                    frames,
                    ..Default::default()
                };
                options.animation().unwrap_err().to_string()
            })
            .collect();
        assert!(refusals.windows(2).all(|w| w[0] == w[1]), "{refusals:#?}");
        assert_eq!(
            refusals[0],
            Error::Turn(turn::check(&turn, &page).unwrap_err()).to_string()
        );
    }
}

#[test]
fn the_curve_check_agrees_with_dense_sampling_on_random_turns() {
    // Random keyframed turns, valid and not: the curve check refuses every turn that a dense
    // sampling (40 001 instants) finds breaking a rule, and whatever it refuses breaks the
    // rule at the instant it names. Some turns it refuses slip through 1024 samples.
    let page = page();
    let mut random = lcg(0x5eed_cafe);
    let (mut refused, mut missed_by_sparse) = (0, 0);
    for _ in 0..300 {
        let inner = 1 + (random() * 4.0) as usize;
        let mut times: Vec<f64> = (0..inner).map(|_| 0.05 + 0.9 * random()).collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut keys = vec![key(0.0, 90.0, -6.0, 0.0)];
        for (i, &t) in times.iter().enumerate() {
            let progress = (i + 1) as f64 / (times.len() + 1) as f64;
            let theta = 5.0 + 85.0 * random();
            let apex = -(0.05 + 3.0 * random());
            let rotation = 180.0 * progress + 40.0 * (random() - 0.5);
            keys.push(key(t, theta, apex, rotation));
        }
        keys.push(key(1.0, 90.0, -6.0, 180.0));
        let turn = Turn::Keyframed(Keyframes::new(None, keys).unwrap());
        let decided = turn::check(&turn, &page);
        let dense = turn::check_at(&turn, &page, samples(40_001));
        if dense.is_err() {
            assert!(
                decided.is_err(),
                "dense sampling finds {dense:?}, the curve check nothing"
            );
        }
        if let Err(e) = decided {
            refused += 1;
            // The named instant really breaks the rule.
            turn::check_at(&turn, &page, [e.t]).unwrap_err();
            if turn::check_at(&turn, &page, samples(1024)).is_ok() {
                missed_by_sparse += 1;
            }
        }
    }
    assert!(refused > 30 && refused < 270, "{refused} of 300 refused");
    eprintln!("{refused} of 300 random turns refused; {missed_by_sparse} of them pass 1024 samples");
}

#[test]
fn the_tightest_radius_is_found_between_the_keys() {
    // A dip in θ between sample instants: the tightest radius is at the dip, not at a sample.
    let turn = with_bad_key(BETWEEN, 20.0, -1.0, 90.0);
    let size = PageSize::default();
    let (radius, t) = turn::tightest_radius(&turn, size, []).unwrap();
    let at_key = turn.params(BETWEEN, size);
    let expected = -at_key.apex_y * at_key.theta.tan();
    assert!(
        (radius - expected).abs() <= 1e-12 * expected,
        "{radius} at {t}, key gives {expected}"
    );
    let dense = samples(40_001)
        .map(|t| turn.params(t, size))
        .filter(|p| !p.is_flat())
        .map(|p| -p.apex_y * p.theta.tan())
        .fold(f64::INFINITY, f64::min);
    assert!(radius <= dense, "{radius} > dense {dense}");
}

#[test]
fn an_apex_too_far_away_to_compute_is_refused_with_its_range() {
    let keys = vec![
        key(0.0, 90.0, -6.0, 0.0),
        key(0.5, 45.0, -1e308, 90.0),
        key(1.0, 90.0, -6.0, 180.0),
    ];
    let e = Keyframes::new(None, keys).unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("key 2") && message.contains("-1000"),
        "{message}"
    );
    // The farthest allowed apex still gives finite frames.
    let keys = vec![
        key(0.0, 90.0, -6.0, 0.0),
        key(0.5, 0.05, -1000.0, 90.0),
        key(1.0, 90.0, -6.0, 180.0),
    ];
    let turn = Turn::Keyframed(Keyframes::new(None, keys).unwrap());
    let animation = Options {
        turn,
        ..Default::default()
    }
    .animation()
    .unwrap();
    for k in 0..animation.frames().len() {
        let frame = animation.sample(k);
        assert!(
            frame
                .positions
                .iter()
                .chain(&frame.normals)
                .all(|v| v.is_finite()),
            "frame {k}"
        );
    }
}
