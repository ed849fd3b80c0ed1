//! `pagecurl bench`: the figures of BENCHMARKS.md, measured side by side in one run.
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
use std::time::{Duration, Instant};

/// How big the benchmark runs are.
pub(crate) struct Plan {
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
}

impl Plan {
    pub(crate) fn full() -> Plan {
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
        }
    }

    /// Small sizes, so CI runs every line of the benchmark in seconds.
    pub(crate) fn quick() -> Plan {
        Plan {
            rounds: 1,
            kernel_grid: Grid { cols: 48, rows: 72 },
            kernel_frames: 4,
            glb: (Grid { cols: 24, rows: 36 }, 11),
            obj: (Grid { cols: 12, rows: 18 }, 5),
            rss_frames: &[3, 30],
            scaling: &[(8, 12), (16, 24)],
            scaling_frames: 5,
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
pub(crate) const SECTIONS: [&str; 5] = ["kernel", "glb", "obj", "memory", "scaling"];

/// Runs the sections named in `only` (all when empty).
pub(crate) fn run(plan: &Plan, dir: &Path, only: &[String]) -> std::io::Result<()> {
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
    if wanted("obj") {
        obj(out, plan, dir)?;
    }
    if wanted("memory") {
        memory(out, plan, dir)?;
    }
    if wanted("scaling") {
        scaling(out, plan, dir)?;
    }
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
    #[cfg(target_arch = "x86_64")]
    let simd = if std::arch::is_x86_feature_detected!("avx512f") {
        "AVX-512 (detected at run time)"
    } else if std::arch::is_x86_feature_detected!("avx2") {
        "AVX2 (detected at run time)"
    } else {
        "SSE2"
    };
    #[cfg(not(target_arch = "x86_64"))]
    let simd = "the target's baseline vectors";
    writeln!(
        out,
        "Machine: {cpu}; {} threads; kernel path: {simd}.\n",
        rayon::current_num_threads()
    )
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
    let isas: Vec<(Isa, &str)> = [
        (Isa::Portable, "portable (SSE2 / NEON)"),
        (Isa::Avx2, "AVX2"),
        (Isa::Avx512, "AVX-512"),
    ]
    .into_iter()
    .filter(|(isa, _)| probe(*isa))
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
    rows.push((format!("vectorised, best path, {threads} threads"), fa));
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

fn obj(out: &mut dyn Write, plan: &Plan, dir: &Path) -> std::io::Result<()> {
    let (grid, frames) = plan.obj;
    let options = Options {
        grid,
        frames,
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

/// Peak resident memory of a fresh `pagecurl` process exporting `args`, in KiB (Linux only).
fn peak_rss(args: &[String]) -> Option<u64> {
    let exe = std::env::current_exe().ok()?;
    let output = std::process::Command::new(exe)
        .arg("bench-export")
        .args(args)
        .output()
        .ok()?;
    String::from_utf8_lossy(&output.stdout).trim().parse().ok()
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
            let args = vec![
                "-o".into(),
                path.display().to_string(),
                "--frames".into(),
                frames.to_string(),
            ];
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

/// The hidden `bench-export` command: exports quietly and prints this process's peak
/// resident memory in KiB.
pub(crate) fn export_and_report_peak(path: &Path, frames: usize) -> std::io::Result<()> {
    let options = Options {
        frames,
        ..Options::default()
    };
    pagecurl::export(path, &options).map_err(std::io::Error::other)?;
    let status = std::fs::read_to_string("/proc/self/status")?;
    let kib = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .ok_or_else(|| std::io::Error::other("no VmHWM"))?;
    println!("{kib}");
    Ok(())
}
