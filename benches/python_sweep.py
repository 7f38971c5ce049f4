#!/usr/bin/env python3
"""A sweep of 5 methods x 4 spp values on the Cornell box: from Python (one
omis.Device and omis.Scene, each kernel compiled once) against the same
renders through the CLI (one process per render, EXR read back).

Usage: benches/python_sweep.py [--omis target/release/omis] [--size 128x96] [--repeats 3]
Needs the package installed (`pip install ./python`)."""
import argparse
import os
import subprocess
import tempfile
import time

import numpy as np
import omis

METHODS = ["balance", "power", "optimal", "optimal-progressive", "light-power"]
SPPS = [1, 4, 16, 64]

ap = argparse.ArgumentParser()
ap.add_argument("--omis", default="target/release/omis")
ap.add_argument("--size", default="128x96")
ap.add_argument("--repeats", type=int, default=3)
a = ap.parse_args()
w, h = map(int, a.size.split("x"))
tmp = tempfile.mkdtemp()


def python_sweep():
    t0 = time.perf_counter()
    device, scene = omis.Device(), omis.Scene.cornell()
    images = [device.render(scene, spp=n, width=w, height=h, method=m).image for m in METHODS for n in SPPS]
    return time.perf_counter() - t0, images


def cli_sweep():
    t0 = time.perf_counter()
    images = []
    for m in METHODS:
        for n in SPPS:
            out = os.path.join(tmp, "o.exr")
            subprocess.run([a.omis, "render", "--spp", str(n), "--width", str(w), "--height", str(h), "--method", m, "--out", out, "--png", os.path.join(tmp, "o.png")], check=True, capture_output=True)
            images.append(omis.read_exr(out))
    return time.perf_counter() - t0, images


py_t, cli_t = [], []
for r in range(a.repeats):
    t, pi = python_sweep()
    py_t.append(t)
    t, ci = cli_sweep()
    cli_t.append(t)
    assert all(np.array_equal(x, y) for x, y in zip(pi, ci)), "Python and CLI images differ"
d = omis.Device()
print(f"{len(METHODS)} methods x {len(SPPS)} spp values ({SPPS}), Cornell box {w}x{h}, {d.describe()}")
print(f"Python (one process, one device): {' '.join(f'{t:.2f}' for t in py_t)} s; CLI (a process per render): {' '.join(f'{t:.2f}' for t in cli_t)} s")
print(f"median: Python {np.median(py_t):.2f} s, CLI {np.median(cli_t):.2f} s, CLI / Python {np.median(cli_t) / np.median(py_t):.2f}")
