import os
import subprocess
import sys
import textwrap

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
    with pytest.raises(ValueError, match="row 2 .*phi_amp must be finite"):
        flapjax.sweep_batch(hawkmoth, us)
    us[1, hawkmoth.controls.index("alpha_amp")] = np.deg2rad(95.0)  # first bad row wins
    with pytest.raises(ValueError, match="row 1 .*alpha_amp = 95 deg is outside"):
        flapjax.sweep_batch(hawkmoth, us)
    with pytest.raises(ValueError, match="shape"):
        flapjax.sweep_batch(hawkmoth, us[:, :5])
    with pytest.raises(ValueError, match="unknown sweep quantity"):
        flapjax.sweep_batch(hawkmoth, us[:1], quantity="power")


def test_sharded_sweep_over_two_cpu_devices_matches():
    code = textwrap.dedent("""
        import jax
        jax.config.update("jax_num_cpu_devices", 2)
        import numpy as np, flapjax
        v = flapjax.vehicle("hawkmoth")
        assert len(jax.devices()) == 2
        rng = np.random.default_rng(0)
        us = np.asarray(v.controls.nominal) + np.deg2rad(rng.uniform(-5, 5, (10, 12)))
        a = flapjax.sweep_batch(v, us, 16, chunk=3, devices=jax.devices())
        b = flapjax.sweep_batch(v, us, 16, chunk=10)
        np.testing.assert_allclose(a, b, rtol=1e-13)
        print("ok")
    """)
    env = {**os.environ, "JAX_PLATFORMS": "cpu"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "ok" in out.stdout


def test_chunked_sweep_memory_does_not_grow_with_the_grid(hawkmoth):
    """Compile (no run) the chunked sweep for 10⁴ and 10⁶ points: beyond one chunk's
    intermediates, XLA's temporaries grow only by copies of the inputs and outputs
    (18 doubles a point); a plain vmap asks for ≈ 17 kB a point (17 GB at 10⁶)."""
    import jax

    from flapjax.analysis.sweep import _wrench_fn

    fn = _wrench_fn(hawkmoth, 64, "auto")
    mapped = jax.jit(lambda us: jax.lax.map(fn, us, batch_size=256))
    temp = []
    for m in (10_000, 1_000_000):
        spec = jax.ShapeDtypeStruct((m, hawkmoth.controls.size), np.float64)
        compiled = mapped.lower(spec).compile()
        temp.append(compiled.memory_analysis().temp_size_in_bytes)
    per_point = (temp[1] - temp[0]) / (1_000_000 - 10_000)
    assert per_point <= 2 * (12 + 6) * 8  # observed ≈ 144 bytes
    assert temp[1] < 300e6  # well under a gigabyte for a million points
