#!/usr/bin/env python3
"""Independent oracle values for servolab's foundation tests (issue 2).

Writes crates/servolab/tests/fixtures/oracles/foundation.json. Run from the repository root:

    python3 tools/oracles/foundation.py

Tools: scipy (cont2discrete, dlsim, dfreqresp, brentq), python-control (c2d, margins, feedback).
Every value here is computed by those libraries or by plain-Python code written independently
of servolab (the closed loop below is a direct transcription of `docs/domain.md`'s loop).
"""
import json
import math
import platform
import sys
from pathlib import Path

import control
import numpy as np
import scipy
import scipy.signal as sig
from scipy.optimize import brentq

OUT = Path(__file__).resolve().parents[2] / "crates/servolab/tests/fixtures/oracles/foundation.json"


def zoh(num, den, t):
    numd, dend, _ = sig.cont2discrete((num, den), t, method="zoh")
    numd = np.trim_zeros(np.atleast_1d(np.squeeze(numd)), "f")
    return [float(x) for x in numd], [float(x) for x in dend]


def trajectory():
    """The seed's 126-point reference, from `docs/domain.md`'s cubic formula."""
    t = 0.04
    pts = [0.0]
    pos = 0.0
    for target, dur in [(1000.0, 1.0), (-1000.0, 2.0), (0.0, 1.0), (None, 1.0)]:
        if target is None:
            target = pos
        steps = round(dur / t)
        d = target - pos
        for j in range(1, steps + 1):
            tl = j * t
            pts.append(target if j == steps else pos + 3 * d / dur**2 * tl**2 - 2 * d / dur**3 * tl**3)
        pos = target
    assert len(pts) == 126
    return pts


def brief_loop(numd, dend, ctrl_num, ctrl_den, r, limit):
    """`docs/domain.md`'s loop, sample by sample: y from the plant's difference equation, e = r - y,
    v from D(z) on e and its own unclipped past, u = clip(v)."""
    n = len(dend) - 1
    b = [0.0] * (n + 1 - len(numd)) + list(numd)  # b[i] multiplies u(k-i)
    a = list(dend)
    p = len(ctrl_den) - 1
    cb = [0.0] * (p + 1 - len(ctrl_num)) + list(ctrl_num)
    ca = list(ctrl_den)
    y, e, v, u = [], [], [], []
    for k, rk in enumerate(r):
        yk = sum(b[i] * u[k - i] for i in range(1, n + 1) if k - i >= 0) - sum(
            a[i] * y[k - i] for i in range(1, n + 1) if k - i >= 0
        )
        ek = rk - yk
        vk = (sum(cb[i] * (ek if i == 0 else e[k - i]) for i in range(0, p + 1) if k - i >= 0)
              - sum(ca[i] * v[k - i] for i in range(1, p + 1) if k - i >= 0)) / ca[0]
        uk = max(-limit, min(limit, vk))
        y.append(yk); e.append(ek); v.append(vk); u.append(uk)
    rms = math.sqrt(sum(x * x for x in e) / len(e))
    return {
        "rms_error_counts": rms,
        "peak_command_v": max(abs(x) for x in v),
        "saturated_fraction": sum(1 for x in v if abs(x) > limit) / len(v),
        "output_counts": y,
    }


def margins_brentq(numd, dend, t):
    """Gain and phase margins of L(z) from a dense grid and brentq on the exact functions."""
    def L(w):
        z = np.exp(1j * w * t)
        return np.polyval(numd, z) / np.polyval(dend, z)
    w = np.logspace(-4, math.log10(math.pi / t), 200000)
    mag = np.abs(L(w))
    im = np.imag(L(w))
    gc = []
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        gc.append(brentq(lambda x: abs(L(x)) - 1.0, w[i], w[i + 1], xtol=1e-15, rtol=1e-15))
    pc = []
    for i in np.nonzero(np.diff(np.sign(im)))[0]:
        wc = brentq(lambda x: np.imag(L(x)), w[i], w[i + 1], xtol=1e-15, rtol=1e-15)
        if np.real(L(wc)) < 0:
            pc.append(wc)
    if np.real(L(math.pi / t)) < 0:
        pc.append(math.pi / t)
    pms = [(180.0 + math.degrees(np.angle(L(x)))) for x in gc]
    pms = [((p + 180.0) % 360.0) - 180.0 for p in pms]
    gms = [1.0 / abs(L(x)) for x in pc]
    return {"gain_crossovers_rad_s": gc, "phase_margins_deg": pms,
            "phase_crossovers_rad_s": pc, "gain_margins_ratio": gms}


