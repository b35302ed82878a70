#!/usr/bin/env python3
"""Check that a porl npz export holds exactly its JSON export.

    npz_check.py FILE.npz FILE.json

Reads both (the npz with numpy alone), compares every field and outcome, and
prints one line of what it compared; fails on the first difference.
"""

import json, sys, numpy as np
npz = np.load(sys.argv[1])
flat = json.load(open(sys.argv[2]))
meta = json.loads(npz["meta.json"])
assert meta["domain"] == flat["domain"] and meta["actions"] == flat["actions"]
assert meta["variables"] == flat["variables"]
assert npz["states"].tolist() == flat["states"], "states"
assert [[int(s), float(p)] for s, p in zip(npz["start_state"], npz["start_p"])] == flat["start"]
A = len(flat["actions"]); off = npz["offsets"]; nxt = npz["next"]; kind = npz["kind"]
for i, t in enumerate(flat["transitions"]):
    assert i == t["state"] * A + t["action"]
    got = [{"p": float(npz["kind_p"][k]), "next": None if n == meta["null_next"] else int(n),
            "reward": float(npz["kind_reward"][k]), "terminal": bool(npz["kind_terminal"][k])}
           for n, k in zip(nxt[off[i]:off[i+1]], kind[off[i]:off[i+1]])]
    assert got == t["outcomes"], (i, got, t["outcomes"])
dtypes = {k: str(npz[k].dtype) for k in npz.files if k != "meta.json"}
print("npz == json:", len(flat["states"]), "states,", len(flat["transitions"]), "pairs,", len(nxt), "outcomes;", dtypes)
