#!/usr/bin/env python3
"""Regenerate the compatibility corpus (tests/compat/) from the history.

Every distinct blob of every `.dom` file that ever stood under `domains/` or
`tests/fixtures/` in the history of REV (default `HEAD`; `--all` for every
ref) is checked with the porl of the commit where it first appeared:

    porl check FILE [--set NAME=VALUE ...]       (valid then: exit status 0)
    porl export FILE --format json [--set ...]   (valid files up to --full-limit states)

The `--set` overrides are the file's own `# --set NAME=VALUE` comment lines,
as the fixture tests read them. The first commits had no command line; there
a small probe (PROBE below, added to the scratch tree and removed again) calls
that commit's `diagnostics::compile_source`, the front end in one call then,
and writes the JSON export as the first `porl export` did.

The commits are built in history order in one scratch worktree with one
shared target directory, so every build after the first is incremental:

    BUILD/old       the scratch worktree (`git worktree add --detach`)
    BUILD/target    CARGO_TARGET_DIR of every old build
    BUILD/results   one BLOB.json per corpus file (what its commit said) and
                    BLOB.export.json (its export); kept between runs, so a
                    second run builds only commits whose results are missing

The canonical form and its SHA-256 are computed by `porl_testkit::compat`
(testkit/src/compat.rs), the same code that tests/compat.rs runs on today's
export, through `cargo run -p porl-testkit --features compat --bin
porl-compat-canon`. The script then writes
tests/compat/corpus/*.dom and tests/compat/manifest.json. The manifest's
hand-written parts (`changes`, `known_regressions`, each file's `changes`, and
the `pinned` entries, files checked by hand with the porl of a commit where
they did not stand) are kept from the manifest in place; a file new to the
corpus starts without any.

Builds run under `nice -n 10`, one at a time. docs/language.md
("Compatibility") explains the corpus and how to extend it.
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ROOTS = ("domains", "tests/fixtures")
TIMEOUT = 600  # seconds for one old command

# The probe for commits without a command line (before `porl check`). It uses
# only what those commits' library had: `diagnostics::compile_source`,
# `Compiled::new`, `valid_states`, `start_states`, `outcomes_into`, and writes
# the export in the format of the first `porl export` (next is null for a
# terminal outcome, as it was then).
PROBE = r'''
use std::io::Write;
use miette::Diagnostic;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (mode, path) = (args[1].as_str(), &args[2]);
    let mut overrides = Vec::new();
    let mut k = 3;
    while k + 1 < args.len() {
        if args[k] == "--set" {
            let (n, v) = args[k + 1].split_once('=').unwrap();
            overrides.push((n.trim().to_string(), v.trim().parse::<f64>().unwrap()));
        }
        k += 2;
    }
    let src = std::fs::read_to_string(path).unwrap();
    let model = match porl::diagnostics::compile_source("file.dom", &src, &overrides) {
        Ok(m) => m,
        Err(report) => {
            for e in report.errors() {
                let code = e.code().map(|c| c.to_string()).unwrap_or_default();
                eprintln!("{code}: {e}");
            }
            std::process::exit(1);
        }
    };
    let cm = porl::model::Compiled::new(model);
    let limit = porl::model::DEFAULT_STATE_LIMIT;
    let states = cm.valid_states(limit).unwrap();
    if mode == "check" {
        let m = &cm.model;
        println!("domain {}: ok", m.name);
        println!("variables ({})", m.vars.len());
        for v in &m.vars {
            println!("  {}  {} values", v.name, v.labels.len());
        }
        println!("actions ({})", m.actions.len());
        let names: Vec<&str> = m.actions.iter().map(|a| a.name.as_str()).collect();
        println!("  {}", names.join(" "));
        println!("valid states |S|   {}", states.len());
        return;
    }
    let mut dense = std::collections::HashMap::new();
    for (k, &s) in states.iter().enumerate() {
        dense.insert(s, k as u64);
    }
    let m = &cm.model;
    let vars: Vec<serde_json::Value> = m
        .vars
        .iter()
        .map(|v| serde_json::json!({"name": v.name, "values": v.labels}))
        .collect();
    let actions: Vec<&str> = m.actions.iter().map(|a| a.name.as_str()).collect();
    let out = std::fs::File::create(&args[args.len() - 1]).unwrap();
    let mut w = std::io::BufWriter::new(out);
    write!(w, "{{\"domain\": {}, \"variables\": {}, \"actions\": {}, \"states\": [",
        serde_json::to_string(&m.name).unwrap(),
        serde_json::to_string(&vars).unwrap(),
        serde_json::to_string(&actions).unwrap()).unwrap();
    for (k, &s) in states.iter().enumerate() {
        let sep = if k == 0 { "" } else { "," };
        write!(w, "{sep}{}", serde_json::to_string(&cm.space.values(s)).unwrap()).unwrap();
    }
    write!(w, "], \"start\": [").unwrap();
    for (k, (s, p)) in cm.start_states(limit).unwrap().iter().enumerate() {
        let sep = if k == 0 { "" } else { "," };
        write!(w, "{sep}[{}, {}]", dense[s], serde_json::to_string(p).unwrap()).unwrap();
    }
    write!(w, "], \"transitions\": [").unwrap();
    let mut buf = Vec::new();
    let mut first = true;
    for &s in &states {
        for a in 0..m.actions.len() {
            cm.outcomes_into(s, a, &mut buf);
            let outs: Vec<serde_json::Value> = buf
                .iter()
                .map(|o| {
                    let next = if o.terminal { None } else { o.next.map(|n| dense[&n]) };
                    serde_json::json!({"p": o.p, "next": next, "reward": o.reward, "terminal": o.terminal})
                })
                .collect();
            let sep = if first { "" } else { "," };
            first = false;
            write!(w, "{sep}{}", serde_json::json!({"state": dense[&s], "action": a, "outcomes": outs})).unwrap();
        }
    }
    writeln!(w, "]}}").unwrap();
}
'''


def git(*args, cwd=ROOT, text=True):
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=text).stdout


def collect(rev):
    """Every distinct blob of a `.dom` file under ROOTS, with the first commit
    (in topological order, oldest first) where it stood and its path there."""
    revs = git("rev-list", "--reverse", "--topo-order", *rev).split()
    seen = {}
    for order, commit in enumerate(revs):
        for line in git("ls-tree", "-r", commit, "--", *ROOTS).splitlines():
            meta, path = line.split("\t", 1)
            blob = meta.split()[2]
            if path.endswith(".dom") and blob not in seen:
                seen[blob] = {"blob": blob, "commit": commit, "path": path, "order": order}
    return sorted(seen.values(), key=lambda e: (e["order"], e["path"])), revs


def overrides(text):
    """`--set` arguments from the file's `# --set NAME=VALUE` lines."""
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("# --set "):
            kv = line[len("# --set "):]
            if "=" in kv:
                out += ["--set", kv.strip()]
    return out


