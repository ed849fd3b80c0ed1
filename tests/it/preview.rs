//! `pagecurl preview`: the pictures show what the export holds, the right way round, and the
//! documentation's pictures are what the current code draws.

use crate::{common, docs};

use common::{fixture, run, temp_dir};
use pagecurl::preview::{self, Picture, Preview, View};
use pagecurl::{Direction, Grid, Options};
use std::path::{Path, PathBuf};

fn printed(front: &str, back: &str) -> Options {
    Options {
        grid: Grid { cols: 12, rows: 18 },
        frames: 5,
        thickness: 1e-4,
        front_image: Some(fixture(front)),
        back_image: Some(fixture(back)),
        ..Options::default()
    }
}

/// The mean colour of each quadrant of a print (top-left, top-right, bottom-left,
/// bottom-right as the image is read), read with the `image` crate.
fn quadrants(name: &str) -> [[f32; 3]; 4] {
    let img = image::open(fixture(name)).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    let mut sums = [[0f32; 4]; 4];
    for (x, y, p) in img.enumerate_pixels() {
        // Skip a margin round each quadrant and the corner's letter.
        let (fx, fy) = (x as f32 / w as f32, y as f32 / h as f32);
        let inner = |f: f32| (0.1..0.4).contains(&f) || (0.6..0.9).contains(&f);
        if !(inner(fx) && inner(fy)) || (fx < 0.3 && fy < 0.3) {
            continue;
        }
        let q = usize::from(fx >= 0.5) + 2 * usize::from(fy >= 0.5);
        for c in 0..3 {
            sums[q][c] += f32::from(p[c]);
        }
        sums[q][3] += 1.0;
    }
    sums.map(|s| [s[0] / s[3], s[1] / s[3], s[2] / s[3]])
}

/// Where each of a print's quadrant colours appears in `picture`: the centroid of the pixels
/// within a small distance of it, or `None` where it does not appear.
fn centroids(picture: &Picture, colours: &[[f32; 3]; 4]) -> [Option<(f32, f32)>; 4] {
    let mut sums = [(0f32, 0f32, 0f32); 4];
    for y in 0..picture.height {
        for x in 0..picture.width {
            let p = picture.pixel(x, y).map(f32::from);
            for (q, c) in colours.iter().enumerate() {
                let d = (0..3).map(|i| (p[i] - c[i]).powi(2)).sum::<f32>().sqrt();
                if d < 28.0 {
                    sums[q].0 += x as f32;
                    sums[q].1 += y as f32;
                    sums[q].2 += 1.0;
                }
            }
        }
    }
    sums.map(|(x, y, n)| (n > 20.0).then(|| (x / n, y / n)))
}

/// Checks that a print reads the right way round from above in `picture`, lying on the
/// `right` or left half.
fn reads_right(picture: &Picture, print: &str, right: bool) -> Result<(), String> {
    let c = centroids(picture, &quadrants(print));
    let [Some(tl), Some(tr), Some(bl), Some(br)] = c else {
        return Err(format!("{print}: not every quadrant is seen: {c:?}"));
    };
    let half = picture.width as f32 / 2.0;
    let on_side = |p: (f32, f32)| if right { p.0 > half } else { p.0 < half };
    if !(tl.0 < tr.0 && bl.0 < br.0 && tl.1 < bl.1 && tr.1 < br.1) {
        return Err(format!("{print}: quadrants out of place: {c:?}"));
    }
    if ![tl, tr, bl, br].into_iter().all(on_side) {
        return Err(format!(
            "{print}: not on the {} half: {c:?}",
            if right { "right" } else { "left" }
        ));
    }
    Ok(())
}

fn from_above(options: &Options) -> Vec<Picture> {
    let view = Preview {
        view: View::Above,
        cell: (240, 180),
        ..Default::default()
    };
    preview::render_frames(options, &view).unwrap()
}

#[test]
fn from_above_the_front_reads_right_before_the_turn_and_the_back_after_it() {
    for direction in [Direction::Ltr, Direction::Rtl] {
        let options = Options {
            direction,
            ..printed("front.png", "back.jpg")
        };
        let frames = from_above(&options);
        let ltr = direction == Direction::Ltr;
        reads_right(&frames[0], "front.png", ltr).unwrap_or_else(|e| panic!("{direction:?}: {e}"));
        reads_right(frames.last().unwrap(), "back.jpg", !ltr)
            .unwrap_or_else(|e| panic!("{direction:?}: {e}"));
    }
}

