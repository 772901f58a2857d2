#!/usr/bin/env python3
"""Independent ARX estimates for servolab's oracle test (crates/servolab/tests/arx_oracle.rs).

Generates seed-shaped identification data (501 samples at T = 0.04 s) from a known model, the
ZOH of `docs/domain.md`'s G2(s) = 6450/(s(s+0.4)) * wr^2/(s^2 + 2 zeta wr s + wr^2), wr = 2 pi 7.5 rad/s,
zeta = 0.03, driven by a random binary input of +-1 V (numpy default_rng, seed 2024), with white
output noise (sigma = 2 counts) and rounding to whole encoder counts. It then fits, in `docs/domain.md`'s
sign convention (rows k = n .. N-1),

- free ARX, orders 1..6:    y(k) = sum a_i y(k-i) + sum b_j u(k-j), i, j = 1..n
- imposed integrator, 1..6: dy(k) = sum a'_i dy(k-i) + sum b_j u(k-j), i = 1..n-1, j = 1..n

with numpy.linalg.lstsq (LAPACK gelsd, SVD), and the free models also with Octave's `arx`
(control package, QR + SVD) when Octave is installed. numpy and Octave must agree to 1e-9
relative (norm-wise per coefficient vector) or the script fails. The fixture records the data,
both sets of estimates and the tool versions.

Run from the repository root:  python3 tools/oracles/arx_oracle.py
Writes:                        crates/servolab/tests/fixtures/arx_oracle.json
"""

import json
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy
from scipy import signal

T = 0.04
N = 501
SEED = 2024
NOISE_COUNTS = 2.0
TOLERANCE = 1e-9
OUT = Path("crates/servolab/tests/fixtures/arx_oracle.json")


def true_model():
    wr = 2 * np.pi * 7.5
    zeta = 0.03
    num = np.polymul([6450.0], [wr * wr])
    den = np.polymul([1.0, 0.4, 0.0], [1.0, 2 * zeta * wr, wr * wr])
    numd, dend, _ = signal.cont2discrete((num, den), T, method="zoh")
    return np.ravel(numd), np.ravel(dend)


def data():
    rng = np.random.default_rng(SEED)
    u = np.where(rng.random(N) < 0.5, -1.0, 1.0)
    num, den = true_model()
    y = signal.lfilter(num, den, u)
    y = np.round(y + NOISE_COUNTS * rng.standard_normal(N))
    return u, y, num, den


def lstsq_free(u, y, n):
    rows = range(n, N)
    phi = np.array([[y[k - i] for i in range(1, n + 1)] + [u[k - j] for j in range(1, n + 1)]
                    for k in rows])
    theta = np.linalg.lstsq(phi, y[n:], rcond=None)[0]
    return theta[:n].tolist(), theta[n:].tolist()


def lstsq_imposed(u, y, n):
    dy = np.concatenate([[0.0], np.diff(y)])
    rows = range(n, N)
    phi = np.array([[dy[k - i] for i in range(1, n)] + [u[k - j] for j in range(1, n + 1)]
                    for k in rows])
    theta = np.linalg.lstsq(phi, dy[n:], rcond=None)[0]
    return theta[: n - 1].tolist(), theta[n - 1:].tolist()


def octave_free(u, y, orders):
    """Octave's arx for each order, or None if Octave or its control package is missing."""
    octave = shutil.which("octave")
    if octave is None:
        print("Octave not found: the fixture holds numpy estimates only", file=sys.stderr)
        return None, None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        np.savetxt(tmp / "u.txt", u, fmt="%.17g")
        np.savetxt(tmp / "y.txt", y, fmt="%.17g")
        script = tmp / "fit.m"
        script.write_text(
            "pkg load control\n"
            f"u = load('{tmp / 'u.txt'}'); y = load('{tmp / 'y.txt'}');\n"
            f"dat = iddata(y, u, {T});\n"
            f"for n = {orders[0]}:{orders[-1]}\n"
            "  sys = arx(dat, 'na', n, 'nb', n);\n"
            "  [num, den] = filtdata(sys);\n"
            "  printf('%d', n); printf(' %.17g', -den{1,1}(2:end)); printf(' |');\n"
            "  printf(' %.17g', num{1,1}(2:end)); printf('\\n');\n"
            "end\n"
            "v = pkg('describe', 'control'); printf('VERSION %s %s\\n', version(), v{1}.version);\n"
        )
        out = subprocess.run([octave, "--no-gui", "-q", str(script)], capture_output=True,
                             text=True, timeout=300)
    fits, version = {}, None
    for line in out.stdout.splitlines():
        if line.startswith("VERSION"):
            version = line.split()[1:]
        elif "|" in line:
            head, b = line.split("|")
            parts = head.split()
            fits[int(parts[0])] = ([float(x) for x in parts[1:]], [float(x) for x in b.split()])
    if len(fits) != len(orders) or version is None:
        sys.exit(f"Octave's arx failed:\n{out.stdout}\n{out.stderr}")
    return fits, {"octave": version[0], "octave_control": version[1]}


def relative(x, ref):
    x, ref = np.asarray(x), np.asarray(ref)
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref)) if len(ref) else 0.0


def main():
    u, y, num, den = data()
    orders = list(range(1, 7))
    octave, octave_versions = octave_free(u, y, orders)
    fits = []
    for n in orders:
        a, b = lstsq_free(u, y, n)
        entry = {"variant": "free", "order": n, "a": a, "b": b}
        if octave is not None:
            oa, ob = octave[n]
            worst = max(relative(oa, a), relative(ob, b))
            if worst > TOLERANCE:
                sys.exit(f"numpy and Octave disagree at order {n}: {worst:.3e}")
            entry.update({"octave_a": oa, "octave_b": ob, "numpy_octave_relative": worst})
        fits.append(entry)
    for n in orders:
        a, b = lstsq_imposed(u, y, n)
        fits.append({"variant": "integrator_imposed", "order": n, "a": a, "b": b})
    fixture = {
        "generator": "tools/oracles/arx_oracle.py",
        "description": "ZOH of G2 (`docs/domain.md`), binary +-1 V input (numpy default_rng seed 2024), "
                       "white output noise sigma 2 counts, rounded to whole counts",
        "tolerance_relative": TOLERANCE,
        "tool_versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            **(octave_versions or {}),
        },
        "sample_time_s": T,
        "true_numerator_descending": num.tolist(),
        "true_denominator_descending": den.tolist(),
        "input_v": u.tolist(),
        "output_counts": y.tolist(),
        "fits": fits,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(fixture, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
