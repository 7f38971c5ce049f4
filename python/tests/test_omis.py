"""Tests of the omis Python package against the command line (small images on
lavapipe in CI). OMIS_BIN names the CLI (default: target/release/omis of this
checkout); tests/suite/python.rs runs this file from `cargo test`."""

import csv
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import omis

ROOT = Path(__file__).resolve().parents[2]
OMIS = os.environ.get("OMIS_BIN", str(ROOT / "target" / "release" / "omis"))
W, H, SPP = 32, 24, 4
ON_CPU = "Cpu)" in omis.Device().describe()


def same(a, b):
    """Equal bit for bit on a CPU adapter (each pixel's sums in one
    invocation's order); on a GPU, whose atomic sums add in any order,
    within 1e-5 of the peak."""
    if a.shape != b.shape:
        return False
    if ON_CPU or a.size == 0:
        return np.array_equal(a, b)
    return np.abs(a - b).max() <= 1e-5 * max(np.abs(b).max(), 1e-30)


def cli(*args, cwd=None):
    r = subprocess.run([OMIS, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    assert r.returncode == 0, f"omis {' '.join(map(str, args))}: {r.stderr}"
    return r


@pytest.fixture(scope="module")
def device():
    return omis.Device()


@pytest.fixture(scope="module")
def cornell():
    return omis.Scene.cornell()


def cli_render(tmp_path, name, *args):
    exr = tmp_path / f"{name}.exr"
    cli("render", *args, "--out", exr, "--png", tmp_path / f"{name}.png")
    return exr


@pytest.mark.parametrize("method", ["optimal", "power", "optimal-progressive", "light-power"])
def test_image_equals_the_cli_exr(device, cornell, tmp_path, method):
    r = device.render(cornell, spp=SPP, width=W, height=H, method=method, seed=3)
    ref = omis.read_exr(cli_render(tmp_path, method, "--spp", SPP, "--width", W, "--height", H, "--method", method, "--seed", 3))
    assert r.image.shape == (H, W, 3) and r.image.dtype == np.float32
    assert same(r.image, ref), f"max difference {np.abs(r.image - ref).max()}"
    assert r.image.mean() > 0.01, "the Cornell box is lit"
    assert (r.spp, r.width, r.height, r.seed, r.method) == (SPP, W, H, 3, method)
    assert r.seconds > 0 and r.msamples_per_s == pytest.approx(W * H * SPP / r.seconds / 1e6)


def test_techniques_and_samples_take_strings_lists_and_dicts(device, cornell):
    a = device.render(cornell, spp=2, width=16, height=12, techniques="bsdf,light-power", samples="bsdf=1,light-power=2")
    b = device.render(cornell, spp=2, width=16, height=12, techniques=["bsdf", "light-power"], samples={"bsdf": 1, "light-power": 2})
    assert a.techniques == b.techniques == "bsdf=1,light-power=2"
    assert same(a.image, b.image)


def test_aov_names_are_the_exr_channels(device, cornell, tmp_path):
    r = device.render(cornell, spp=SPP, width=W, height=H, aov=True)
    img, names = omis.read_exr(cli_render(tmp_path, "aov", "--spp", SPP, "--width", W, "--height", H, "--aov"), channels=True)
    assert names[:3] == ["R", "G", "B"]
    assert sorted(r.aov) == sorted(names[3:]) and any(n.startswith("alpha.") for n in r.aov)
    for k, n in enumerate(names[3:]):
        assert r.aov[n].shape == (H, W)
        assert np.allclose(r.aov[n], img[:, :, 3 + k], rtol=1e-6, atol=1e-7), n
    assert device.render(cornell, spp=1, width=8, height=8).aov == {}


@pytest.mark.parametrize("method", ["balance", "optimal"])
def test_adaptive_allocation_equals_the_cli_and_returns_its_map(device, cornell, tmp_path, method):
    args = dict(spp=16, width=W, height=H, method=method, seed=2)
    # Costs given (measured ones make the choice depend on the timing).
    r = device.render(cornell, allocation="adaptive", pilot_spp=4, allocation_tile=8, allocation_costs=[1, 1.5, 0.8], **args)
    exr = cli_render(tmp_path, "adaptive", "--spp", 16, "--width", W, "--height", H, "--method", method, "--seed", 2,
                     "--allocation", "adaptive", "--pilot-spp", 4, "--allocation-tile", 8, "--allocation-costs", "1,1.5,0.8")
    img, names = omis.read_exr(exr, channels=True)
    assert same(r.image, img[:, :, :3])
    assert sorted(r.aov) == sorted(names[3:]) == ["alloc.bsdf.Y", "alloc.light-power.Y"]
    for k, n in enumerate(names[3:]):
        assert np.allclose(r.aov[n], img[:, :, 3 + k]) and ((r.aov[n] >= 0) & (r.aov[n] <= 2)).all(), n
    # Its sums (accumulator version 7) solve to the same image (f64 against the GPU's f32 solve).
    acc = device.render(cornell, allocation="adaptive", pilot_spp=4, allocation_tile=8, allocation_costs="rays", accumulators=True, **args)
    assert np.abs(acc.accumulators().image - acc.image).max() <= 1e-3 * max(acc.image.max(), 1e-6) + 1e-6
    assert acc.accumulators().allocations == ["adaptive tile=8 pilot_spp=4 costs=rays min_gain=1.1"]
    # The choice's predicted gain; asked for more, the set's counts kept in every pixel
    # (the pilot's pairs for 1 camera sample of 16, then 1 of each); a fixed render has none.
    assert acc.predicted_gain > 0 and acc.kept_set in (True, False)
    kept = device.render(cornell, allocation="adaptive", pilot_spp=4, allocation_min_gain=1e9, **args)
    assert kept.kept_set is True and kept.predicted_gain == acc.predicted_gain
    for n in ["alloc.bsdf.Y", "alloc.light-power.Y"]:
        assert np.allclose(kept.aov[n], 17 / 16), n
    fixed = device.render(cornell, **args)
    assert fixed.predicted_gain is None and fixed.kept_set is None
    with pytest.raises(ValueError, match="min-gain"):
        device.render(cornell, allocation="adaptive", allocation_min_gain=-1, **args)
    with pytest.raises(ValueError, match="allocation"):
        device.render(cornell, allocation="sometimes", **args)
    # Paths: vertex 1's map and the deeper vertices'.
    p = device.render(cornell, allocation="adaptive", pilot_spp=4, max_depth=3, **args)
    assert sorted(p.aov) == ["alloc.bsdf.Y", "alloc.deep.bsdf.Y", "alloc.deep.light-power.Y", "alloc.light-power.Y"]
    assert np.isfinite(p.image).all() and p.image.mean() > 0
    with pytest.raises(ValueError, match="shades none"):
        device.render(cornell, allocation="adaptive", max_depth=1, **args)
    with pytest.raises(ValueError, match="positive costs"):
        device.render(cornell, allocation="adaptive", allocation_costs=[1, 2], **args)


@pytest.mark.parametrize("method", ["power", "optimal"])
def test_merge_of_two_seeds_equals_the_cli_merge(device, cornell, tmp_path, method):
    parts = [device.render(cornell, spp=SPP, width=W, height=H, method=method, seed=s, accumulators=True).accumulators() for s in (1, 2)]
    m = omis.merge(parts)
    assert m.spp == 2 * SPP and m.seeds == [1, 2]
    files = []
    for s in (1, 2):
        f = tmp_path / f"{s}.omisacc"
        cli_render(tmp_path, f"acc{s}", "--spp", SPP, "--width", W, "--height", H, "--method", method, "--seed", s, "--accumulators", f)
        files.append(f)
        assert same(omis.Accumulators.read(f).data, parts[s - 1].data), "the sums equal the CLI's file"
    cli("merge", *files, "--out", tmp_path / "merged.exr", "--png", tmp_path / "merged.png")
    assert same(m.image, omis.read_exr(tmp_path / "merged.exr"))
    if method == "power":
        # Heuristic sums: the merge is the mean of the two images.
        a, b = (p.image for p in parts)
        assert np.allclose(m.image, (a + b) / 2, rtol=1e-5, atol=1e-6)
    m.write(tmp_path / "py.omisacc")
    assert np.array_equal(omis.Accumulators.read(tmp_path / "py.omisacc").image, m.image)
    with pytest.raises(ValueError, match="accumulators=True"):
        device.render(cornell, spp=1, width=8, height=8).accumulators()
    with pytest.raises(ValueError):
        omis.merge([parts[0], parts[0]])


def test_metrics_agree_with_compare_csv(cornell, tmp_path):
    ref = tmp_path / "ref.exr"
    cli("render", "--spp", 64, "--width", W, "--height", H, "--method", "balance", "--seed", 9, "--out", ref, "--png", tmp_path / "ref.png")
    out = tmp_path / "cmp"
    cli("compare", "--spp", SPP, "--time", 0.01, "--methods", "power", "--width", W, "--height", H, "--reference", ref, "--out", out)
    rows = [r for r in csv.DictReader(open(out / "errors.csv")) if r["method"] == "power" and r["repeat"] == "0"]
    last = max(rows, key=lambda r: int(r["iteration"]))
    e = omis.metrics(omis.read_exr(out / "power.exr"), omis.read_exr(ref))
    for k in ("mse", "mse_clamped", "relmse"):
        assert e[k] == pytest.approx(float(last[k]), rel=1e-5), k
    assert e["mse"] > 0
    img = np.zeros((H, W, 3), np.float32)
    assert omis.metrics(img, img) == {"mse": 0.0, "mse_clamped": 0.0, "relmse": 0.0}
    with pytest.raises(ValueError):
        omis.metrics(img, img[:, :-1])


def test_bad_arguments_raise_the_right_exception(device, cornell, tmp_path):
    with pytest.raises(ValueError, match="method"):
        device.render(cornell, spp=1, method="nope")
    with pytest.raises(ValueError, match="technique"):
        device.render(cornell, spp=1, techniques="bsdf,light-nope")
    with pytest.raises(ValueError):
        device.render(cornell, spp=0)
    with pytest.raises(ValueError):
        device.render(cornell, spp=1, max_depth=-7)
    with pytest.raises(ValueError):
        device.render(cornell, spp=1, samples=3.5)
    with pytest.raises(FileNotFoundError):
        omis.Scene(tmp_path / "missing.gltf")
    bad = tmp_path / "bad.gltf"
    bad.write_text("{ not gltf")
    with pytest.raises(OSError):
        omis.Scene(bad)
    with pytest.raises(ValueError):
        omis.Scene.cornell(env_strength=-1.0)
    with pytest.raises(OSError):
        omis.read_exr(bad)
    with pytest.raises(OSError):
        omis.write_exr(tmp_path / "no" / "such" / "dir.exr", np.zeros((2, 2, 3), np.float32))
    with pytest.raises(omis.GpuError, match="no adapter matches"):
        omis.Device(adapter="no-such-adapter-anywhere")
    with pytest.raises(ValueError):
        omis.Device(tracing="warp")
    assert issubclass(omis.GpuError, Exception)


def test_the_second_render_of_a_variant_skips_compilation(cornell, monkeypatch):
    # The device's own cache is timed, not wgpu's on-disk cache of earlier runs.
    monkeypatch.setenv("OMIS_NO_PIPELINE_CACHE", "1")
    d = omis.Device()
    t0 = time.perf_counter()
    d.render(cornell, spp=1, width=16, height=16, method="balance")
    first = time.perf_counter() - t0
    n = d.compiled_variants
    t0 = time.perf_counter()
    d.render(cornell, spp=1, width=16, height=16, method="balance", seed=1)
    second = time.perf_counter() - t0
    print(f"first render {first:.3f} s (compiles), second {second:.3f} s: ratio {second / first:.3f}")
    assert n >= 1 and d.compiled_variants == n, "no variant compiled again"
    assert second < 0.5 * first, f"second {second:.3f} s against first {first:.3f} s"


def test_progress_is_called_and_an_exception_in_it_stops_the_render(device, cornell):
    calls = []
    device.render(cornell, spp=SPP, width=16, height=16, progress=lambda d, t: calls.append((d, t)))
    assert calls and calls[-1] == (SPP, SPP) and all(t == SPP for _, t in calls)

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        device.render(cornell, spp=SPP, width=16, height=16, progress=stop)

    def fail(done, total):
        raise RuntimeError("from the callback")

    with pytest.raises(RuntimeError, match="from the callback"):
        device.render(cornell, spp=SPP, width=16, height=16, progress=fail)


def test_ctrl_c_stops_a_long_render(device, cornell):
    device.render(cornell, spp=1, width=64, height=64)  # compiled before timing
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        device.render(cornell, spp=1 << 20, width=64, height=64)
    took = time.perf_counter() - t0
    timer.cancel()
    assert took < 60, f"stopped after {took:.1f} s"


def test_the_gil_is_released_while_the_gpu_works(device, cornell):
    device.render(cornell, spp=1, width=64, height=64)
    ticks = [0]
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    t0, before = time.perf_counter(), ticks[0]
    r = device.render(cornell, spp=1024, width=64, height=64)
    took, during = time.perf_counter() - t0, ticks[0] - before
    done.set()
    t.join()
    print(f"render {took:.2f} s, {during} ticks of the other thread meanwhile")
    assert r.image.mean() > 0.01
    # Holding the GIL, the render would leave the other thread one tick at most.
    assert during >= min(20, took * 100), f"{during} ticks in {took:.2f} s"


def test_two_threads_render_on_two_devices(cornell):
    devices = [omis.Device(), omis.Device()]
    want = [d.render(cornell, spp=SPP, width=W, height=H, seed=s).image for s, d in enumerate(devices)]
    got = [None, None]

    def go(k):
        got[k] = devices[k].render(cornell, spp=SPP, width=W, height=H, seed=k).image

    threads = [threading.Thread(target=go, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(same(g, w) for g, w in zip(got, want))


def test_scene_info_and_adapters(cornell):
    i = cornell.info()
    assert i["name"] == "cornell" and i["triangles"] > 10 and i["emitters"] >= 1
    lo, hi = i["bounds"]
    assert all(a < b for a, b in zip(lo, hi))
    assert set(i["camera"]) == {"position", "forward", "up", "yfov", "aspect"}
    assert len(i["default_size"]) == 2
    adapters = omis.Device.adapters()
    assert adapters and all("adapter" in a and "backend" in a for a in adapters)
    assert "adapter:" in omis.Device().describe()


def test_exr_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    img = rng.random((5, 7, 3), dtype=np.float32)
    layer = rng.random((5, 7), dtype=np.float32)
    omis.write_exr(tmp_path / "a.exr", img, layers={"extra.Y": layer})
    back, names = omis.read_exr(tmp_path / "a.exr", channels=True)
    assert names == ["R", "G", "B", "extra.Y"]
    assert np.array_equal(back[:, :, :3], img) and np.array_equal(back[:, :, 3], layer)
    omis.write_exr(tmp_path / "b.exr", img.astype(np.float64))
    assert np.array_equal(omis.read_exr(tmp_path / "b.exr"), img)


def test_scene_warnings_are_python_warnings():
    with pytest.warns(UserWarning, match="uniform white environment"):
        s = omis.Scene(ROOT / "assets" / "spheres.gltf")
    assert s.info()["environment"]
    with pytest.warns(UserWarning, match="black"):
        omis.Scene(ROOT / "assets" / "spheres.gltf", env="none")


def test_a_tiled_render_equals_the_untiled_one(device, cornell):
    kw = dict(spp=SPP, width=W, height=H, aov=True, accumulators=True, seed=5)
    whole, tiled = device.render(cornell, **kw), device.render(cornell, tile=(16, 16), **kw)
    assert same(tiled.image, whole.image)
    assert sorted(tiled.aov) == sorted(whole.aov) and all(same(tiled.aov[k], whole.aov[k]) for k in whole.aov)
    assert same(tiled.accumulators().data, whole.accumulators().data)


def test_a_render_for_seconds_stops_at_the_budget_and_records_its_spp(device, cornell):
    calls = []
    r = device.render(cornell, seconds=0.3, width=16, height=16, accumulators=True, progress=lambda d, t: calls.append((d, t)))
    # It stops once less than a sample's time is left: at least half the budget passed.
    assert r.spp >= 1 and r.seconds >= 0.15, r
    assert r.accumulators().spp == r.spp and calls[-1] == (r.spp, 0)
    assert np.isfinite(r.image).all()
    assert device.render(cornell, seconds=100.0, spp=3, width=16, height=16).spp == 3
    for bad in (0.0, -1.0, float("nan"), 1e9):
        with pytest.raises(ValueError, match="seconds"):
            device.render(cornell, seconds=bad, width=16, height=16)
