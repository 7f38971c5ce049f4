#!/usr/bin/env python3
"""omis against Mitsuba 3 on the same CPU: the same glTF scene (Lambertian
materials and emitters) at the same size and spp, Mitsuba's `direct`
integrator (1 emitter + 1 BSDF sample, power heuristic) against omis `power`
with BSDF + uniform light selection (Mitsuba selects emitters uniformly).
Prints both Msamples/s, the ratio, and the relMSE between the two images
(both noisy: relMSE of two independent renders at equal spp is about twice
each one's own), plus the ratio of their mean radiance (1 when they agree).

Needs: pip install mitsuba==3.9.1 drjit==1.5.0; for the LLVM variant on
Debian 12: apt-get install libllvm19 (the script sets DRJIT_LIBLLVM_PATH).
With --max-depth D (Mitsuba's convention: 1 = emitters seen, 2 = direct,
-1 = unbounded) Mitsuba runs its `path` integrator (max_depth D, rr_depth
--rr-depth, default 5) and omis renders `--max-depth D --rr-depth R`, both
with the power heuristic; the worst 16x16 block's relative difference of
the two images is printed too.
Usage: benches/vs_mitsuba.py [SCENE.gltf ...] [--suite] [--size 256] [--spp 64]
       [--variant llvm_ad_rgb] [--omis target/release/omis] [--repeats 3]
       [--max-depth D] [--rr-depth R] [--reference-spp N --seeds S]
--reference-spp adds the clamped MSE at --spp of Mitsuba, omis power and
omis optimal (the default technique set) against a Mitsuba reference
and their equal-time efficiency against Mitsuba (MSE x seconds)
(--omis-method "METHOD[:TECHNIQUES] [OMIS ARGS]", repeatable, names other
omis methods, e.g. "optimal --allocation adaptive";
--mse-only skips the timed renders).
--suite measures the Cornell box, the many-light corridor, the staircase
interior and the million-triangle hall (the last two from `omis gen-scene`)
and prints one table with the adapter's driver.
Only glTF files with embedded (data:) or side-by-side .bin buffers, no
textures; node matrices / TRS are applied; the first camera is used.
"""
import argparse, base64, json, os, re, subprocess, sys, tempfile, time
from pathlib import Path

import numpy as np

LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"


def load_gltf(path):
    g = json.loads(Path(path).read_text())
    bufs = []
    for b in g["buffers"]:
        uri = b["uri"]
        if uri.startswith("data:"):
            bufs.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            bufs.append((Path(path).parent / uri).read_bytes())

    def accessor(i):
        a = g["accessors"][i]
        v = g["bufferViews"][a["bufferView"]]
        comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
        dtype = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}[a["componentType"]]
        off = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        stride = v.get("byteStride", 0)
        item = np.dtype(dtype).itemsize * comps
        raw = bufs[v["buffer"]]
        if stride and stride != item:
            rows = [np.frombuffer(raw, dtype, comps, off + k * stride) for k in range(a["count"])]
            return np.array(rows)
        return np.frombuffer(raw, dtype, a["count"] * comps, off).reshape(a["count"], comps) if comps > 1 else np.frombuffer(raw, dtype, a["count"], off)

    def local(n):
        if "matrix" in n:
            return np.array(n["matrix"], dtype=np.float64).reshape(4, 4).T
        t = np.array(n.get("translation", [0, 0, 0]), dtype=np.float64)
        x, y, z, w = n.get("rotation", [0, 0, 0, 1])
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        s = np.array(n.get("scale", [1, 1, 1]), dtype=np.float64)
        m = np.eye(4)
        m[:3, :3] = r * s
        m[:3, 3] = t
        return m

    meshes, camera = [], None
    scene = g["scenes"][g.get("scene", 0)]

    def visit(i, parent):
        nonlocal camera
        n = g["nodes"][i]
        m = parent @ local(n)
        if "camera" in n and camera is None:
            camera = (m, g["cameras"][n["camera"]]["perspective"])
        if "mesh" in n:
            for p in g["meshes"][n["mesh"]]["primitives"]:
                pos = accessor(p["attributes"]["POSITION"]).astype(np.float64)
                pos = (np.c_[pos, np.ones(len(pos))] @ m.T)[:, :3]
                idx = accessor(p["indices"]).astype(np.uint32).reshape(-1, 3) if "indices" in p else np.arange(len(pos), dtype=np.uint32).reshape(-1, 3)
                if np.linalg.det(m[:3, :3]) < 0:
                    idx = idx[:, ::-1].copy()
                mat = g["materials"][p["material"]] if "material" in p else {}
                base = mat.get("pbrMetallicRoughness", {}).get("baseColorFactor", [1, 1, 1, 1])[:3]
                emis = np.array(mat.get("emissiveFactor", [0, 0, 0])) * mat.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
                meshes.append((pos.astype(np.float32), idx, base, emis, mat))
        for c in n.get("children", []):
            visit(c, m)

    for i in scene["nodes"]:
        visit(i, np.eye(4))
    if camera is None:
        sys.exit("vs_mitsuba: the scene has no camera")
    return meshes, camera


