#!/usr/bin/env python3
"""Independent fits of servolab's friction structures (crates/servolab/tests/identify_friction.rs).

Versions used to write the committed fixture: Python 3.11.7, numpy 2.4.6, scipy 1.17.1 (also
recorded in the fixture).

Two seed-shaped data sets (501 samples at T = 0.04 s) from the ZOH of `docs/domain.md`'s
G1(s) = 6450/(s(s + 0.4)), with white output noise (sigma = 0.5 count) and rounding to whole
encoder counts (numpy default_rng, seed 13):

- "one_way": a random binary input of 0.5 / 3.5 V plus a constant input offset of -0.15 V (the
  Coulomb friction of one-way rotation);
- "reversing": a +-1 V random binary input around 0.6 sin(2 pi t / 10 s), with an input of
  -0.15 sgn(velocity) V (Coulomb friction that reverses).

It fits, in `docs/domain.md`'s sign convention over the rows k = first .. N-1, with numpy.linalg.lstsq
(LAPACK gelsd, SVD):

- offset structures:  s(k) = sum a_i s(k-i) + sum b_j u(k-j) + c
- Coulomb structures: s(k) = sum a_i s(k-i) + sum b_j u(k-j) + c w(k),
  w(k) = (sigma(k) + sigma(k-1)) / 2, sigma(j) = sgn(y(j) - y(j-1)), 0 when |y(j) - y(j-1)| <= 1

with s = y (free, order n, n input terms) or s = dy (integrator imposed, n-1 denominator terms,
n input terms); first = n (and at least 2 for the Coulomb term). It also refines the order-2
imposed structures by output error with scipy.optimize.least_squares (Levenberg-Marquardt,
tolerances 1e-15, the exact Jacobian by the sensitivity recursion) from the lstsq estimate, with the friction at the input, through B(z), in
volts (servolab's output error): the free-run simulation of

    s(k) = sum a_i s(k-i) + sum b_j (u(k-j) + f w(k-j))

from the measured first samples, the position the running sum of the simulated dy from
y(first - 1), started from f = c / (b_1 + ... + b_n). w(m) is the friction input held over the
interval (m, m+1), fixed before the fit from the measured output: 1 (offset), or (Coulomb) the
sign, with the dead band, of the measured velocity averaged over one beam-mode period
(25 / 7.5 = 10/3 sample intervals) centred on the interval (m, m+1):

    vbar(j) = (dy(j-1) + dy(j) + dy(j+1) + (dy(j-2) + dy(j+2)) / 6) / (10/3),   j = m + 1,

the plain dy(j) where the window runs off the record (j < 3 or j + 2 > N - 1), w(N-1) = 0. The
fixture records this column ("coulomb_input" of the reversing set), which servolab's
`coulomb_input` must reproduce, and the sum of squared simulation errors ("sse") at scipy's
optimum. With w fixed the criterion is smooth in (a, b, f).

Run from the repository root:  python3 tools/oracles/friction_oracle.py
Writes:                        crates/servolab/tests/fixtures/friction_oracle.json
"""

import json
import platform
from pathlib import Path

import numpy as np
import scipy
from scipy import optimize, signal

T = 0.04
N = 501
SEED = 13
NOISE_COUNTS = 0.5
FRICTION_V = 0.15
DEAD_BAND = 1.0
OUT = Path("crates/servolab/tests/fixtures/friction_oracle.json")


def g1_zoh():
    numd, dend, _ = signal.cont2discrete(([6450.0], [1.0, 0.4, 0.0]), T, method="zoh")
    num = np.ravel(numd)
    # num = [0, b1, b2] over den = [1, -a1, -a2]
    return num[1:], -np.ravel(dend)[1:]


def simulate(u, friction):
    b, a = g1_zoh()
    y = np.zeros(N)
    f = np.zeros(N)
    for k in range(N):
        if k >= 2:
            y[k] = a[0] * y[k - 1] + a[1] * y[k - 2] + b[0] * (u[k - 1] + f[k - 1]) + b[1] * (u[k - 2] + f[k - 2])
        elif k == 1:
            y[k] = a[0] * y[0] + b[0] * (u[0] + f[0])
        v = y[k] - (y[k - 1] if k > 0 else 0.0)
        f[k] = friction(v)
    return y


def data():
    rng = np.random.default_rng(SEED)
    t = np.arange(N) * T
    u1 = np.where(rng.random(N) < 0.5, 0.5, 3.5)
    y1 = simulate(u1, lambda v: -FRICTION_V)
    y1 = np.round(y1 + NOISE_COUNTS * rng.standard_normal(N))
    u2 = np.where(rng.random(N) < 0.5, -1.0, 1.0) + 0.6 * np.sin(2 * np.pi * t / 10.0)
    y2 = simulate(u2, lambda v: -FRICTION_V * np.sign(v))
    y2 = np.round(y2 + NOISE_COUNTS * rng.standard_normal(N))
    return {"one_way": (u1, y1), "reversing": (u2, y2)}


def friction_column(y, term):
    if term == "offset":
        return np.ones(len(y))
    dy = np.diff(y, prepend=y[0])
    sigma = np.where(np.abs(dy) <= DEAD_BAND, 0.0, np.sign(dy))
    w = np.zeros(len(y))
    w[2:] = 0.5 * (sigma[2:] + sigma[1:-1])
    return w