def main():
    out = {
        "generator": "tools/oracles/foundation.py",
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "python-control": control.__version__,
        },
    }
    # ZOH discretizations (scipy.signal.cont2discrete).
    cases = [
        ("g1", [6450.0], [1.0, 0.4, 0.0], 0.04),
        ("issue465", [2.0], [1.0, 3.0, 2.0, 0.0], 0.05),
        ("zero_and_integrator", [5.0, 2.0], [1.0, 3.0, 7.0, 0.0], 0.1),
        ("resonance", [100.0], [1.0, 2.0, 100.0], 0.05),
        ("g2", [6450.0 * (2 * math.pi * 7.5) ** 2],
         list(np.polymul([1.0, 0.4, 0.0], [1.0, 2 * 0.03 * 2 * math.pi * 7.5, (2 * math.pi * 7.5) ** 2])), 0.04),
    ]
    out["zoh"] = []
    for name, num, den, t in cases:
        numd, dend = zoh(num, den, t)
        out["zoh"].append({"name": name, "num": num, "den": [float(x) for x in den], "t": t,
                           "num_d": numd, "den_d": dend})
    # Tustin with and without prewarp (python-control c2d).
    out["tustin"] = []
    for name, num, den, t, w0 in [("resonance", [100.0], [1.0, 2.0, 100.0], 0.05, None),
                                  ("resonance_prewarp", [100.0], [1.0, 2.0, 100.0], 0.05, 10.0)]:
        sysd = control.sample_system(control.tf(num, den), t, method="tustin", prewarp_frequency=w0)
        out["tustin"].append({"name": name, "num": num, "den": den, "t": t, "prewarp_rad_s": w0,
                              "num_d": [float(x) for x in sysd.num[0][0]],
                              "den_d": [float(x) for x in sysd.den[0][0]]})
    # Loops: lead on ZOH(G1) and the issue-465 plant.
    g1n, g1d = zoh([6450.0], [1.0, 0.4, 0.0], 0.04)
    lead_num, lead_den = [0.004, 0.004 * -0.92], [1.0, -0.6]
    loops = []
    for name, numd, dend, t in [
        ("lead_g1", list(np.polymul(lead_num, g1n)), list(np.polymul(lead_den, g1d)), 0.04),
        ("issue465", *zoh([2.0], [1.0, 3.0, 2.0, 0.0], 0.05), 0.05),
        ("pd_g1", list(np.polymul([0.03, 0.03 * -0.95], g1n)), list(np.polymul([1.0, 0.0], g1d)), 0.04),
    ]:
        sysd = control.tf(numd, dend, t)
        gm, pm, wcg, wcp = control.margin(sysd)
        cl = control.feedback(sysd, 1)
        poles = np.sort_complex(np.asarray(cl.poles()))
        loops.append({
            "name": name, "num": [float(x) for x in numd], "den": [float(x) for x in dend], "t": t,
            "python_control_margin": {"gm_ratio": float(gm), "pm_deg": float(pm),
                                      "w_phase_crossover": float(wcg), "w_gain_crossover": float(wcp)},
            "brentq": margins_brentq(np.asarray(numd), np.asarray(dend), t),
            "closed_loop_poles": [[float(p.real), float(p.imag)] for p in poles],
        })
    out["loops"] = loops
    # Frequency response of lead x ZOH(G1) (scipy.signal.dfreqresp).
    w = [0.1, 1.0, 3.0, 10.0, 30.0, 70.0]
    _, h = sig.dfreqresp((np.polymul(lead_num, g1n), np.polymul(lead_den, g1d), 0.04), w=np.array(w) * 0.04)
    out["frequency_response"] = {"omega_rad_s": w, "magnitude_db": [float(20 * np.log10(abs(x))) for x in h],
                                 "phase_deg_wrapped": [float(np.degrees(np.angle(x))) for x in h]}
    # The brief's loop on the reference.
    r = trajectory()
    out["brief_loop"] = []
    for limit in [4.0, 0.5]:
        res = brief_loop(g1n, g1d, lead_num, lead_den, r, limit)
        out["brief_loop"].append({"controller": {"kind": "lead", "a": -0.6, "b": -0.92, "K": 0.004},
                                  "limit_v": limit, **res})
    # Linear cross-check of the unsaturated loop with scipy.signal.dlsim.
    cl_num = np.polymul(lead_num, g1n)
    cl_den = np.polyadd(np.polymul(lead_den, g1d), cl_num)
    _, y = sig.dlsim((cl_num, cl_den, 0.04), np.asarray(r))
    e = np.asarray(r) - y[:, 0]
    out["dlsim_rms_error_counts"] = float(np.sqrt(np.mean(e**2)))
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {OUT}")
    for l in loops:
        print(l["name"], l["python_control_margin"], {k: v for k, v in l["brentq"].items()})
    print("brief loop rms", [b["rms_error_counts"] for b in out["brief_loop"]], "dlsim", out["dlsim_rms_error_counts"])


if __name__ == "__main__":
    sys.exit(main())
