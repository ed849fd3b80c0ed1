use super::*;
use crate::page::Grid;

fn page() -> Page {
    Page::new(PageSize::default(), Grid { cols: 8, rows: 12 }).unwrap()
}

#[test]
fn theta_for_elevation_inverts_corner_elevation() {
    let (w, ay) = (0.108, -0.2);
    for phi in [1e-6, 0.1, 0.5, 1.0, 1.4] {
        let theta = theta_for_elevation(phi, w, ay);
        let back = curl::corner_elevation(w, theta, ay);
        assert!((back - phi).abs() < 1e-12, "φ = {phi}: θ = {theta} gives {back}");
    }
    assert_eq!(theta_for_elevation(0.0, w, ay), FLAT_THETA);
}

#[test]
fn every_built_in_turn_keeps_the_rules() {
    for name in Turn::BUILT_IN {
        let turn = Turn::built_in(name).unwrap();
        assert_eq!(Turn::from_arg(name).unwrap(), turn);
        check(&turn, &page()).unwrap();
    }
}

#[test]
fn the_corner_leads_the_page_by_less_than_a_right_angle_whatever_the_lead() {
    // The bound the no-scroll argument of `DefaultTurn` rests on: S(warp) − S(t) < 0.434
    // for every lead up to 1, largest at lead 1.
    let gap = |lead: f64| {
        (0..=100_000)
            .map(|k| {
                let t = k as f64 / 100_000.0;
                smootherstep(t + lead * t * (1.0 - t)) - smootherstep(t)
            })
            .fold(0.0, f64::max)
    };
    let gaps: Vec<f64> = (0..=10).map(|k| gap(k as f64 / 10.0)).collect();
    assert!(gaps.windows(2).all(|w| w[0] < w[1]), "{gaps:?}");
    assert!(gaps[10] > 0.433 && gaps[10] < 0.434, "{}", gaps[10]);
}

fn dense() -> impl Iterator<Item = f64> {
    (0..=200).map(|k| k as f64 / 200.0)
}

/// The default turn with one curve changed, for the negative tests.
fn altered(change: impl Fn(f64, &mut CurlParams)) -> impl Fn(f64) -> CurlParams {
    move |t| {
        let mut p = Turn::Default.params(t, PageSize::default());
        change(t, &mut p);
        p
    }
}

#[test]
fn leaning_past_the_left_page_is_refused_with_time_and_vertex() {
    // Rotate 10% further mid-turn while keeping the curl: the leading corner goes under.
    let curves = altered(|t, p| p.rotation *= 1.0 + 0.4 * (PI * t).sin().powi(2));
    let e = check_curves(&page(), curves, dense()).unwrap_err();
    assert_eq!(e.rule, Rule::BelowBook);
    assert!(e.value < 0.0 && e.vertex.is_some(), "{e:?}");
    assert!(
        e.to_string().starts_with("page passes below the book at t = 0."),
        "{e}"
    );
}

#[test]
fn the_earliest_violation_is_reported_whatever_the_order_of_the_times() {
    let curves = || altered(|t, p| p.rotation *= 1.0 + 0.4 * (PI * t).sin().powi(2));
    let sorted = check_curves(&page(), curves(), dense()).unwrap_err();
    let frames_first = [0.75, 0.6].into_iter().chain(dense());
    let shuffled = check_curves(&page(), curves(), frames_first).unwrap_err();
    assert_eq!(shuffled, sorted);
    assert!(sorted.t < 0.6, "{sorted}");
}

#[test]
fn apex_in_the_page_is_refused() {
    let curves = altered(|t, p| {
        if t > 0.4 && t < 0.6 {
            p.apex_y = 0.05;
        }
    });
    let e = check_curves(&page(), curves, dense()).unwrap_err();
    assert_eq!(e.rule, Rule::ApexInPage);
    assert!(e.t > 0.4 && e.t < 0.6);
}

#[test]
fn a_tight_curl_near_the_apex_is_refused_as_a_scroll() {
    let curves = altered(|t, p| {
        if t > 0.2 && t < 0.3 {
            p.theta = 0.05;
            p.apex_y = -0.05;
        }
    });
    let e = check_curves(&page(), curves, dense()).unwrap_err();
    assert_eq!(e.rule, Rule::Scroll, "{e}");
    assert!(e.value > PI);
}

#[test]
fn turns_that_do_not_start_or_end_flat_are_refused() {
    let e = check_curves(&page(), altered(|_, p| p.theta = 1.5), dense()).unwrap_err();
    assert_eq!(e.rule, Rule::FlatStart);
    let e = check_curves(&page(), altered(|t, p| p.rotation = 0.9 * PI * t), dense()).unwrap_err();
    assert_eq!(e.rule, Rule::FlatEnd);
    let e = check_curves(&page(), altered(|_, p| p.theta = f64::NAN), [0.5]).unwrap_err();
    assert_eq!(e.rule, Rule::FlatStart);
    let nan_mid = altered(|t, p| {
        if t == 0.5 {
            p.rotation = f64::NAN
        }
    });
    assert_eq!(
        check_curves(&page(), nan_mid, [0.5]).unwrap_err().rule,
        Rule::NotFinite
    );
}
