#!/usr/bin/env python3
"""High-precision reference values for tetvis_render::optics (the homogeneous φ1 and the
linear-extinction Ψ of Williams, Max and Stein, IEEE TVCG 1998).

Writes fixtures/render/optics_reference.txt: whitespace-separated rows, 20 significant digits,
every value computed with mpmath at 40 decimal digits.

  phi1 x phi1(x) exp(-x)
      phi1(x) = -expm1(-x)/x, over x = tau*rho*l from 1e-12 to 1e4.
  psi a b Psi OneMinusPsi PsiMinusZeta
      Psi = int_0^1 exp(-(a u + b u^2)) du, 1 - Psi and Psi - zeta with zeta = exp(-(a+b)),
      each integrated directly (tanh-sinh quadrature of the integrand, not of the difference of
      two integrals), and Psi cross-checked against the erfcx / Dawson closed forms at 60 digits.
      Rows cover a in {0, 1e-12 .. 1e4} and b in {0, +-1e-14 .. +-1e4} with a + 2b >= 0
      (both extinctions >= 0), plus stress points (cancellation, the b -> 0 series, erfcx / Dawson overflow).

Run: python3 scripts/optics_reference.py  (about a minute; needs mpmath 1.3).
"""

import os
import sys

import mpmath as mp

mp.mp.dps = 40


def psi_parts(a, b):
    a = mp.mpf(a)
    b = mp.mpf(b)
    k = lambda u: a * u + b * u * u
    zeta = mp.exp(-(a + b))
    pts = [0, mp.mpf("1e-6"), mp.mpf("1e-3"), mp.mpf("0.01"), mp.mpf("0.1"), mp.mpf("0.5"), 1]
    psi = mp.quad(lambda u: mp.exp(-k(u)), pts)
    one_minus = mp.quad(lambda u: -mp.expm1(-k(u)), pts)
    # exp(-K(u)) - exp(-K(1)) = exp(-K(1)) * expm1(K(1) - K(u)), no cancellation.
    minus_zeta = mp.quad(lambda u: zeta * mp.expm1((a + b) - k(u)), pts)
    return psi, one_minus, minus_zeta


def psi_closed(a, b):
    with mp.workdps(60):
        a = mp.mpf(a)
        b = mp.mpf(b)
        if b == 0:
            return -mp.expm1(-a) / a if a != 0 else mp.mpf(1)
        if b > 0:
            z0 = a / (2 * mp.sqrt(b))
            z1 = z0 + mp.sqrt(b)
            erfcx = lambda z: mp.exp(z * z) * mp.erfc(z)
            return mp.sqrt(mp.pi) / (2 * mp.sqrt(b)) * (erfcx(z0) - mp.exp(-(a + b)) * erfcx(z1))
        beta = -b
        w0 = a / (2 * mp.sqrt(beta))
        w1 = w0 - mp.sqrt(beta)
        dawson = lambda x: mp.sqrt(mp.pi) / 2 * mp.exp(-x * x) * mp.erfi(x)
        return (dawson(w0) - mp.exp(-(a + b)) * dawson(w1)) / mp.sqrt(beta)


def fmt(x):
    return mp.nstr(mp.mpf(x), 20, min_fixed=0, max_fixed=0)


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = os.path.join(root, "fixtures", "render", "optics_reference.txt")
    rows = ["# tetvis optics reference values: scripts/optics_reference.py (mpmath 1.3, 40 digits)"]
    xs = [mp.mpf(10) ** (e / 4) for e in range(-48, 17)]
    for x in xs:
        rows.append(" ".join(["phi1", fmt(x), fmt(-mp.expm1(-x) / x), fmt(mp.exp(-x))]))
    a_vals = ["0", "1e-12", "1e-9", "1e-6", "1e-4", "1e-3", "0.01", "0.1", "0.5", "1", "2", "5",
              "10", "30", "100", "1000", "10000"]
    b_mag = ["1e-14", "1e-12", "1e-10", "1e-8", "1e-6", "1e-4", "1e-3", "1.1e-3", "1e-2", "0.1",
             "0.5", "1", "2", "5", "10", "50", "100", "1000", "10000"]
    pairs = []
    for a in a_vals:
        pairs.append((a, "0"))
        for m in b_mag:
            pairs.append((a, m))
            if mp.mpf(a) - 2 * mp.mpf(m) >= 0:
                pairs.append((a, "-" + m))
    # Stress points: cancellation, the b -> 0 series, erfcx / Dawson overflow.
    for p in [("1", "1e-4"), ("1", "1e-8"), ("1", "1e-12"), ("30", "1e-3"), ("30", "1"),
              ("3", "50"), ("5", "-2"), ("1e-6", "1e-14"), ("1e-6", "1e-12"), ("1e-3", "1e-14"),
              ("0.3", "-0.15"), ("20", "-10"), ("2", "-0.999")]:
        if p not in pairs:
            pairs.append(p)
    worst = mp.mpf(0)
    for a, b in pairs:
        if a == "0" and b == "0":
            continue
        psi, om, mz = psi_parts(a, b)
        closed = psi_closed(a, b)
        worst = max(worst, abs(closed - psi) / psi)
        rows.append(" ".join(["psi", a, b, fmt(psi), fmt(om), fmt(mz)]))
    if worst > mp.mpf("1e-30"):
        sys.exit(f"quadrature and closed form disagree: {worst}")
    with open(out, "w") as f:
        f.write("\n".join(rows) + "\n")
    print(f"wrote {len(rows) - 1} rows to {out}; quadrature vs closed form: {mp.nstr(worst, 3)}")


if __name__ == "__main__":
    main()