def glass_bsdf(mat, base):
    """A glTF transmission material (KHR_materials_transmission, _ior, _volume) as Mitsuba's
    dielectric (a volume; its attenuation an absorbing homogeneous interior medium) or
    thindielectric (no volume), the base colour as specular_transmittance; rough transmission
    as roughdielectric with alpha = roughness^2. (None, {}) for any other material."""
    ext = mat.get("extensions", {})
    t = ext.get("KHR_materials_transmission")
    if t is None or t.get("transmissionFactor", 0.0) <= 0.0:
        return None, {}
    if t.get("transmissionFactor") != 1.0 or mat.get("pbrMetallicRoughness", {}).get("metallicFactor", 1.0) != 0.0:
        sys.exit("vs_mitsuba: only transmissionFactor 1 with metallicFactor 0 is mapped")
    ior = ext.get("KHR_materials_ior", {}).get("ior", 1.5)
    rough = mat.get("pbrMetallicRoughness", {}).get("roughnessFactor", 1.0)
    tint = {"type": "rgb", "value": [float(c) for c in base]}
    vol = ext.get("KHR_materials_volume")
    if vol is None or vol.get("thicknessFactor", 0.0) <= 0.0:
        return {"type": "thindielectric", "int_ior": ior, "ext_ior": 1.0, "specular_transmittance": tint}, {}
    bsdf = {"type": "dielectric", "int_ior": ior, "ext_ior": 1.0, "specular_transmittance": tint}
    if rough > 0.0:
        bsdf = {"type": "roughdielectric", "distribution": "ggx", "alpha": rough * rough, "int_ior": ior, "ext_ior": 1.0, "specular_transmittance": tint}
    extra = {}
    colour, dist = vol.get("attenuationColor", [1.0, 1.0, 1.0]), vol.get("attenuationDistance")
    if dist is not None and min(colour) < 1.0:
        sigma = [-np.log(max(c, 1e-6)) / dist for c in colour]
        # Mitsuba reads an RGB sigma_t as a reflectance (at most 1): normalised, with its maximum as `scale`.
        top = max(sigma)
        extra["interior"] = {"type": "homogeneous", "albedo": 0.0, "sigma_t": {"type": "rgb", "value": [c / top for c in sigma]}, "scale": top}
    return bsdf, extra


