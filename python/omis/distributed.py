"""omis on a Ray cluster: a render split into parts of distinct seeds, each
a Ray task on its own worker, whose per-pixel sums merge exactly
(`omis.merge`, as `omis merge` does).

    import omis.distributed
    r = omis.distributed.render("assets/many-lights.gltf", spp=256, parts=8)
    r.image, r.spp, r.seeds, r.seconds, r.msamples_per_s

Needs Ray (`pip install ./python[ray]`). It uses the cluster `ray.init`
connected to, or starts a local one. The scene's files (the glTF or GLB,
the buffers and images a .gltf names by relative uri, the environment map)
go to the object store once per call; each worker process keeps one
`omis.Device` and the scenes it loaded, so a later call on the same
workers compiles and trains nothing again. A part whose worker dies is
retried (`max_retries`) with its own seed, so the merged image is the
image of an undisturbed run; a part that fails with an error of omis
(a bad scene, bad settings) fails the call with that error at once.
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Union
from urllib.parse import unquote

import numpy as np

import omis

# Per worker process: one device (its kernels compiled once) and the scenes
# it loaded, by the hash of their files.
_DEVICE: Optional["omis.Device"] = None
_SCENES: Dict[str, "omis.Scene"] = {}

# Device.render's arguments a part sets itself.
_OWN = ("spp", "seed", "accumulators", "progress", "seconds")


@dataclass
class Render:
    """A distributed render: omis.Render's attributes for the merged image,
    and what the parts took."""

    image: np.ndarray
    """float32 (height, width, 3), as Device.render's."""
    aov: Dict[str, np.ndarray]
    """The merged AOV layers (aov=True), as Device.render's."""
    seconds: float
    """Wall time of the whole call (scheduling, set-up, sampling, merge)."""
    setup_seconds: float
    """The longest set-up of a part (device, upload, training, kernels)."""
    training_seconds: float
    """The longest training of a part."""
    msamples_per_s: float
    """Summed over the parts: Σ width × height × spp_i / seconds_i / 1e6."""
    spp: int
    width: int
    height: int
    seed: int
    """The first part's seed (part i: seed + i)."""
    method: str
    techniques: str
    seeds: List[int]
    part_seconds: List[float]
    """Each part's sampling seconds (omis.Render.seconds of its part), in seed order."""
    merged: "omis.Accumulators"

    def accumulators(self) -> "omis.Accumulators":
        """The merged per-pixel sums (as omis.Render.accumulators())."""
        return self.merged


def _ray():
    try:
        import ray
    except ImportError as e:
        raise ImportError("omis.distributed needs Ray: pip install ./python[ray]") from e
    return ray


def _cpu_threads(num_gpus: float, num_cpus: float, job_env: Dict[str, str]) -> Optional[str]:
    """LP_NUM_THREADS for the parts on a CPU driver (no GPU asked): the
    cores each task reserves, so that W parts on W cores do not all run
    lavapipe's default of every core and share them (as Ray sets
    OMP_NUM_THREADS for its tasks). None where a GPU
    renders, a task reserves less than a core, or the user set it (the
    driver's environment or the job's runtime_env)."""
    if num_gpus or num_cpus < 1 or "LP_NUM_THREADS" in os.environ or "LP_NUM_THREADS" in job_env:
        return None
    return str(int(num_cpus))


def _scene_files(scene: Optional[Union[str, os.PathLike]], env: Optional[Union[str, os.PathLike]]) -> Dict[str, bytes]:
    """Relative names -> bytes of every file the scene is read from."""
    files: Dict[str, bytes] = {}
    if scene is not None:
        path = Path(scene)
        files[path.name] = path.read_bytes()
        if path.suffix.lower() == ".gltf":
            doc = json.loads(files[path.name])
            for item in list(doc.get("buffers", [])) + list(doc.get("images", [])):
                uri = item.get("uri")
                if not isinstance(uri, str) or uri.startswith("data:") or "://" in uri:
                    continue
                rel = Path(unquote(uri))
                if rel.is_absolute() or ".." in rel.parts:
                    continue  # read from the same path on every worker
                files[rel.as_posix()] = (path.parent / rel).read_bytes()
    if env is not None:
        files["env/" + Path(env).name] = Path(env).read_bytes()
    return files


