//! `pagecurl shader`: the curl as a GPU shader library.

use super::args::{Output, PlacementArgs, Quiet};
use super::report::{self, report};
use clap::{Args, ValueEnum};
use pagecurl::shader::Language;
use std::process::ExitCode;

#[derive(Args)]
pub(crate) struct ShaderArgs {
    /// The shading language: wgsl, glsl (GLSL ES 3.00, for WebGL 2 and OpenGL) or hlsl
    /// (Shader Model 5.0).
    #[arg(long, value_enum)]
    lang: LangArg,

    #[command(flatten)]
    output: Output,

    #[command(flatten)]
    placement: PlacementArgs,

    #[command(flatten)]
    quiet: Quiet,
}

#[derive(Clone, Copy, ValueEnum)]
enum LangArg {
    /// WGSL (WebGPU, wgpu).
    Wgsl,
    /// GLSL ES 3.00 (WebGL 2, OpenGL ES 3; desktop GLSL 3.30 and later).
    Glsl,
    /// HLSL, Shader Model 5.0.
    Hlsl,
}

pub(crate) fn run(args: &ShaderArgs) -> ExitCode {
    let language = match args.lang {
        LangArg::Wgsl => Language::Wgsl,
        LangArg::Glsl => Language::Glsl,
        LangArg::Hlsl => Language::Hlsl,
    };
    let placement = args.placement.placement();
    let Some(output) = &args.output.output else {
        return match pagecurl::shader::source(language, placement) {
            Ok(text) => report::write_stdout(&text, "cannot write the shader"),
            Err(e) => report(&e),
        };
    };
    let result = pagecurl::shader::write(output, language, placement);
    report::finish(result, output, args.quiet.quiet, |bytes| {
        format!(" ({language}): {bytes} bytes")
    })
    .unwrap_or_else(|e| report(&e))
}
