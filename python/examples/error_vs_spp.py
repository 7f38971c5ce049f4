"""Error against samples per pixel, per method: the experiment of the paper's figures.

    python python/examples/error_vs_spp.py [SCENE.gltf] [--plot error_vs_spp.png]

Renders a reference (balance heuristic, 2048 spp), then every method at
1, 4, 16 and 64 spp over three seeds; prints the mean relMSE per method and
spp and, if matplotlib is installed, saves a log-log plot."""
import argparse

import numpy as np
import omis

ap = argparse.ArgumentParser()
ap.add_argument("scene", nargs="?")
ap.add_argument("--plot", default="error_vs_spp.png")
a = ap.parse_args()
device = omis.Device()
scene = omis.Scene(a.scene) if a.scene else omis.Scene.cornell()
size = dict(width=128, height=96)
ref = device.render(scene, spp=2048, method="balance", seed=1000, **size).image
methods, spps = ["balance", "power", "optimal", "optimal-progressive", "light-power"], [1, 4, 16, 64]
err = {m: [np.mean([omis.metrics(device.render(scene, spp=n, method=m, seed=s, **size).image, ref)["relmse"] for s in range(3)]) for n in spps] for m in methods}
print(f"relMSE on {scene.name} ({device.name}), mean of 3 seeds")
print(f"{'method':<22}" + "".join(f"{f'{n} spp':>12}" for n in spps))
for m, e in err.items():
    print(f"{m:<22}" + "".join(f"{x:>12.3e}" for x in e))
try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    raise SystemExit(print("matplotlib is not installed: no plot"))
for m, e in err.items():
    plt.loglog(spps, e, marker="o", label=m)
plt.xlabel("samples per pixel")
plt.ylabel("relMSE")
plt.legend()
plt.title(scene.name)
plt.savefig(a.plot, dpi=120)
print(f"wrote {a.plot}")
