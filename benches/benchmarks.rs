//! The figures of BENCHMARKS.md, measured side by side in one run: `cargo bench`, with the
//! options of [`USAGE`] after `--`.
//!
//! Every comparison times its contenders in turn, round after round, and reports medians, so
//! that a shared, noisy machine shifts both sides alike. Nothing here asserts on time.

use glam::{Vec2, Vec3};
use pagecurl::kernel::{FrameKernel, Isa};
use pagecurl::{Grid, Options, PageSize, Turn};
use rayon::prelude::*;
use std::cell::RefCell;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// How big the benchmark runs are.
struct Plan {
    /// Rounds per comparison (the median is reported).
    rounds: usize,
    /// Grid of the kernel benchmark.
    kernel_grid: Grid,
    /// Frames of the kernel benchmark.
    kernel_frames: usize,
    /// Grid and frames of the end-to-end GLB export.
    glb: (Grid, usize),
    /// Grid and frames of the OBJ export.
    obj: (Grid, usize),
    /// Frame counts of the memory measurement.
    rss_frames: &'static [usize],
    /// Grids of the scaling table, and its frame count.
    scaling: &'static [(u32, u32)],
    scaling_frames: usize,
    /// Leaves of the books exported (hard covers, default page).
    books: &'static [usize],
}

impl Plan {
    fn full() -> Plan {
        Plan {
            rounds: 5,
            kernel_grid: Grid { cols: 512, rows: 720 },
            kernel_frames: 32,
            glb: (Grid { cols: 256, rows: 384 }, 300),
            obj: (Grid { cols: 128, rows: 192 }, 120),
            rss_frames: &[30, 300, 3000],
            scaling: &[
                (8, 12),
                (16, 24),
                (32, 48),
                (64, 96),
                (128, 192),
                (256, 360),
                (512, 720),
            ],
            scaling_frames: 31,
            books: &[20, 300, 1000],
        }
    }

    /// Small sizes, so CI runs every line of the benchmark in seconds.
    fn quick() -> Plan {
        Plan {
            rounds: 1,
            kernel_grid: Grid { cols: 48, rows: 72 },
            kernel_frames: 4,
            glb: (Grid { cols: 24, rows: 36 }, 11),
            obj: (Grid { cols: 12, rows: 18 }, 5),
            rss_frames: &[3, 30],
            scaling: &[(8, 12), (16, 24)],
            scaling_frames: 5,
            books: &[3],
        }
    }
}

const USAGE: &str = "Measures the curl kernel and the exporters (the figures of BENCHMARKS.md) and prints a
report in Markdown.

Usage: cargo bench -- [--quick] [--dir DIR] [--only SECTIONS]

  --quick          small sizes and one round, to check that every benchmark runs (for CI)
  --dir DIR        folder for the benchmark's files [default: a new temporary folder in the
                   system's temporary directory]; disk speed matters: pick the disk you export to
  --only SECTIONS  run only these sections, comma-separated: kernel, glb, obj, memory, scaling,
                   book
                   [default: all]

PAGECURL_KERNEL (portable, avx2, avx512) sets the kernel path of the multi-threaded rows.";

/// What the command line asks for.
struct Args {
    quick: bool,
    dir: Option<PathBuf>,
    only: Vec<String>,
}

