#!/usr/bin/env bash
# Redraws every picture the README and the docs/ pages show, from the `<!-- preview: ARGS -->`
# line above each
# (tests/it/preview.rs checks that the committed pictures are what these commands draw).
#   bash scripts/readme_pictures.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release --quiet
bin="${CARGO_TARGET_DIR:-target}/release/pagecurl"
grep -ho '<!-- preview: .* -->' README.md docs/*.md | sed -e 's/^<!-- preview: //' -e 's/ -->$//' |
  while read -r line; do
    # shellcheck disable=SC2086
    "$bin" $line
  done
