"""Type stubs of omis (the extension module omis._omis)."""

from os import PathLike
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str
METHODS: List[str]
"""The combining methods: balance, power, optimal, optimal-progressive (or a technique's name alone)."""
TECHNIQUES: List[str]
"""Every technique's name (bsdf, light-power, light-trained, light-bvh, env, ...)."""

_Path = Union[str, "PathLike[str]"]
_Image = npt.NDArray[np.float32]

class GpuError(Exception):
    """A failure of the GPU device: no adapter, a device limit, a kernel that did not build or run."""

class Scene:
    """A glTF/GLB scene, loaded once; the light selections trained for it are kept."""

    def __init__(self, path: _Path, env: Optional[_Path] = None, env_strength: float = 1.0, env_rotation: float = 0.0) -> None:
        """Load `path`. env: an .exr/.hdr environment map or "none" (default: none, except a
        uniform white one for a scene with no other light); env_strength scales its radiance;
        env_rotation turns it about +Y in degrees. Warnings become UserWarning; an unreadable
        file raises OSError, a bad strength ValueError."""
    @staticmethod
    def cornell(env: Optional[_Path] = None, env_strength: float = 1.0, env_rotation: float = 0.0) -> "Scene":
        """The embedded Cornell box (what `omis render` renders without a scene)."""
    @property
    def name(self) -> str: ...
    def info(self) -> Dict[str, Any]:
        """name, triangles, emitters, emissive_triangles, punctual_lights, environment,
        bounds ((min), (max)), camera {position, forward, up, yfov, aspect}, default_size
        (width, height), content_hash."""

class Render:
    """One finished render."""

    image: _Image
    """float32 (height, width, 3), linear RGB, first row = top."""
    aov: Dict[str, _Image]
    """float32 (height, width) per EXR channel name of `omis render --aov` (alpha.<tech>.R, cond.Y, ...)."""
    seconds: float
    """The sampling's wall time (dispatches, the solve, the read-back), as the CLI's seconds=."""
    setup_seconds: float
    """The rest of the call: scene upload, training, the kernels' build and first run."""
    training_seconds: float
    msamples_per_s: float
    spp: int
    width: int
    height: int
    seed: int
    method: str
    techniques: str
    """The technique set with samples per technique, e.g. "bsdf=1,light-power=1"."""
    predicted_gain: Optional[float]
    """Adaptive: the last choice's predicted efficiency over the set's counts (None: fixed)."""
    kept_set: Optional[bool]
    """Adaptive: the gain was below allocation_min_gain and the set's counts were kept."""
    def accumulators(self) -> "Accumulators":
        """The per-pixel sums (render with accumulators=True): omis.merge adds renders of distinct seeds."""

class Accumulators:
    """Additive per-pixel sums and their settings (`omis render --accumulators`, `omis merge`)."""

    @staticmethod
    def read(path: _Path) -> "Accumulators": ...
    def write(self, path: _Path) -> None: ...
    @property
    def image(self) -> _Image:
        """The estimate (optimal: α solved per pixel in f64), float32 (height, width, 3)."""
    @property
    def aov(self) -> Dict[str, _Image]: ...
    @property
    def spp(self) -> int: ...
    @property
    def seeds(self) -> List[int]: ...
    @property
    def header(self) -> Dict[str, Any]: ...
    @property
    def data(self) -> npt.NDArray[np.float64]:
        """The raw sums, float64 (height, width, stride)."""

class Device:
    """One GPU device (wgpu adapter) and its compiled kernels, reused by every render on it."""

    def __init__(self, adapter: Optional[str] = None, tracing: Optional[Literal["ray-query", "bvh", "kernel"]] = None, limits: Optional[Literal["adapter", "webgpu"]] = None, self_test: bool = True) -> None:
        """adapter: substring of the adapter's name (default: the best, or env OMIS_ADAPTER);
        tracing and limits as `omis --tracing`, `--limits`; self_test=False (or env
        OMIS_NO_SELF_TEST=1) skips the device's known-answer self-test, which refuses
        a driver that renders wrong (once per driver, the verdict cached). Raises
        GpuError, ValueError."""
    @staticmethod
    def adapters() -> List[Dict[str, str]]:
        """Every adapter wgpu finds, as `omis info --adapters` lists them."""
    @property
    def name(self) -> str: ...
    @property
    def compiled_variants(self) -> int:
        """Kernel variants compiled on this device so far."""
    def describe(self) -> str: ...
    def render(
        self,
        scene: Scene,
        spp: Optional[int] = None,
        width: Optional[int] = None,
        height: Optional[int] = None,
        method: str = "optimal",
        techniques: Union[None, str, Sequence[str]] = None,
        samples: Union[None, str, Mapping[str, int]] = None,
        update_step: int = 1,
        seed: int = 0,
        max_depth: int = 2,
        aov: bool = False,
        progress: Optional[Callable[[int, int], Any]] = None,
        *,
        preset: Optional[Literal["defensive", "nomax"]] = None,
        rr_depth: int = 5,
        optimal_vertices: int = 2,
        accumulators: bool = False,
        tile: Optional[Tuple[int, int]] = None,
        seconds: Optional[float] = None,
        allocation: Literal["fixed", "adaptive"] = "fixed",
        pilot_spp: int = 8,
        allocation_tile: int = 8,
        allocation_costs: Union[None, str, Sequence[float]] = None,
        allocation_min_gain: float = 1.1,
    ) -> Render:
        """Render `scene` as `omis render` does (the same flags; see help(omis.Device.render)).
        progress(done, total) is called after each batch; an exception it raises, or Ctrl-C,
        stops the render. The GIL is released while the GPU works."""

def merge(parts: Sequence[Accumulators]) -> Accumulators:
    """Sum accumulators of distinct seeds (same scene, size, method, techniques), exactly in f64."""

def metrics(image: npt.ArrayLike, reference: npt.ArrayLike) -> Dict[str, float]:
    """mse, mse_clamped and relmse of image against reference, as `omis compare` computes them."""

@overload
def read_exr(path: _Path, channels: Literal[False] = False) -> _Image: ...
@overload
def read_exr(path: _Path, channels: Literal[True]) -> Tuple[_Image, List[str]]: ...
def write_exr(path: _Path, image: npt.ArrayLike, layers: Optional[Mapping[str, npt.ArrayLike]] = None) -> None:
    """Write linear float32 EXR (R, G, B, first row = top), plus named channels from `layers`."""