def run(cmd, cwd=None):
    t = time.time()
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT)
        return p.returncode, p.stdout, p.stderr, time.time() - t
    except subprocess.TimeoutExpired:
        return None, "", f"timed out after {TIMEOUT} s", time.time() - t


STATES = re.compile(r"valid states \|S\|\s+([0-9,]+)")


def summary_of(check_stdout):
    """Variables (name, number of values), actions and the number of valid
    states, as `porl check` (or the probe) prints them."""
    lines = check_stdout.splitlines()
    out = {"variables": [], "actions": [], "states": None}
    section = None
    for line in lines:
        if line.startswith("variables ("):
            section = "v"
            continue
        if line.startswith("actions ("):
            section = "a"
            continue
        m = STATES.search(line)
        if m:
            out["states"] = int(m.group(1).replace(",", ""))
            section = None
            continue
        if not line.startswith("  ") or not line.strip():
            section = None if not line.strip() else section
            continue
        if section == "v":
            m = re.match(r"\s+(\S+)\s+(\d+) values", line)
            if m:
                out["variables"].append([m.group(1), int(m.group(2))])
        elif section == "a":
            out["actions"] += line.split()
    return out


def build(tree, target, log):
    """`cargo build` of the porl binary (or of the probe) in `tree`."""
    has_cli = (tree / "src/cmd/check.rs").exists()
    probe = tree / "src/bin/compat_probe.rs"
    if not has_cli:
        probe.parent.mkdir(exist_ok=True)
        probe.write_text(PROBE)
    env = dict(os.environ, CARGO_TARGET_DIR=str(target))
    bin_name = "porl" if has_cli else "compat_probe"
    t = time.time()
    with open(log, "a") as f:
        p = subprocess.run(
            ["nice", "-n", "10", "cargo", "build", "--bin", bin_name],
            cwd=tree, env=env, stdout=f, stderr=subprocess.STDOUT)
    took = time.time() - t
    exe = target / "debug" / bin_name
    if p.returncode != 0:
        raise SystemExit(f"build failed in {tree}, see {log}")
    # Keep this commit's binary: the next checkout overwrites the target.
    return exe, has_cli, took


