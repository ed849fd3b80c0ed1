//! The report as text: a head of what was read, a short aligned table of the frames, and
//! the worst of each measure. Up to [`MAX_ROWS`] frames are all listed; longer animations
//! list the first and last [`EDGE_ROWS`] frames and each measure's worst frame, with "…"
//! where frames are left out (the JSON report always has every frame).

use super::{AnimationReport, CurlReport, Extreme, FrameReport, PlaybackReport, Report};
use crate::Opt;
use crate::input::printable;
use crate::options::opt::{Named, Names, ShowNamed, quoted};
use std::fmt;

/// Frames listed in full up to this many.
const MAX_ROWS: usize = 40;
/// Frames listed at each end of a longer animation.
const EDGE_ROWS: usize = 5;

fn sci(v: f64) -> String {
    if v == 0.0 { "0".into() } else { format!("{v:.2e}") }
}

fn opt(v: Option<f64>, f: fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "-".into())
}

impl Report {
    /// The frames the table lists.
    fn rows(&self) -> Vec<usize> {
        let n = self.per_frame.len();
        if n <= MAX_ROWS {
            return (0..n).collect();
        }
        let w = &self.worst;
        let mut rows: Vec<usize> = (0..EDGE_ROWS).chain(n - EDGE_ROWS..n).collect();
        for e in [&w.max_edge_error, &w.min_height, &w.max_normal_error]
            .into_iter()
            .flatten()
        {
            rows.push(e.frame);
        }
        rows.sort_unstable();
        rows.dedup();
        rows
    }

    fn table(&self) -> Vec<Vec<String>> {
        let frames = &self.per_frame;
        let has = |f: fn(&FrameReport) -> bool| frames.iter().any(f);
        let time = has(|f| f.time.is_some());
        let edges = has(|f| f.max_edge_error.is_some());
        let paper = has(|f| f.paper_edge_error.is_some());
        let normals = has(|f| f.max_normal_error.is_some());
        let bad = has(|f| f.non_finite_positions + f.non_finite_normals > 0);
        let curl = has(|f| f.curl.is_some());
        let mut header = vec!["frame", "name"];
        if time {
            header.push(if self.time_unit == Some("frames") {
                "at frame"
            } else {
                "time s"
            });
        }
        if paper {
            header.push("paper err");
        }
        if edges {
            header.push(if paper { "face err" } else { "edge err" });
        }
        header.push("min height m");
        if normals {
            header.push("normal err");
        }
        if bad {
            header.push("non-finite");
        }
        if curl {
            header.extend(["t", "theta", "apex_y", "rotation"]);
        }
        let mut table = vec![header.into_iter().map(String::from).collect::<Vec<_>>()];
        let mut last = None;
        for k in self.rows() {
            if last.is_some_and(|l| l + 1 != k) {
                table.push(vec!["…".into()]);
            }
            last = Some(k);
            let f = &frames[k];
            let mut row = vec![k.to_string(), printable(&f.label).into_owned()];
            if time {
                row.push(opt(f.time, |t| format!("{t:.4}")));
            }
            if paper {
                row.push(opt(f.paper_edge_error, sci));
            }
            if edges {
                row.push(opt(f.max_edge_error, sci));
            }
            row.push(opt(f.min_height, sci));
            if normals {
                row.push(opt(f.max_normal_error, sci));
            }
            if bad {
                row.push((f.non_finite_positions + f.non_finite_normals).to_string());
            }
            if curl {
                match f.curl {
                    Some(c) => {
                        for v in [c.t, c.theta, c.apex_y, c.rotation] {
                            row.push(format!("{v:.4}"));
                        }
                    }
                    None => row.extend(std::iter::repeat_n("-".to_string(), 4)),
                }
            }
            table.push(row);
        }
        table
    }
}

impl Report {
    /// The head: what was read, one line a key.
    fn head(&self) -> Vec<(&'static str, String)> {
        let mut head: Vec<(&str, String)> = vec![
            ("file", self.file.clone()),
            ("kind", self.kind.describe().to_string()),
            ("source", self.source.clone()),
        ];
        if let Some(a) = &self.animation {
            head.push(("animation", animation_line(a)));
            if a.clips.len() > 1 {
                head.push(("clips", clips_line(&a.clips)));
            }
        }
        if let Some(p) = &self.playback {
            head.push(("playback", playback_line(p)));
        }
        if !self.clips.is_empty() {
            head.push(("clip play", clip_play_line(&self.clips)));
        }
        if let Some(g) = &self.leaf_gap {
            head.push(("leaf gap", leaf_gap_line(g)));
        }
        if let Some(c) = &self.curl {
            head.push(("curl", curl_line(c)));
        }
        head.push(("frames", self.frames.to_string()));
        head.push(("vertices", self.vertices.to_string()));
        head.push(("triangles", self.triangles.to_string()));
        let mut edges = self.edges.to_string();
        if self.skipped_edges > 0 {
            edges.push_str(&format!(
                " ({} of zero or non-finite length in frame 0 skipped)",
                self.skipped_edges
            ));
        }
        head.push(("edges", edges));
        let mut normals = String::from(if self.has_normals { "yes" } else { "none" });
        match self.target_normals {
            Some((0, n)) if n > 0 && self.has_normals => normals.push_str(&format!(
                "; none of the {n} morph targets carries NORMAL deltas: the lighting stays that of the base shape"
            )),
            Some((k, n)) if n > 0 && self.has_normals => normals.push_str(&format!(
                "; {k} of the {n} morph targets carry NORMAL deltas"
            )),
            _ => {}
        }
        head.push(("normals", normals));
        head.push(("up axis", "Y (min height is the lowest Y)".into()));
        head
    }