#[test]
fn the_check_fails_on_swapped_prints_and_on_a_page_seen_from_below() {
    let swapped = from_above(&printed("back.jpg", "front.png"));
    assert!(reads_right(&swapped[0], "front.png", true).is_err());
    // From below, before the turn, the back is seen (mirrored as seen through the book),
    // never the front.
    let below = Preview {
        view: View::Below,
        cell: (240, 180),
        ..Default::default()
    };
    let frames = preview::render_frames(&printed("front.png", "back.jpg"), &below).unwrap();
    // Lit from above, the underside is darker: colours are matched by their hue here.
    let seen = |colour: [f32; 3]| {
        let unit = |c: [f32; 3]| {
            let m = c[0].max(c[1]).max(c[2]).max(1.0);
            c.map(|v| v / m)
        };
        let want = unit(colour);
        let picture = &frames[0];
        (0..picture.height)
            .flat_map(|y| (0..picture.width).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = picture.pixel(x, y).map(f32::from);
                let got = unit(p);
                p.iter().copied().fold(0.0, f32::max) > 20.0
                    && (0..3).map(|i| (got[i] - want[i]).powi(2)).sum::<f32>().sqrt() < 0.15
            })
            .count()
            > 20
    };
    let (front, back) = (quadrants("front.png"), quadrants("back.jpg"));
    assert!(front.iter().all(|&c| !seen(c)), "the front is seen from below");
    // The back's three coloured quadrants (its fourth is grey, like the background).
    assert!(
        back[..3].iter().all(|&c| seen(c)),
        "the back is not seen from below"
    );
}

#[test]
fn a_bare_sheet_shows_each_side_from_its_own_side() {
    // Zero thickness: two coincident faces; culling keeps each to its own side.
    let options = Options {
        thickness: 0.0,
        ..printed("front.png", "back.jpg")
    };
    let frames = from_above(&options);
    reads_right(&frames[0], "front.png", true).unwrap();
    reads_right(frames.last().unwrap(), "back.jpg", false).unwrap();
}

#[test]
fn previews_are_refused_with_the_option_and_its_range() {
    let dir = temp_dir();
    for (args, message) in [
        (
            vec!["-o", "p.png", "--cell", "8x8"],
            "--cell: must be a width of 16 to 4096 px (got 8 px)",
        ),
        (
            vec!["-o", "p.png", "--shots", "0"],
            "--shots: must be 1 to 100 (got 0)",
        ),
        (
            vec!["-o", "p.png", "--shots", "4", "--columns", "5"],
            "--columns: must be 1 to the number of shots (4)",
        ),
        (
            vec!["-o", "p.gif"],
            "a preview is a PNG picture: use a .png or .apng extension",
        ),
        (
            vec!["-o", "p.png", "--view", "sideways"],
            "expected one of reader, above, below, spine or AZIMUTH,ELEVATION",
        ),
        (vec!["-o", "p.png", "--view", "10,95"], "elevation -90 to 90"),
        // Refused before anything is drawn: the sheet alone would be 4.7 GiB, a 4096 × 4096
        // canvas 1 GiB.
        (
            vec!["-o", "p.png", "--cell", "4096x4096", "--shots", "100"],
            "--cell: 4096x4096 with 100 shots: the contact sheet is 41004 × 41004 pixels: drawing it needs 10.4 GiB of memory, over the 1.0 GiB memory budget; give a smaller --cell or fewer --shots",
        ),
        (
            vec![
                "-o",
                "p.apng",
                "--cell",
                "4096x4096",
                "--frames",
                "10000",
                "--fps",
                "1000",
            ],
            "--cell: 4096x4096 frames: drawing it needs 1.1 GiB of memory, over the 1.0 GiB memory budget",
        ),
    ] {
        let mut full = vec!["preview"];
        full.extend(&args);
        let (status, stdout, stderr) = run(&full, dir.path());
        assert_eq!(status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(stdout.is_empty());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{args:?} left a file"
        );
    }
}

