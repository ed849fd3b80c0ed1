//! The curl as a GPU shader library: the same cone curl, rotation and placement as the CPU
//! kernel ([`crate::kernel`]), for an engine or a web page that turns the page itself.
//!
//! Written once in WGSL (`src/shader/pagecurl.wgsl`) and translated to GLSL and HLSL by
//! [`naga`]; every output is validated by naga before it is handed out. In every language the
//! library has these functions, each taking a page point `page_xy` in metres (page frame: x
//! away from the binding, y along it) and `curl = (theta, apex_y, rotation)` in radians and
//! metres (see [`crate::CurlParams`]), and returning glTF coordinates of the default
//! placement: the numbers an export holds for that vertex at that instant, before any node
//! transform.
//!
//! | function | returns |
//! |---|---|
//! | `pagecurl_position(page_xy, curl)` | the front face's vertex |
//! | `pagecurl_normal(page_xy, curl)` | the front face's unit normal |
//! | `pagecurl_back_position(page_xy, curl)` | the back face's vertex |
//! | `pagecurl_back_normal(page_xy, curl)` | the back face's unit normal |
//! | `pagecurl_rim_normal(a_xy, b_xy, curl)` | the rim's outward normal along a boundary segment |
//!
//! The placement ([`Placement`]: orientation, reading direction and thickness) is baked in
//! as constants, as an export bakes it into its vertices. The library carries its own sine,
//! cosine and arctangent (the kernel's polynomials, [`crate::kernel::fast`]), since GPUs'
//! built-in ones are too coarse for the page to match the exported frames.
//!
//! GLSL is GLSL ES 3.00 (WebGL 2; it also compiles as desktop GLSL 3.30 and later) without a
//! `#version` line or a `main`, to be pasted or included above a shader's own `main`. HLSL is
//! Shader Model 5.0 functions without an entry point.

use crate::model::mesh::{Direction, Orientation, Placement, check_thickness_range};
use crate::options::opt::message;
use crate::{Error, Opt, Result};
use std::fmt;
use std::path::Path;

/// The library's source, as written (with the default placement baked in).
pub const WGSL_SOURCE: &str = include_str!("pagecurl.wgsl");

/// The interface every language's library has: the functions a shader calls.
pub const FUNCTIONS: [&str; 5] = [
    "pagecurl_position",
    "pagecurl_normal",
    "pagecurl_back_position",
    "pagecurl_back_normal",
    "pagecurl_rim_normal",
];

/// A shading language the library is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Language {
    /// WGSL (WebGPU, wgpu).
    Wgsl,
    /// GLSL ES 3.00 (WebGL 2, OpenGL ES 3, desktop OpenGL 3.3+).
    Glsl,
    /// HLSL, Shader Model 5.0 (Direct3D 11 and 12, Unity, Unreal).
    Hlsl,
}

impl Language {
    /// Every language, as `--lang` lists them.
    pub const ALL: [Language; 3] = [Language::Wgsl, Language::Glsl, Language::Hlsl];

    /// The short name: `wgsl`, `glsl` or `hlsl`, which is also the usual file extension.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Language::Wgsl => "wgsl",
            Language::Glsl => "glsl",
            Language::Hlsl => "hlsl",
        }
    }

    /// The language a file extension names (`.wgsl`, `.glsl`, `.hlsl`, in any case), if any.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Language> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Language::ALL.into_iter().find(|l| l.name() == ext)
    }
}

