//! The shader library (`pagecurl::shader`, `pagecurl shader`): every language and placement
//! is produced and validated (naga for WGSL; glslang, where installed, compiles the GLSL as
//! GLSL ES 3.00 and desktop GLSL 3.30 and parses the HLSL back). What it computes is checked
//! on a GPU by scripts/web_check/gpu.mjs, against the CPU kernel's frames.

#![cfg(feature = "shader")]

use crate::common;

use common::{listing, run, temp_dir};
use pagecurl::shader::{FUNCTIONS, Language, source};
use pagecurl::{Direction, Orientation, Placement};
use std::path::Path;
use std::process::Command;

fn placements() -> Vec<Placement> {
    let mut all = Vec::new();
    for orientation in [Orientation::Flat, Orientation::Upright] {
        for direction in [Direction::Ltr, Direction::Rtl] {
            for thickness in [0.0, 1e-6, 1e-4, 1.5e-3, 1e-2] {
                all.push(Placement {
                    orientation,
                    direction,
                    thickness,
                });
            }
        }
    }
    all
}

/// The declaration of `function` in `language`, up to its first parameter's name.
fn signature(language: Language, function: &str) -> String {
    let rim = function == "pagecurl_rim_normal";
    match language {
        Language::Wgsl if rim => {
            format!("fn {function}(a_xy: vec2<f32>, b_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32>")
        }
        Language::Wgsl => format!("fn {function}(page_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32>"),
        Language::Glsl => format!("vec3 {function}(vec2 "),
        Language::Hlsl => format!("float3 {function}(float2 "),
        _ => unreachable!("a new language needs its signature here"),
    }
}

#[test]
fn every_language_and_placement_is_produced_validated_and_has_the_interface() {
    for placement in placements() {
        for language in Language::ALL {
            let text = source(language, placement).unwrap();
            let what = format!("{language} {placement:?}");
            for function in FUNCTIONS {
                assert_eq!(
                    text.matches(&signature(language, function)).count(),
                    1,
                    "{what}: {function}\n{text}"
                );
            }
            assert!(text.starts_with("// The pagecurl shader library in "), "{what}");
            assert!(
                text.contains(&format!(
                    "--orientation {} --direction {}",
                    placement.orientation.name(),
                    placement.direction.name()
                )),
                "{what}"
            );
            // A library to include: no version, no entry point.
            assert!(
                !text.lines().any(|l| l.starts_with("#version")
                    || l.starts_with("void main")
                    || l.starts_with("@vertex")),
                "{what}"
            );
            assert!(!text.contains("pagecurl_library_entry"), "{what}");
            // The baked half thickness reads back as the kernel's f32.
            let half =
                baked_half_thickness(&text).unwrap_or_else(|| panic!("{what}: no half thickness\n{text}"));
            assert_eq!(half, (0.5 * placement.thickness) as f32, "{what}");
        }
        // The WGSL is what naga validates (and translates).
        let wgsl = source(Language::Wgsl, placement).unwrap();
        let module =
            naga::front::wgsl::parse_str(&wgsl).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&wgsl)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&wgsl)));
    }
}

/// The value of the half-thickness constant, in any of the languages.
fn baked_half_thickness(text: &str) -> Option<f32> {
    let line = text
        .lines()
        .find(|l| l.contains("PAGECURL_HALF_THICKNESS") && l.contains('='))?;
    let value = line.split('=').nth(1)?.trim().trim_end_matches(';').trim();
    value.parse().ok()
}

#[test]
fn a_thickness_outside_its_range_is_refused_as_export_refuses_it() {
    for thickness in [-1e-3, 2e-2, 1e-300, f64::NAN] {
        let placement = Placement {
            thickness,
            ..Placement::default()
        };
        let e = source(Language::Glsl, placement).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("thickness: must be 0 (no thickness) or 0.001 to 10 mm"),
            "{e}"
        );
    }
}

/// glslangValidator, if installed: CI installs it (Debian's glslang-tools) and sets
/// PAGECURL_REQUIRE_GLSLANG, so that there a missing one fails instead of skipping.
fn glslang() -> Option<&'static str> {
    let found = Command::new("glslangValidator").arg("--version").output().is_ok();
    if !found {
        assert!(
            std::env::var_os("PAGECURL_REQUIRE_GLSLANG").is_none(),
            "glslangValidator is not installed (apt-get install glslang-tools)"
        );
        eprintln!("glslangValidator is not installed: the GLSL and HLSL are not compiled here");
    }
    found.then_some("glslangValidator")
}

