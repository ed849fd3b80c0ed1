//! Seeded property test of the keyframe reader: random and mutated TOML and JSON text never
//! panics it, and every file it accepts keeps the rules a keyframe file must keep (the
//! checks of `pagecurl::turn::keys`), on its keys and on the curves between them.
//! (The image check has its own, beside it: `src/files/images.rs`.)

use crate::common;

use common::{Rng, fixture, mutate};
use pagecurl::turn::keys::{Key, Keyframes};

const ROUNDS: usize = 4000;

/// Values that break assumptions, in the units of every field.
const VALUES: &[&str] = &[
    "0",
    "1",
    "0.5",
    "90",
    "180",
    "-6",
    "-1.5",
    "-0.0",
    "1e-320",
    "-1e-320",
    "1e308",
    "-1e308",
    "89.99999999999999",
    "90.00000000000001",
    "179.99999999999997",
    "0.9999999999999999",
    "45",
    "-1e-300",
    "2",
    "-180",
    "360",
];

/// A key's fields, one of them perhaps renamed, dropped or doubled.
const FIELDS: [&str; 4] = ["t", "theta_deg", "apex", "rotation_deg"];

/// A valid turn's keys, then `n` random keys among them.
fn keys_text(rng: &mut Rng, json: bool) -> String {
    let n = 2 + rng.below(5);
    let mut keys: Vec<[String; 4]> = Vec::new();
    for k in 0..n {
        let t = k as f64 / (n - 1) as f64;
        let (theta, rotation) = if k == 0 {
            (90.0, 0.0)
        } else if k == n - 1 {
            (90.0, 180.0)
        } else {
            (30.0 + 50.0 * rng.below(2) as f64, 180.0 * t)
        };
        keys.push([
            t.to_string(),
            theta.to_string(),
            "-3".into(),
            rotation.to_string(),
        ]);
    }
    // Break (or keep) a few values.
    for _ in 0..rng.below(3) {
        let k = rng.below(n);
        keys[k][rng.below(4)] = VALUES[rng.below(VALUES.len())].to_string();
    }
    if rng.below(5) == 0 {
        let (a, b) = (rng.below(n), rng.below(n));
        keys.swap(a, b);
    }
    let field = |rng: &mut Rng, i: usize| {
        if rng.below(40) == 0 {
            format!("{}x", FIELDS[i])
        } else {
            FIELDS[i].to_string()
        }
    };
    let mut text = String::new();
    if rng.below(10) == 0 {
        text.push('\u{feff}');
    }
    if json {
        text.push_str("{\"name\": \"fuzz\", \"keys\": [");
        for (k, key) in keys.iter().enumerate() {
            if k > 0 {
                text.push(',');
            }
            let mut fields = Vec::new();
            for (i, value) in key.iter().enumerate() {
                if rng.below(50) != 0 {
                    fields.push(format!("\"{}\": {value}", field(rng, i)));
                }
            }
            text.push_str(&format!("{{{}}}", fields.join(", ")));
        }
        text.push_str("]}");
    } else {
        text.push_str("name = \"fuzz\"\n");
        for key in &keys {
            text.push_str("[[key]]\n");
            for (i, value) in key.iter().enumerate() {
                if rng.below(50) != 0 {
                    text.push_str(&format!("{} = {}\n", field(rng, i), toml_number(value)));
                }
            }
        }
    }
    text
}

/// TOML floats need a fraction or an exponent; integers are integers.
fn toml_number(v: &str) -> String {
    if v.contains(['.', 'e']) || v.starts_with("-0") {
        v.to_string()
    } else {
        format!("{v}.0")
    }
}

/// The rules every accepted file keeps (see the docs of `pagecurl::turn::keys`).
fn check_rules(keys: &[Key], turn: &Keyframes, text: &str) {
    let fail = |why: &str| panic!("accepted, but {why}:\n{text}");
    if keys.len() < 2 {
        fail("fewer than 2 keys");
    }
    for (i, k) in keys.iter().enumerate() {
        if ![k.t, k.theta_deg, k.apex, k.rotation_deg]
            .iter()
            .all(|v| v.is_finite())
        {
            fail("a value is not finite");
        }
        if !(0.0..=1.0).contains(&k.t) || (i > 0 && k.t <= keys[i - 1].t) {
            fail("t is not strictly increasing in [0, 1]");
        }
        if !(k.theta_deg > 0.0 && k.theta_deg <= 90.0) {
            fail("theta_deg is outside (0, 90]");
        }
        if k.apex >= 0.0 {
            fail("the apex is not negative");
        }
    }
    let (first, last) = (keys[0], keys[keys.len() - 1]);
    if (first.t, first.theta_deg, first.rotation_deg) != (0.0, 90.0, 0.0) {
        fail("the first key is not flat on the right at t = 0");
    }
    if (last.t, last.theta_deg, last.rotation_deg) != (1.0, 90.0, 180.0) {
        fail("the last key is not flat on the left at t = 1");
    }
    // Between the keys: never beyond them.
    for s in 0..=64 {
        let at = turn.at(s as f64 / 64.0);
        if !(at.theta_deg > 0.0 && at.theta_deg <= 90.0 && at.apex < 0.0 && at.rotation_deg.is_finite()) {
            fail(&format!("the curves leave the rules at t = {}: {at:?}", at.t));
        }
    }
}

fn parse(text: &str, json: bool) -> Result<Keyframes, pagecurl::turn::keys::KeyframeError> {
    if json {
        Keyframes::from_json(text)
    } else {
        Keyframes::from_toml(text)
    }
}

#[test]
fn random_and_mutated_keyframe_files_never_panic_and_what_is_accepted_keeps_the_rules() {
    let mut seeds: Vec<(String, bool)> = Vec::new();
    for name in ["turn-example.toml", "turn-example.json"] {
        seeds.push((
            std::fs::read_to_string(fixture(name)).unwrap(),
            name.ends_with("json"),
        ));
    }
    for entry in std::fs::read_dir(fixture("bad-turns")).unwrap() {
        let path = entry.unwrap().path();
        if let Ok(text) = std::fs::read_to_string(&path) {
            seeds.push((text, path.extension().is_some_and(|e| e == "json")));
        }
    }
    let mut rng = Rng(0x4b65_7966_7a7a);
    let (mut accepted, mut refused) = (0, 0);
    for round in 0..ROUNDS {
        let json = rng.below(2) == 0;
        let (text, json) = match rng.below(3) {
            // A generated file, sometimes valid.
            0 => (keys_text(&mut rng, json), json),
            // A generated file, mutated.
            1 => {
                let mut bytes = keys_text(&mut rng, json).into_bytes();
                mutate(&mut rng, &mut bytes, true);
                (String::from_utf8_lossy(&bytes).into_owned(), json)
            }
            // A fixture, mutated.
            _ => {
                let (seed, seed_json) = &seeds[rng.below(seeds.len())];
                let mut bytes = seed.clone().into_bytes();
                mutate(&mut rng, &mut bytes, true);
                (String::from_utf8_lossy(&bytes).into_owned(), *seed_json)
            }
        };
        match parse(&text, json) {
            Ok(turn) => {
                check_rules(turn.keys(), &turn, &text);
                accepted += 1;
            }
            Err(e) => {
                assert!(!e.to_string().is_empty(), "round {round}");
                refused += 1;
            }
        }
    }
    // Both outcomes are exercised.
    assert!(
        accepted > ROUNDS / 20 && refused > ROUNDS / 4,
        "{accepted} accepted, {refused} refused"
    );
}
