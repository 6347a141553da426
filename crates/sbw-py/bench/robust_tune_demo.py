"""Robust vs nominal gains on examples/sweep/population.toml (issue 19 note).

    python crates/sbw-py/bench/robust_tune_demo.py [torque|position] PM BW [OUT.json]
"""
import json
import sys
import time

import sbw

ctrl = sys.argv[1] if len(sys.argv) > 1 else "torque"
pm = float(sys.argv[2]) if len(sys.argv) > 2 else 30.0
bw = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
t = time.perf_counter()
r = sbw.robust_tune("examples/sweep/population.toml", ctrl, pm, bw, 0.99, "d1", n_train=128, n_verify=1024)
el = time.perf_counter() - t
res = {k: v for k, v in r.items() if k not in ("params", "candidates")}
res["elapsed_s"] = el
print(json.dumps(res, indent=1, default=str))
print(r["candidates"].sort_values("score", ascending=False).head(8).to_string())
if len(sys.argv) > 4:
    with open(sys.argv[4], "w") as f:
        json.dump(res, f, indent=1, default=str)