impl fmt::Display for Language {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An `f32` as a WGSL literal that reads back as the same number: its shortest decimal, with
/// a point.
fn float(x: f32) -> String {
    let text = x.to_string();
    if text.contains('.') { text } else { text + ".0" }
}

/// The placement constants of the WGSL source, with their values for `placement`.
fn constants(placement: Placement) -> [(&'static str, String); 3] {
    // The kernel's own rounding: h/2 in f32.
    let half = (0.5 * placement.thickness) as f32;
    let mirror = match placement.direction {
        Direction::Ltr => "1.0",
        Direction::Rtl => "-1.0",
    };
    let upright = match placement.orientation {
        Orientation::Flat => "false",
        Orientation::Upright => "true",
    };
    [
        ("PAGECURL_HALF_THICKNESS", float(half)),
        ("PAGECURL_MIRROR_X", mirror.to_owned()),
        ("PAGECURL_UPRIGHT", upright.to_owned()),
    ]
}

/// The WGSL source with `placement` baked in: each placement constant's value replaced.
fn baked_wgsl(placement: Placement) -> String {
    let mut out = String::with_capacity(WGSL_SOURCE.len());
    let constants = constants(placement);
    for line in WGSL_SOURCE.lines() {
        let baked = constants.iter().find_map(|(name, value)| {
            let rest = line
                .strip_prefix("const ")?
                .strip_prefix(name)?
                .strip_prefix(':')?;
            let (ty, _) = rest.split_once('=')?;
            Some(format!("const {name}:{ty}= {value};"))
        });
        out.push_str(baked.as_deref().unwrap_or(line));
        out.push('\n');
    }
    out
}

/// What the header of an emitted library says: what it is and how it was made.
fn header(language: Language, placement: Placement) -> String {
    let mut h = format!(
        "// The pagecurl shader library in {}, made by pagecurl {} with\n",
        match language {
            Language::Wgsl => "WGSL",
            Language::Glsl => "GLSL ES 3.00 (no #version line and no main: include it above your own main)",
            Language::Hlsl => "HLSL, Shader Model 5.0 (functions only, no entry point)",
        },
        env!("CARGO_PKG_VERSION"),
    );
    h.push_str(&format!(
        "//   pagecurl shader --lang {} --orientation {} --direction {} --thickness {}mm\n",
        language.name(),
        placement.orientation.name(),
        placement.direction.name(),
        crate::limits::short_number(placement.thickness * 1e3),
    ));
    h.push_str(
        "// Each function takes a page point page_xy in metres (page frame: x away from the binding,\n\
         // y along it) and curl = (theta, apex_y, rotation) in radians and metres, and returns glTF\n\
         // coordinates of the page as a pagecurl export with these options holds it:\n\
         //   pagecurl_position(page_xy, curl), pagecurl_normal(page_xy, curl): the front face;\n\
         //   pagecurl_back_position(page_xy, curl), pagecurl_back_normal(page_xy, curl): the back face;\n\
         //   pagecurl_rim_normal(a_xy, b_xy, curl): the rim's outward normal along a boundary segment.\n\
         // theta >= pi/2 is a flat page. The curl's rules (apex below the page, no scroll, nothing\n\
         // below the book) are the caller's to keep: pagecurl's turns and drag solver keep them.\n\n",
    );
    h
}

/// Parses and validates WGSL text with naga.
fn parse(text: &str) -> std::result::Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(text).map_err(|e| e.emit_to_string(text))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(text))?;
    Ok((module, info))
}

/// A do-nothing vertex entry point, which the GLSL writer needs to write anything; it is cut
/// from what the writer gives.
const GLSL_ENTRY: &str = "pagecurl_library_entry";

/// The library in `language` with `placement` baked in, its header first.
///
/// # Errors
/// [`Error::InvalidOption`] for a thickness outside 0 or 0.001 to 10 mm, as `export` refuses
/// it. (A page with thickness h stays a closed solid only while the curl's tightest radius is
/// over h/2; the shader draws whatever curl it is given, so that is the caller's to keep, as
/// pagecurl's turns keep it for the thicknesses they accept.)
///
/// # Panics
/// If naga refuses the library (a bug: the tests translate and validate every placement).
pub fn source(language: Language, placement: Placement) -> Result<String> {
    check_thickness_range(placement.thickness)?;
    let wgsl = baked_wgsl(placement);
    let body = match language {
        Language::Wgsl => {
            parse(&wgsl).unwrap_or_else(|e| panic!("the WGSL library does not validate:\n{e}"));
            wgsl
        }
        Language::Glsl => glsl(&wgsl),
        Language::Hlsl => hlsl(&wgsl),
    };
    Ok(header(language, placement) + &body)
}