fn parse_args(mut args: impl Iterator<Item = String>) -> Result<Args, String> {
    let mut parsed = Args {
        quick: false,
        dir: None,
        only: Vec::new(),
    };
    while let Some(arg) = args.next() {
        let (name, inline) = match arg.split_once('=') {
            Some((name, value)) if name.starts_with("--") => (name.to_owned(), Some(value.to_owned())),
            _ => (arg.clone(), None),
        };
        let mut value = |name: &str| {
            inline
                .clone()
                .or_else(|| args.next())
                .ok_or_else(|| format!("{name} needs a value"))
        };
        match name.as_str() {
            "--quick" => parsed.quick = true,
            "--dir" => parsed.dir = Some(PathBuf::from(value("--dir")?)),
            "--only" => {
                for section in value("--only")?.split(',') {
                    if !SECTIONS.contains(&section) {
                        return Err(format!(
                            "--only: no section '{section}' (the sections: {})",
                            SECTIONS.join(", ")
                        ));
                    }
                    parsed.only.push(section.to_owned());
                }
            }
            // Cargo passes --bench to every benchmark it runs.
            "--bench" => {}
            _ => return Err(format!("unknown argument '{arg}'")),
        }
    }
    Ok(parsed)
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1).peekable();
    if args.peek().is_some_and(|a| a == PEAK_EXPORT) {
        return peak_export(args.skip(1));
    }
    if args.peek().is_some_and(|a| a == "--help" || a == "-h") {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    let args = match parse_args(args) {
        Ok(args) => args,
        Err(e) => {
            eprintln!("error: {e}\n\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = pagecurl::kernel::requested() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let plan = if args.quick { Plan::quick() } else { Plan::full() };
    let temp;
    let dir = match args.dir {
        Some(dir) => dir,
        None => match tempfile::tempdir() {
            Ok(d) => {
                temp = d;
                temp.path().to_owned()
            }
            Err(e) => {
                eprintln!("error: cannot make a temporary folder: {e}");
                return ExitCode::FAILURE;
            }
        },
    };
    match run(&plan, &dir, &args.only) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: benchmark: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The median of `rounds` timings of each contender, interleaved round by round.
fn race(rounds: usize, contenders: &mut [&mut dyn FnMut()]) -> Vec<Duration> {
    let mut times = vec![Vec::with_capacity(rounds); contenders.len()];
    for _ in 0..rounds {
        for (c, t) in contenders.iter_mut().zip(&mut times) {
            let start = Instant::now();
            c();
            t.push(start.elapsed());
        }
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort();
            t[t.len() / 2]
        })
        .collect()
}

fn per_second(count: f64, d: Duration) -> f64 {
    count / d.as_secs_f64()
}

fn millions(x: f64) -> String {
    format!("{:.1} M", x / 1e6)
}

fn mb(x: f64) -> String {
    format!("{:.0} MB/s", x / 1e6)
}

/// The benchmark's sections, in the order they run.
const SECTIONS: [&str; 7] = ["kernel", "glb", "playback", "obj", "memory", "scaling", "book"];

/// Runs the sections named in `only` (all when empty).
fn run(plan: &Plan, dir: &Path, only: &[String]) -> std::io::Result<()> {
    let out = &mut std::io::stdout().lock();
    writeln!(out, "# pagecurl {} benchmark\n", env!("CARGO_PKG_VERSION"))?;
    machine(out)?;
    let wanted = |name: &str| only.is_empty() || only.iter().any(|o| o == name);
    if wanted("kernel") {
        kernel(out, plan)?;
    }
    if wanted("glb") {
        glb(out, plan, dir)?;
    }
    if wanted("playback") {
        playback(out, plan, dir)?;
    }
    if wanted("obj") {
        obj(out, plan, dir)?;
    }
    if wanted("memory") {
        memory(out, plan, dir)?;
    }
    if wanted("scaling") {
        scaling(out, plan, dir)?;
    }
    if wanted("book") {
        book(out, plan, dir)?;
    }
    Ok(())
}

/// Whole books in hard covers (`pagecurl book`): export time and size against one page's
/// `.glb` of the same grid.
fn book(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    let page_path = dir.join("page.glb");
    let page = export(&page_path, &Options::default()).bytes;
    std::fs::remove_file(&page_path)?;
    writeln!(
        out,
        "## Books
"
    )?;
    writeln!(
        out,
        "`pagecurl::export_book` to `.glb`, hard covers, default page and grid; median of {} rounds. One page's `.glb` of the same grid: {page} bytes.\n",
        plan.rounds
    )?;
    writeln!(
        out,
        "| leaves | clips | time | bytes | × one page | `inspect` (clips measured for the leaf gap) |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|")?;
    for &leaves in plan.books {
        let book = pagecurl::Book {
            pages: pagecurl::Pages::Plain(leaves),
            ..pagecurl::Book::default()
        };
        let path = dir.join("book.glb");
        let summary = pagecurl::export_book(&path, &book).expect("benchmark book");
        let mut e = || {
            pagecurl::export_book(&path, &book).expect("benchmark book");
        };
        let t = race(plan.rounds, &mut [&mut e])[0];
        let mut measured = 0;
        let mut i = || {
            let report = pagecurl::inspect::inspect(&path).expect("benchmark book inspected");
            measured = report.leaf_gap.map_or(0, |g| g.measured_clips);
        };
        let ti = race(plan.rounds, &mut [&mut i])[0];
        std::fs::remove_file(&path)?;
        writeln!(
            out,
            "| {leaves} | {} | {:.2} s | {} | {:.2} | {:.2} s ({measured}) |",
            summary.clips.len(),
            t.as_secs_f64(),
            summary.bytes,
            summary.bytes as f64 / page as f64,
            ti.as_secs_f64(),
        )?;
    }
    writeln!(out)?;
    Ok(())
}

fn machine(out: &mut dyn Write) -> std::io::Result<()> {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_owned())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_owned());
    let active = Isa::active();
    let how = if std::env::var_os(pagecurl::kernel::KERNEL_VAR).is_some() {
        format!("set by {}", pagecurl::kernel::KERNEL_VAR)
    } else {
        "detected at run time".to_owned()
    };
    let simd = format!("{} ({how})", label(active));
    writeln!(
        out,
        "Machine: {cpu}; {} threads; kernel path: {simd}.\n",
        rayon::current_num_threads()
    )
}

/// How the report names a kernel path.
fn label(isa: Isa) -> &'static str {
    match isa {
        Isa::Portable => "portable (SSE2 / NEON)",
        Isa::Avx2 => "AVX2",
        Isa::Avx512 => "AVX-512",
        _ => isa.name(),
    }
}

