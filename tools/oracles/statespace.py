#!/usr/bin/env python3
"""Independent oracle values for servolab's state-space design tests (issue 15, Part II).

Writes crates/servolab/tests/fixtures/oracles/statespace.json. Run from the repository root:

    python3 tools/oracles/statespace.py

Tools: scipy (cont2discrete, place_poles, solve_discrete_are), python-control (ctrb, obsv, acker,
place, dlqr, dlqe), numpy. The closed loops below are plain-Python transcriptions of `docs/domain.md`'s
Part II equations (prediction / current / reduced estimator fed the clipped command, integral
action with conditional integration, N-bar and trajectory feed-forward), written independently
of servolab. The versions used are written into the fixture.
"""
import json
import math
import platform
from pathlib import Path

import control
import numpy as np
import scipy
import scipy.linalg as la
import scipy.signal as sig

OUT = Path(__file__).resolve().parents[2] / "crates/servolab/tests/fixtures/oracles/statespace.json"
T = 0.04
K_MOTOR, P_MOTOR = 6450.0, 0.4
WR, ZR = 2 * math.pi * 7.5, 0.03
# The plant's start in the estimator runs (the estimate starts at zero): 20 counts, -100 counts/s.
X0 = [20.0, -100.0]


def motor():
    a = np.array([[0.0, 1.0], [0.0, -P_MOTOR]])
    return a, np.array([[0.0], [K_MOTOR]]), np.array([[1.0, 0.0]])


def motor_mode():
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1, 1] = -P_MOTOR
    a[2, 3] = 1.0
    a[3, 0] = WR**2
    a[3, 2] = -WR**2
    a[3, 3] = -2 * ZR * WR
    return a, np.array([[0.0], [K_MOTOR], [0.0], [0.0]]), np.array([[0.0, 0.0, 1.0, 0.0]])


def zoh(a, b, c):
    phi, gam, h, _, _ = sig.cont2discrete((a, b, c, np.zeros((1, 1))), T, method="zoh")
    return phi, gam, h


def zpoles(zeta, wn):
    s = complex(-zeta * wn, wn * math.sqrt(1 - zeta**2))
    z = np.exp(s * T)
    return [z, z.conjugate()]


def trajectory():
    """The 126-point reference of `docs/domain.md` with its velocity (counts/s)."""
    r, v = [0.0], [0.0]
    pos = 0.0
    for target, dur in [(1000.0, 1.0), (-1000.0, 2.0), (0.0, 1.0), (None, 1.0)]:
        if target is None:
            target = pos
        steps = round(dur / T)
        d = target - pos
        a2, a3 = 3 * d / dur**2, -2 * d / dur**3
        for j in range(1, steps + 1):
            tl = j * T
            r.append(target if j == steps else pos + a2 * tl**2 + a3 * tl**3)
            v.append(0.0 if j == steps else 2 * a2 * tl + 3 * a3 * tl**2)
        pos = target
    assert len(r) == 126
    return r, v


def nx_nu(phi, gam, h):
    n = phi.shape[0]
    m = np.block([[phi - np.eye(n), gam], [h, np.zeros((1, 1))]])
    sol = np.linalg.solve(m, np.r_[np.zeros(n), 1.0])
    rhs = np.r_[sol[:n] * T, 0.0]
    vel = np.linalg.solve(m, rhs)
    return sol[:n], sol[n], vel[:n]