def mitsuba_scene(mi, meshes, camera, size, spp, max_depth=None, rr_depth=5):
    m, persp = camera
    # glTF cameras look down −Z with +Y up; Mitsuba's look down +Z: flip X and Z.
    to_world = m @ np.diag([-1.0, 1.0, -1.0, 1.0])
    if max_depth is None:
        integrator = {"type": "direct", "emitter_samples": 1, "bsdf_samples": 1}
    else:
        integrator = {"type": "path", "max_depth": max_depth, "rr_depth": rr_depth}
    d = {
        "type": "scene",
        "integrator": integrator,
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": float(np.degrees(persp["yfov"])),
            "near_clip": float(persp.get("znear", 0.01)),
            "to_world": mi.ScalarTransform4f(to_world.tolist()),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }
    tmp = Path(tempfile.mkdtemp())
    if any("interior" in glass_bsdf(mat, base)[1] for (_, _, base, _, mat) in meshes) and max_depth is not None:
        # Absorbing glass: its medium needs the volumetric path tracer (the same paths otherwise).
        d["integrator"]["type"] = "volpath"
    for k, (pos, idx, base, emis, mat) in enumerate(meshes):
        # Binary PLY: the portable way to hand Mitsuba a triangle mesh with its BSDF and emitter.
        ply = tmp / f"mesh{k}.ply"
        header = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(pos)}\nproperty float x\nproperty float y\nproperty float z\nelement face {len(idx)}\nproperty list uchar uint vertex_indices\nend_header\n"
        faces = np.zeros(len(idx), dtype=[("n", "u1"), ("v", "<u4", 3)])
        faces["n"] = 3
        faces["v"] = idx
        ply.write_bytes(header.encode() + pos.astype("<f4").tobytes() + faces.tobytes())
        bsdf, extra = glass_bsdf(mat, base)
        shape = {"type": "ply", "filename": str(ply), "face_normals": True, "bsdf": bsdf or {"type": "diffuse", "reflectance": {"type": "rgb", "value": [float(c) for c in base]}}}
        shape.update(extra)
        if emis.max() > 0:
            shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": [float(c) for c in emis]}}
        d[f"mesh{k}"] = shape
    return mi.load_dict(d)


def worst_block(a, b, n=16):
    """The largest relative difference of n x n block means (luminance) of a against b."""
    lum = lambda x: x @ np.array([0.2126, 0.7152, 0.0722])
    la, lb = lum(a), lum(b)
    h, w = la.shape
    worst = 0.0
    for y in range(0, h - n + 1, n):
        for x in range(0, w - n + 1, n):
            mb = lb[y : y + n, x : x + n].mean()
            if mb > 1e-4:
                worst = max(worst, abs(la[y : y + n, x : x + n].mean() / mb - 1.0))
    return worst


def measure(mi, omis, scene_path, size, spp, repeats, variant, max_depth=None, rr_depth=5):
    """(Mitsuba seconds, omis seconds, relMSE, mean ratio RGB, triangles, worst block) of one scene."""
    meshes, camera = load_gltf(scene_path)
    # omis first: Dr.Jit's worker threads may still spin after Mitsuba's renders.
    tmp = Path(tempfile.mkdtemp())
    times, img_om = [], None
    depth = [] if max_depth is None else ["--max-depth", str(max_depth), "--rr-depth", str(rr_depth)]
    for r in range(repeats + 1):  # the first run compiles the kernel
        out = subprocess.run([omis, "render", scene_path, "--width", str(size), "--height", str(size), "--spp", str(spp), "--method", "power", "--techniques", "bsdf,light-uniform", "--seed", str(r + 1), "--out", str(tmp / "omis.exr"), "--png", str(tmp / "omis.png")] + depth, capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"vs_mitsuba: omis failed: {out.stderr.strip()}")
        m = re.search(r"seconds=([0-9.]+)", out.stdout)
        if r > 0:
            times.append(float(m.group(1)))
        if img_om is None:
            img_om = np.array(mi.Bitmap(str(tmp / "omis.exr")), dtype=np.float64)[:, :, :3]
    t_om = min(times)
    scene = mitsuba_scene(mi, meshes, camera, size, spp, max_depth, rr_depth)
    mi.render(scene, spp=spp, seed=0)  # JIT warm-up
    times, img_mi = [], None
    for r in range(repeats):
        t0 = time.perf_counter()
        img = mi.render(scene, spp=spp, seed=r + 1)
        arr = np.array(img)  # forces evaluation
        times.append(time.perf_counter() - t0)
        img_mi = arr if img_mi is None else img_mi
    t_mi = min(times)
    img_mi = img_mi[:, :, :3].astype(np.float64)
    relmse = float(np.mean((img_om - img_mi) ** 2 / (img_mi**2 + 0.01)))
    mean_ratio = img_om.mean(axis=(0, 1)) / np.maximum(img_mi.mean(axis=(0, 1)), 1e-12)
    return t_mi, t_om, relmse, mean_ratio, sum(len(m[1]) for m in meshes), worst_block(img_om, img_mi)


