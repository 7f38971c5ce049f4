#!/usr/bin/env python3
"""Adaptive against fixed allocation (issue 47) at equal spp, timed: per
scene a reference (balance, --reference-spp, seed 1), then --pairs
alternating pairs of fixed and adaptive renders (seeds 100 + k, the same
seed for both of a pair) with the scene's default technique set; prints
per pair the sampling seconds, the clamped MSE and the efficiency
(MSE × seconds of fixed over adaptive: > 1 means adaptive wins), the
median over pairs, and the rays per camera sample adaptive drew; per
pair also adaptive's predicted gain over the set's counts and whether it
kept them (`--min-gain`, the CLI's `--allocation-min-gain`).
Needs the omis Python package (pip install ./python).
Usage: benches/allocation.py [SCENE.gltf|cornell ...] [--size 128] [--spp 64]
       [--method optimal] [--pilot-spp 8] [--tile 8] [--pairs 3] [--reference-spp 4096]
       [--env FILE.exr] [--max-depth 2] [--costs "rays;measured;C,C1,..."] [--min-gain 1.1]
With several --costs (separated by ";"), each pair renders
adaptive once per cost model, in turn, after the fixed render.
"""
import argparse
import statistics

import omis


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=["cornell"])
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--method", default="optimal")
    ap.add_argument("--pilot-spp", type=int, default=8)
    ap.add_argument("--tile", type=int, default=8)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--reference-spp", type=int, default=4096)
    ap.add_argument("--env", default=None)
    ap.add_argument("--max-depth", type=int, default=2)
    ap.add_argument("--costs", default="rays", help="';'-separated --allocation-costs to compare")
    ap.add_argument("--min-gain", type=float, default=1.1, help="--allocation-min-gain (0: take every choice)")
    a = ap.parse_args()
    dev = omis.Device()
    print(f"adapter: {dev.describe()}")
    costs = a.costs.split(";")
    print("scene,size,spp,method,max_depth,costs,pair,fixed_s,adaptive_s,fixed_mse_clamped,adaptive_mse_clamped,efficiency,predicted_gain,kept_set")
    for name in a.scenes:
        scene = omis.Scene.cornell() if name == "cornell" else omis.Scene(name, env=a.env) if a.env else omis.Scene(name)
        size = dict(width=a.size, height=a.size)
        d = dict(max_depth=a.max_depth)
        ref = dev.render(scene, spp=a.reference_spp, method="balance", seed=1, **size, **d).image
        kw = dict(spp=a.spp, method=a.method, **size, **d)
        # Build and warm both kernels before timing.
        dev.render(scene, spp=2, method=a.method, width=16, height=16, **d)
        dev.render(scene, spp=2, method=a.method, width=16, height=16, allocation="adaptive", pilot_spp=1, allocation_tile=a.tile, **d)
        eff = {c: [] for c in costs}
        means = {}
        for k in range(a.pairs):
            f = dev.render(scene, seed=100 + k, **kw)
            mf = omis.metrics(f.image, ref)["mse_clamped"]
            for c in costs:
                ad = dev.render(scene, seed=100 + k, allocation="adaptive", pilot_spp=a.pilot_spp, allocation_tile=a.tile, allocation_costs=c, allocation_min_gain=a.min_gain, **kw)
                ma = omis.metrics(ad.image, ref)["mse_clamped"]
                e = (mf * f.seconds) / max(ma * ad.seconds, 1e-30)
                eff[c].append(e)
                means[c] = {n: round(float(v.mean()), 3) for n, v in ad.aov.items()}
                print(f"{name},{a.size},{a.spp},{a.method},{a.max_depth},{c},{k},{f.seconds:.3f},{ad.seconds:.3f},{mf:.4e},{ma:.4e},{e:.3f},{ad.predicted_gain},{ad.kept_set}")
        for c in costs:
            print(f"# {name} costs {c}: median efficiency {statistics.median(eff[c]):.3f}; adaptive mean n_i {means[c]}")


if __name__ == "__main__":
    main()