    /// The table of frames, each column as wide as its widest cell.
    fn write_table(&self, f: &mut fmt::Formatter<'_>, names: Names<'_>) -> fmt::Result {
        let table = self.table();
        let columns = table.iter().map(Vec::len).max().unwrap_or(0);
        let widths: Vec<usize> = (0..columns)
            .map(|c| {
                table
                    .iter()
                    .filter(|r| r.len() > 1)
                    .filter_map(|r| r.get(c))
                    .map(|s| s.chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for row in &table {
            let mut line = String::new();
            for (c, (cell, w)) in row.iter().zip(&widths).enumerate() {
                let pad = w.saturating_sub(cell.chars().count());
                if c > 0 {
                    line.push_str("  ");
                }
                if c == 1 {
                    line.push_str(cell);
                    line.extend(std::iter::repeat_n(' ', pad));
                } else {
                    line.extend(std::iter::repeat_n(' ', pad));
                    line.push_str(cell);
                }
            }
            writeln!(f, "{}", line.trim_end())?;
        }
        if self.per_frame.len() > MAX_ROWS {
            writeln!(
                f,
                "({} of {} frames listed: the first and last {EDGE_ROWS} and the worst; {} lists all)",
                self.rows().len(),
                self.per_frame.len(),
                names(Opt::Json)
            )?;
        }

        Ok(())
    }

    /// The tail: the worst frame of each measure.
    fn tail(&self) -> Vec<(&'static str, String)> {
        let w = &self.worst;
        let mut tail: Vec<(&str, String)> = Vec::new();
        let at = |e: &Extreme, unit: &str| {
            format!(
                "{}{unit} in frame {} ({})",
                sci(e.value),
                e.frame,
                printable(&e.label)
            )
        };
        if let Some(e) = &w.paper_edge_error {
            tail.push(("paper edge error", at(e, " (mid-surface, keyframes)")));
        }
        if let Some(e) = &w.max_edge_error {
            let name = if w.paper_edge_error.is_some() {
                "face edge error"
            } else {
                "worst edge error"
            };
            tail.push((name, at(e, " (every edge as written, keyframes)")));
        }
        if let Some(e) = &w.min_height {
            tail.push(("lowest point", at(e, " m")));
        }
        if let Some(e) = &w.max_normal_error {
            tail.push(("worst normal", at(e, "")));
        }
        if w.non_finite_frames > 0 {
            tail.push((
                "non-finite",
                format!(
                    "{} of {} frames have NaN or infinite values (left out of the measures)",
                    w.non_finite_frames,
                    self.per_frame.len()
                ),
            ));
        }
        tail
    }
}

/// The head's line of clips, when a file has more than one animation (a book): their
/// count and names, the middle left out of a long list.
fn clips_line(clips: &[String]) -> String {
    let shown: Vec<&str> = if clips.len() <= 8 {
        clips.iter().map(String::as_str).collect()
    } else {
        let mut v: Vec<&str> = clips[..4].iter().map(String::as_str).collect();
        v.push("…");
        v.extend(clips[clips.len() - 3..].iter().map(String::as_str));
        v
    };
    let names: Vec<String> = shown
        .iter()
        .map(|n| crate::input::printable(n).into_owned())
        .collect();
    format!(
        "{} in the file: {} (the rows below are the first's)",
        clips.len(),
        names.join(", ")
    )
}

/// The head's line on a book's clips: how many curl the inspected mesh's targets, the worst
/// stretch any of them shows (each played as the playback line says), and how many only
/// move nodes.
fn clip_play_line(clips: &[crate::inspect::report::ClipPlayback]) -> String {
    let curling: Vec<_> = clips.iter().filter(|c| c.playback.is_some()).collect();
    let rigid_only = clips
        .iter()
        .filter(|c| c.playback.is_none() && c.rigid_channels > 0)
        .count();
    // The first clip with the largest stretch.
    let worst = curling
        .iter()
        .filter_map(|c| Some((c, c.playback.as_ref()?.stretch?)))
        .fold(None, |best: Option<(&&_, f64)>, (c, s)| match best {
            Some((_, b)) if b >= s => best,
            _ => Some((c, s)),
        });
    let mut line = format!(
        "{} of {} clips curl this mesh's targets",
        curling.len(),
        clips.len()
    );
    if let Some((c, stretch)) = worst {
        let p = c.playback.as_ref().expect("a played clip");
        line.push_str(&format!(
            "; worst {} stretch {} in {}{} (played as above, measured here)",
            if p.paper { "paper" } else { "edge" },
            sci(stretch),
            crate::input::printable(&c.name),
            p.stretch_at.map(|t| format!(" at {t:.4} s")).unwrap_or_default(),
        ));
    }
    if rigid_only > 0 {
        line.push_str(&format!(
            "; {rigid_only} only move nodes rigidly (nothing to stretch)"
        ));
    }
    line
}

/// The head's line on how close a book's consecutive leaves come in its clips.
fn leaf_gap_line(g: &crate::inspect::LeafGap) -> String {
    let paper = g
        .paper
        .filter(|p| *p > 0.0)
        .map(|p| format!(" = {:.3} × the paper's {} mm", g.closest / p, p * 1e3))
        .unwrap_or_default();
    let measured = if g.measured_clips == g.moving_clips {
        format!("{} clips that move leaves", g.moving_clips)
    } else {
        format!(
            "{} of the {} clips that move leaves, evenly spread",
            g.measured_clips, g.moving_clips
        )
    };
    format!(
        "closest approach of two consecutive leaves' mid-surfaces {} m{paper}, {} and {} in {} at {:.4} s{}; {measured}, at every key and halfway between ({} instants in all)",
        sci(g.closest),
        crate::input::printable(&g.leaves[0]),
        crate::input::printable(&g.leaves[1]),
        crate::input::printable(&g.clip),
        g.time,
        if g.closest < 0.0 {
            " (a leaf passes through the other)"
        } else {
            ""
        },
        g.instants,
    )
}

/// The head's animation line.
fn animation_line(a: &AnimationReport) -> String {
    let mut line = format!(
        "{}{} on node {}{}: {} keyframes, {}, {} of them one-hot",
        a.index,
        a.name.as_ref().map(|n| format!(" {n:?}")).unwrap_or_default(),
        a.node,
        a.node_name
            .as_ref()
            .map(|n| format!(" {n:?}"))
            .unwrap_or_default(),
        a.keyframes,
        a.interpolation,
        a.one_hot,
    );
    if a.in_order && a.keyframes == a.one_hot + 1 {
        line.push_str(", keyframe 0 shows the base shape and keyframe k target k-1");
    } else if a.in_order {
        line.push_str(", keyframe k shows target k");
    }
    line
}

/// The head's playback line: what the animation shows between keys, measured here, and what
/// the file says of it.
fn playback_line(p: &PlaybackReport) -> String {
    let stretch = opt(p.stretch, sci);
    let at = p.stretch_at.map(|t| format!(" at {t:.4} s")).unwrap_or_default();
    let mut line = format!(
        "{} played at {} Hz and halfway between keys ({} instants): {} stretch {stretch}{at} (measured here, against frame 0), lowest point {} m",
        p.interpolation,
        p.rate_hz,
        p.instants,
        if p.paper { "paper" } else { "edge" },
        opt(p.lowest, sci),
    );
    if let Some(c) = &p.claimed {
        line.push_str(&format!(
            "; the file says: stretch {}, position error {} page heights against the exact turn",
            opt(c.stretch, sci),
            opt(c.position, sci)
        ));
        if let Some(e) = c.max_error {
            line.push_str(&format!(", keys placed for {}", sci(e)));
        }
    }
    line
}

/// The head's curl line.
fn curl_line(c: &CurlReport) -> String {
    let mut line = format!(
        "pagecurl v{}",
        opt(c.version.map(|v| v as f64), |v| v.to_string())
    );
    if let (Some(w), Some(h)) = (c.width, c.height) {
        line.push_str(&format!(", page {w} × {h} m"));
    }
    if let (Some(cols), Some(rows)) = (c.cols, c.rows) {
        line.push_str(&format!(", {cols} × {rows} quads"));
    }
    if let Some(o) = &c.orientation {
        line.push_str(&format!(", {o}"));
    }
    if let Some(fps) = c.fps {
        line.push_str(&format!(", {fps} fps"));
    }
    line.push_str(&format!(", parameters for {} frames", c.frames_with_parameters));
    line
}

impl Report {
    /// The report as its `Display` shows it, with the options it mentions named by `names`
    /// (see [`crate::Error::named`]).
    #[must_use]
    pub fn named<'a>(&'a self, names: Names<'a>) -> impl fmt::Display + 'a {
        Named(self, names)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.show(f, &quoted)
    }
}

impl ShowNamed for Report {
    fn show(&self, f: &mut fmt::Formatter<'_>, names: Names<'_>) -> fmt::Result {
        let head = self.head();
        let width = head.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (key, value) in &head {
            writeln!(f, "{key:<width$}  {}", printable(value))?;
        }
        writeln!(f)?;
        self.write_table(f, names)?;
        writeln!(f)?;
        let tail = self.tail();
        let width = tail.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (key, value) in &tail {
            writeln!(f, "{key:<width$}  {value}")?;
        }
        if !self.notes.is_empty() {
            writeln!(f, "notes:")?;
            for note in &self.notes {
                writeln!(f, "  - {}", printable(note))?;
            }
        }
        Ok(())
    }
}
