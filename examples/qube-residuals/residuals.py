#!/usr/bin/env python3
"""What the model lacks on the real QUBE-Servo 2: least-squares residuals of the arm equation.

A diagnosis, not a guarantee. Each recording is resampled to its nominal 100 Hz, both angles are
filtered by the same zero-phase 8th-order Butterworth at 15 Hz as vnmpc's (scipy's own design) and
differentiated by central differences. The voltage's white noise reaches 50 Hz, so the torque
tau = kt (V - km dtheta) / Rm is filtered too, two ways:
  - once (every signal of the equation through the filter once);
  - parallel: every regressor column and the torque filtered (once more for the columns).
(Unfiltered, the arm residual is 0.87x the torque itself: the filters' missing upper band.)
The SPEC's 7 parameters, plus candidate terms the model lacks, are fitted on the 15 training
files; the residuals are reported on the 6 validation files.

Usage: /usr/bin/python3 residuals.py [DATA_DIR]  (default ../../../shared/data/qube-servo2)
Needs python3-numpy and python3-scipy (Debian). Output: residuals.txt beside this script.
"""
import glob
import os
import sys

import numpy as np
from scipy.signal import butter, filtfilt

KT, KM, RM, H = 0.042, 0.042, 8.4, 0.01  # the manufacturer's motor constants; 100 Hz
B, A = butter(8, 15.0 / 50.0)


def smooth(x):
    return filtfilt(B, A, x)


def rows(path, delay, parallel):
    """Arm and pendulum rows (7 parameters, then the candidate terms) and the arm torque."""
    d = np.genfromtxt(path, delimiter=",")
    grid = np.arange(len(d)) * H
    # Both recorded angles have the opposite sign to the SPEC's, relative to the voltage.
    q1 = smooth(np.interp(grid, d[:, 3], -d[:, 1]))
    q3 = smooth(np.interp(grid, d[:, 3], np.pi - d[:, 2]))
    d1, d3 = np.gradient(q1, H), np.gradient(q3, H)
    dd1, dd3 = np.gradient(d1, H), np.gradient(d3, H)
    # The held voltage applied `delay` s after its time stamp, averaged over each sample period.
    v = d[:, 0]
    v = (1 - delay / H) * v + (delay / H) * np.concatenate([[0.0], v[:-1]])
    s, c, z = np.sin(q3), np.cos(q3), np.zeros_like(q3)
    arm = [s * s * dd1 + 2 * s * c * d1 * d3, dd1, c * dd3 - s * d3**2, z, z, d1, z]
    pend = [-s * c * d1**2, z, c * dd1, dd3, s, z, d3]
    terms = {"coulomb": np.sign(d1), "theta": q1, "sin theta": np.sin(q1)}
    keep = slice(30, -30)  # the filters' end transients
    f = smooth if parallel else (lambda x: x)
    col = lambda xs: np.column_stack([f(x) for x in xs])[keep]
    tau = smooth(KT / RM * (v - KM * d1)) if parallel else smooth(KT / RM * v) - KT * KM / RM * d1
    return col(arm), col(pend), {k: f(x)[keep] for k, x in terms.items()}, tau[keep]


def system(paths, delay, extra, parallel):
    out = []
    for p in paths:
        arm, pend, terms, tau = rows(p, delay, parallel)
        e = np.column_stack([terms[k] for k in extra]) if extra else np.zeros((len(tau), 0))
        m = np.vstack([np.column_stack([arm, -e]), np.column_stack([pend, np.zeros_like(e)])])
        out.append((os.path.basename(p), m, np.concatenate([tau, np.zeros_like(tau)]), len(tau)))
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    data = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "../../../shared/data/qube-servo2")
    train = sorted(glob.glob(os.path.join(data, "train", "*.csv")))
    val = sorted(glob.glob(os.path.join(data, "validation", "*.csv")))
    if not train or not val:
        sys.exit(f"residuals.py: no train/ and validation/ recordings under {data}")
    lines = ["Arm residual on the validation files, mN m: RMS / largest |residual| (fit on train/).",
             "Extra terms enter as M ddq = R + tau + sum(c_k term_k); c in N m (per rad for theta).", ""]
    cases = [(0.0, []), (0.0, ["coulomb"]), (0.0, ["theta", "sin theta"]), (0.005, []),
             (0.005, ["theta", "sin theta"]), (0.005, ["theta", "sin theta", "coulomb"])]
    cases += [(dl, ["theta", "sin theta"]) for dl in (0.002, 0.004, 0.006, 0.008, 0.010)]
    for parallel, delay, extra in [(p, d, e) for p in (False, True) for d, e in cases]:
        if delay == cases[0][0] and extra == cases[0][1]:
            lines.append("filtered " + ("in parallel" if parallel else "once") + ":")
        fit = system(train, delay, extra, parallel)
        x, *_ = np.linalg.lstsq(np.vstack([m for _, m, _, _ in fit]),
                                np.concatenate([y for _, _, y, _ in fit]), rcond=None)
        cells = []
        for name, m, y, n in system(val, delay, extra, parallel):
            r = (m @ x - y)[:n] * 1e3
            cells.append(f"{name.replace('Velocity.csv', '')} {np.sqrt(np.mean(r**2)):.2f}/{np.abs(r).max():.1f}")
        coef = ", ".join(f"{k} {v:.2e}" for k, v in zip(extra, x[7:])) or "none"
        lines.append(f"delay {delay * 1e3:4.1f} ms, extra: {coef}")
        lines.append(f"   mu = {', '.join(f'{v:.3e}' for v in x[:7])}")
        lines.append("   " + "  ".join(cells))
    text = "\n".join(lines) + "\n"
    with open(os.path.join(here, "residuals.txt"), "w") as f:
        f.write(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
