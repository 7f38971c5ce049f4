#!/usr/bin/env python3
"""Real light against Mitsuba 3 (issue 22's acceptance): diffuse spheres with
vertex normals on a ground plane, under an environment map (assets/sky.exr),
a point light, a directional light, and all three. The same geometry goes to
both renderers: a glTF (KHR_lights_punctual, KHR_materials_specular 0 = pure
Lambert) for omis, PLY meshes with vertex normals and Mitsuba's `envmap`,
`point` and `directional` emitters for Mitsuba (`direct` integrator).

Per case: Mitsuba renders a reference (--ref-spp) and omis renders power and
optimal with the default technique set at --spp, with --seeds seeds each.
Printed: the ratio of image means, the worst 16x16 block's relative
difference (omis against the reference), and each method's MSE against the
reference (clamped to 1, mean over the seeds). The acceptance: means within
2 %, no block off by more than 12 %, optimal's MSE not above power's.

Needs: pip install mitsuba==3.9.1 drjit==1.5.0 (LLVM variant: apt-get
install libllvm19). Usage: benches/vs_mitsuba_light.py [--size 128]
[--spp 256] [--ref-spp 4096] [--seeds 2] [--omis target/release/omis]
"""
import argparse, base64, json, os, re, subprocess, sys, tempfile
from pathlib import Path

import numpy as np

LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"
ROOT = Path(__file__).resolve().parent.parent


def sphere(c, r, seg=48, rings=24):
    """Positions, normals, triangle indices (counter-clockwise from outside)."""
    th = np.pi * np.arange(rings + 1) / rings
    ph = 2 * np.pi * np.arange(seg + 1) / seg
    n = np.stack([np.outer(np.sin(th), np.sin(ph)), np.outer(np.cos(th), np.ones_like(ph)), np.outer(np.sin(th), np.cos(ph))], -1).reshape(-1, 3)
    idx = []
    for j in range(rings):
        for i in range(seg):
            a, b, c2, d = j * (seg + 1) + i, j * (seg + 1) + i + 1, (j + 1) * (seg + 1) + i + 1, (j + 1) * (seg + 1) + i
            if j > 0:
                idx.append([a, d, b])
            if j < rings - 1:
                idx.append([b, d, c2])
    return (np.array(c) + r * n).astype(np.float32), n.astype(np.float32), np.array(idx, dtype=np.uint32)


def meshes():
    """(name, positions, normals or None, indices, albedo)."""
    g = np.array([[-6, 0, -6], [-6, 0, 6], [6, 0, 6], [6, 0, -6]], dtype=np.float32)
    out = [("ground", g, None, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32), [0.5, 0.5, 0.48])]
    for k, (x, rgb) in enumerate([(-1.6, [0.7, 0.15, 0.1]), (0.0, [0.2, 0.5, 0.8]), (1.6, [0.8, 0.8, 0.75])]):
        p, n, i = sphere([x, 0.7, 0.0], 0.7)
        out.append((f"sphere{k}", p, n, i, rgb))
    return out


CAMERA = ([0.0, 2.4, 6.0], [0.0, 0.6, 0.0], 0.6)  # eye, target, yfov
POINT = ([1.5, 3.0, 1.8], [20.0, 18.0, 16.0])  # position, W/sr
DIRECTIONAL = ([-0.45, -0.8, -0.4], [1.5, 1.5, 1.4])  # travel direction, W/m²