class _Progress:
    """Camera samples per pixel done, per part (a Ray actor the parts report to)."""

    def __init__(self) -> None:
        self.done: Dict[int, int] = {}

    def set(self, seed: int, done: int) -> None:
        self.done[seed] = done

    def total(self) -> int:
        return sum(self.done.values())


def _part(files: Dict[str, bytes], key: str, scene_name: Optional[str], env_name: Optional[str], env_kw: Dict[str, float], spp: int, seed: int, kw: Dict[str, Any], meter: Any = None, shared_dir: Optional[str] = None):
    """One part on a worker: its accumulator file's bytes (with shared_dir:
    the path of the file it wrote there) and its seconds."""
    global _DEVICE
    kill = os.environ.get("_OMIS_DISTRIBUTED_KILL_ONCE")  # tests/: a worker dies once
    if kill:
        marker, victim = kill.rsplit(":", 1)
        if int(victim) == seed and not os.path.exists(marker):
            Path(marker).write_text(str(os.getpid()))
            os.kill(os.getpid(), 9)
    if _DEVICE is None:
        _DEVICE = omis.Device()
    scene = _SCENES.get(key)
    if scene is None:
        d = Path(tempfile.mkdtemp(prefix="omis-scene-"))
        atexit.register(shutil.rmtree, d, True)
        for name, data in files.items():
            (d / name).parent.mkdir(parents=True, exist_ok=True)
            (d / name).write_bytes(data)
        env = d / env_name if env_name else None
        scene = omis.Scene(d / scene_name, env=env, **env_kw) if scene_name else omis.Scene.cornell(env=env, **env_kw)
        _SCENES[key] = scene
    report = None if meter is None else (lambda done, total: meter.set.remote(seed, done))
    r = _DEVICE.render(scene, spp=spp, seed=seed, accumulators=True, progress=report, **kw)
    about = {k: getattr(r, k) for k in ("seconds", "setup_seconds", "training_seconds", "width", "height", "method", "techniques")}
    if shared_dir is not None:
        # The writer is atomic (a temporary file renamed when complete,
        # src/util/atomic_file.rs): a retried part replaces its own file,
        # and a worker killed mid-write leaves none behind.
        final = Path(shared_dir) / f"part-{seed}.omisacc"
        r.accumulators().write(final)
        return str(final), about
    with tempfile.TemporaryDirectory(prefix="omis-part-") as t:
        p = Path(t) / "part.omisacc"
        r.accumulators().write(p)
        return p.read_bytes(), about


