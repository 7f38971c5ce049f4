#!/usr/bin/env python3
"""Issue 43's overlapping hall: every method converges to the same image
where emitters overlap, and the default is no noisier than power with
bsdf + light-uniform.

The hall: `omis gen-scene lights hall.gltf --count 99856 --light-size 0.3`
(316 x 316 lights at 12 cm pitch, edges 9-30 cm, so neighbours overlap in
the plane under the ceiling). Two references at --reference-spp (the
default method and power with bsdf + light-uniform, their own seeds),
then each method at --spp over --seeds seeds: the image's mean (against
the references' means) and the MSE of images clamped to 1 against the
mean of both references. Prints one row per method.

Needs the package installed (`pip install ./python`). Usage:
benches/overlap_hall.py HALL.gltf [--size 96x64] [--spp 64]
[--reference-spp 2048] [--seeds 4]
"""
import argparse
import time

import numpy as np
import omis

ap = argparse.ArgumentParser()
ap.add_argument("scene")
ap.add_argument("--size", default="96x64")
ap.add_argument("--spp", type=int, default=64)
ap.add_argument("--reference-spp", type=int, default=2048)
ap.add_argument("--seeds", type=int, default=4)
a = ap.parse_args()
w, h = map(int, a.size.split("x"))

device = omis.Device()
scene = omis.Scene(a.scene)
print(f"adapter: {device.describe()}")
print(f"scene: {a.scene}, {w}x{h}, {a.spp} spp x {a.seeds} seeds, references {a.reference_spp} spp")

METHODS = [
    ("default (optimal)", dict()),
    ("power bsdf+light-uniform", dict(method="power", techniques="bsdf,light-uniform")),
    ("bsdf", dict(method="bsdf")),
    ("light-uniform", dict(method="light-uniform")),
    ("light-bvh-trained", dict(method="light-bvh-trained")),
    ("optimal bsdf+light-uniform", dict(method="optimal", techniques="bsdf,light-uniform")),
]


def render(spp, seed, kw):
    t = time.perf_counter()
    r = device.render(scene, spp=spp, width=w, height=h, seed=seed, **kw)
    return np.asarray(r.image, dtype=np.float64)[:, :, :3], time.perf_counter() - t


refs = []
for name, kw in METHODS[:2]:
    img, s = render(a.reference_spp, 10_000, kw)
    refs.append(img)
    print(f"reference {name}: mean {img.mean():.5f} ({s:.1f} s)")
ref = 0.5 * (refs[0] + refs[1])
ref_c = np.clip(ref, 0.0, 1.0)
print(f"references differ by {refs[0].mean() / refs[1].mean() - 1.0:+.4%} in mean; clamped MSE between them {np.mean((np.clip(refs[0], 0, 1) - np.clip(refs[1], 0, 1)) ** 2):.3e}")
print(f"{'method':<28} {'mean':>8} {'±':>8} {'/ref':>8} {'clamped MSE':>12} {'s':>6}")
for name, kw in METHODS:
    means, mses, secs = [], [], []
    for seed in range(a.seeds):
        img, s = render(a.spp, 1 + seed, kw)
        means.append(img.mean())
        mses.append(np.mean((np.clip(img, 0.0, 1.0) - ref_c) ** 2))
        secs.append(s)
    m = float(np.mean(means))
    se = float(np.std(means, ddof=1) / np.sqrt(len(means))) if len(means) > 1 else float("nan")
    print(f"{name:<28} {m:8.5f} {se:8.5f} {m / ref.mean():8.4f} {np.median(mses):12.3e} {np.median(secs):6.2f}")