/// Kernel throughput: the plain scalar loop against the vectorised path and the memory-write
/// bound, all on the same output buffers.
fn kernel(out: &mut dyn Write, plan: &Plan) -> std::io::Result<()> {
    let page = pagecurl::Page::new(PageSize::default(), plan.kernel_grid).expect("valid page");
    let points: Vec<Vec2> = page.rest_points().iter().map(|p| p.as_vec2()).collect();
    let n = points.len();
    let frames: Vec<FrameKernel> = (0..plan.kernel_frames)
        .map(|k| {
            FrameKernel::new(Turn::Default.params((k as f64 + 0.5) / plan.kernel_frames as f64, page.size()))
        })
        .collect();
    let threads = rayon::current_num_threads();
    // One pair of output buffers per thread, shared by every contender.
    let buffers = RefCell::new(vec![(vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]); threads]);
    let vertex_frames = (n * frames.len()) as f64;

    let mut accuracy = 0.0f32;
    {
        let (mut p0, mut n0) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        let (mut p1, mut n1) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        for k in &frames {
            k.deform_all_reference(&points, &mut p0, &mut n0);
            k.deform_all(&points, &mut p1, &mut n1);
            accuracy = p0
                .iter()
                .zip(&p1)
                .map(|(a, b)| (*a - *b).abs().max_element())
                .fold(accuracy, f32::max);
        }
    }

    // One thread, one path: `None` is the scalar reference loop.
    let one_thread = |isa: Option<Isa>| {
        let mut b = buffers.borrow_mut();
        let (pos, nrm) = &mut b[0];
        for k in &frames {
            match isa {
                None => k.deform_all_reference(&points, pos, nrm),
                Some(isa) => {
                    k.deform_all_on(isa, &points, pos, nrm);
                }
            }
        }
    };
    // All cores: frames dealt round-robin to threads, each writing into its own buffers.
    let all_threads = |fill: bool| {
        buffers
            .borrow_mut()
            .par_iter_mut()
            .enumerate()
            .for_each(|(t, (pos, nrm))| {
                for k in frames.iter().skip(t).step_by(threads) {
                    if fill {
                        pos.fill(Vec3::splat(0.5));
                        nrm.fill(Vec3::splat(0.5));
                    } else {
                        k.deform_all(&points, pos, nrm);
                    }
                }
            })
    };
    let probe = |isa| frames[0].deform_all_on(isa, &[], &mut [], &mut []);
    let isas: Vec<(Isa, &str)> = Isa::ALL
        .into_iter()
        .filter(|isa| probe(*isa))
        .map(|isa| (isa, label(isa)))
        .collect();
    let mut scalar = || one_thread(None);
    let mut per_isa: Vec<Box<dyn FnMut() + '_>> = isas
        .iter()
        .map(|(isa, _)| Box::new(move || one_thread(Some(*isa))) as Box<dyn FnMut()>)
        .collect();
    let (mut fast_all, mut fill_all) = (|| all_threads(false), || all_threads(true));
    let mut contenders: Vec<&mut dyn FnMut()> = vec![&mut scalar, &mut fast_all, &mut fill_all];
    contenders.extend(per_isa.iter_mut().map(|c| &mut **c as &mut dyn FnMut()));
    let times = race(plan.rounds, &mut contenders);
    let rate = |t: Duration| per_second(vertex_frames, t);
    let (s, fa, bound) = (rate(times[0]), rate(times[1]), rate(times[2]));

    writeln!(out, "## Curl kernel (positions + unit normals)\n")?;
    writeln!(
        out,
        "{}×{} grid ({n} points) × {} frames of the default turn; vertex-frames per second, median of {} rounds.\n",
        plan.kernel_grid.cols,
        plan.kernel_grid.rows,
        frames.len(),
        plan.rounds
    )?;
    writeln!(
        out,
        "| path | vertex-frames/s | vs scalar loop | vs memory-write bound |"
    )?;
    writeln!(out, "|---|---|---|---|")?;
    let mut rows = vec![("scalar loop (std atan2/sin_cos), 1 thread".to_owned(), s)];
    for ((_, name), t) in isas.iter().zip(&times[3..]) {
        rows.push((format!("vectorised, {name}, 1 thread"), rate(*t)));
    }
    let path = if Isa::active() == Isa::fastest() {
        "best path".to_owned()
    } else {
        format!("{} path", label(Isa::active()))
    };
    rows.push((format!("vectorised, {path}, {threads} threads"), fa));
    rows.push((
        format!("memory-write bound: fill the same buffers, {threads} threads"),
        bound,
    ));
    for (name, v) in rows {
        writeln!(
            out,
            "| {name} | {} | {:.2}× | {:.2} |",
            millions(v),
            v / s,
            v / bound
        )?;
    }
    writeln!(
        out,
        "\nLargest difference between the vectorised and the scalar positions over those frames: {accuracy:.2e} m = {:.2e} of the page height.\n",
        f64::from(accuracy) / PageSize::default().height
    )?;
    Ok(())
}

