#!/usr/bin/env bash
# Writes every export of the matrix .ci/run writes (.ci/matrix.txt, read by both), OBJ
# sequences, .pc2 and .mdd caches, previews with and without prints and thickness, and the
# books of .ci/books.txt (and a book's picture), into DIR; then what the binary printed for
# each, and `pagecurl inspect` (text and JSON) of each (its refusal, for a compressed file); and
# DIR/SHA256SUMS over all of it. With a reference SHA256SUMS, it compares and exits 1 naming
# every file that differs, is new or is gone: a refactoring that claims to leave the output
# unchanged runs it before (to record) and after (to compare).
#
#   scripts/same_bytes.sh BIN DIR              record
#   scripts/same_bytes.sh BIN DIR OLD_SUMS     record, then compare with OLD_SUMS
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ $# -ge 2 ] || { echo "usage: $0 BIN DIR [OLD_SHA256SUMS]" >&2; exit 2; }
bin=$(realpath "$1")
out=$2
ref=${3:-}
[ -z "$ref" ] || ref=$(realpath "$ref")
[ ! -e "$out" ] || [ -z "$(ls -A "$out")" ] || { echo "$out is not empty" >&2; exit 2; }
mkdir -p "$out"
out=$(realpath "$out")

# shellcheck source=../.ci/rows.sh
. .ci/rows.sh
P="--front fixtures/front.png --back fixtures/back.jpg"
rows .ci/matrix.txt
matrix=("${ROWS[@]}")
prints="$P"
cases=("${matrix[@]}"
  "seq/plain.obj|--frames 5"
  "seq/printed-thick-rtl.obj|$prints --thickness 0.8 --direction rtl --frames 21"
  "seq/sheet.obj|--thickness 0 --frames 4 --grid 5x7"
  "seq/everything.obj|$prints --thickness 0.5 --direction rtl --reverse --paper b6-jis --orientation upright --frames 9 --fps 24"
  "pc2/plain.pc2|"
  "pc2/printed-thick-rtl.pc2|$prints --thickness 0.8 --direction rtl --frames 21"
  "pc2/sheet.pc2|--thickness 0 --turn flick"
  "mdd/plain.mdd|--paper a5 --reverse --fps 24 --frames 13"
  "mdd/printed-thick.mdd|$prints --thickness 0.5 --orientation upright"
  "mdd/sheet.mdd|--thickness 0 --grid 1x1 --frames 2"
  "gltf-printed/page.gltf|$prints --thickness 1.5 --frames 7"
)
# The books .ci/run writes, and a picture of one.
rows .ci/books.txt
books=()
for entry in "${ROWS[@]}"; do books+=("book/$entry"); done
books+=("book/picture.png|--pages 6 --open-at 5 --cell 96x64")
previews=(
  "preview/sheet.png|--shots 4 --cell 64x48"
  "preview/printed-thick.png|$prints --thickness 1 --direction rtl --shots 3 --cell 80x60 --view above"
  "preview/anim.apng|--frames 4 --cell 48x36 --view spine"
)

run() { # name, command words: keeps what it prints, with DIR spelt as <out>
  local name=$1 log
  shift
  log="$out/log/$name.txt"
  mkdir -p "$(dirname "$log")"
  "$@" >"$log" 2>&1 || { cat "$log"; echo "failed: $*" >&2; exit 1; }
  sed -i "s|$out|<out>|g" "$log"
}
refused() { # name, command words: a command that must fail; keeps what it prints and its status
  local name=$1 log status=0
  shift
  log="$out/log/$name.txt"
  mkdir -p "$(dirname "$log")"
  "$@" >"$log" 2>&1 || status=$?
  [ "$status" -ne 0 ] || { cat "$log"; echo "expected to fail: $*" >&2; exit 1; }
  echo "exit $status" >>"$log"
  sed -i "s|$out|<out>|g" "$log"
}
for entry in "${cases[@]}"; do
  name=${entry%%|*}
  opts=${entry#*|}
  mkdir -p "$(dirname "$out/$name")"
  # shellcheck disable=SC2086
  run "export/$name" "$bin" export -o "$out/$name" $opts
  target="$out/$name"
  [[ $name == *.obj && $name != pc2/* && $name != mdd/* ]] && target="${target%.obj}_0001.obj"
  # inspect refuses a compressed file (it cannot decode EXT_meshopt_compression): its
  # refusal is kept, and must stay the same.
  if [[ $opts == *--compress* ]]; then
    refused "inspect/$name" "$bin" inspect "$target"
    continue
  fi
  run "inspect/$name" "$bin" inspect "$target"
  run "inspect-json/$name" "$bin" inspect --json "$target"
done
for entry in "${previews[@]}"; do
  name=${entry%%|*}
  opts=${entry#*|}
  mkdir -p "$(dirname "$out/$name")"
  # shellcheck disable=SC2086
  run "preview/$name" "$bin" preview -o "$out/$name" $opts
done

for entry in "${books[@]}"; do
  name=${entry%%|*}
  opts=${entry#*|}
  mkdir -p "$(dirname "$out/$name")"
  # shellcheck disable=SC2086
  run "book/$name" "$bin" book -o "$out/$name" $opts
  [[ $name == *.png ]] && continue
  run "inspect/$name" "$bin" inspect "$out/$name"
  run "inspect-json/$name" "$bin" inspect --json "$out/$name"
done

(cd "$out" && find . -type f ! -name SHA256SUMS | LC_ALL=C sort | xargs sha256sum >SHA256SUMS)
echo "$(wc -l <"$out/SHA256SUMS") files hashed in $out/SHA256SUMS"
if [ -n "$ref" ]; then
  if diff <(cat "$ref") "$out/SHA256SUMS" >/dev/null; then
    echo "byte-identical to $ref"
  else
    echo "differs from $ref:"
    diff "$ref" "$out/SHA256SUMS" | grep '^[<>]' | sed 's/^</  before:/; s/^>/  after: /'
    exit 1
  fi
fi