def simulate(phi, gam, h, k, r, v, estimator=None, lgain=None, ff="nbar", ki=None, limit=4.0,
             reduced_t=None, x0=None):
    """`docs/domain.md`'s Part II loop on the design model (plant = model) from x(0) = x0 (rest by
    default) with the estimate starting at zero."""
    n = phi.shape[0]
    nx, nu, nv = nx_nu(phi, gam, h)
    nbar = nu + k @ nx
    xr = [nx * r[i] + nv * v[i] for i in range(len(r))] + [nx * r[-1]]
    gpinv = np.linalg.pinv(gam)
    x = np.zeros(n) if x0 is None else np.array(x0, dtype=float)
    xhat = np.zeros(n)
    xi = 0.0
    e_prev = v_prev = u_prev = y_prev = 0.0
    errors = []
    clipped = 0
    if reduced_t is not None:
        ti = np.linalg.inv(reduced_t)
        pr = reduced_t @ phi @ ti
        gr = reduced_t @ gam[:, 0]
        xb = np.zeros(n - 1)
    for kk in range(len(r)):
        y = float((h @ x)[0])
        if estimator == "prediction" and kk > 0:
            xhat = phi @ xhat + gam[:, 0] * u_prev + lgain * (y_prev - float((h @ xhat)[0]))
        elif estimator == "current":
            xbar = xhat if kk == 0 else phi @ xhat + gam[:, 0] * u_prev
            xhat = xbar + lgain * (y - float((h @ xbar)[0]))
        elif estimator == "reduced":
            if kk > 0:
                meas = y - pr[0, 0] * y_prev - gr[0] * u_prev - pr[0, 1:] @ xb
                xb = pr[1:, 1:] @ xb + pr[1:, 0] * y_prev + gr[1:] * u_prev + lgain * meas
            xhat = ti @ np.r_[y, xb]
        elif estimator is None:
            xhat = x.copy()
        if ki is not None and kk > 0:
            if v_prev == u_prev:  # conditional integration: hold while clipped
                xi += e_prev
        if ki is not None:
            e_prev = y - r[kk]
        if ff == "nbar" and ki is not None:  # the reference enters through the integrator
            cmd = -k @ xhat
        elif ff == "nbar":
            cmd = nbar * r[kk] - k @ xhat
        else:
            uff = float((gpinv @ (xr[kk + 1] - phi @ xr[kk]))[0])
            cmd = uff - k @ (xhat - xr[kk])
        if ki is not None:
            cmd -= ki * xi
        u = max(-limit, min(limit, cmd))
        clipped += u != cmd
        errors.append(r[kk] - y)
        x = phi @ x + gam[:, 0] * u
        v_prev, u_prev, y_prev = cmd, u, y
    if clipped:
        print(f"  ({clipped} clipped samples)")
    return math.sqrt(sum(e * e for e in errors) / len(errors))


def flat(m):
    return [float(x) for x in np.asarray(m).ravel()]


def cplx(zs):
    return [[float(np.real(z)), float(np.imag(z))] for z in zs]