#[test]
fn an_animated_preview_has_a_frame_per_exported_frame_at_the_export_rate() {
    let dir = temp_dir();
    let (status, stdout, stderr) = run(
        &[
            "preview",
            "-o",
            "turn.apng",
            "--frames",
            "7",
            "--fps",
            "20",
            "--cell",
            "64x48",
            "--grid",
            "4x6",
        ],
        dir.path(),
    );
    assert!(status.success(), "{stderr}");
    assert!(
        stdout.starts_with("wrote turn.apng: 7 frames (animated PNG), 64 × 48 pixels, "),
        "{stdout}"
    );
    let bytes = std::fs::read(dir.path().join("turn.apng")).unwrap();
    assert!(
        stdout.trim_end().ends_with(&format!("{} bytes", bytes.len())),
        "{stdout}"
    );
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    let control = info.animation_control().expect("an animated PNG");
    assert_eq!(control.num_frames, 7);
    assert_eq!(control.num_plays, 0, "loops forever");
    let frame = info.frame_control().expect("frame control");
    assert_eq!((frame.delay_num, frame.delay_den), (50, 1000), "1 / 20 s a frame");
    // Drawn as it is written, frame by frame: the frames are those drawn all at once.
    let options = Options {
        frames: 7,
        fps: 20.0,
        grid: Grid { cols: 4, rows: 6 },
        ..Options::default()
    };
    let view = Preview {
        cell: (64, 48),
        ..Default::default()
    };
    let drawn = preview::render_frames(&options, &view).unwrap();
    let mut reader = reader;
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    for (k, want) in drawn.iter().enumerate() {
        let out = reader.next_frame(&mut buf).unwrap();
        assert_eq!(&buf[..out.buffer_size()], &want.rgb[..], "frame {k}");
    }
}

/// The documentation's pictures, each after a `<!-- preview: ARGS -->` line naming the command
/// that draws it (with `-o FILE`, from the repository's root), with the page that shows it.
fn docs_pictures() -> Vec<(Vec<String>, PathBuf, PathBuf)> {
    docs::pages()
        .into_iter()
        .flat_map(|(page, text)| {
            text.lines()
                .filter_map(|line| line.trim().strip_prefix("<!-- preview: ")?.strip_suffix(" -->"))
                .map(|args| {
                    let args: Vec<String> = args.split_whitespace().map(str::to_owned).collect();
                    let o = args.iter().position(|a| a == "-o").expect("-o FILE");
                    let file = PathBuf::from(&args[o + 1]);
                    (args, file, page.clone())
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Whether `text`, the page at `page`, shows the picture `file` (a path from the root).
fn shows(page: &Path, text: &str, file: &Path) -> bool {
    text.contains(&format!("]({})", docs::link_from(page, file).display()))
}

#[test]
fn the_docs_pictures_are_what_the_current_code_draws() {
    let pictures = docs_pictures();
    assert!(pictures.len() >= 5, "{pictures:?}");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir();
    for (args, file, page) in &pictures {
        let text = std::fs::read_to_string(root.join(page)).unwrap();
        assert!(
            shows(page, &text, file),
            "{} is not shown on {}, which draws it",
            file.display(),
            page.display()
        );
        let fresh = dir.path().join(file.file_name().unwrap());
        let mut run_args: Vec<String> = args.clone();
        let o = run_args.iter().position(|a| a == "-o").unwrap();
        run_args[o + 1] = fresh.to_str().unwrap().to_owned();
        let run_args: Vec<&str> = run_args.iter().map(String::as_str).collect();
        let (status, _, stderr) = run(&run_args, root);
        assert!(status.success(), "{args:?}: {stderr}");
        let (old, new) = (
            image::open(root.join(file)).unwrap().to_rgb8(),
            image::open(&fresh).unwrap().to_rgb8(),
        );
        assert_eq!(old.dimensions(), new.dimensions(), "{}: size", file.display());
        let differ = old
            .pixels()
            .zip(new.pixels())
            .filter(|(a, b)| (0..3).any(|c| a[c].abs_diff(b[c]) > 1))
            .count();
        assert_eq!(
            differ,
            0,
            "{}: {differ} pixels differ from what `pagecurl {}` draws now; run that command from the repository's root",
            file.display(),
            args.join(" ")
        );
    }
}

#[test]
fn every_picture_in_docs_pictures_is_shown_on_a_page() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let pages = docs::pages();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("docs/pictures"))
        .unwrap()
        .map(|e| e.unwrap().path().strip_prefix(root).unwrap().to_owned())
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    let unshown: Vec<&PathBuf> = files
        .iter()
        .filter(|file| !pages.iter().any(|(page, text)| shows(page, text, file)))
        .collect();
    assert!(unshown.is_empty(), "shown on no page: {unshown:?}");
    // And the check can fail: a picture is not shown by a page that names it another way.
    assert!(!shows(
        Path::new("docs/book.md"),
        "![a](docs/pictures/book.png)",
        Path::new("docs/pictures/book.png")
    ));
}
