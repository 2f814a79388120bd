import os
import re
import shutil
import subprocess
import sys
import textwrap

import jax
import numpy as np
import pytest

import flapjax
from flapjax.analysis.sweep import default_values, one_at_a_time


def test_sweep_equals_pointwise_average(hawkmoth):
    values = np.deg2rad([-20.0, 0.0, 15.0])
    w = flapjax.sweep(hawkmoth, "alpha0", values, n_samples=32)
    assert w.shape == (3, 6)
    for k, x in enumerate(values):
        u = np.asarray(hawkmoth.controls.nominal).copy()
        u[hawkmoth.controls.index("alpha0")] = x
        np.testing.assert_allclose(w[k], flapjax.averaged_wrench(hawkmoth, u, n_samples=32),
                                   rtol=1e-13)


@pytest.mark.slow
def test_chunking_does_not_change_results(hawkmoth):
    rng = np.random.default_rng(0)
    us = np.asarray(hawkmoth.controls.nominal) + np.deg2rad(rng.uniform(-5, 5, (37, 12)))
    a = flapjax.sweep_batch(hawkmoth, us, 32, chunk=37)
    b = flapjax.sweep_batch(hawkmoth, us, 32, chunk=5)
    calls = []
    c = flapjax.sweep_batch(hawkmoth, us, 32, chunk=4, progress=lambda d, t: calls.append((d, t)))
    np.testing.assert_allclose(a, b, rtol=1e-13)
    np.testing.assert_allclose(a, c, rtol=1e-13)
    assert calls[-1] == (37, 37)


@pytest.mark.slow
def test_effectiveness_sweep_matches_single_matrices(hawkmoth):
    us = one_at_a_time(hawkmoth, "phi_amp", np.deg2rad([40.0, 60.0]))
    batch = flapjax.sweep_batch(hawkmoth, us, 32, quantity="effectiveness")
    for k in range(2):
        np.testing.assert_allclose(
            batch[k], flapjax.control_effectiveness(hawkmoth, us[k], n_samples=32).matrix,
            rtol=1e-12, atol=1e-18)


def test_default_sweep_values_follow_the_published_ranges(hawkmoth):
    v = default_values(hawkmoth, "phi_amp")
    np.testing.assert_allclose(np.rad2deg(v), np.arange(30, 81, 5.0))
    np.testing.assert_allclose(np.rad2deg(default_values(hawkmoth, "d_theta0")), np.arange(-25, 26, 5.0))


def test_bad_grid_rows_are_named(hawkmoth):
    us = np.repeat(np.asarray(hawkmoth.controls.nominal)[None], 3, 0)
    us[2, 0] = np.nan
    with pytest.raises(ValueError, match="row 2 of the control grid us: input phi_amp must be "
                                         "finite, got nan"):
        flapjax.sweep_batch(hawkmoth, us)
    us[1, hawkmoth.controls.index("alpha_amp")] = np.deg2rad(95.0)  # first bad row wins
    with pytest.raises(ValueError, match="row 1 .*alpha_amp = 95 deg is outside"):
        flapjax.sweep_batch(hawkmoth, us)
    with pytest.raises(ValueError, match="shape"):
        flapjax.sweep_batch(hawkmoth, us[:, :5])
    with pytest.raises(ValueError, match="unknown sweep quantity"):
        flapjax.sweep_batch(hawkmoth, us[:1], quantity="power")


@pytest.mark.slow
def test_sharded_sweep_over_two_cpu_devices_matches():
    """Two CPU devices (``FLAPJAX_CPU_DEVICES=2``): the default sweep splits its rows over both
    and equals the one-device sweep."""
    code = textwrap.dedent("""
        import numpy as np, flapjax, jax
        v = flapjax.vehicle("hawkmoth")
        assert len(jax.devices()) == 2
        rng = np.random.default_rng(0)
        us = np.asarray(v.controls.nominal) + np.deg2rad(rng.uniform(-5, 5, (10, 12)))
        a = flapjax.sweep_batch(v, us, 16, chunk=3)
        b = flapjax.sweep_batch(v, us, 16, chunk=10, devices=())
        np.testing.assert_allclose(a, b, rtol=1e-13)
        print("ok")
    """)
    env = {**os.environ, "JAX_PLATFORMS": "cpu", "FLAPJAX_CPU_DEVICES": "2"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "ok" in out.stdout


def _devices_after_import(**env):
    code = "import flapjax, jax; print(len(jax.devices('cpu')))"
    env = {k: v for k, v in os.environ.items()
           if k not in ("FLAPJAX_CPU_DEVICES", "JAX_NUM_CPU_DEVICES", "XLA_FLAGS")} | env
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=120)


def test_importing_flapjax_gives_one_cpu_device_per_core_unless_told():
    from flapjax.config import cpu_cores

    assert _devices_after_import().stdout.split() == [str(cpu_cores())]
    assert _devices_after_import(FLAPJAX_CPU_DEVICES="1").stdout.split() == ["1"]
    assert _devices_after_import(FLAPJAX_CPU_DEVICES="3").stdout.split() == ["3"]
    assert _devices_after_import(JAX_NUM_CPU_DEVICES="3").stdout.split() == ["3"]  # the user's
    bad = _devices_after_import(FLAPJAX_CPU_DEVICES="two")
    assert bad.returncode != 0
    assert "FLAPJAX_CPU_DEVICES must be a positive integer, got 'two'" in bad.stderr
    # the command line says it in its one line, no traceback
    env = {**os.environ, "FLAPJAX_CPU_DEVICES": "0"}
    cli = subprocess.run([shutil.which("flapjax"), "effectiveness", "hawkmoth"], capture_output=True,
                         text=True, env=env, timeout=120)
    assert cli.returncode == 2
    assert cli.stderr.strip() == "flapjax: error: FLAPJAX_CPU_DEVICES must be a positive integer, got '0'"


