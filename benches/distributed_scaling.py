#!/usr/bin/env python3
"""omis.distributed scaling (issue 49's goal): one render of --spp camera
samples per pixel split into W parts on a local Ray cluster of W worker
processes, for each W of --workers, timed on warm workers (a first call
per cluster compiles the kernels and loads the scene), --repeats rounds
alternating between the cluster sizes (the VM's speed drifts). Every
worker renders with LP_NUM_THREADS=--threads (1: each worker one core of
lavapipe, so W workers on W cores can scale ideally; lavapipe's default
uses every core in one process, and then two workers share them).
Prints per W the whole call's wall seconds (scheduling, sampling, merge)
and the longest part's sampling, and the speed-up over the first W
against the ideal (W / W_first). With --per-worker each W renders
W / W_first times --spp (the same samples per worker: the ideal is the
first W's time, and "of ideal" its time over W's; issue 49 bounds a
2-part render against a 1-part render of half the samples at 1.3×).
Needs Ray (pip install ./python[ray]).
Usage: benches/distributed_scaling.py [SCENE.gltf|cornell] [--spp 512]
       [--size 256] [--workers 1,2] [--repeats 2] [--threads 1] [--method optimal]
       [--per-worker]
"""
import argparse
import os
import statistics

import ray

import omis.distributed


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?", default="cornell")
    ap.add_argument("--spp", type=int, default=512)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1, help="LP_NUM_THREADS of every worker (0: lavapipe's default)")
    ap.add_argument("--method", default="optimal")
    ap.add_argument("--per-worker", action="store_true", help="--spp per worker (times W / W_first), not per render")
    a = ap.parse_args()
    scene = None if a.scene == "cornell" else a.scene
    sizes = [int(w) for w in a.workers.split(",")]
    env = {"LP_NUM_THREADS": str(a.threads)} if a.threads > 0 else {}
    kw = dict(width=a.size, height=a.size, method=a.method)
    wall = {w: [] for w in sizes}
    part = {w: [] for w in sizes}
    first = sizes[0]
    spp = {w: a.spp * w // first if a.per_worker else a.spp for w in sizes}
    for r in range(a.repeats):
        for w in sizes:
            ray.init(num_cpus=w, log_to_driver=False, runtime_env={"env_vars": env}, include_dashboard=False)
            try:
                # Warm the workers: every worker compiles and loads the scene once.
                omis.distributed.render(scene, spp=w, parts=w, **dict(kw, width=16, height=16))
                res = omis.distributed.render(scene, spp=spp[w], parts=w, **kw)
            finally:
                ray.shutdown()
            wall[w].append(res.seconds)
            part[w].append(max(res.part_seconds))
            print(f"round {r}: {w} worker(s): {res.seconds:.2f} s whole call, longest part {max(res.part_seconds):.2f} s sampling, spp={res.spp}", flush=True)
    print(f"\n{a.scene}, {a.size}x{a.size}, {a.spp} spp{' per worker' if a.per_worker else ''}, {a.method}, LP_NUM_THREADS={a.threads or 'default'}, {a.repeats} rounds (median)")
    print("| workers | whole call, s | longest part's sampling, s | speed-up (whole call) | ideal | of ideal |")
    print("|---|---|---|---|---|---|")
    for w in sizes:
        t, p = statistics.median(wall[w]), statistics.median(part[w])
        s = statistics.median(wall[first]) / t
        ideal = 1 if a.per_worker else w / first
        print(f"| {w} | {t:.2f} | {p:.2f} | {s:.2f} | {ideal:.0f} | {100 * s / ideal:.0f} % |")


if __name__ == "__main__":
    os.environ.setdefault("RAY_DEDUP_LOGS", "0")
    main()
