#!/usr/bin/env bash
# Wall time and peak memory (max RSS) of `porl compile` on the n-room family,
# n = 1, 2, 4, ..., MAX_N, the median of RUNS runs each.
#
#   cargo build --release && scripts/bench_rooms.sh [MAX_N] [RUNS]
#
# Needs bash 5 (EPOCHREALTIME), GNU time (/usr/bin/time) and bc. Wall time
# includes process start and writing the text output. Prints a Markdown table.
set -euo pipefail
MAX_N=${1:-1024}
RUNS=${2:-5}
PORL=${PORL:-target/release/porl}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }

echo "| n | states | wall time (ms, median of $RUNS) | max RSS (MiB, median) |"
echo "|---:|---:|---:|---:|"
n=1
while [ "$n" -le "$MAX_N" ]; do
  "$PORL" generate rooms "$n" -o "$dir/rooms_$n.dom"
  : > "$dir/wall"; : > "$dir/rss"
  for _ in $(seq "$RUNS"); do
    t0=$EPOCHREALTIME
    /usr/bin/time -f "%M" -o "$dir/t" "$PORL" compile "$dir/rooms_$n.dom" -o "$dir/out.txt" 2>/dev/null
    t1=$EPOCHREALTIME
    echo "($t1 - $t0) * 1000" | bc -l >> "$dir/wall"
    cat "$dir/t" >> "$dir/rss"
  done
  w=$(median < "$dir/wall"); r=$(median < "$dir/rss")
  printf '| %d | %d | %.1f | %.1f |\n' "$n" $((25 * n)) "$w" "$(echo "$r / 1024" | bc -l)"
  n=$((n * 2))
done
