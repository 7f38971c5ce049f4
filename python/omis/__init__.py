"""omis: Optimal Multiple Importance Sampling on the GPU (wgpu), from Python.

    import omis
    device = omis.Device()                  # one GPU device, its kernels reused
    scene = omis.Scene("scene.gltf")        # or omis.Scene.cornell()
    r = device.render(scene, spp=64, method="optimal")
    r.image                                 # numpy float32 (height, width, 3)

The arguments are those of `omis render` (README.md); `help(omis.Device.render)`
explains each. Errors: ValueError (bad settings), OSError (files),
omis.GpuError (the device).
"""

from ._omis import (
    METHODS,
    TECHNIQUES,
    Accumulators,
    Device,
    GpuError,
    Render,
    Scene,
    __version__,
    merge,
    metrics,
    read_exr,
    write_exr,
)

__all__ = [
    "Accumulators",
    "Device",
    "GpuError",
    "METHODS",
    "Render",
    "Scene",
    "TECHNIQUES",
    "__version__",
    "merge",
    "metrics",
    "read_exr",
    "write_exr",
]