def check_group(commit, entries, args, timings):
    build_dir = Path(args.build_dir)
    tree, target, results = build_dir / "old", build_dir / "target", build_dir / "results"
    if not tree.exists():
        git("worktree", "add", "--detach", str(tree), commit)
    else:
        git("checkout", "--detach", "-f", commit, cwd=tree)
        git("clean", "-fdq", "src", cwd=tree)
    log = build_dir / "build.log"
    with open(log, "a") as f:
        f.write(f"\n==== {commit}\n")
    exe, has_cli, took = build(tree, target, log)
    timings.append({"commit": commit, "build_seconds": round(took, 1), "files": len(entries)})
    print(f"{commit[:7]}: built in {took:.0f} s ({'porl' if has_cli else 'probe'}), "
          f"{len(entries)} files", flush=True)
    files = build_dir / "files"
    for e in entries:
        text = git("cat-file", "blob", e["blob"])
        d = files / e["blob"]
        d.mkdir(parents=True, exist_ok=True)
        f = d / Path(e["path"]).name
        f.write_text(text)
        sets = overrides(text)
        cmd = [str(exe), "check", str(f), *sets]
        rc, out, err, secs = run(cmd)
        res = {"blob": e["blob"], "commit": commit, "path": e["path"], "cli": has_cli,
               "check_rc": rc, "check_stdout": out, "check_stderr": err,
               "check_seconds": round(secs, 2), "export": None}
        if rc == 0:
            res["summary"] = summary_of(out)
            n = res["summary"]["states"]
            if n is not None and n <= args.full_limit:
                exp = results / f"{e['blob']}.export.json"
                if has_cli:
                    cmd = [str(exe), "export", str(f), "--format", "json", *sets, "-o", str(exp)]
                else:
                    cmd = [str(exe), "export", str(f), *sets, str(exp)]
                xrc, _, xerr, _ = run(cmd)
                if xrc == 0:
                    res["export"] = exp.name
                else:
                    res["export_error"] = xerr
        (results / f"{e['blob']}.json").write_text(json.dumps(res, indent=1))
        print(f"  {e['path']}: {'valid' if rc == 0 else 'invalid' if rc else 'timeout'}"
              f"{' + export' if res['export'] else ''}", flush=True)