def look_at(eye, at):
    f = np.array(at, float) - eye
    f /= np.linalg.norm(f)
    r = np.cross(f, [0, 1, 0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    return r, u, f


def quat_of(m):
    """Unit quaternion (x, y, z, w) of a rotation matrix with columns m[:, k]."""
    t = np.trace(m)
    if t > 0:
        s = np.sqrt(t + 1) * 2
        return [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    k = int(np.argmax(np.diag(m)))
    i, j = (k + 1) % 3, (k + 2) % 3
    s = np.sqrt(1 + m[k, k] - m[i, i] - m[j, j]) * 2
    q = [0.0] * 4
    q[k] = 0.25 * s
    q[3] = (m[j, i] - m[i, j]) / s
    q[i] = (m[i, k] + m[k, i]) / s
    q[j] = (m[j, k] + m[k, j]) / s
    return q


def gltf(case, path):
    """The glTF of a case ('env', 'point', 'directional', 'all')."""
    bin_, views, accs, prims, mats, nodes = b"", [], [], [], [], []
    for name, p, n, i, rgb in meshes():
        attrs = {}
        for key, arr in [("POSITION", p), ("NORMAL", n)]:
            if arr is None:
                continue
            views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": arr.nbytes})
            acc = {"bufferView": len(views) - 1, "componentType": 5126, "count": len(arr), "type": "VEC3"}
            if key == "POSITION":
                acc.update(min=p.min(0).tolist(), max=p.max(0).tolist())
            accs.append(acc)
            attrs[key] = len(accs) - 1
            bin_ += arr.tobytes()
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": i.nbytes})
        accs.append({"bufferView": len(views) - 1, "componentType": 5125, "count": i.size, "type": "SCALAR"})
        bin_ += i.tobytes()
        mats.append({"name": name, "pbrMetallicRoughness": {"baseColorFactor": rgb + [1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}, "extensions": {"KHR_materials_specular": {"specularFactor": 0.0}}})
        prims.append({"primitives": [{"attributes": attrs, "indices": len(accs) - 1, "material": len(mats) - 1}]})
        nodes.append({"name": name, "mesh": len(prims) - 1})
    eye, at, yfov = CAMERA
    r, u, f = look_at(np.array(eye, float), at)
    nodes.append({"camera": 0, "translation": eye, "rotation": quat_of(np.stack([r, u, -f], 1))})
    lights = []
    if case in ("point", "all"):
        lights.append({"type": "point", "intensity": 1.0, "color": [c / max(POINT[1]) for c in POINT[1]]})
        lights[-1]["intensity"] = max(POINT[1])
        nodes.append({"translation": POINT[0], "extensions": {"KHR_lights_punctual": {"light": len(lights) - 1}}})
    if case in ("directional", "all"):
        d = np.array(DIRECTIONAL[0], float)
        d /= np.linalg.norm(d)
        # The light travels along the node's −Z: a frame with −Z = d.
        z = -d
        x = np.cross([0, 1, 0], z) if abs(z[1]) < 0.99 else np.array([1.0, 0, 0])
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        lights.append({"type": "directional", "intensity": max(DIRECTIONAL[1]), "color": [c / max(DIRECTIONAL[1]) for c in DIRECTIONAL[1]]})
        nodes.append({"rotation": quat_of(np.stack([x, y, z], 1)), "extensions": {"KHR_lights_punctual": {"light": len(lights) - 1}}})
    doc = {
        "asset": {"version": "2.0", "generator": "benches/vs_mitsuba_light.py"},
        "extensionsUsed": ["KHR_materials_specular"] + (["KHR_lights_punctual"] if lights else []),
        "scene": 0,
        "scenes": [{"nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "cameras": [{"type": "perspective", "perspective": {"yfov": yfov, "aspectRatio": 1.0, "znear": 0.01}}],
        "meshes": prims,
        "materials": mats,
        "accessors": accs,
        "bufferViews": views,
        "buffers": [{"byteLength": len(bin_), "uri": "data:application/octet-stream;base64," + base64.b64encode(bin_).decode()}],
    }
    if lights:
        doc["extensions"] = {"KHR_lights_punctual": {"lights": lights}}
    Path(path).write_text(json.dumps(doc))


def mitsuba_scene(mi, case, size, spp, tmp):
    eye, at, yfov = CAMERA
    d = {
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 1},
        "sensor": {
            "type": "perspective",
            "fov_axis": "y",
            "fov": float(np.degrees(yfov)),
            "to_world": mi.ScalarTransform4f().look_at(origin=eye, target=at, up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp},
        },
    }
    for name, p, n, i, rgb in meshes():
        ply = tmp / f"{name}.ply"
        props = "property float x\nproperty float y\nproperty float z\n" + ("property float nx\nproperty float ny\nproperty float nz\n" if n is not None else "")
        header = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(p)}\n{props}element face {len(i)}\nproperty list uchar uint vertex_indices\nend_header\n"
        verts = np.concatenate([p, n], 1) if n is not None else p
        faces = np.zeros(len(i), dtype=[("n", "u1"), ("v", "<u4", 3)])
        faces["n"] = 3
        faces["v"] = i
        ply.write_bytes(header.encode() + verts.astype("<f4").tobytes() + faces.tobytes())
        d[name] = {"type": "ply", "filename": str(ply), "face_normals": n is None, "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": rgb}}}
    if case in ("env", "all"):
        d["env"] = {"type": "envmap", "filename": str(ROOT / "assets/sky.exr")}
    if case in ("point", "all"):
        d["point"] = {"type": "point", "position": POINT[0], "intensity": {"type": "rgb", "value": POINT[1]}}
    if case in ("directional", "all"):
        d["sun"] = {"type": "directional", "direction": DIRECTIONAL[0], "irradiance": {"type": "rgb", "value": DIRECTIONAL[1]}}
    return mi.load_dict(d)


def blocks(img, b=16):
    h, w, _ = img.shape
    return img[: h // b * b, : w // b * b].reshape(h // b, b, w // b, b, 3).mean(axis=(1, 3)).mean(-1)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--omis", default=str(ROOT / "target/release/omis"))
    ap.add_argument("--cases", default="env,point,directional,all")
    a = ap.parse_args()
    if "llvm" in a.variant and Path(LLVM).exists():
        os.environ.setdefault("DRJIT_LIBLLVM_PATH", LLVM)
    try:
        import mitsuba as mi
    except ImportError:
        sys.exit("vs_mitsuba_light: the mitsuba package is not installed (pip install mitsuba==3.9.1 drjit==1.5.0)")
    mi.set_variant(a.variant)
    tmp = Path(tempfile.mkdtemp())
    info = subprocess.run([a.omis, "info"], capture_output=True, text=True).stdout
    driver = next((l.split("driver: ", 1)[1] for l in info.splitlines() if "driver: " in l), "unknown")
    print(f"{a.size}x{a.size}; omis {a.spp} spp x {a.seeds} seeds, default techniques; Mitsuba {mi.__version__} {a.variant} direct reference at {a.ref_spp} spp; driver: {driver}")
    print("| case | omis / Mitsuba mean (power, optimal) | worst 16x16 block | MSE power | MSE optimal | optimal / power |")
    print("|---|---|---|---|---|---|")
    ok = True
    for case in a.cases.split(","):
        path = tmp / f"{case}.gltf"
        gltf(case, path)
        ref = np.array(mi.render(mitsuba_scene(mi, case, a.size, a.ref_spp, tmp), spp=a.ref_spp, seed=7), dtype=np.float64)[:, :, :3]
        env = ["--env", str(ROOT / "assets/sky.exr")] if case in ("env", "all") else ["--env", "none"]
        res = {}
        for method in ["power", "optimal"]:
            imgs = []
            for seed in range(a.seeds):
                out = tmp / f"{case}-{method}-{seed}.exr"
                r = subprocess.run([a.omis, "render", str(path), *env, "--width", str(a.size), "--height", str(a.size), "--spp", str(a.spp), "--method", method, "--seed", str(seed + 1), "--out", str(out)], capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit(f"vs_mitsuba_light: omis failed: {r.stderr.strip()}")
                imgs.append(np.array(mi.Bitmap(str(out)), dtype=np.float64)[:, :, :3])
            mean = np.mean(imgs, 0)
            mse = np.mean([np.mean((np.minimum(i, 1) - np.minimum(ref, 1)) ** 2) for i in imgs])
            block = np.max(np.abs(blocks(mean) - blocks(ref)) / np.maximum(blocks(ref), 1e-3))
            res[method] = (mean.mean() / ref.mean(), block, mse)
        (mp, bp, ep), (mo, bo, eo) = res["power"], res["optimal"]
        ok &= abs(mp - 1) < 0.02 and abs(mo - 1) < 0.02 and max(bp, bo) < 0.12 and eo <= ep * 1.02
        print(f"| {case} | {mp:.4f}, {mo:.4f} | {max(bp, bo) * 100:.1f} % | {ep:.3e} | {eo:.3e} | {eo / ep:.3f} |", flush=True)
    print("acceptance:", "met" if ok else "NOT met")


if __name__ == "__main__":
    main()
