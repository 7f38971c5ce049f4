"""omis.distributed on a local Ray cluster of two worker processes (issue 49).
Without Ray installed these tests are skipped, except under CI=true, where
.ci/run installs it and a missing Ray fails."""

import base64
import json
import os
from pathlib import Path

import numpy as np
import pytest

import omis

if os.environ.get("CI") == "true":
    import ray
else:
    ray = pytest.importorskip("ray")

import omis.distributed as od

ASSETS = Path(__file__).resolve().parents[2] / "assets"
KW = dict(width=32, height=32, method="optimal")


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    # The part of seed 7 kills its worker once (the marker file says it did).
    marker = tmp_path_factory.mktemp("kill") / "killed"
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": {"_OMIS_DISTRIBUTED_KILL_ONCE": f"{marker}:7"}})
    yield marker
    ray.shutdown()


def single_process(scene, seeds, spp_each, **kw):
    d = omis.Device()
    parts = [d.render(scene, spp=spp_each, seed=s, accumulators=True, **kw).accumulators() for s in seeds]
    return omis.merge(parts)


def external_cornell(tmp_path):
    """assets/cornell.gltf with its buffer in a file beside it (a relative uri)."""
    doc = json.loads((ASSETS / "cornell.gltf").read_text())
    uri = doc["buffers"][0]["uri"]
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / "cornell box.bin").write_bytes(base64.b64decode(uri.split(",", 1)[1]))
    doc["buffers"][0]["uri"] = "bin/cornell%20box.bin"
    path = tmp_path / "cornell-external.gltf"
    path.write_text(json.dumps(doc))
    return path


def test_the_distributed_image_is_the_merge_of_the_same_seeds(cluster, tmp_path):
    path = external_cornell(tmp_path)
    calls = []
    r = od.render(path, spp=8, parts=2, seed=3, progress=lambda d, t: calls.append((d, t)), **KW)
    ref = single_process(omis.Scene(path), [3, 4], 4, **KW)
    assert r.spp == 8 and r.seeds == [3, 4] and calls[-1] == (8, 8)
    assert all(t == 8 for _, t in calls) and all(a[0] < b[0] for a, b in zip(calls, calls[1:])), calls
    assert np.array_equal(r.image, ref.image), np.abs(r.image - ref.image).max()
    assert r.image.shape == (32, 32, 3) and np.isfinite(r.image).all()
    assert len(r.part_seconds) == 2 and r.msamples_per_s > 0
    assert (r.width, r.height, r.seed, r.method) == (32, 32, 3, "optimal") and r.techniques == "bsdf=1,light-power=1"
    assert r.accumulators().spp == 8 and r.accumulators().seeds == [3, 4]
    # Unequal parts: 5 spp in 2 parts are 3 + 2.
    assert od.render(path, spp=5, parts=2, **KW).spp == 5


def test_a_worker_killed_mid_render_loses_nothing(cluster):
    r = od.render(None, spp=8, parts=2, seed=6, **KW)
    assert cluster.exists(), "the part of seed 7 did not kill its worker"
    ref = single_process(omis.Scene.cornell(), [6, 7], 4, **KW)
    assert np.array_equal(r.image, ref.image), np.abs(r.image - ref.image).max()


def test_a_bad_scene_or_argument_raises_the_library_error(cluster, tmp_path):
    bad = tmp_path / "bad.gltf"
    bad.write_text('{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": "data:,x"}], "meshes": 7}')
    with pytest.raises(OSError, match="cannot load glTF"):
        od.render(bad, spp=2, parts=2, **KW)
    with pytest.raises(ValueError, match="method"):
        od.render(None, spp=2, parts=2, width=8, height=8, method="nonsense")
    with pytest.raises(ValueError, match="per part"):
        od.render(None, spp=2, parts=2, seed=1, accumulators=True)
    with pytest.raises(ValueError, match="parts"):
        od.render(None, spp=2, parts=3)


def test_parts_on_a_cpu_driver_take_the_cores_they_reserve(monkeypatch):
    monkeypatch.delenv("LP_NUM_THREADS", raising=False)
    assert od._cpu_threads(0, 1, {}) == "1" and od._cpu_threads(0, 2.0, {}) == "2"
    # A GPU renders, less than a core, or the user's own setting: left alone.
    assert od._cpu_threads(1, 1, {}) is None and od._cpu_threads(0, 0.5, {}) is None
    assert od._cpu_threads(0, 1, {"LP_NUM_THREADS": "4"}) is None
    monkeypatch.setenv("LP_NUM_THREADS", "3")
    assert od._cpu_threads(0, 1, {}) is None


def test_parts_through_a_shared_directory_give_the_same_image(cluster, tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    r = od.render(None, spp=6, parts=3, seed=20, shared_dir=shared, **KW)
    ref = od.render(None, spp=6, parts=3, seed=20, **KW)
    assert np.array_equal(r.image, ref.image), np.abs(r.image - ref.image).max()
    assert sorted(p.name for p in shared.iterdir()) == ["part-20.omisacc", "part-21.omisacc", "part-22.omisacc"]
    assert r.accumulators().seeds == [20, 21, 22]
    with pytest.raises(ValueError, match="shared_dir"):
        od.render(None, spp=2, parts=2, shared_dir=tmp_path / "missing", **KW)