/// Writes `bytes` bytes to a file in `dir` the way an export does (1 MiB writes, then fsync).
fn raw_write(dir: &Path, bytes: u64) {
    let path = dir.join("raw-write.bin");
    let mut f = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(&path).expect("create"));
    let block = vec![0x5au8; 1 << 20];
    let mut left = bytes;
    while left > 0 {
        let n = left.min(block.len() as u64) as usize;
        f.write_all(&block[..n]).expect("write");
        left -= n as u64;
    }
    f.into_inner().expect("flush").sync_all().expect("sync");
    std::fs::remove_file(path).expect("remove");
}

fn export(path: &Path, options: &Options) -> pagecurl::Summary {
    pagecurl::export(path, options).expect("benchmark export")
}

fn glb(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    let (grid, frames) = plan.glb;
    let options = Options {
        grid,
        frames,
        keys: pagecurl::Keys::Even,
        ..Options::default()
    };
    let path = dir.join("bench.glb");
    let bytes = export(&path, &options).bytes;
    let mut e = || {
        export(&path, &options);
    };
    let mut w = || raw_write(dir, bytes);
    let t = race(plan.rounds, &mut [&mut e, &mut w]);
    let (t_export, t_write) = (t[0], t[1]);
    std::fs::remove_file(&path)?;
    let (ex, wr) = (
        per_second(bytes as f64, t_export),
        per_second(bytes as f64, t_write),
    );
    writeln!(out, "## GLB export, end to end\n")?;
    writeln!(
        out,
        "Default page, {}×{} grid, {frames} frames: {bytes} bytes; median of {} rounds, each side synced to disk.\n",
        grid.cols, grid.rows, plan.rounds
    )?;
    writeln!(out, "| | time | throughput |")?;
    writeln!(out, "|---|---|---|")?;
    writeln!(
        out,
        "| `pagecurl::export` to `.glb` | {:.3} s | {} |",
        t_export.as_secs_f64(),
        mb(ex)
    )?;
    writeln!(
        out,
        "| writing as many bytes to the same folder | {:.3} s | {} |",
        t_write.as_secs_f64(),
        mb(wr)
    )?;
    writeln!(
        out,
        "\nExport runs at {:.0}% of the raw write speed.\n",
        100.0 * ex / wr
    )?;
    Ok(())
}