def omis_render(omis, scene_path, size, spp, seed, extra):
    """The EXR of one omis render and its sampling seconds (`seconds=`)."""
    tmp = Path(tempfile.mkdtemp())
    out = subprocess.run([omis, "render", scene_path, "--width", str(size), "--height", str(size), "--spp", str(spp), "--seed", str(seed), "--out", str(tmp / "o.exr"), "--png", str(tmp / "o.png")] + extra, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"vs_mitsuba: omis failed: {out.stderr.strip()}")
    return tmp / "o.exr", float(re.search(r"seconds=([0-9.]+)", out.stdout).group(1))


def method_args(spec):
    """omis arguments of a method spec METHOD[:TECHNIQUES] [OMIS ARGS...]
    (e.g. power:bsdf,light-bvh, or "optimal --allocation adaptive")."""
    head, *rest = spec.split()
    method, _, techniques = head.partition(":")
    return ["--method", method] + (["--techniques", techniques] if techniques else []) + rest


DEFAULT_METHODS = ["power:bsdf,light-uniform", "optimal"]


def errors_per_sample(mi, omis, scene_path, size, spp, ref_spp, seeds, max_depth, rr_depth, methods=DEFAULT_METHODS):
    """Clamped MSE at equal spp against a Mitsuba reference of ref_spp and
    seconds (Mitsuba's render to an array; omis's `seconds=`): (Mitsuba,
    then each omis method), means over seeds, each seed's renders in turn
    (the VM's speed drifts)."""
    meshes, camera = load_gltf(scene_path)
    depth = [] if max_depth is None else ["--max-depth", str(max_depth), "--rr-depth", str(rr_depth)]
    scene = mitsuba_scene(mi, meshes, camera, size, spp, max_depth, rr_depth)
    ref = np.zeros((size, size, 3))
    chunk = 1024
    for k in range(max(ref_spp // chunk, 1)):  # in chunks: memory
        ref += np.array(mi.render(scene, spp=min(chunk, ref_spp), seed=100000 + k), dtype=np.float64)[:, :, :3]
    ref /= max(ref_spp // chunk, 1)
    clamp = lambda x: np.clip(x, 0.0, 1.0)
    mse = lambda img: float(np.mean((clamp(img) - clamp(ref)) ** 2))
    out, secs = np.zeros(1 + len(methods)), np.zeros(1 + len(methods))
    for j, extra in enumerate(method_args(m) for m in methods):  # omis's kernels compiled before the timed renders
        omis_render(omis, scene_path, 16, 2, 1, extra + depth)
    for s in range(1, seeds + 1):
        t0 = time.perf_counter()
        img = np.array(mi.render(scene, spp=spp, seed=s), dtype=np.float64)[:, :, :3]
        secs[0] += time.perf_counter() - t0
        out[0] += mse(img)
        for j, extra in enumerate(method_args(m) for m in methods):
            exr, t = omis_render(omis, scene_path, size, spp, s, extra + depth)
            out[1 + j] += mse(np.array(mi.Bitmap(str(exr)), dtype=np.float64)[:, :, :3])
            secs[1 + j] += t
    return out / seeds, secs / seeds


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    root = Path(__file__).resolve().parent.parent
    ap.add_argument("scenes", nargs="*")
    ap.add_argument("--suite", action="store_true", help="Cornell box, corridor, staircase, million")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--omis", default=str(root / "target/release/omis"))
    ap.add_argument("--repeats", type=int, default=3, help="timed renders per renderer (best is reported)")
    ap.add_argument("--max-depth", type=int, default=None, help="paths: Mitsuba `path` with this max_depth against omis --max-depth")
    ap.add_argument("--rr-depth", type=int, default=5)
    ap.add_argument("--reference-spp", type=int, default=None, help="also: clamped MSE at --spp against a Mitsuba reference of this many spp (Mitsuba, omis power, omis optimal with the default set)")
    ap.add_argument("--seeds", type=int, default=2, help="seeds of the MSE comparison")
    ap.add_argument("--omis-method", action="append", default=None, help="\"METHOD[:TECHNIQUES] [OMIS ARGS]\" of the MSE and equal-time comparison (repeatable; default power:bsdf,light-uniform and optimal with the default set)")
    ap.add_argument("--mse-only", action="store_true", help="skip the timed renders (the MSE comparison alone)")
    a = ap.parse_args()
    if "llvm" in a.variant and Path(LLVM).exists():
        os.environ.setdefault("DRJIT_LIBLLVM_PATH", LLVM)
    try:
        import mitsuba as mi
    except ImportError:
        sys.exit("vs_mitsuba: the mitsuba package is not installed (pip install mitsuba==3.9.1 drjit==1.5.0)")
    mi.set_variant(a.variant)
    scenes = list(a.scenes)
    if a.suite:
        gen = Path(tempfile.mkdtemp())
        scenes += [str(root / "assets/cornell.gltf"), str(root / "assets/many-lights.gltf")]
        for name in ["staircase", "million"]:
            subprocess.run([a.omis, "gen-scene", name, str(gen / f"{name}.gltf")], check=True, capture_output=True)
            scenes.append(str(gen / f"{name}.gltf"))
    if not scenes:
        scenes = [str(root / "assets/cornell.gltf")]
    info = subprocess.run([a.omis, "info", scenes[0]], capture_output=True, text=True).stdout
    driver = next((l.split("driver: ", 1)[1] for l in info.splitlines() if "driver: " in l), "unknown")
    samples = a.size * a.size * a.spp
    what = "direct" if a.max_depth is None else f"path max_depth={a.max_depth} rr_depth={a.rr_depth}"
    print(f"{a.size}x{a.size}, {a.spp} spp, best of {a.repeats}; omis power (bsdf + light-uniform) against Mitsuba {mi.__version__} {a.variant} {what}; driver: {driver}")
    print(f"| scene | triangles | Mitsuba Msamples/s | omis Msamples/s | omis / Mitsuba | relMSE | mean ratio (G) | worst 16x16 block |")
    print(f"|---|---|---|---|---|---|---|---|")
    for sp in [] if a.mse_only else scenes:
        t_mi, t_om, relmse, mean_ratio, tris, worst = measure(mi, a.omis, sp, a.size, a.spp, a.repeats, a.variant, a.max_depth, a.rr_depth)
        print(f"| {Path(sp).stem} | {tris} | {samples / t_mi / 1e6:.2f} | {samples / t_om / 1e6:.2f} | {t_mi / t_om:.3f} | {relmse:.2e} | {mean_ratio[1]:.4f} | {worst:.3f} |", flush=True)
    if a.reference_spp:
        print(f"\nclamped MSE at {a.spp} spp against Mitsuba {what} at {a.reference_spp} spp, mean of {a.seeds} seeds")
        methods = a.omis_method or DEFAULT_METHODS
        print("(seconds in brackets; equal-time efficiency = Mitsuba's MSE x seconds over omis's, > 1: omis wins)")
        print("| scene | Mitsuba | " + " | ".join(f"omis {m}" for m in methods) + " | Mitsuba / omis " + methods[-1] + " per sample | " + " | ".join(f"equal-time {m}" for m in methods) + " |")
        print("|---" * (2 * len(methods) + 3) + "|")
        for sp in scenes:
            e, t = errors_per_sample(mi, a.omis, sp, a.size, a.spp, a.reference_spp, a.seeds, a.max_depth, a.rr_depth, methods)
            cells = [f"{x:.3e} ({y:.2f} s)" for x, y in zip(e, t)]
            eff = [e[0] * t[0] / max(x * y, 1e-30) for x, y in zip(e[1:], t[1:])]
            print(f"| {Path(sp).stem} | " + " | ".join(cells) + f" | {e[0] / e[-1]:.2f} | " + " | ".join(f"{x:.2f}" for x in eff) + " |", flush=True)


if __name__ == "__main__":
    main()