def main():
    out = {"versions": {"python": platform.python_version(), "numpy": np.__version__,
                        "scipy": scipy.__version__, "control": control.__version__}}
    phi, gam, h = zoh(*motor())
    phi4, gam4, h4 = zoh(*motor_mode())
    out["zoh_g1"] = {"phi": flat(phi), "gamma": flat(gam)}
    out["zoh_g2"] = {"phi": flat(phi4), "gamma": flat(gam4)}
    for name, (p, g, hh) in {"g1": (phi, gam, h), "g2": (phi4, gam4, h4)}.items():
        c, o = control.ctrb(p, g), control.obsv(p, hh)
        out["ctrb_" + name] = {"matrix": flat(c), "rank": int(np.linalg.matrix_rank(c)),
                               "cond": float(np.linalg.cond(c)), "obsv": flat(o),
                               "obsv_rank": int(np.linalg.matrix_rank(o)),
                               "obsv_cond": float(np.linalg.cond(o))}
    poles2 = zpoles(0.7, 10.0)
    out["acker_g1"] = {"poles": cplx(poles2), "k": flat(control.acker(phi, gam, poles2))}
    out["place_g1"] = {"k": flat(sig.place_poles(phi, gam, poles2).gain_matrix)}
    poles4 = zpoles(0.7, 10.0) + zpoles(0.5, 40.0)
    out["acker_g2"] = {"poles": cplx(poles4), "k": flat(control.acker(phi4, gam4, poles4))}
    out["place_g2"] = {"k": flat(sig.place_poles(phi4, gam4, poles4).gain_matrix)}
    repeated = [0.8, 0.8, 0.8, 0.8]
    out["acker_g2_repeated"] = {"poles": cplx(repeated),
                                "k": flat(control.acker(phi4, gam4, repeated))}
    nx, nu, nv = nx_nu(phi, gam, h)
    k2 = np.array(control.acker(phi, gam, poles2)).ravel()
    out["nbar_g1"] = {"nx": flat(nx), "nu": float(nu), "nv": flat(nv), "nbar": float(nu + k2 @ nx)}
    # Estimators on G1, poles zeta 0.7, wn 30 (reduced: one pole at s = -30).
    ep = zpoles(0.7, 30.0)
    lp = np.array(control.place(phi.T, h.T, ep)).T.ravel()
    lc = np.array(control.place(phi.T, (h @ phi).T, ep)).T.ravel()
    zr = [math.exp(-30.0 * T)]
    lr = np.array(control.acker(np.array([[phi[1, 1]]]), np.array([[phi[0, 1]]]), zr)).ravel()
    out["estimators_g1"] = {"poles": cplx(ep), "prediction": flat(lp), "current": flat(lc),
                            "reduced_pole": zr[0], "reduced": flat(lr)}
    # dlqr by Bryson's rule: position 50 counts, velocity 1500 counts/s, command 4 V.
    q = np.diag([1 / 50.0**2, 1 / 1500.0**2])
    rr = np.array([[1 / 16.0]])
    kq, s, _ = control.dlqr(phi, gam, q, rr)
    x_scipy = la.solve_discrete_are(phi, gam, q, rr)
    out["dlqr_g1"] = {"q": [1 / 50.0**2, 1 / 1500.0**2], "r": 1 / 16.0, "k": flat(kq),
                      "x": flat(x_scipy), "x_control": flat(s)}
    q4 = np.diag([1 / 50.0**2, 1 / 1500.0**2, 1 / 50.0**2, 1 / 1500.0**2])
    kq4, _, _ = control.dlqr(phi4, gam4, q4, rr)
    out["dlqr_g2"] = {"q": flat(np.diag(q4)), "r": 1 / 16.0, "k": flat(kq4),
                      "x": flat(la.solve_discrete_are(phi4, gam4, q4, rr))}
    # Kalman: w through Gamma with variance 0.15^2 V^2; v variance 1/12 count^2.
    qn, rn = np.array([[0.15**2]]), np.array([[1 / 12.0]])
    l_pc, p_pc, _ = control.dlqe(phi, gam, h, qn, rn)
    p_prior = la.solve_discrete_are(phi.T, h.T, gam @ qn @ gam.T, rn)
    m = p_prior @ h.T @ np.linalg.inv(h @ p_prior @ h.T + rn)
    out["kalman_g1"] = {"python_control_l": flat(l_pc), "m": flat(m), "phi_m": flat(phi @ m),
                        "p": flat(p_prior)}
    r, v = trajectory()
    k4 = np.array(kq4).ravel()
    m4 = (lambda p: p @ h4.T @ np.linalg.inv(h4 @ p @ h4.T + rn))(
        la.solve_discrete_are(phi4.T, h4.T, gam4 @ qn @ gam4.T, rn)).ravel()
    # Integral: augmented [x; xI], poles zeta 0.7 wn 10 and s = -10.
    pa = np.block([[phi, np.zeros((2, 1))], [h, np.ones((1, 1))]])
    ga = np.r_[gam, np.zeros((1, 1))]
    ka = np.array(control.acker(pa, ga, poles2 + [math.exp(-10.0 * T)])).ravel()
    out["integral_g1"] = {"k": flat(ka)}
    # A fast integral design that holds the 4 V limit (tests the conditional integration).
    kf = np.array(control.acker(pa, ga, zpoles(0.7, 25.0) + [math.exp(-25.0 * T)])).ravel()
    out["rms"] = {
        "full_state_nbar": simulate(phi, gam, h, k2, r, v),
        "full_state_trajectory": simulate(phi, gam, h, k2, r, v, ff="trajectory"),
        "prediction_nbar": simulate(phi, gam, h, k2, r, v, "prediction", lp, x0=X0),
        "current_trajectory": simulate(phi, gam, h, k2, r, v, "current", lc, ff="trajectory",
                                       x0=X0),
        "reduced_trajectory": simulate(phi, gam, h, k2, r, v, "reduced", lr, ff="trajectory",
                                       reduced_t=np.eye(2), x0=X0),
        "integral_prediction_nbar": simulate(phi, gam, h, ka[:2], r, v, "prediction", lp,
                                             ki=ka[2], x0=X0),
        "integral_saturating_prediction_nbar": simulate(phi, gam, h, kf[:2], r, v, "prediction",
                                                        lp, ki=kf[2], x0=X0),
        "lqr_g2_kalman_current_trajectory": simulate(phi4, gam4, h4, k4, r, v, "current", m4,
                                                     ff="trajectory", x0=X0 + X0),
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {OUT}")
    print("python-control dlqe L / (Phi M):", np.array(l_pc).ravel() / (phi @ m).ravel())
    print(json.dumps(out["rms"], indent=1))


if __name__ == "__main__":
    main()
