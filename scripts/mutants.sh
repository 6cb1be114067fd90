#!/usr/bin/env bash
# Mutation check of the test suite (issue 13): applies each deliberate bug of the mutation
# tables to a scratch copy of the tree, one at a time, rebuilds, runs the test binaries that
# should catch it and records which tests failed. Every mutation must be caught; a mutation
# that survives is a hole in the net (or, where a table says so, physically harmless).
#
#   scripts/mutants.sh [TABLE.tsv ...]     (default: mutants_solver.tsv and mutants_render.tsv)
#   MUTANTS_REV=eefda3a MUTANTS_DIR=/tmp/sphlux-mutants-before scripts/mutants.sh scripts/mutants_before.tsv
#
# Table lines: id <TAB> file <TAB> old <TAB> new <TAB> test binaries (comma-separated names of
# tests/*.rs). `old` is a literal that must occur exactly once in `file`; lines with the same id
# are applied together (a bug written twice, in the WGSL and in its CPU twin). Lines starting
# with # are comments. The copy of HEAD (commit first; or of $MUTANTS_REV) lives in ${MUTANTS_DIR:-/tmp/sphlux-mutants} with its own target
# directory, seeded from the tree's target/ (each mutation rebuilds the crate and links the
# named test binaries). Needs python3.
# Not run by CI: about 3–5 minutes per mutation here. The report goes to stdout and to
# $MUTANTS_DIR/report.md.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
work="${MUTANTS_DIR:-/tmp/sphlux-mutants}"
tables=()
for t in "$@"; do tables+=("$(realpath "$t")"); done
if [ ${#tables[@]} -eq 0 ]; then
  tables=("$root"/scripts/mutants_solver.tsv "$root"/scripts/mutants_render.tsv)
fi

# The committed tree, so that what is measured can be named and rerun; commit first.
rev="${MUTANTS_REV:-HEAD}"
rm -rf "$work/tree"
mkdir -p "$work/tree"
git -C "$root" archive "$rev" | tar -x -C "$work/tree"
# Fresh times: the archive carries commit times, older than the seeded build outputs.
find "$work/tree" -type f -exec touch {} +
export CARGO_TARGET_DIR="$work/target"
# Seeded from the tree's own build, so that only the crate itself is rebuilt.
if [ ! -d "$work/target" ] && [ -d "$root/target" ]; then
  # (A build running meanwhile may remove files under the copy's feet: those are rebuilt.)
  cp -a --reflink=auto "$root/target" "$work/target" 2>/dev/null || true
fi
cd "$work/tree"
git -C "$root" rev-parse --short "$rev" > "$work/revision" 2>/dev/null || true

# All mutation lines of all tables, comments dropped.
lines="$work/mutations.tsv"
grep -hv '^#' "${tables[@]}" | grep -v '^[[:space:]]*$' > "$lines"
ids=$(cut -f1 "$lines" | awk '!seen[$0]++')

apply() { # id: applies every line of the mutation; fails when an `old` is not found once
  python3 - "$lines" "$1" <<'PY'
import sys
table, wanted = sys.argv[1], sys.argv[2]
for line in open(table, encoding="utf-8"):
    parts = line.rstrip("\n").split("\t")
    if len(parts) != 5 or parts[0] != wanted:
        continue
    _, path, old, new, _ = parts
    text = open(path, encoding="utf-8").read()
    n = text.count(old)
    if n != 1:
        sys.exit(f"{wanted}: `{old}` occurs {n} times in {path}")
    open(path, "w", encoding="utf-8").write(text.replace(old, new))
PY
}
tests_of() { # id: the union of the test binaries its lines name, as --test flags
  awk -F'\t' -v id="$1" '$1 == id { print $5 }' "$lines" | tr ',' '\n' | sed 's/ //g' |
    awk 'NF && !seen[$0]++ { printf "--test %s ", $0 }'
}
files_of() {
  awk -F'\t' -v id="$1" '$1 == id { print $2 }' "$lines" | awk '!seen[$0]++'
}

all_tests=$(cut -f5 "$lines" | tr ',' '\n' | sed 's/ //g' | awk 'NF && !seen[$0]++ { printf "--test %s ", $0 }')
echo "baseline: building and running $all_tests"
# shellcheck disable=SC2086
if ! cargo test --locked -q $all_tests --no-fail-fast > "$work/baseline.log" 2>&1; then
  echo "the unmutated tree fails its tests: see $work/baseline.log" >&2
  exit 1
fi

report="$work/report.md"
{
  echo "| mutation | result | failing tests |"
  echo "|---|---|---|"
} > "$report.tmp"
caught=0
missed=0
for id in $ids; do
  files=$(files_of "$id")
  for f in $files; do cp "$f" "$f.orig"; done
  # Restored files get a new time too, so that the next build sees them.
  restore() { for f in $files; do mv "$f.orig" "$f"; touch "$f"; done; }
  if ! apply "$id"; then
    restore
    echo "| $id | not applicable | |" >> "$report.tmp"
    continue
  fi
  flags=$(tests_of "$id")
  start=$(date +%s)
  log="$work/$id.log"
  # shellcheck disable=SC2086
  if cargo test --locked $flags --no-fail-fast > "$log" 2>&1; then
    result="MISSED"
    failing=""
    missed=$((missed + 1))
  else
    result="caught"
    caught=$((caught + 1))
    # "test NAME ... FAILED" lines, or a build failure.
    failing=$(grep -E '^test .* \.\.\. FAILED$' "$log" | sed -E 's/^test (.*) \.\.\. FAILED$/\1/' | sort -u | paste -sd ',' - || true)
    if [ -z "$failing" ]; then
      failing="(build or run error: see $log)"
    fi
  fi
  restore
  echo "$id: $result in $(( $(date +%s) - start )) s ${failing:+— $failing}"
  echo "| $id | $result | ${failing//,/, } |" >> "$report.tmp"
done
echo "" >> "$report.tmp"
echo "$caught caught, $missed missed (tree at $(cat "$work/revision" 2>/dev/null || echo '?'))" >> "$report.tmp"
mv "$report.tmp" "$report"
cat "$report"
[ "$missed" -eq 0 ]
