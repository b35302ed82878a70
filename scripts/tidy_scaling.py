#!/usr/bin/env python3
"""Measure `porl compile` and `porl solve --episodes 1000` on tidy K = 3..8
and plot the result as docs/tidy_scaling.svg.

Usage: scripts/tidy_scaling.py [PORL] [--runs N]

PORL is the release binary (default target/release/porl). For each K it
generates the domain with `porl generate tidy K`, runs each command N times
(default 3) under /usr/bin/time -v, and keeps the median wall time and the
median peak RSS. It prints a Markdown table (for docs/benchmarks.md) and
writes the SVG: wall time and peak RSS against K, beside the flat state
count, all on log scales. Needs only the Python standard library and GNU
time.
"""

import math
import os
import re
import statistics
import subprocess
import sys
import tempfile

KS = range(3, 9)


def run(cmd):
    """Wall seconds, peak RSS in MiB and stdout of one run."""
    p = subprocess.run(
        ["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True, check=True
    )
    wall = re.search(r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+):([\d.]+)", p.stderr)
    h, m, s = wall.groups()
    secs = int(h or 0) * 3600 + int(m) * 60 + float(s)
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    return secs, rss / 1024, p.stdout


def field(out, key):
    for line in out.splitlines():
        if line.strip().startswith(key):
            return line.strip()[len(key):].strip()
    return ""


def measure(porl, runs):
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for k in KS:
            path = os.path.join(d, f"tidy_{k}.dom")
            with open(path, "w") as f:
                f.write(subprocess.run([porl, "generate", "tidy", str(k)], capture_output=True, text=True, check=True).stdout)
            row = {"k": k}
            for name, cmd in [
                ("compile", [porl, "compile", path]),
                ("solve", [porl, "solve", path, "--episodes", "1000"]),
            ]:
                rs = [run(cmd) for _ in range(runs)]
                row[name + "_secs"] = statistics.median(r[0] for r in rs)
                row[name + "_rss"] = statistics.median(r[1] for r in rs)
                row[name + "_out"] = rs[0][2]
            out = row["compile_out"]
            check = subprocess.run([porl, "check", path], capture_output=True, text=True, check=True).stdout
            row["states"] = int(field(check, "valid states |S|").replace(",", ""))
            row["entries"] = int(re.search(r"^\s*total\s+(\d+)", out, re.M).group(1))
            rows.append(row)
            print(f"K={k} done", file=sys.stderr)
    return rows


def svg(rows, path):
    w, h, left, right, top, bottom = 720, 420, 70, 170, 30, 50
    series = [
        ("compile wall (s)", [r["compile_secs"] for r in rows], "#1f77b4"),
        ("solve wall (s)", [r["solve_secs"] for r in rows], "#d62728"),
        ("solve peak RSS (MiB)", [r["solve_rss"] for r in rows], "#2ca02c"),
        ("table entries", [r["entries"] for r in rows], "#9467bd"),
        ("flat states", [r["states"] for r in rows], "#7f7f7f"),
    ]
    ys = [v for _, vs, _ in series for v in vs if v > 0]
    lo, hi = math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys)))
    ks = [r["k"] for r in rows]
    x = lambda k: left + (k - ks[0]) / max(1, ks[-1] - ks[0]) * (w - left - right)
    y = lambda v: top + (hi - math.log10(v)) / (hi - lo) * (h - top - bottom)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{left}" y="18" font-size="14">tidy K: porl compile and solve (log scale)</text>']
    for e in range(lo, hi + 1):
        yy = y(10 ** e)
        out.append(f'<line x1="{left}" y1="{yy:.1f}" x2="{w - right}" y2="{yy:.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{left - 6}" y="{yy + 4:.1f}" text-anchor="end">1e{e}</text>')
    for k in ks:
        out.append(f'<text x="{x(k):.1f}" y="{h - bottom + 18}" text-anchor="middle">{k}</text>')
    out.append(f'<text x="{(left + w - right) / 2:.1f}" y="{h - 12}" text-anchor="middle">objects K</text>')
    for i, (name, vs, color) in enumerate(series):
        pts = " ".join(f"{x(k):.1f},{y(v):.1f}" for k, v in zip(ks, vs) if v > 0)
        out.append(f'<polyline points="{pts}" fill="none" stroke="{color}" stroke-width="2"/>')
        for k, v in zip(ks, vs):
            if v > 0:
                out.append(f'<circle cx="{x(k):.1f}" cy="{y(v):.1f}" r="3" fill="{color}"/>')
        ly = top + 20 + 20 * i
        out.append(f'<line x1="{w - right + 10}" y1="{ly}" x2="{w - right + 30}" y2="{ly}" stroke="{color}" stroke-width="2"/>')
        out.append(f'<text x="{w - right + 35}" y="{ly + 4}">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    args = sys.argv[1:]
    runs = 3
    if "--runs" in args:
        i = args.index("--runs")
        runs = int(args[i + 1])
        del args[i:i + 2]
    porl = args[0] if args else "target/release/porl"
    rows = measure(porl, runs)
    print("| K | flat states | table entries | compile wall | compile peak RSS | solve --episodes 1000 wall | solve peak RSS |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['k']} | {r['states']:.3g} | {r['entries']:,} | {r['compile_secs']:.2f} s | {r['compile_rss']:.0f} MiB | {r['solve_secs']:.2f} s | {r['solve_rss']:.0f} MiB |")
    svg(rows, "docs/tidy_scaling.svg")


if __name__ == "__main__":
    main()