/// What playback shows and what it costs: keys placed for cubic playback against evenly
/// spaced linear and step keys, for every built-in turn and the example keyframe file; and
/// a long run of keys on a small grid.
fn playback(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    use pagecurl::{Interpolation, Keys, Turn};
    writeln!(
        out,
        "## Playback between keys
"
    )?;
    writeln!(
        out,
        "Default page and grid, one-second turn. Playback error: the largest paper edge stretch and distance from the exact turn (page heights) at 240 instants a second and halfway between keys, with the file's own interpolation (the summary line's figures). Time: median of {} rounds of `pagecurl::export` to `.glb`, key placement included.\n",
        plan.rounds
    )?;
    writeln!(
        out,
        "| turn | keys | interpolation | morph targets | bytes | stretch | position | time |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/turn-example.toml");
    let mut turns = vec![Turn::Default, Turn::Flick, Turn::Lazy];
    if let Ok(t) = Turn::from_arg(example.to_str().unwrap_or_default()) {
        turns.push(t);
    }
    let path = dir.join("bench-playback.glb");
    for turn in turns {
        use pagecurl::Targets;
        for (keys, interpolation, targets, label) in [
            (
                Keys::default(),
                Interpolation::Linear,
                Targets::Basis,
                "placed (`--max-error 1e-3`), on a basis",
            ),
            (
                Keys::default(),
                Interpolation::Linear,
                Targets::Keys,
                "placed (`--max-error 1e-3`), `--targets keys`",
            ),
            (
                Keys::default(),
                Interpolation::Cubic,
                Targets::Basis,
                "placed (`--max-error 1e-3`)",
            ),
            (Keys::Even, Interpolation::Cubic, Targets::Basis, "31 even"),
            (Keys::Even, Interpolation::Linear, Targets::Basis, "31 even"),
            (Keys::Even, Interpolation::Step, Targets::Basis, "31 even"),
        ] {
            let options = Options {
                turn: turn.clone(),
                keys,
                interpolation,
                targets,
                ..Options::default()
            };
            let summary = export(&path, &options);
            let mut e = || {
                export(&path, &options);
            };
            let t = race(plan.rounds, &mut [&mut e])[0];
            let p = summary.playback.expect("glTF playback");
            writeln!(
                out,
                "| {} | {label} ({} keys) | {} | {} | {} | {:.2e} | {:.2e} | {:.3} s |",
                turn.label(),
                summary.frames,
                interpolation.gltf_name(),
                summary.targets.expect("a glTF export's targets"),
                summary.bytes,
                p.stretch,
                p.position,
                t.as_secs_f64()
            )?;
        }
    }
    // Many keys on a small grid: past 2^18 values the weights are sparse, so the file grows
    // with the keys.
    writeln!(out, "\n| 2×2 grid, 3000 even keys over 10 s | bytes | time |")?;
    writeln!(out, "|---|---|---|")?;
    for (thickness, label) in [
        (pagecurl::DEFAULT_THICKNESS_M, "0.1 mm page"),
        (0.0, "bare sheet"),
    ] {
        let options = Options {
            grid: pagecurl::Grid { cols: 2, rows: 2 },
            frames: 3000,
            fps: 299.9,
            keys: Keys::Even,
            thickness,
            ..Options::default()
        };
        let summary = export(&path, &options);
        let mut e = || {
            export(&path, &options);
        };
        let t = race(plan.rounds, &mut [&mut e])[0];
        writeln!(out, "| {label} | {} | {:.3} s |", summary.bytes, t.as_secs_f64())?;
    }
    writeln!(out)?;
    std::fs::remove_file(&path)?;
    Ok(())
}

fn obj(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    let (grid, frames) = plan.obj;
    let options = Options {
        grid,
        frames,
        keys: pagecurl::Keys::Even,
        ..Options::default()
    };
    let path = dir.join("bench.obj");
    let bytes = export(&path, &options).bytes;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    let mut single = || {
        one.install(|| export(&path, &options));
    };
    let mut all = || {
        export(&path, &options);
    };
    let t = race(plan.rounds, &mut [&mut single, &mut all]);
    let (t_one, t_all) = (t[0], t[1]);
    clean(dir, "bench")?;
    writeln!(out, "## OBJ sequence export\n")?;
    writeln!(
        out,
        "Default page, {}×{} grid, {frames} frames: {bytes} bytes of OBJ text (shortest round-trip floats); median of {} rounds, synced to disk.\n",
        grid.cols, grid.rows, plan.rounds
    )?;
    writeln!(out, "| threads | time | OBJ text per second |")?;
    writeln!(out, "|---|---|---|")?;
    writeln!(
        out,
        "| 1 | {:.3} s | {} |",
        t_one.as_secs_f64(),
        mb(per_second(bytes as f64, t_one))
    )?;
    writeln!(
        out,
        "| {} | {:.3} s | {} |\n",
        rayon::current_num_threads(),
        t_all.as_secs_f64(),
        mb(per_second(bytes as f64, t_all))
    )?;
    Ok(())
}