def regression(u, y, variant, n, term):
    s = y if variant == "free" else np.diff(y, prepend=y[0])
    na = n if variant == "free" else n - 1
    first = n if term == "offset" else max(n, 2)
    rows = range(first, len(y))
    w = friction_column(y, term)
    phi = np.array([[s[k - i] for i in range(1, na + 1)] + [u[k - j] for j in range(1, n + 1)] + [w[k]] for k in rows])
    return phi, s[first:], na, first, w


def lstsq(u, y, variant, n, term):
    phi, target, na, _, _ = regression(u, y, variant, n, term)
    theta, *_ = np.linalg.lstsq(phi, target, rcond=None)
    return theta, na


def sign(dy):
    return 0.0 if abs(dy) <= DEAD_BAND else float(np.sign(dy))


MODE_PERIOD = 25.0 / 7.5


def friction_input(y, term):
    """w(m) for m = 0 .. N-1 from the measured output: 1, or the mode-period mean sign (w(N-1) = 0)."""
    if term == "offset":
        return np.ones(len(y))
    n = len(y)
    dy = np.diff(y, prepend=y[0])
    edge = (MODE_PERIOD - 3.0) / 2.0
    w = np.zeros(n)
    for m in range(n - 1):
        j = m + 1
        if j < 3 or j + 2 >= n:
            w[m] = sign(dy[j])
        else:
            w[m] = sign((dy[j - 1] + dy[j] + dy[j + 1] + edge * (dy[j - 2] + dy[j + 2])) / MODE_PERIOD)
    return w


def oe_residuals(theta, u, y, n, first, term):
    na = n - 1
    a, b, f = theta[:na], theta[na:na + n], theta[-1]
    dy = np.diff(y, prepend=y[0])
    s = dy.copy()
    uw = u + f * friction_input(y, term)
    out = []
    y_hat = y[first - 1]
    for k in range(first, len(y)):
        v = sum(a[i] * s[k - 1 - i] for i in range(na)) + sum(b[j] * uw[k - 1 - j] for j in range(n))
        s[k] = v
        y_hat += v
        out.append(y[k] - y_hat)
    return np.array(out)


def oe_jacobian(theta, u, y, n, first, term):
    """d(residual)/d(theta), exact: the sensitivity recursion of s, summed for y_hat, negated."""
    na = n - 1
    a, b, f = theta[:na], theta[na:na + n], theta[-1]
    w = friction_input(y, term)
    uw = u + f * w
    s = np.diff(y, prepend=y[0])
    d = len(theta)
    sens = np.zeros((len(y), d))
    jac = []
    total = np.zeros(d)
    for k in range(first, len(y)):
        phi = [s[k - 1 - i] for i in range(na)] + [uw[k - 1 - j] for j in range(n)]
        phi.append(sum(b[j] * w[k - 1 - j] for j in range(n)))
        g = np.array(phi)
        for i in range(na):
            if k - 1 - i >= first:
                g = g + a[i] * sens[k - 1 - i]
        sens[k] = g
        s[k] = sum(a[i] * s[k - 1 - i] for i in range(na)) + sum(b[j] * uw[k - 1 - j] for j in range(n))
        total = total + g
        jac.append(-total)
    return np.array(jac)


def oe_imposed(u, y, n, term, start):
    _, _, _, first, _ = regression(u, y, "imposed", n, term)
    result = optimize.least_squares(
        oe_residuals, start, jac=oe_jacobian, args=(u, y, n, first, term), method="lm", xtol=1e-15,
        ftol=1e-15, gtol=1e-15, max_nfev=20000
    )
    return result.x


def main():
    sets = data()
    fits = []
    for name, term in (("one_way", "offset"), ("reversing", "coulomb")):
        u, y = sets[name]
        for variant in ("free", "imposed"):
            for n in (1, 2, 3):
                theta, na = lstsq(u, y, variant, n, term)
                fits.append({"data": name, "method": "arx", "variant": variant, "order": n, "friction": term,
                             "a": theta[:na].tolist(), "b": theta[na:na + n].tolist(), "c": float(theta[-1])})
        theta, na = lstsq(u, y, "imposed", 2, term)
        start = np.append(theta[:-1], theta[-1] / np.sum(theta[na:na + 2]))
        x = oe_imposed(u, y, 2, term, start)
        _, _, _, first, _ = regression(u, y, "imposed", 2, term)
        sse = float(np.sum(oe_residuals(x, u, y, 2, first, term) ** 2))
        fits.append({"data": name, "method": "oe", "variant": "imposed", "order": 2, "friction": term,
                     "a": x[:1].tolist(), "b": x[1:3].tolist(), "f": float(x[-1]), "sse": sse})
    fixture = {
        "source": "tools/oracles/friction_oracle.py",
        "sample_time_s": T,
        "tool_versions": {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__},
        "sets": {k: {"input_v": v[0].tolist(), "output_counts": v[1].tolist(),
                     "coulomb_input": friction_input(v[1], "coulomb").tolist()} for k, v in sets.items()},
        "fits": fits,
    }
    OUT.write_text(json.dumps(fixture, indent=1) + "\n")
    print(f"wrote {OUT}: {len(fits)} fits")


if __name__ == "__main__":
    main()
