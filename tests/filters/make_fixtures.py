#!/usr/bin/python3
"""Reference vectors for the filter tests, from Debian's python3-scipy.

Regenerate with:  /usr/bin/python3 tests/filters/make_fixtures.py
Writes tests/filters/fixtures/*.json (committed; the tests never run Python).
"""
import json
import os

import numpy as np
import scipy
import scipy.signal as sg

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures")
os.makedirs(here, exist_ok=True)
rng = np.random.default_rng(20261212)

cases = []
for order, cutoff, fs, n in [(1, 3.0, 100.0, 40), (2, 10.0, 100.0, 333), (4, 5.0, 100.0, 1000),
                             (5, 20.0, 500.0, 257), (8, 8.0, 100.0, 1000), (8, 40.0, 1000.0, 2000),
                             (8, 2.0, 100.0, 600), (3, 0.4, 10.0, 150)]:
    t = np.arange(n) / fs
    x = np.sin(2 * np.pi * 1.3 * t) + 0.5 * np.cos(2 * np.pi * 7.1 * t) + 0.2 * rng.standard_normal(n)
    sos = sg.butter(order, cutoff, fs=fs, output="sos")
    y = sg.sosfiltfilt(sos, x)
    cases.append({"order": order, "cutoff": cutoff, "fs": fs, "x": x.tolist(), "y": y.tolist(),
                  "sos": sos.tolist()})
with open(os.path.join(here, "butterworth.json"), "w") as f:
    json.dump({"scipy": scipy.__version__, "cases": cases}, f)

diffs = []
for numtaps, fs, fpass, fstop in [(21, 100.0, 10.0, 20.0), (31, 100.0, 15.0, 25.0),
                                  (41, 1000.0, 50.0, 100.0), (20, 100.0, 10.0, 20.0),
                                  (51, 100.0, 8.0, 16.0)]:
    slope = 2 * np.pi  # desired response 2 pi f (f in Hz) -> derivative in 1/s
    h = sg.remez(numtaps, [0, fpass, fstop, fs / 2], [slope * fs, 0], type="differentiator", fs=fs)
    diffs.append({"numtaps": numtaps, "fs": fs, "pass": fpass, "stop": fstop, "h": h.tolist()})
with open(os.path.join(here, "differentiator.json"), "w") as f:
    json.dump({"scipy": scipy.__version__, "cases": diffs}, f)
print("wrote", here)
