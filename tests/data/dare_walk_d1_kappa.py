#!/usr/bin/env python3
"""Generates tests/data/dare_walk_d1_kappa.json: the exact first-order condition number
kappa_K of the LQR gain (the definition of `bauv::riccati::gain_condition`) at points of
tests/data/dare_walk_d1.json. Usage: dare_walk_d1_kappa.py > dare_walk_d1_kappa.json

kappa_K = || sum_p |dK_p| ||_F / ||K||_F over the nonzero entries x_p of A_a, B_a, Q and R,
dK_p the derivative of K under x_p -> x_p (1 + t) at t = 0, from the perturbed equations
(F = A - BK, S = R + B^T P B)

    dP - F^T dP F = dQ + K^T dR K + E^T P F + F^T P E,   E = dA - dB K
    S dK = dB^T P F + B^T dP F + B^T P E - dR K

with the stabilizing P at 120 digits (Newton-Hewer from the stored 40-digit gain; next to
d1 the Stein operator's condition number reaches about 1e49). Each value is checked against
a central finite difference of K (Newton-Hewer on the perturbed data, t = 1e-40).
"""
import json
import sys

import mpmath as mp

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import dare_reference as ref  # noqa: E402

mp.mp.dps = 120


def newton(A, B, Q, R, K):
    for _ in range(60):
        F = A - B * K
        P = ref.stein(F, Q + K.T * R * K)
        S = R + (B.T * P * B)[0, 0]
        K_next = (B.T * P * A) / S
        step = max(abs(K_next[0, j] - K[0, j]) for j in range(4))
        K = K_next
        if step < mp.mpf(10) ** -105 * max(abs(K[0, j]) for j in range(4)):
            break
    F = A - B * K
    P = ref.stein(F, Q + K.T * R * K)
    return P, K


def directions(A, B, Q, R):
    n = A.rows
    dirs = []
    for i in range(n):
        for j in range(n):
            if A[i, j] != 0:
                dirs.append(("A", i, j))
            if Q[i, j] != 0:
                dirs.append(("Q", i, j))
        if B[i] != 0:
            dirs.append(("B", i, 0))
    dirs.append(("R", 0, 0))
    return dirs


def perturbed(A, B, Q, R, m, i, j, t):
    A, B, Q = A.copy(), B.copy(), Q.copy()
    if m == "A":
        A[i, j] *= 1 + t
    elif m == "B":
        B[i] *= 1 + t
    elif m == "Q":
        Q[i, j] *= 1 + t
    else:
        R = R * (1 + t)
    return A, B, Q, R


def kappa(A, B, Q, R, P, K):
    n = A.rows
    F = A - B * K
    S = R + (B.T * P * B)[0, 0]
    dks = []
    for m, i, j in directions(A, B, Q, R):
        dA = mp.zeros(n, n)
        dB = mp.zeros(n, 1)
        dQ = mp.zeros(n, n)
        dR = 0
        if m == "A":
            dA[i, j] = A[i, j]
        elif m == "B":
            dB[i] = B[i]
        elif m == "Q":
            dQ[i, j] = Q[i, j]
        else:
            dR = R
        E = dA - dB * K
        W = dQ + K.T * dR * K + E.T * P * F + F.T * P * E
        dP = ref.stein(F, W)
        dK = (dB.T * P * F + B.T * dP * F + B.T * P * E - dR * K) / S
        dks.append(dK)
    tot = mp.sqrt(sum(sum(abs(dk[0, c]) for dk in dks) ** 2 for c in range(n)))
    return tot / mp.norm(K), dks


def main():
    here = __file__.rsplit("/", 1)[0]
    with open(f"{here}/dare_walk_d1.json") as fh:
        data = json.load(fh)
    d1 = data["d1"]
    out = []
    for idx, p in enumerate(data["points"]):
        A, B = ref.augment(p["a"], p["b"])
        Q = mp.diag([mp.mpf(x) for x in p["q"]])
        R = mp.mpf(p["mu"])
        K0 = mp.matrix([[mp.mpf(x) for x in p["k"]]])
        P, K = newton(A, B, Q, R, K0)
        k, dks = kappa(A, B, Q, R, P, K)
        # Check: the largest direction's derivative by a central difference.
        big = max(range(len(dks)), key=lambda q: mp.norm(dks[q]))
        m, i, j = directions(A, B, Q, R)[big]
        t = mp.mpf(10) ** -40
        _, Kp = newton(*perturbed(A, B, Q, R, m, i, j, t), K)
        _, Km = newton(*perturbed(A, B, Q, R, m, i, j, -t), K)
        fd = (Kp - Km) / (2 * t)
        check = mp.norm(fd - dks[big]) / mp.norm(dks[big])
        assert check < mp.mpf(10) ** -20, (idx, check)
        out.append({"index": idx, "freq": p["freq"], "n_s": p["n_s"], "d_cg": p["d_cg"],
                    "offset": p["d_cg"] - d1, "kappa": mp.nstr(k, 12)})
        print(f"{idx} {p['freq']} {p['n_s']} {p['d_cg'] - d1:+.1e} kappa {mp.nstr(k, 6)} "
              f"fd check {mp.nstr(check, 3)}", file=sys.stderr, flush=True)
    json.dump({"d1": d1, "points": out}, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