def canonical_hashes(build_dir, entries):
    """SHA-256 of each result's canonical form, from porl_testkit::compat."""
    results = Path(build_dir) / "results"
    paths = [str(results / f"{e['blob']}.json") for e in entries]
    listing = Path(build_dir) / "canon-input.txt"
    listing.write_text("\n".join(paths) + "\n")
    out = subprocess.run(
        ["nice", "-n", "10", "cargo", "run", "-q", "-p", "porl-testkit", "--features", "compat",
         "--bin", "porl-compat-canon", "--", str(listing)],
        cwd=ROOT, check=True, capture_output=True, text=True).stdout
    hashes = {}
    for line in out.splitlines():
        blob, kind, digest = line.split()
        hashes[blob] = (kind, digest)
    return hashes


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", default="HEAD",
                    help="the revision whose history is walked (default HEAD)")
    ap.add_argument("--all", action="store_true",
                    help="walk every ref (`git log --all`), not only REV's history")
    ap.add_argument("--build-dir", default="/work/compat-build")
    ap.add_argument("--full-limit", type=int, default=100_000,
                    help="export files with at most this many valid states; record only "
                         "the check summary of larger ones")
    ap.add_argument("--no-build", action="store_true",
                    help="only write the corpus and manifest from the results at hand")
    ap.add_argument("--no-manifest", action="store_true",
                    help="only build and check; leave tests/compat/ as it is")
    args = ap.parse_args()

    entries, revs = collect(["--all"] if args.all else [args.rev])
    build_dir = Path(args.build_dir)
    (build_dir / "results").mkdir(parents=True, exist_ok=True)
    groups = {}
    for e in entries:
        groups.setdefault(e["commit"], []).append(e)
    missing = [c for c in groups
               if any(not (build_dir / "results" / f"{e['blob']}.json").exists() for e in groups[c])]
    print(f"{len(revs)} commits, {len(entries)} distinct files first seen at {len(groups)} commits; "
          f"{len(missing)} to build", flush=True)
    timings = []
    if not args.no_build:
        order = {c: i for i, c in enumerate(revs)}
        t = time.time()
        for commit in sorted(missing, key=order.get):
            check_group(commit, groups[commit], args, timings)
        (build_dir / "timings.json").write_text(json.dumps(
            {"total_seconds": round(time.time() - t, 1), "builds": timings}, indent=1))
    if not args.no_manifest:
        write_manifest(entries, build_dir, args)


def write_manifest(entries, build_dir, args):
    compat = ROOT / "tests" / "compat"
    corpus = compat / "corpus"
    manifest_path = compat / "manifest.json"
    old = json.loads(manifest_path.read_text()) if manifest_path.exists() else {}
    old_files = {f["blob"]: f for f in old.get("files", [])}
    # Entries checked by hand with the porl of a commit where the file did
    # not stand (`pinned`): kept as written, in place of the history's.
    pinned = {f["blob"]: f for f in old.get("files", []) if f.get("pinned")}
    hashes = canonical_hashes(build_dir, entries)
    if corpus.exists():
        shutil.rmtree(corpus)
    corpus.mkdir(parents=True)
    files = []
    for p in pinned.values():
        (corpus / p["file"]).write_text(git("cat-file", "blob", p["blob"]))
        files.append(p)
    for e in entries:
        if e["blob"] in pinned:
            continue
        res = json.loads((build_dir / "results" / f"{e['blob']}.json").read_text())
        name = f"{e['commit'][:7]}-{e['path'].replace('/', '_')}"
        (corpus / name).write_text(git("cat-file", "blob", e["blob"]))
        entry = {
            "file": name,
            "path": e["path"],
            "blob": e["blob"],
            "commit": e["commit"],
            "valid": res["check_rc"] == 0,
        }
        if res["check_rc"] is None:
            raise SystemExit(f"{e['path']} at {e['commit'][:7]}: check timed out")
        if entry["valid"]:
            kind, digest = hashes[e["blob"]]
            entry["states"] = res["summary"]["states"]
            entry["canonical"] = kind
            entry["sha256"] = digest
        kept = old_files.get(e["blob"], {})
        if kept.get("changes"):
            entry["changes"] = kept["changes"]
        files.append(entry)
    manifest = {
        "about": old.get("about", "The compatibility corpus: docs/language.md, \"Compatibility\"."),
        "changes": old.get("changes", []),
        "known_regressions": old.get("known_regressions", []),
        "files": files,
    }
    manifest_path.write_text(json.dumps(manifest, indent=1, ensure_ascii=False) + "\n")
    valid = sum(f["valid"] for f in files)
    print(f"wrote {len(files)} files ({valid} valid then) and {manifest_path.relative_to(ROOT)}")


if __name__ == "__main__":
    sys.exit(main())
