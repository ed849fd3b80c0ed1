#!/bin/sh
# What assimp, and a client that follows the glTF spec, show of pagecurl's files, through the
# one judge (scripts/clients/judge.py): every figure into OUT/judge.json, the lines on stdout.
#
#   scripts/clients/measure.sh PAGECURL OUT
#
# PAGECURL is a pagecurl binary. Writes into OUT: the exports (the default page, --interpolation
# linear and step, a --thickness 0 sheet, a printed page, the keyed turn of
# fixtures/turn-example.toml, the default book), the exact turns they are judged against, the
# weights-storage variants of scripts/clients/variants.py (checked by the Khronos validator when
# scripts/validator is installed), and the .shown dumps of spec_shown.py and assimp_check.py
# (flags none and Triangulate on every file; Triangulate|JoinIdenticalVertices and
# TargetRealtime_MaxQuality on the page, the linear page and the book). Needs /usr/bin/python3
# with numpy, gcc and libassimp-dev. Exits 0 whatever the judge finds (its FAIL lines are the
# findings); non-zero when a step breaks.
set -eu
[ $# -eq 2 ] || { echo "usage: $0 PAGECURL OUT" >&2; exit 2; }
PC=$1
OUT=$2
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(dirname "$(dirname "$HERE")")
PY=/usr/bin/python3
mkdir -p "$OUT"
cd "$OUT"

exact="--frames 241 --fps 240 --interpolation step -q"
"$PC" export -o page.glb -q
"$PC" export -o linear.glb --interpolation linear -q
"$PC" export -o step.glb --interpolation step -q
"$PC" export -o sheet.glb --thickness 0 -q
"$PC" export -o printed.glb --front "$ROOT/fixtures/front.png" --back "$ROOT/fixtures/back.jpg" -q
"$PC" export -o keyed.glb --turn "$ROOT/fixtures/turn-example.toml" -q
"$PC" book -o book.glb -q
"$PC" export -o exact.glb $exact
"$PC" export -o exact-sheet.glb --thickness 0 $exact
"$PC" export -o exact-keyed.glb --turn "$ROOT/fixtures/turn-example.toml" $exact

$PY "$HERE/variants.py" linear.glb linear-dense.glb --dense-weights
$PY "$HERE/variants.py" linear.glb linear-zero-view.glb --sparse-zero-view
$PY "$HERE/variants.py" page.glb page-dense.glb --dense-weights
$PY "$HERE/variants.py" page.glb page-zero-view.glb --sparse-zero-view
if [ -d "$ROOT/scripts/validator/node_modules" ]; then
  node "$ROOT/scripts/validator/validate.mjs" linear-dense.glb linear-zero-view.glb page-dense.glb page-zero-view.glb \
    | grep -v '^  info UNUSED_OBJECT'
fi

files="page.glb linear.glb step.glb linear-dense.glb linear-zero-view.glb page-dense.glb page-zero-view.glb
  sheet.glb printed.glb keyed.glb book.glb"
rm -rf shown
# shellcheck disable=SC2086
$PY "$HERE/spec_shown.py" $files -o shown
# shellcheck disable=SC2086
$PY "$HERE/assimp_check.py" $files -o shown --flags none --flags Triangulate
$PY "$HERE/assimp_check.py" page.glb linear.glb book.glb -o shown \
  --flags "Triangulate|JoinIdenticalVertices" --flags TargetRealtime_MaxQuality
$PY "$HERE/spec_shown.py" book.glb -o shown --clip turn_0001 --wrong linear-rotations
$PY "$HERE/judge.py" --reference exact.glb --reference exact-sheet.glb --reference exact-keyed.glb \
  --json judge.json shown/*.shown || true
