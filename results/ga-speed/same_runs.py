"""The paper's GA from one tree copy: a digest of every run's history and final members, and its time.

    PYTHONPATH=COPY python results/ga-speed/same_runs.py COPY > COPY.json
    python results/ga-speed/same_runs.py --compare OLD.json NEW.json [NEWER.json ...]

Run from two (or more) copies of the tree, each with its own compiled core, one after the
other; --compare prints, per run, whether the histories, final members and best agree across
the copies and each copy's fastest of three (n = 30) or one (n = 100) evolve, in ms.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time


def runs(copy: str) -> dict:
    from mintet import _core
    from mintet.ga import GAConfig
    from mintet.points import sphere
    from mintet.problem import prepare

    sys.path.insert(0, copy + "/tests/bench")
    from bench_ga import populations

    out = {}
    for n in (30, 100):
        for seed in range(3):
            for init, mut in (("rp", "random"), ("rp", "ranking"), ("op", "random"), ("pulling", "random")):
                pr = prepare(sphere(n, seed))
                cfg = GAConfig(init=init, mutation=mut).resolved(n)
                times = []
                for _ in range(3 if n == 30 else 1):
                    _, pop = populations(pr, cfg, seed)
                    rows: list = []
                    t0 = time.perf_counter()
                    _core.GA(cfg.params()).evolve(pop, callback=rows.append)
                    times.append(time.perf_counter() - t0)
                history = hashlib.sha1(json.dumps(rows, sort_keys=True).encode()).hexdigest()[:12]
                members = hashlib.sha1(json.dumps([m.tet_array().tolist() for m in pop.members]).encode()).hexdigest()[:12]
                out[f"{n}/{seed}/{init}/{mut}"] = (history, members, pop.best_ever.internal_edges, min(times))
    return out


def compare(paths: list[str]) -> None:
    data = [json.load(open(p)) for p in paths]
    print(f"{'run':28s} {'same':>5s} " + " ".join(f"{p.rsplit('/', 1)[-1]:>14s}" for p in paths))
    for k in data[0]:
        same = all(d[k][:3] == data[0][k][:3] for d in data)
        print(f"{k:28s} {'yes' if same else 'NO':>5s} " + " ".join(f"{d[k][3] * 1e3:11.1f} ms" for d in data))


if __name__ == "__main__":
    if sys.argv[1] == "--compare":
        compare(sys.argv[2:])
    else:
        print(json.dumps(runs(sys.argv[1])))
