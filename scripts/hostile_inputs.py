#!/usr/bin/env python3
"""Writes the hostile inputs of docs/benchmarks.md ("Hostile inputs, round
three") into a directory, one `.dom` file each.

    python3 scripts/hostile_inputs.py /tmp/hostile
    for f in /tmp/hostile/*.dom; do
      /usr/bin/time -f "%e s %M KB" prlimit --as=4294967296 \
        timeout 120 target/release/porl compile "$f" >/dev/null
    done
"""
import pathlib
import sys

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "hostile")
out.mkdir(parents=True, exist_ok=True)


def write(name, text):
    (out / f"{name}.dom").write_text(text)


XY = "var x : 0..255\nvar y : 0..255\n"
START_XY = "reward -1 per step\nstart x = 0 & y = 0\n"

# 300 comparisons between variables of 65,536 cases each.
acts = "".join(f"action a{i} when b < c -> b := {i % 2}\n" for i in range(300))
write("compare300", f"domain compare300\nvar b : 0..1\nvar c : 0..32767\n{acts}"
      "action done when b = 1 -> terminate\nstart b = 0 & c = 0\n")
# A guard of 1,000 alternatives that none of 65,536 cases resolves.
guard = " | ".join(f"z = {2 * k}" for k in range(1000))
write("expand", f"domain expand\n{XY}var z : 0..1999\naction a when {guard} -> x := (x + y) % 256\n"
      "action done when x = 255 -> terminate\nstart x = 0 & y = 0 & z = 0\n")
# Forty `else` lines.
elses = "".join(f"  when x = {k} -> x := {k + 1}\n" for k in range(3)) + "  else -> stay\n" * 40
write("else40", f"domain else40\n{XY}action a\n{elses}action done when x = 255 -> terminate\n{START_XY}")
# 5,000 `into` rules on a 1000x1000 grid.
rules = "".join(f"  into {{({i % 1000}, {i // 1000})}} -> blocked\n" for i in range(5000))
write("into5000", f"domain into5000\ngrid g 1000 x 1000\nvar agent : g\nmove agent : north south east west\n"
      f"{rules}action leave when agent = (999, 999) -> terminate\nreward -1 per step\nstart agent = (0, 0)\n")
# A copy between two variables of 65,536 values.
write("copy", "domain copy\nvar p : 0..65535\nvar q : 0..65535\naction c -> p := q\n"
      "action d -> q := (q + 1) % 65536\naction done when p = 65535 -> terminate\n"
      "reward -1 per step\nstart p = 0 & q = 0\n")
# 20,000 consts beside one assignment of 65,536 cases.
consts = "".join(f"const c{i} = {i}\n" for i in range(20000))
write("consts", f"domain consts\n{consts}var x : 0..65535\naction dec -> x := x - 1\n"
      "action done when x = 0 -> terminate\nreward -1 per step\nstart x = 65535\n")
# 31 actions of 65,536 cases each, 131,072 states.
acts = "".join(f"action a{i} -> x := x - {i % 7}\n" for i in range(31))
write("acts31", f"domain acts31\nvar x : 0..65535\nvar b : 0..1\n{acts}"
      "action done when x = 0 -> terminate\nreward -1 per step\nstart x = 65535 & b = 0\n")
# Two 700x700 grids.
write("grids700", "domain grids700\ngrid g 700 x 700\ngrid h 700 x 700\nvar a : g\nvar b : h\n"
      "move a, b : north south east west\n"
      "action leave when a = (699, 699) & b = (699, 699) -> terminate\n"
      "reward -1 per step\nstart a = (0, 0) & b = (0, 0)\n")
# A 20,000,000-state chain with 100 actions.
acts = "".join(f"action t{i} when y = {i % 20} -> y := {(i + 1) % 20}\n" for i in range(96))
write("chain", f"domain chain\ngrid g 1000 x 1000\nvar p : g\nvar y : 0..19\n"
      f"move p : north south east west\n{acts}goal when p = (999, 999)\n"
      "reward -1 per step\nstart p = (0, 0) & y = 0\n")
# Three variables of 10^6 values and a pinned start.
write("three", "domain three\nvar a : 0..999999\nvar b : 0..999999\nvar c : 0..999999\n"
      "action sa -> a := 0\naction sb -> b := 0\naction sc -> c := 0\n"
      "goal when a = 1 & b = 1 & c = 1\nreward -1 per step\nstart a = 5 & b = 5 & c = 5\n")
# Ten variables of ten values, 10^10 states, with overlapping guards.
vars10 = "".join(f"var v{i} : 0..9\n" for i in range(10))
write("overlap1e10", f"domain overlap\n{vars10}action a -> v0 := (v0 + 1) % 10\n"
      "action b\n  when v3 > 4 -> v4 := 0\n  when v5 = 7 -> v4 := 1\ngoal when v0 = 9 & v9 = 9\n")
# 16 MB of statements for `porl fmt`.
lines = "".join(f"const k{i} = {i}\n" for i in range(800000))
write("fmt16mb", f"domain fmtbig\n{lines}var x : 0..3\naction done when x = 3 -> terminate\n"
      "action inc -> x := x + 1\nstart x = 0\n")
