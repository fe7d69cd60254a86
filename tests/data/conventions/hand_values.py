#!/usr/bin/env python3
"""Numbers that pin the mechanism's conventions (docs/model.md §1), computed here from the written
conventions alone, with no delta-sim code: tests/conventions_test.cpp hard-codes what this prints.
A mirrored arm (u_i = (0, -sin phi, cos phi)), a flipped joint axis or another branch changes them.

    python3 tests/data/conventions/hand_values.py
"""
import math

rb, rp, R, L = 0.10, 0.04, 0.12, 0.24351          # default geometry [m]
phi = [0.0, 120.0, 240.0]                         # arm angles [deg], from +z toward +y
g = 9.81
m_m, m_lp, m_sp, m_d = 0.10, 0.03, 0.01, 0.15     # default masses [kg]


def u(i):   # radial direction of arm i
    p = math.radians(phi[i])
    return (0.0, math.sin(p), math.cos(p))


def add(a, b, s=1.0):
    return tuple(x + s * y for x, y in zip(a, b))


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def tip(i, th):     # B_i = r_b u_i + R (cos th u_i + sin th e_x)
    ui = u(i)
    return (R * math.sin(th), (rb + R * math.cos(th)) * ui[1], (rb + R * math.cos(th)) * ui[2])


def ik(P):          # |P + (r_p - r_b) u_i - R d_i(th)| = L, the branch through th = 0 at home
    out = []
    for i in range(3):
        q = add(P, u(i), rp - rb)
        a, b = dot(q, u(i)), q[0]                 # q.d(th) = a cos th + b sin th
        k = (dot(q, q) + R * R - L * L) / (2 * R)
        base, spread = math.atan2(b, a), math.acos(k / math.hypot(a, b))
        out.append(min((base + spread, base - spread), key=abs))
    return out


def fk(th, guess=(0.16, 0.0, 0.0)):   # Newton on |P + r_p u_i - B_i|^2 = L^2 from the x > 0 side
    P = list(guess)
    for _ in range(60):
        F, Jm = [], []
        for i in range(3):
            r = add(add(P, u(i), rp), tip(i, th[i]), -1.0)
            F.append(dot(r, r) - L * L)
            Jm.append([2 * c for c in r])
        det = (Jm[0][0] * (Jm[1][1] * Jm[2][2] - Jm[1][2] * Jm[2][1]) - Jm[0][1] * (Jm[1][0] * Jm[2][2] - Jm[1][2] * Jm[2][0])
               + Jm[0][2] * (Jm[1][0] * Jm[2][1] - Jm[1][1] * Jm[2][0]))
        def solve_col(c):   # Cramer's rule
            M = [row[:] for row in Jm]
            for r_ in range(3):
                M[r_][c] = F[r_]
            return (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
                    + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det
        step = [solve_col(c) for c in range(3)]
        P = [p - s for p, s in zip(P, step)]
    return P


def potential(th):  # rigid bodies: platform, half-ring centroids, long rods at their middles, short rods
    P = fk(th)
    rc = 2 * R / (math.pi + 2)
    V = m_m * P[2]
    for i in range(3):
        B = tip(i, th[i])
        C = add(P, u(i), rp)
        n = (math.cos(th[i]), -math.sin(th[i]) * u(i)[1], -math.sin(th[i]) * u(i)[2])  # n = cos th e_x - sin th u
        D = add(add((0, 0, 0), u(i), rb), n, -rc)
        V += m_d * D[2] + 2 * m_lp * (B[2] + C[2]) / 2 + m_sp * B[2] + m_sp * C[2]
    return g * V


if __name__ == "__main__":
    P0 = (0.2, 0.08, 0.0)   # the paper's Eq. 26 at t = 0
    print("IK(0.2, 0.08, 0) [deg]:", ["%.12f" % math.degrees(t) for t in ik(P0)])
    th = (0.3, -0.2, 0.1)
    print("FK(0.3, -0.2, 0.1) [m]:", ["%.12f" % p for p in fk(th)])
    h = 1e-6
    G = []
    for j in range(3):
        a = list(th); b = list(th)
        a[j] += h; b[j] -= h
        G.append((potential(a) - potential(b)) / (2 * h))
    print("rigid G(0.3, -0.2, 0.1) [N*m]:", ["%.9f" % x for x in G])