/// The WGSL library translated to GLSL ES 3.00, without `#version`, precision statements or
/// the entry point.
fn glsl(wgsl: &str) -> String {
    let text = format!(
        "{wgsl}\n@vertex\nfn {GLSL_ENTRY}() -> @builtin(position) vec4<f32> {{\n    return vec4<f32>(0.0);\n}}\n"
    );
    let (module, info) = parse(&text).unwrap_or_else(|e| panic!("the WGSL library does not validate:\n{e}"));
    let options = naga::back::glsl::Options {
        version: naga::back::glsl::Version::Embedded {
            version: 300,
            is_webgl: true,
        },
        writer_flags: naga::back::glsl::WriterFlags::INCLUDE_UNUSED_ITEMS,
        ..Default::default()
    };
    let pipeline = naga::back::glsl::PipelineOptions {
        shader_stage: naga::ShaderStage::Vertex,
        entry_point: GLSL_ENTRY.into(),
        multiview: None,
    };
    let mut out = String::new();
    naga::back::glsl::Writer::new(
        &mut out,
        &module,
        &info,
        &options,
        &pipeline,
        naga::proc::BoundsCheckPolicies::default(),
    )
    .and_then(|mut w| w.write().map(drop))
    .unwrap_or_else(|e| panic!("naga cannot write the library as GLSL: {e}"));
    strip_glsl(&out)
}

/// The library part of naga's GLSL: everything before the entry point's `void main()`, less
/// the `#version` line and the precision statements, which belong to the shader it goes in.
fn strip_glsl(out: &str) -> String {
    let body = out
        .split_once("\nvoid main()")
        .map_or(out, |(library, _)| library);
    let mut text = String::new();
    for line in body.lines() {
        if line.starts_with("#version") || line.starts_with("precision ") {
            continue;
        }
        text.push_str(line);
        text.push('\n');
    }
    text.trim_start_matches('\n').trim_end().to_owned() + "\n"
}

/// The WGSL library translated to HLSL (Shader Model 5.0), functions only.
fn hlsl(wgsl: &str) -> String {
    let (module, info) = parse(wgsl).unwrap_or_else(|e| panic!("the WGSL library does not validate:\n{e}"));
    let options = naga::back::hlsl::Options {
        shader_model: naga::back::hlsl::ShaderModel::V5_0,
        ..Default::default()
    };
    let pipeline = naga::back::hlsl::PipelineOptions::default();
    let mut out = String::new();
    naga::back::hlsl::Writer::new(&mut out, &options, &pipeline)
        .write(&module, &info, None)
        .unwrap_or_else(|e| panic!("naga cannot write the library as HLSL: {e}"));
    out.trim().to_owned() + "\n"
}

/// Writes the library in `language` with `placement` baked in to `path`, as every output is
/// written: to a hidden temporary file beside it, put in place only once complete. Returns
/// the bytes written.
///
/// # Errors
/// As [`source`]; [`Error::InvalidOption`] when `path` names another shading language by its
/// extension, or is a folder; [`Error::OutputFolder`] or [`Error::Io`] when it cannot be
/// written.
pub fn write(path: impl AsRef<Path>, language: Language, placement: Placement) -> Result<u64> {
    let path = path.as_ref();
    if let Some(named) = Language::from_path(path)
        && named != language
    {
        let (shown, extension_of) = (path.display(), named.name().to_uppercase());
        return Err(Error::InvalidOption {
            option: Opt::Output,
            message: message![
                "{shown} has the extension of {extension_of}, but ",
                Lang,
                " is {language}"
            ],
        });
    }
    let text = source(language, placement)?;
    crate::files::names::check_destination_dir(path)?;
    crate::files::names::check_outputs(path, &[path.to_owned()], &[])?;
    let mut staging = crate::files::staging::Staging::default();
    let bytes = staging.write(path, |w| w.write_all(text.as_bytes()))?;
    staging.commit()?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_placement_constant_is_baked_once() {
        let placement = Placement {
            orientation: Orientation::Upright,
            direction: Direction::Rtl,
            thickness: 0.0015,
        };
        let text = baked_wgsl(placement);
        for (name, value) in constants(placement) {
            let line = format!("const {name}: ");
            assert_eq!(text.matches(&line).count(), 1, "{name}");
            assert!(text.contains(&format!("{value};")), "{name} = {value}");
        }
        assert!(
            text.contains("const PAGECURL_HALF_THICKNESS: f32 = 0.00075;"),
            "{text}"
        );
        assert!(text.contains("const PAGECURL_MIRROR_X: f32 = -1.0;"));
        assert!(text.contains("const PAGECURL_UPRIGHT: bool = true;"));
        // The default placement is the source as written.
        assert_eq!(
            baked_wgsl(Placement {
                thickness: 1e-4,
                ..Placement::default()
            }),
            WGSL_SOURCE
        );
    }
}