/// Compiles `text` with glslang: the GLSL in `shader`'s stage, the HLSL to SPIR-V (glslang's
/// HLSL front end needs a target). Returns what glslang says when it refuses.
fn compile(tool: &str, dir: &Path, name: &str, text: &str) -> Result<(), String> {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let mut command = Command::new(tool);
    if name.ends_with(".hlsl") {
        command
            .args(["-D", "-V", "-S", "vert", "-e", "main", "-o"])
            .arg(dir.join("out.spv"));
    }
    let out = command.arg(&path).output().expect("run glslangValidator");
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// A vertex shader around the GLSL library that calls every function.
fn glsl_shader(version: &str, library: &str) -> String {
    format!(
        "#version {version}\nprecision highp float;\n{library}\nin vec2 xy;\nuniform vec3 curl;\nout vec3 n;\n\
         void main() {{\n    gl_Position = vec4(pagecurl_position(xy, curl), 1.0);\n    \
         n = pagecurl_normal(xy, curl) + pagecurl_back_position(xy, curl) + pagecurl_back_normal(xy, curl)\n        \
         + pagecurl_rim_normal(xy, xy + vec2(0.01, 0.0), curl);\n}}\n"
    )
}

/// A vertex shader around the HLSL library that calls every function.
fn hlsl_shader(library: &str) -> String {
    format!(
        "{library}\nfloat4 main(float2 xy : POSITION, float3 curl : TEXCOORD0) : SV_Position {{\n    \
         return float4(pagecurl_position(xy, curl) + pagecurl_normal(xy, curl) + pagecurl_back_position(xy, curl)\n        \
         + pagecurl_back_normal(xy, curl) + pagecurl_rim_normal(xy, xy + float2(0.01, 0.0), curl), 1.0);\n}}\n"
    )
}

#[test]
fn glslang_compiles_the_glsl_and_parses_the_hlsl_back_and_refuses_a_broken_one() {
    let Some(tool) = glslang() else { return };
    let dir = temp_dir();
    for placement in placements() {
        let what = format!("{placement:?}");
        let glsl = source(Language::Glsl, placement).unwrap();
        for version in ["300 es", "330 core"] {
            let name = if version == "300 es" {
                "es.vert"
            } else {
                "core.vert"
            };
            compile(tool, dir.path(), name, &glsl_shader(version, &glsl))
                .unwrap_or_else(|e| panic!("{what}: GLSL {version}:\n{e}"));
        }
        let hlsl = source(Language::Hlsl, placement).unwrap();
        compile(tool, dir.path(), "lib.hlsl", &hlsl_shader(&hlsl))
            .unwrap_or_else(|e| panic!("{what}: HLSL:\n{e}"));
    }
    // The checks can fail: a call with one argument too many is refused in both.
    let broken = |text: String| text.replacen("pagecurl_place(outward)", "pagecurl_place(outward, 1.0)", 1);
    let glsl = broken(source(Language::Glsl, Placement::default()).unwrap());
    let e = compile(tool, dir.path(), "broken.vert", &glsl_shader("300 es", &glsl)).unwrap_err();
    assert!(e.contains("pagecurl_place"), "{e}");
    let hlsl = broken(source(Language::Hlsl, Placement::default()).unwrap());
    let e = compile(tool, dir.path(), "broken.hlsl", &hlsl_shader(&hlsl)).unwrap_err();
    assert!(e.contains("pagecurl_place"), "{e}");
}

#[test]
fn the_command_writes_what_it_prints_and_says_so() {
    let dir = temp_dir();
    for language in Language::ALL {
        let lang = language.name();
        let args = [
            "shader",
            "--lang",
            lang,
            "--direction",
            "rtl",
            "--thickness",
            "0.5mm",
        ];
        let (status, printed, stderr) = run(&args, dir.path());
        assert!(status.success() && stderr.is_empty(), "{stderr}");
        let file = format!("pagecurl.{lang}");
        let mut with_output = args.to_vec();
        with_output.extend(["-o", &file]);
        let (status, stdout, _) = run(&with_output, dir.path());
        assert!(status.success());
        let written = std::fs::read_to_string(dir.path().join(&file)).unwrap();
        assert_eq!(written, printed);
        assert_eq!(
            stdout,
            format!("wrote {file} ({lang}): {} bytes\n", written.len())
        );
        let placement = Placement {
            direction: Direction::Rtl,
            thickness: 5e-4,
            ..Placement::default()
        };
        assert_eq!(written, source(language, placement).unwrap());
    }
    // Nothing but the outputs is left behind.
    let names = listing(dir.path());
    assert_eq!(names.len(), 3, "{names:?}");
}
