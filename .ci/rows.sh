# rows FILE: the rows of a data file (NAME|OPTIONS; blank lines and # comments left out), $P
# spelt out as the two prints, into the array ROWS.
rows() {
  ROWS=()
  local line
  while IFS= read -r line || [ -n "$line" ]; do
    [[ -z $line || $line == \#* ]] && continue
    ROWS+=("${line//\$P/--front fixtures/front.png --back fixtures/back.jpg}")
  done <"$1"
}
