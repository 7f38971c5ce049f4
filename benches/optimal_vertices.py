#!/usr/bin/env python3
"""How many optimal systems per pixel paths need (`--optimal-vertices K`):
omis renders SCENE at --max-depth D with the optimal estimator for each K,
at equal spp over several seeds, against a reference omis renders with the
balance heuristic at --reference-spp (another seed range). Prints per K the
clamped MSE (images clamped to 1), the mean ratio to the reference, the
render time and the floats per pixel of the sums buffer (`omis info`).

Needs numpy and an EXR reader (Mitsuba's Bitmap from pip mitsuba, else
imageio). Usage: benches/optimal_vertices.py SCENE.gltf
[--max-depth 8] [--size 64] [--spp 64] [--reference-spp 4096] [--seeds 3]
[--ks 1,2,3,4,6] [--omis target/release/omis]
"""
import argparse, re, subprocess, sys, tempfile
from pathlib import Path

import numpy as np


def read_exr(path):
    try:
        import mitsuba as mi

        mi.set_variant("scalar_rgb")
        return np.array(mi.Bitmap(str(path)), dtype=np.float64)[:, :, :3]
    except ImportError:
        import imageio.v3 as iio

        return np.asarray(iio.imread(path), dtype=np.float64)[:, :, :3]


def render(omis, scene, size, spp, seed, extra):
    tmp = Path(tempfile.mkdtemp())
    out = subprocess.run([omis, "render", scene, "--width", str(size), "--height", str(size), "--spp", str(spp), "--seed", str(seed), "--out", str(tmp / "o.exr"), "--png", str(tmp / "o.png")] + extra, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"optimal_vertices: omis failed: {out.stderr.strip()}")
    secs = float(re.search(r"seconds=([0-9.]+)", out.stdout).group(1))
    return read_exr(tmp / "o.exr"), secs


def main():
    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--ks", default="1,2,3,4,6")
    ap.add_argument("--omis", default=str(root / "target/release/omis"))
    a = ap.parse_args()
    depth = ["--max-depth", str(a.max_depth)]
    ref, _ = render(a.omis, a.scene, a.size, a.reference_spp, 100000, depth + ["--method", "balance"])
    clamp = lambda x: np.clip(x, 0.0, 1.0)
    print(f"{Path(a.scene).stem} {a.size}x{a.size}, max depth {a.max_depth}, optimal at {a.spp} spp (mean of {a.seeds} seeds) against balance at {a.reference_spp} spp")
    print("| K | clamped MSE | MSE / MSE(first K) | mean ratio | seconds | sums per pixel |")
    print("|---|---|---|---|---|---|")
    base = None
    for k in [int(x) for x in a.ks.split(",")]:
        extra = depth + ["--method", "optimal", "--optimal-vertices", str(k)]
        mse, ratio, secs = 0.0, 0.0, 0.0
        for s in range(1, a.seeds + 1):
            img, t = render(a.omis, a.scene, a.size, a.spp, s, extra)
            mse += float(np.mean((clamp(img) - clamp(ref)) ** 2)) / a.seeds
            ratio += float(img.mean() / ref.mean()) / a.seeds
            secs += t / a.seeds
        info = subprocess.run([a.omis, "info", a.scene, "--no-gpu", "--width", "1", "--height", "1"] + extra, capture_output=True, text=True).stdout
        floats = re.search(r"sums\s+\S+ \S+ \((\d+) floats per pixel", info)
        base = base or mse
        print(f"| {k} | {mse:.4e} | {mse / base:.3f} | {ratio:.4f} | {secs:.2f} | {floats.group(1) if floats else '?'} floats |", flush=True)


if __name__ == "__main__":
    main()
