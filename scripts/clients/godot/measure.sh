#!/bin/sh
# What Godot 3 shows of pagecurl's files, through the one judge (scripts/clients/judge.py).
#
#   scripts/clients/godot/measure.sh PAGECURL OUT
#
# PAGECURL is a pagecurl binary. Writes into OUT: the exports (the default page,
# --interpolation linear and step, a --thickness 0 sheet, a printed page, the keyed turn of
# fixtures/turn-example.toml, the default book), the exact turns they are judged against, the
# linear and default pages with their weights stored densely (scripts/clients/variants.py
# --dense-weights), three deliberately wrong files (wrong.py: the dense linear page's weights
# x 1.01, its weights one key early, the book's rotations one key early), then
#   - one batch of godot_check.py over all of them, with Godot's default import settings and
#     with animation/fps=60, animation/fps=120, and animation/fps=60 with the animation
#     optimizer off (the book: clips turn_0001, turn_0020, back_0020, open, close), into
#     OUT/shown, the project kept in OUT/project;
#   - the judge over every dump (OUT/judge.json, OUT/judge.txt), pivots.py over the batch
#     (OUT/pivots.json, OUT/pivots.txt: the leaves' and covers' node transforms alone);
#   - a plain and a printed page imported into one folder, each order (OUT/collision-*):
#     whose print each shows.
# Exits 0 whatever the judge finds on the exports (its FAIL lines are the findings), and 1
# when the check cannot tell right from wrong: the dense linear page must pass the judge and
# each wrong page must FAIL it. Needs /usr/bin/python3 with numpy and godot3-server (installed
# with apt-get when missing and run as root), and the judge's scripts in scripts/clients/
# (or in $PAGECURL_CLIENTS).
set -eu
[ $# -eq 2 ] || { echo "usage: $0 PAGECURL OUT" >&2; exit 2; }
PC=$(realpath "$1")
OUT=$2
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(dirname "$(dirname "$(dirname "$HERE")")")
CLIENTS=${PAGECURL_CLIENTS:-$(dirname "$HERE")}
PY=/usr/bin/python3
for script in judge.py variants.py gltf_spec.py; do
  [ -f "$CLIENTS/$script" ] || { echo "$0: needs $CLIENTS/$script (the judge's scripts)" >&2; exit 2; }
done
if ! command -v godot3-server >/dev/null 2>&1; then
  [ "$(id -u)" = 0 ] || { echo "$0: needs godot3-server (apt-get install godot3-server)" >&2; exit 2; }
  apt-get install -y -q godot3-server >/dev/null
fi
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
$PY "$CLIENTS/variants.py" linear.glb linear-dense.glb --dense-weights
$PY "$CLIENTS/variants.py" page.glb page-dense.glb --dense-weights
$PY "$HERE/wrong.py" linear-dense.glb wrong-scaled.glb --scale-weights 1.01
$PY "$HERE/wrong.py" linear-dense.glb wrong-early.glb --early weights
$PY "$HERE/wrong.py" book.glb book-early.glb --early rotation

rm -rf shown project collision-plain-first collision-printed-first
$PY "$HERE/godot_check.py" --out shown --keep project \
  page.glb linear.glb step.glb linear-dense.glb page-dense.glb sheet.glb printed.glb keyed.glb book.glb \
  wrong-scaled.glb wrong-early.glb book-early.glb \
  --clips turn,turn_0001,turn_0020,back_0020,open,close \
  --settings animation/fps=60 --settings animation/fps=120 \
  --settings animation/fps=60,animation/optimizer/enabled=false || true
$PY "$CLIENTS/judge.py" --reference exact.glb --reference exact-sheet.glb --reference exact-keyed.glb \
  --json judge.json shown/*.shown > judge.txt || true
grep -v '^  the file by the spec' judge.txt || true
PYTHONPATH=$CLIENTS $PY "$HERE/pivots.py" project --json pivots.json > pivots.txt || true
grep '^book\|^FAIL' pivots.txt || true

# Material files are named after the materials, in the folder of the file: whichever of two
# files imports first makes "paper front.material", and the other uses it.
mkdir -p collision
cp page.glb collision/a_plain.glb && cp printed.glb collision/b_printed.glb
cp printed.glb collision/a_printed.glb && cp page.glb collision/b_plain.glb
$PY "$HERE/godot_check.py" --one-folder --out collision-plain-first collision/a_plain.glb collision/b_printed.glb \
  > /dev/null
$PY "$HERE/godot_check.py" --one-folder --out collision-printed-first collision/a_printed.glb collision/b_plain.glb \
  > /dev/null
for record in collision-plain-first/*.godot.json collision-printed-first/*.godot.json; do
  $PY - "$record" <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
front = r["meshes"][0]["surfaces"][0]["material"]
print("one folder: %s shows %s, its print %s" % (r["res"], front["path"], front["albedo_texture"] or "none"))
EOF
done

# The check must tell right from wrong.
status=0
$PY "$CLIENTS/judge.py" --reference exact.glb shown/linear-dense.defaults.turn.shown > /dev/null \
  || { echo "FAIL the judge fails the dense linear page as Godot shows it"; status=1; }
for wrong in wrong-scaled wrong-early; do
  if $PY "$CLIENTS/judge.py" --reference exact.glb "shown/$wrong.defaults.turn.shown" > /dev/null; then
    echo "FAIL the judge passes $wrong.glb as Godot shows it"
    status=1
  else
    echo "as it must: the judge fails $wrong.glb as Godot shows it"
  fi
done
exit $status
