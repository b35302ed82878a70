#!/usr/bin/env bash
# Seed the corpora of the fuzz targets (see docs/fuzzing.md). Idempotent:
# it only adds files, so a corpus grown by earlier runs is kept.
#
#   parse_check_compile: every bundled domain and every fixture, valid,
#                        invalid and warning, as raw bytes.
#   pipeline:            a few short inputs; the generator turns any bytes
#                        into a domain, and libFuzzer grows the rest.
set -euo pipefail
cd "$(dirname "$0")"
mkdir -p corpus/parse_check_compile corpus/pipeline
for f in ../domains/*.dom ../tests/fixtures/*/*.dom; do
  [ -e "$f" ] || continue
  kind=$(basename "$(dirname "$f")")
  cp "$f" "corpus/parse_check_compile/${kind}-$(basename "$f")"
done
i=0
for s in '' 'porl' 'breakfast kitchen' '0123456789abcdef0123456789abcdef' \
         "$(printf '\377%.0s' $(seq 64))" "$(printf '\001\002\003\004%.0s' $(seq 32))"; do
  printf '%s' "$s" > "corpus/pipeline/seed-$i"
  i=$((i + 1))
done
echo "seeded: $(ls corpus/parse_check_compile | wc -l) parse_check_compile, $(ls corpus/pipeline | wc -l) pipeline"