def render(
    scene: Optional[Union[str, os.PathLike]] = None,
    spp: int = 64,
    *,
    parts: int = 2,
    seed: int = 0,
    env: Optional[Union[str, os.PathLike]] = None,
    env_strength: float = 1.0,
    env_rotation: float = 0.0,
    num_gpus: Optional[float] = None,
    num_cpus: float = 1,
    max_retries: int = 3,
    progress: Optional[Callable[[int, int], Any]] = None,
    shared_dir: Optional[Union[str, os.PathLike]] = None,
    **kw: Any,
) -> Render:
    """Render `scene` (a .gltf/.glb path; None: the Cornell box) with `spp`
    camera samples per pixel in `parts` Ray tasks, part i with seed
    seed + i and spp // parts samples (the first spp % parts one more),
    merged exactly. Other keyword arguments are Device.render's (method,
    techniques, width, aov, max_depth, ...); env, env_strength and
    env_rotation are omis.Scene's. Each task asks for `num_gpus` (default:
    1 when the cluster has GPUs, else 0) and `num_cpus` (without a GPU,
    its workers run lavapipe with that many threads, LP_NUM_THREADS,
    unless the environment sets it). progress(done,
    spp) is called as the parts report their batches (done: camera samples
    per pixel over all parts, never decreasing; a retried part's samples
    count again only past what it had reached), last with (spp, spp).
    shared_dir: a directory every worker and the driver see at the same
    path (a shared file system): each part writes its sums there as
    part-SEED.omisacc and the driver merges them from there, instead of
    their bytes travelling through the object store (large images; the
    files stay).
    Raises the first part's omis error (ValueError, OSError,
    omis.GpuError) and cancels the others."""
    ray = _ray()
    bad = [k for k in kw if k in _OWN]
    if bad:
        raise ValueError(f"omis.distributed.render sets {', '.join(bad)} per part itself")
    if not isinstance(parts, int) or parts < 1 or not isinstance(spp, int) or spp < parts:
        raise ValueError(f"parts must be at least 1 and at most spp (parts={parts}, spp={spp})")
    shared = None
    if shared_dir is not None:
        shared = str(Path(shared_dir).resolve())
        if not Path(shared).is_dir():
            raise ValueError(f"shared_dir {shared_dir} is not a directory")
    t0 = time.perf_counter()
    files = _scene_files(scene, env)
    key = hashlib.sha256(json.dumps([sorted((k, hashlib.sha256(v).hexdigest()) for k, v in files.items()), env_strength, env_rotation]).encode()).hexdigest()
    if not ray.is_initialized():
        ray.init(log_to_driver=False)
    if num_gpus is None:
        num_gpus = 1 if ray.cluster_resources().get("GPU", 0) > 0 else 0
    opts: Dict[str, Any] = dict(num_gpus=num_gpus, num_cpus=num_cpus, max_retries=max_retries)
    threads = _cpu_threads(num_gpus, num_cpus, (ray.get_runtime_context().runtime_env or {}).get("env_vars") or {})
    if threads is not None:
        opts["runtime_env"] = {"env_vars": {"LP_NUM_THREADS": threads}}
    task = ray.remote(**opts)(_part)
    files_ref = ray.put(files)
    scene_name = Path(scene).name if scene is not None else None
    env_name = "env/" + Path(env).name if env is not None else None
    env_kw = {"env_strength": env_strength, "env_rotation": env_rotation}
    seeds = [seed + i for i in range(parts)]
    spps = [spp // parts + (1 if i < spp % parts else 0) for i in range(parts)]
    meter = ray.remote(num_cpus=0)(_Progress).remote() if progress is not None else None
    refs = [task.remote(files_ref, key, scene_name, env_name, env_kw, n, s, kw, meter, shared) for n, s in zip(spps, seeds)]
    results: Dict[Any, Any] = {}
    pending = list(refs)
    shown = 0
    while pending:
        ready, pending = ray.wait(pending, num_returns=1, timeout=None if meter is None else 0.25)
        for ref in ready:
            try:
                results[ref] = ray.get(ref)
            except Exception as e:
                for r in pending:
                    ray.cancel(r, force=True)
                cause = getattr(e, "cause", None)
                raise (cause if isinstance(cause, BaseException) else e) from None
        if meter is not None:
            done = ray.get(meter.total.remote()) if pending else spp
            if done > shown:
                shown = min(done, spp)
                progress(shown, spp)
    with tempfile.TemporaryDirectory(prefix="omis-merge-") as t:
        accs = []
        for i, r in enumerate(refs):
            if shared is not None:
                p = Path(results[r][0])
            else:
                p = Path(t) / f"part-{i}.omisacc"
                p.write_bytes(results[r][0])
            accs.append(omis.Accumulators.read(p))
        merged = omis.merge(accs) if len(accs) > 1 else accs[0]
    about = [results[r][1] for r in refs]
    rate = sum(a["width"] * a["height"] * n / max(a["seconds"], 1e-12) for a, n in zip(about, spps)) / 1e6
    return Render(
        image=merged.image,
        aov=merged.aov if kw.get("aov") else {},
        seconds=time.perf_counter() - t0,
        setup_seconds=max(a["setup_seconds"] for a in about),
        training_seconds=max(a["training_seconds"] for a in about),
        msamples_per_s=rate,
        spp=merged.spp,
        width=about[0]["width"],
        height=about[0]["height"],
        seed=seed,
        method=about[0]["method"],
        techniques=about[0]["techniques"],
        seeds=merged.seeds,
        part_seconds=[a["seconds"] for a in about],
        merged=merged,
    )
