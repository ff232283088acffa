#!/usr/bin/env python3
"""Generates tests/data/dare_walk_d1.json: the LQR gain at 60 digits along walks through
d1 = 0.41793456070968421 m (where a zero of G(z) crosses z = 1) from both sides, for
several (f, n_s, weights). Usage: dare_walk_d1.py path/to/bauv > dare_walk_d1.json

The discrete model (A_d, B_d) of each point is taken from `bauv analyze --json` (exact
doubles) and stored with the reference, so the test checks the DARE on these very matrices.
Newton-Hewer starts from the stable eigenvectors of the symplectic matrix (60 digits), so
the reference does not depend on bauv's own gain.
"""
import json
import subprocess
import sys

import mpmath as mp

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import dare_reference as ref  # noqa: E402

D1 = 0.41793456070968421
CONFIGS = [
    {"freq": 8.0, "ns": 4, "q": [1000.0, 1000.0, 1000.0, 1000.0], "mu": 1.5},
    {"freq": 2.0, "ns": 1, "q": [0.01, 5.0, 300.0, 2000.0], "mu": 0.07},
    {"freq": 6.0, "ns": 2, "q": [1.0, 10.0, 100.0, 1.0], "mu": 10.0},
    {"freq": 12.0, "ns": 8, "q": [1000.0, 1000.0, 1000.0, 1000.0], "mu": 1.5},
]
OFFSETS = [m * 10.0 ** -k for k in range(2, 10) for m in (3.0, 1.0)]


def analyze(bauv, c, d):
    args = [bauv, "analyze", "--json", "--freq", repr(c["freq"]), "--dcg", repr(d),
            "--ns", str(c["ns"]), "--q", ",".join(repr(x) for x in c["q"]), "--mu", repr(c["mu"])]
    return json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)


def main():
    bauv = sys.argv[1]
    points = []
    for c in CONFIGS:
        for side in (1.0, -1.0):
            for off in OFFSETS:
                d = D1 - side * off  # side +1: d below d1, the z > 1 side
                j = analyze(bauv, c, d)
                a, b = j["discrete"]["a"], j["discrete"]["b"]
                K, rho, step = ref.solve(a, b, c["q"], c["mu"])
                if not rho < 1:
                    print(f"no stabilizing solution at {c} d {d!r}", file=sys.stderr)
                    continue
                zmax = max((z["modulus"] for z in j["zeros"] if z["re"] > 0), default=None)
                points.append({
                    "freq": c["freq"], "n_s": c["ns"], "q": c["q"], "mu": c["mu"],
                    "d_cg": d, "a": a, "b": b,
                    "k": [mp.nstr(K[0, i], 40) for i in range(4)],
                    "rho": mp.nstr(rho, 30), "zero": zmax,
                })
                print(f"{c['freq']} {c['ns']} d1-{side*off:+.1e} rho {mp.nstr(rho, 12)} "
                      f"bauv {j['lqr']['status']}", file=sys.stderr, flush=True)
    json.dump({"d1": D1, "points": points}, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