/// The first argument that runs this program as [`peak_export`]'s fresh process.
const PEAK_EXPORT: &str = "--peak-export";

/// Peak resident memory of a fresh process exporting with `args` ([`peak_export`]), in KiB.
fn peak_rss(args: &[String]) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let output = std::process::Command::new(exe)
        .arg(PEAK_EXPORT)
        .args(args)
        .output()
        .ok()?;
    String::from_utf8_lossy(&output.stdout).trim().parse().ok()
}

/// Run as `--peak-export PATH FRAMES`: exports the default page with FRAMES frames to PATH and
/// prints this process's peak resident memory (VmHWM, Linux only) in KiB. The peak is read
/// in the process itself, which the memory table needs fresh for each export: a parent's
/// figure for its children would also count what the parent held when it started them.
fn peak_export(mut args: impl Iterator<Item = String>) -> ExitCode {
    let (Some(path), Some(Ok(frames))) = (args.next(), args.next().map(|f| f.parse::<usize>())) else {
        eprintln!("error: {PEAK_EXPORT} PATH FRAMES");
        return ExitCode::from(2);
    };
    let options = Options {
        frames,
        keys: pagecurl::Keys::Even,
        ..Options::default()
    };
    if let Err(e) = pagecurl::export(path, &options) {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    let kib = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            status
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        });
    match kib {
        Some(kib) => {
            println!("{kib}");
            ExitCode::SUCCESS
        }
        None => {
            eprintln!("error: no VmHWM in /proc/self/status");
            ExitCode::FAILURE
        }
    }
}

fn memory(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    writeln!(out, "## Peak resident memory\n")?;
    writeln!(
        out,
        "Default page and grid; a fresh process per export (VmHWM).\n"
    )?;
    write!(out, "| frames |")?;
    for f in ["glb", "gltf", "obj"] {
        write!(out, " .{f} |")?;
    }
    writeln!(out, "\n|---|---|---|---|")?;
    for &frames in plan.rss_frames {
        write!(out, "| {frames} |")?;
        for ext in ["glb", "gltf", "obj"] {
            let path = dir.join(format!("rss.{ext}"));
            let args = vec![path.display().to_string(), frames.to_string()];
            match peak_rss(&args) {
                Some(kib) => write!(out, " {:.1} MiB |", kib as f64 / 1024.0)?,
                None => write!(out, " n/a |")?,
            }
        }
        writeln!(out)?;
        clean(dir, "rss")?;
    }
    writeln!(out)?;
    Ok(())
}

fn clean(dir: &Path, prefix: &str) -> std::io::Result<()> {
    for f in std::fs::read_dir(dir)? {
        let f = f?.path();
        if f.file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
        {
            std::fs::remove_file(f)?;
        }
    }
    Ok(())
}

fn scaling(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    let frames = plan.scaling_frames;
    writeln!(out, "## Scaling\n")?;
    writeln!(
        out,
        "`.glb` export of the default turn, {frames} frames; median of {} rounds.\n",
        plan.rounds
    )?;
    writeln!(
        out,
        "| grid | vertices | vertex-frames | bytes | time | ns per vertex-frame |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|")?;
    let path: PathBuf = dir.join("scale.glb");
    for &(cols, rows) in plan.scaling {
        let options = Options {
            grid: Grid { cols, rows },
            frames,
            keys: pagecurl::Keys::Even,
            ..Options::default()
        };
        let mut bytes = 0;
        let mut e = || bytes = export(&path, &options).bytes;
        let t = race(plan.rounds, &mut [&mut e])[0];
        let verts = 2 * (cols as usize + 1) * (rows as usize + 1);
        let vf = (verts * frames) as f64;
        writeln!(
            out,
            "| {}×{} | {verts} | {:.3e} | {bytes} | {:.4} s | {:.2} |",
            cols + 1,
            rows + 1,
            vf,
            t.as_secs_f64(),
            t.as_secs_f64() * 1e9 / vf
        )?;
    }
    std::fs::remove_file(&path)?;
    writeln!(out)?;
    Ok(())
}
