#!/usr/bin/env python3
"""High-precision stabilizing DARE solutions for the LQR design of `bauv`.

Reads JSON lines {"name", "a" (3x3 A_d), "b" (B_d), "q" (4), "mu", "k0" (optional, a stabilizing
gain)} on standard input, the model exactly as `bauv analyze --json` prints it (shortest
round-trip decimals, so the doubles are exact), and writes JSON lines with the gain K of
the integral-augmented design at 60 digits (as decimal strings), its closed-loop spectral
radius and the size of the last Newton step. Newton-Hewer iteration in mpmath from the
given gain, or from the stable eigenvectors of the symplectic matrix; needs only mpmath.
"""
import json
import sys

import mpmath as mp

mp.mp.dps = 60


def augment(a, b):
    A = mp.zeros(4, 4)
    for i in range(3):
        for j in range(3):
            A[i, j] = mp.mpf(a[i][j])
    A[3, 2] = -1
    A[3, 3] = 1
    B = mp.matrix([mp.mpf(b[0]), mp.mpf(b[1]), mp.mpf(b[2]), 0])
    return A, B


def stein(F, W):
    """X with F^T X F - X + W = 0 (Kronecker form)."""
    n = F.rows
    M = mp.zeros(n * n, n * n)
    rhs = mp.zeros(n * n, 1)
    for i in range(n):
        for j in range(n):
            r = i + n * j
            rhs[r] = W[i, j]
            for k in range(n):
                for l in range(n):
                    c = k + n * l
                    M[r, c] = (1 if r == c else 0) - F[k, i] * F[l, j]
    x = mp.lu_solve(M, rhs)
    X = mp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            X[i, j] = x[i + n * j]
    return (X + X.T) / 2


def schur_start(A, B, Q, R):
    """The stabilizing gain from the stable eigenvectors of the symplectic matrix
    [[A + G A^-T Q, -G A^-T], [-A^-T Q, A^-T]], G = B R^-1 B^T (A invertible here)."""
    n = A.rows
    Ait = (A.T) ** -1
    G = B * B.T / R
    Z = mp.zeros(2 * n, 2 * n)
    blocks = [[A + G * Ait * Q, -G * Ait], [-Ait * Q, Ait]]
    for bi in range(2):
        for bj in range(2):
            for i in range(n):
                for j in range(n):
                    Z[bi * n + i, bj * n + j] = blocks[bi][bj][i, j]
    E, V = mp.eig(Z)
    idx = sorted(range(2 * n), key=lambda i: abs(E[i]))[:n]
    X1 = mp.matrix(n, n)
    X2 = mp.matrix(n, n)
    for c, i in enumerate(idx):
        for r in range(n):
            X1[r, c] = V[r, i]
            X2[r, c] = V[n + r, i]
    P = X2 * X1 ** -1
    P = mp.matrix([[mp.re(P[i, j]) for j in range(n)] for i in range(n)])
    P = (P + P.T) / 2
    S = R + (B.T * P * B)[0, 0]
    return (B.T * P * A) / S


def solve(a, b, q, mu, k0=None):
    A, B = augment(a, b)
    Q = mp.diag([mp.mpf(x) for x in q])
    R = mp.mpf(mu)
    if k0 is None:
        K = schur_start(A, B, Q, R)
    else:
        K = mp.matrix([[mp.mpf(x) for x in k0]])
    step = None
    for _ in range(40):
        F = A - B * K
        P = stein(F, Q + K.T * R * K)
        S = R + (B.T * P * B)[0, 0]
        K_next = (B.T * P * A) / S
        step = max(abs(K_next[0, j] - K[0, j]) for j in range(4))
        K = K_next
        size = max(abs(K[0, j]) for j in range(4))
        if step < mp.mpf(10) ** -45 * size:
            break
    F = A - B * K
    rho = max(abs(e) for e in mp.eig(F)[0])
    return K, rho, step


def main():
    for line in sys.stdin:
        if not line.strip():
            continue
        case = json.loads(line)
        K, rho, step = solve(case["a"], case["b"], case["q"], case["mu"], case.get("k0"))
        out = {
            "name": case["name"],
            "k": [mp.nstr(K[0, j], 60) for j in range(4)],
            "rho": mp.nstr(rho, 30),
            "last_step": mp.nstr(step, 5),
        }
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