@pytest.mark.parametrize("chunk", [1, 3, 10])
def test_sweep_batch_rows_equal_single_averages_for_any_chunk(hawkmoth, chunk):
    """10 rows in chunks of 1, 3 (not dividing 10: the last chunk is padded) and 10: every row
    must be that row's own averaged_wrench."""
    rng = np.random.default_rng(1)
    us = np.asarray(hawkmoth.controls.nominal) + np.deg2rad(rng.uniform(-10, 10, (10, 12)))
    single = np.stack([flapjax.averaged_wrench(hawkmoth, u, n_samples=16) for u in us])
    out = flapjax.sweep_batch(hawkmoth, us, 16, chunk=chunk)
    assert out.shape == (10, 6)
    np.testing.assert_allclose(out, single, rtol=1e-13, atol=1e-18)
    assert np.all(np.abs(np.diff(single, axis=0)).max(axis=1) > 0)  # the rows differ


@pytest.mark.slow
def test_sweep_batch_memory_does_not_grow_with_the_grid(hawkmoth, monkeypatch):
    """Compile (no run) the very function sweep_batch dispatches for chunks of 256, for 10⁴
    and 10⁶ points: beyond one chunk's intermediates, XLA's temporaries grow only by copies of
    the inputs and outputs (18 doubles a point); a plain vmap asks for ≈ 17 kB a point."""
    from flapjax.analysis import dispatch

    used = []
    real_call = dispatch.call

    def spy(fn, vehicle, *args, static=(), **options):
        used.append((fn, static))
        return real_call(fn, vehicle, *args, static=static, **options)

    monkeypatch.setattr(dispatch, "call", spy)
    us = np.repeat(np.asarray(hawkmoth.controls.nominal)[None], 256, axis=0)
    flapjax.sweep_batch(hawkmoth, us, 64, chunk=256)
    fn, static = used[0]  # the outer call (the averages it maps trace through dispatch.call too)
    arrays, structure, _ = dispatch._flatten(hawkmoth)
    jitted = dispatch._jitted(fn, structure, static)
    temp = []
    for m in (10_000, 1_000_000):
        spec = jax.ShapeDtypeStruct((m, hawkmoth.controls.size), np.float64)
        temp.append(jitted.lower(arrays, spec, None).compile().memory_analysis().temp_size_in_bytes)
    per_point = (temp[1] - temp[0]) / (1_000_000 - 10_000)
    assert per_point <= 2 * (12 + 6) * 8  # observed ≈ 144 bytes
    assert temp[1] < 300e6  # well under a gigabyte for a million points


def test_bad_sweep_values_are_named(hawkmoth):
    with pytest.raises(ValueError, match=r"values for input alpha0 is empty"):
        flapjax.sweep(hawkmoth, "alpha0", [])
    with pytest.raises(ValueError, match=r"values for input alpha0 must be finite, got "
                                         r"values\[1\] = nan"):
        flapjax.sweep(hawkmoth, "alpha0", [0.1, np.nan])
    with pytest.raises(ValueError, match=r"values for input alpha0 must be a 1-D array.*"
                                         r"shape \(2, 2\)"):
        flapjax.sweep(hawkmoth, "alpha0", [[0.1, 0.2], [0.3, 0.4]])
    with pytest.raises(ValueError, match=r"values for input alpha0 must be numbers"):
        flapjax.sweep(hawkmoth, "alpha0", ["a"])


@pytest.mark.parametrize("shape", [(0, 12), (0, 5), (12,), (3, 5), (2, 3, 12)])
def test_bad_grid_shapes_are_named(hawkmoth, shape):
    us = np.zeros(shape)
    want = (r"control grid us is empty \(shape \(0, 12\)\); it must have shape \(m, 12\)"
            if shape == (0, 12) else
            rf"control grid us must have shape \(m, 12\).*got shape {re.escape(str(shape))}")
    with pytest.raises(ValueError, match=want):
        flapjax.sweep_batch(hawkmoth, us)


@pytest.mark.slow
def test_sweep_batch_at_a_body_velocity_equals_the_single_averages(hawkmoth):
    us = np.repeat(np.asarray(hawkmoth.controls.nominal)[None], 2, axis=0)
    us[1, 0] += 0.1
    v_b = np.array([0.8, 0.0, -0.2])
    out = flapjax.sweep_batch(hawkmoth, us, 16, velocity_b=v_b)
    for k in range(2):
        np.testing.assert_allclose(out[k], flapjax.averaged_wrench(hawkmoth, us[k], 16,
                                                                   velocity_b=v_b),
                                   rtol=1e-12, atol=1e-15)
    rest = flapjax.sweep_batch(hawkmoth, us, 16)
    assert np.max(np.abs(out - rest)) > 1e-4  # the velocity reaches the strips


def test_rows_that_solve_are_refused_several_devices_naming_why():
    robobee = flapjax.vehicle("robobee")
    two = [jax.devices()[0]] * 2  # checked before any device is used
    with pytest.raises(ValueError, match=r"^robobee: a vehicle with states .* on one device; "
                                         r"got 2 devices"):
        flapjax.sweep_batch(robobee, np.asarray(robobee.controls.nominal)[None], devices=two)
    from flapjax.analysis.dispatch import batch_devices

    moth = flapjax.vehicle("hawkmoth")
    with pytest.raises(ValueError, match=r"^hawkmoth: a trim is mapped on one device"):
        batch_devices(moth, two, solves=True)
    assert batch_devices(moth, None, solves=True) == ()
    assert batch_devices(robobee) == ()
