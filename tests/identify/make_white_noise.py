#!/usr/bin/python3
"""Voltage-driven recordings of the SPEC model, simulated by scipy (an independent simulator).

The QUBE-Servo 2's experiments without their unknowns: the DC motor tau = kt (V - km dy1) / Rm,
QUBE-scale parameters, 2048-count encoders (floor), released at rest hanging down, the voltage
held for each sample period:
  - white_noise_{100,500}hz: drawn uniformly in [-2.5, 2.5] V every sample (content up to fs/2,
    far above the filters' 15 Hz cut-off), as the QUBE's white-noise files;
  - steps_500hz: two slow sines plus a +-1.5 V square wave switching every 1.5 s (out-of-band
    content only around the switches);
  - disturbed_100hz: white noise as above plus an arm disturbance torque of +-10 mN m that
    switches sign at 3 random times inside every sample period (a model error that is not held);
  - spring_100hz: white noise as above on a plant with a spring on the arm, the torque -ks y1
    with ks = 2 mN m/rad (furuta-pendulum+spring, as the QUBE's residuals show).
Used by tests/filters/derivative_pipeline_test.cpp and tests/identify/identify_test.cpp: the
filters' bounds break under such inputs, and the input's own check must say where.

Regenerate with:  /usr/bin/python3 tests/identify/make_white_noise.py
Writes tests/identify/fixtures/NAME.{csv,meta.json,truth.json} (committed), and
.states.csv: the true state at each sample time and the accelerations just before and after it
(the held voltage switches there), for the tests of the filters' bounds.
"""
import json
import os

import numpy as np
from scipy.integrate import solve_ivp

KT, KM, RM = 0.042, 0.042, 8.4
P = {"mu1": 1.0e-4, "mu2": 3.2e-4, "mu3": 1.45e-4, "mu4": 1.4e-4, "mug": 0.017,
     "fv1": 1.5e-4, "fv2": 1.3e-5}
CPR = 2048
here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures")


def rhs(_, y, v, w=0.0, ks=0.0):
    mu1, mu2, mu3, mu4, mug, fv1, fv2 = (P[k] for k in ("mu1", "mu2", "mu3", "mu4", "mug", "fv1", "fv2"))
    s, c = np.sin(y[2]), np.cos(y[2])
    tau = KT * (v - KM * y[1]) / RM + w - ks * y[0]
    m11, m12, m22 = mu2 + mu1 * s * s, mu3 * c, mu4
    r1 = mu3 * s * y[3] ** 2 - 2 * mu1 * s * c * y[1] * y[3] + tau - fv1 * y[1]
    r2 = mu1 * s * c * y[1] ** 2 - fv2 * y[3] - mug * s
    det = m11 * m22 - m12 * m12
    return [y[1], (m22 * r1 - m12 * r2) / det, y[3], (m11 * r2 - m12 * r1) / det]


def record(name, fs, seconds, voltage, disturbance=None, ks=0.0):
    """disturbance: (W, rng): an arm torque of +-W N m that switches sign at 3 random times in
    every sample period (not held: the model error a tube must hold as varying); ks: the arm's
    spring (N m/rad)."""
    n = int(round(seconds * fs)) + 1
    v = voltage(np.arange(n) / fs)
    y, h = np.zeros(4), 1.0 / fs
    step = 2 * np.pi / CPR
    rows, states = [], []
    for k in range(n):
        rows.append((k * h, np.floor(y[0] / step) * step, np.floor(y[2] / step) * step, v[k]))
        before, after = rhs(0, y, v[k - 1] if k > 0 else v[k], 0.0, ks), rhs(0, y, v[k], 0.0, ks)
        states.append((k * h, *y, before[1], after[1], before[3], after[3]))
        if disturbance is None:
            y = solve_ivp(rhs, (0, h), y, args=(v[k], 0.0, ks), rtol=1e-11, atol=1e-13).y[:, -1]
            continue
        big_w, rng = disturbance
        cuts = np.concatenate(([0.0], np.sort(rng.uniform(0.0, h, 3)), [h]))
        sign = rng.choice([-1.0, 1.0])
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b > a:
                y = solve_ivp(rhs, (0, b - a), y, args=(v[k], sign * big_w), rtol=1e-11,
                              atol=1e-13).y[:, -1]
            sign = -sign
    name = os.path.join(here, name)
    with open(name + ".csv", "w") as f:
        f.write("t,y1,y3,voltage\n")
        for r in rows:
            f.write(",".join(repr(float(x)) for x in r) + "\n")
    with open(name + ".states.csv", "w") as f:
        f.write("t,y1,y2,y3,y4,ddy1_before,ddy1_after,ddy3_before,ddy3_after\n")
        for r in states:
            f.write(",".join(repr(float(x)) for x in r) + "\n")
    with open(name + ".meta.json", "w") as f:
        json.dump({"encoder_cpr": CPR, "encoder_convention": "floor", "actuator": "voltage",
                   "kt": KT, "km": KM, "rm": RM}, f, indent=1)
    with open(name + ".truth.json", "w") as f:
        truth = {k: [x, x] for k, x in P.items()}
        if ks > 0.0:
            truth["ks"] = [ks, ks]
        json.dump({"model": "furuta-pendulum+spring" if ks > 0.0 else "furuta-pendulum",
                   "simulator": "scipy solve_ivp, rtol 1e-11", "parameters": truth}, f, indent=1)


os.makedirs(here, exist_ok=True)
record("white_noise_100hz", 100.0, 15.0, lambda t: np.random.default_rng(1).uniform(-2.5, 2.5, t.size))
record("white_noise_500hz", 500.0, 6.0, lambda t: np.random.default_rng(2).uniform(-2.5, 2.5, t.size))
record("steps_500hz", 500.0, 6.0, lambda t: 1.5 * np.sin(2 * np.pi * 0.7 * t) + np.sin(2 * np.pi * 1.9 * t)
       + 1.5 * np.where(np.floor(t / 1.5) % 2 == 0, 1.0, -1.0))
record("disturbed_100hz", 100.0, 6.0, lambda t: np.random.default_rng(3).uniform(-2.5, 2.5, t.size),
       (0.01, np.random.default_rng(4)))
record("spring_100hz", 100.0, 15.0, lambda t: np.random.default_rng(5).uniform(-2.5, 2.5, t.size),
       ks=2.0e-3)
print("wrote", here)
