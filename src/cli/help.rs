//! What `--help` says after the options: each command's output, examples and exit status.
//! The options' own help is their doc comments, in [`super::args`] and each command's
//! arguments.

/// The exit status of the commands that write files, as [`super::report`]'s codes give it.
macro_rules! exit_status {
    () => {
        "Exit status: 0 success, 2 usage error (bad option or combination), 3 invalid input \
(a file that is missing, not a regular file, too large or not valid), 4 I/O error (a file \
that exists cannot be read, or cannot be written), 130 interrupted, 141 standard output \
closed early."
    };
}

/// `--thickness` in `pagecurl book --help` (the shared definition's help states a page's).
pub(crate) const BOOK_THICKNESS: &str = "The paper's thickness, by which the leaves stack: millimetres, or a length \
with a unit (0.1mm, 100um); each leaf is a thin closed solid (two faces and a rim) [default: 0.1 (mm, common \
paper); 0.001 to 10 mm]";

/// `--cell` in `pagecurl book --help` (the shared definition's help states a preview's).
pub(crate) const BOOK_CELL: &str =
    "Size of the book's picture (-o NAME.png) in pixels [default: 640x400; each 16 to 4096]";

pub(crate) const MAIN: &str = concat!(
    "Formats (from the output's extension): .glb, .gltf (+ .bin): animated glTF 2.0; \
.obj: an OBJ sequence (NAME_0001.obj …, NAME.mtl, NAME.json); .pc2, .mdd: point caches with a \
base NAME.obj; .png, .apng: pictures (pagecurl preview).

Examples:
  pagecurl export -o page.glb                          a one-second turn, animated glTF
  pagecurl export -o page.obj --paper a5               an OBJ sequence of an A5 page
  pagecurl export -o card.glb --thickness 1.5mm        a card page
  pagecurl preview -o turn.png --turn flick            a contact sheet of the flick
  pagecurl inspect page.glb                            frames, vertices and errors of a file
  pagecurl shader --lang glsl -o pagecurl.glsl         the curl as a GPU shader library
  pagecurl curves --turn flick --json                  a turn's curves as data

Environment: PAGECURL_KERNEL=portable, avx2 or avx512 picks the curl kernel's instruction \
set (default: the fastest this CPU has; every choice writes the same bytes, only the speed \
differs); one the CPU lacks is refused as a usage error.

",
    exit_status!()
);

pub(crate) const EXPORT: &str = concat!(
    "Output (-o): NAME.glb, NAME.gltf (+ NAME.bin), NAME.obj (writes NAME_0001.obj … with \
NAME.mtl and NAME.json), or a point cache NAME.pc2 or NAME.mdd (with a base NAME.obj, NAME.mtl \
and NAME.json).

Examples:
  pagecurl export -o page.glb                                a one-second turn
  pagecurl export -o page.gltf --frames 61 --fps 60          .gltf + .bin, 61 frames at 60 fps
  pagecurl export -o page.obj --paper a4 --grid 32x48        an OBJ sequence of an A4 page
  pagecurl export -o page.pc2 --thickness 0.1mm              a point cache with a base OBJ
  pagecurl export -o manga.glb --direction rtl --paper b6-jis --front p1.png --back p2.jpg
  pagecurl export -o mine.glb --turn my-turn.toml            your own curves (see fixtures/turn-example.toml)

",
    exit_status!(),
    " A failed or interrupted export leaves existing files as they were."
);

pub(crate) const PREVIEW: &str = concat!(
    "Output (-o): NAME.png (a contact sheet, or with --animate an animated PNG) or NAME.apng \
(an animated PNG).

Examples:
  pagecurl preview -o turn.png                               9 moments of the default turn
  pagecurl preview -o flick.png --turn flick --view spine    the flick's profile along the binding
  pagecurl preview -o page.png --front p1.png --view above --shots 4 --columns 4
  pagecurl preview -o turn.apng --cell 160x120               every frame, as an animated PNG

",
    exit_status!(),
    " A failed preview leaves an existing picture as it was."
);

pub(crate) const BOOK: &str = concat!(
    "Output (-o): NAME.glb, or NAME.gltf (with NAME.bin and the images beside it); or \
NAME.png, a picture of the book at one instant of a clip (see --show).

Examples:
  pagecurl book -o book.glb                                  20 plain leaves in hard covers
  pagecurl book -o book.glb --pages 300 --open-at 101        a thick book, open at page 101
  pagecurl book -o book.glb scans/                           a page a PNG/JPEG, in natural order
  pagecurl book -o manga.glb p1.png p2.png p3.png --direction rtl --paper b6-jis --cover soft
  pagecurl book -o book.gltf pages/ --front-cover front.jpg  .gltf + .bin, images beside
  pagecurl book -o book.glb mybook.toml                      pages, covers and options from a book file
  pagecurl book -o book.glb --pages 60 --riffle 8            and a clip riffle that flips through 8 leaves

Clips: turn_0001 turns leaf 1 (pages 1 and 2) over, back_0001 turns it back, and so on;
open and close move the front cover; riffle (with --riffle) flips through leaves from the
spread the book lies open at. Each plays from the spread it belongs to.

",
    exit_status!(),
    " A failed export leaves existing files as they were."
);

pub(crate) const INSPECT: &str = "Examples:
  pagecurl inspect page.glb                 a table of every frame
  pagecurl inspect page_0001.obj --json     an OBJ sequence, as JSON

Exit status: 0 success, 2 usage error, 3 the file is missing, not a regular file, too large \
or not a valid animated mesh, 4 I/O error (a file that exists cannot be read), 130 \
interrupted, 141 standard output closed early.";

pub(crate) const SHADER: &str = "Output (-o): the library in the --lang, whose extension \
.wgsl, .glsl or .hlsl (if it has one) must name the --lang; without -o, standard output.

Examples:
  pagecurl shader --lang glsl -o pagecurl.glsl               GLSL ES 3.00 (WebGL 2), no #version, no main
  pagecurl shader --lang wgsl                                WGSL to standard output
  pagecurl shader --lang hlsl --orientation upright --thickness 0 -o pagecurl.hlsl

Every language has the same functions: pagecurl_position(page_xy, curl) and \
pagecurl_normal(page_xy, curl) for the front face, pagecurl_back_position and \
pagecurl_back_normal for the back, pagecurl_rim_normal(a_xy, b_xy, curl) for the rim; page_xy \
in metres (page frame), curl = (theta, apex_y, rotation) in radians and metres; they return \
glTF coordinates, the numbers an export with the same options holds.

Exit status: 0 success, 2 usage error, 4 I/O error (the file cannot be written), 141 standard \
output closed early.";

pub(crate) const CURVES: &str = "Examples:
  pagecurl curves                                  the default turn's knobs
  pagecurl curves --turn my-turn.toml --json       a keyframed turn's keys and slopes, as JSON

A keyframed turn gives its keys (t, theta_deg, apex in page heights, rotation_deg) and the \
slopes of its monotone cubic at each key; a built-in turn gives the knobs of its construction \
(pagecurl::turn::DefaultTurn). web/pagecurl.js evaluates either as pagecurl does. A keyframe \
file is checked as it is read; the rules that depend on the page (no scroll, nothing below \
the book) are checked by export and preview, for their page.

Exit status: 0 success, 2 usage error, 3 invalid input (the turn file), 4 I/O error, 141 \
standard output closed early.";
