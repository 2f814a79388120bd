"""Studies: designs, parameter batches through the preset, the zarr store, resume, processes, CLI."""

import hashlib
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import flapjax
from flapjax.cli import main
from flapjax.study.design import parse_axis

ROOT = Path(__file__).resolve().parents[1]
N = 16  # quadrature samples: small, the study machinery is under test
ENV = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
       "FLAPJAX_CACHE_DIR": os.environ.get("FLAPJAX_CACHE_DIR", "/tmp/flapjax-test-cache")}
KILLED = textwrap.dedent("""
    import sys, time
    import numpy as np
    import flapjax
    v = flapjax.vehicle("hawkmoth")
    d = flapjax.grid(phi_amp=np.linspace(0.8, 1.1, 12), alpha0=np.linspace(-0.2, 0.2, 5))
    import jax
    assert len(jax.local_devices()) == 2
    flapjax.study(v, d, "wrench", out=sys.argv[1], chunk=4, n_samples=16,
                  progress=lambda done, total: time.sleep(0.25))
""")


def _design():
    return flapjax.grid(phi_amp=np.linspace(0.8, 1.1, 12), alpha0=np.linspace(-0.2, 0.2, 5))


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in path.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(path)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def reference(hawkmoth):
    """The uninterrupted study of the killed one, in memory."""
    return flapjax.study(hawkmoth, _design(), "wrench", chunk=4, n_samples=N, progress=False)


def _committed(path: Path) -> int:
    folder = path / "_study" / "committed" / "c"
    return len(list(folder.iterdir())) if folder.is_dir() else 0


@pytest.mark.slow
def test_killed_study_resumes_to_the_uninterrupted_result(tmp_path, hawkmoth, reference):
    out = tmp_path / "killed.zarr"
    # the killed run shards its chunks over two CPU devices; the resumed one runs on one
    env = {**ENV, "XLA_FLAGS": "--xla_force_host_platform_device_count=2"}
    proc = subprocess.Popen([sys.executable, "-c", KILLED, str(out)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while _committed(out) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = _committed(out)
    n_chunks = 15
    assert 2 <= done < n_chunks, proc.stderr.read().decode()[-2000:]
    partial = flapjax.open_study(out)
    assert partial.attrs["points_done"] == 4 * done
    assert int(np.isnan(partial["Fz"].values).sum()) == 60 - 4 * done  # not done reads NaN
    calls = []
    ds = flapjax.study(hawkmoth, _design(), "wrench", out=out, resume=True, n_samples=N,
                       progress=lambda d, t: calls.append(d))
    assert len(calls) == n_chunks - done  # each missing chunk once, no committed one again
    for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"):
        np.testing.assert_array_equal(ds[name].values, reference[name].values)
    assert ds.attrs["points_done"] == 60
    before = _digest(out)
    again = []
    flapjax.study(hawkmoth, _design(), "wrench", out=out, resume=True, n_samples=N,
                  progress=lambda d, t: again.append(d))
    assert again == [] and _digest(out) == before


@pytest.mark.slow
def test_two_processes_equal_one(tmp_path, reference):
    out = tmp_path / "two.zarr"
    port = _free_port()
    argv = ["-m", "flapjax.cli", "study", "hawkmoth", "--grid", "phi_amp=0.8:1.1:12",
            "alpha0=-0.2:0.2:5", "--samples", str(N), "--chunk", "4", "--out", str(out),
            "--num-processes", "2", "--coordinator", f"127.0.0.1:{port}", "--json"]
    procs = [subprocess.Popen([sys.executable, *argv, "--process-id", str(i)], env=ENV,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for i in (0, 1)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs[0][1].decode()[-1500:]
    assert '"points_done": 60' in outs[0][0].decode()  # process 0 reports, process 1 does not
    assert b"points_done" not in outs[1][0]
    two = flapjax.open_study(out)
    assert two.sizes == reference.sizes and two.attrs["points_done"] == 60
    for name in ("Fx", "Fy", "Fz", "Mx", "My", "Mz"):
        np.testing.assert_array_equal(two[name].values, reference[name].values)
    # plain xarray, no flapjax: named dimensions and units
    code = textwrap.dedent(f"""
        import sys, xarray as xr
        ds = xr.open_zarr({str(out)!r})
        assert "flapjax" not in sys.modules
        print(sorted(ds.sizes.items()), ds["phi_amp"].attrs["units"], ds["alpha0"].attrs["units"],
              ds["Fz"].attrs["units"], ds["My"].attrs["units"])
    """)
    shown = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env={k: v for k, v in ENV.items() if k != "PYTHONPATH"}, check=True)
    assert shown.stdout.split() == ["[('design',", "60)]", "rad", "rad", "N", "N*m"]


@pytest.mark.slow
def test_a_point_that_cannot_trim_is_flagged_not_dropped(hawkmoth):
    ds = flapjax.study(hawkmoth, flapjax.grid(mass=[1.4e-3, 40e-3]), "trim", n_samples=N,
                       progress=False)
    assert ds.sizes["mass"] == 2
    assert ds["converged"].values.tolist() == [True, False]
    names = dict(zip(ds["status"].attrs["flag_values"],
                     ds["status"].attrs["flag_meanings"].split(), strict=True))
    assert names[int(ds["status"].values[0])] == "successful"
    assert names[int(ds["status"].values[1])] == "outside_limits"
    ok = flapjax.hover_trim(flapjax.vehicle("hawkmoth", mass=1.4e-3), n_samples=N)
    np.testing.assert_allclose([ds[n].values[0] for n in ok.free], np.asarray(ok.x), rtol=1e-10)
    assert ds["phi_amp"].attrs["units"] == "rad" and ds["residual"].dims == ("mass", "output")


@pytest.mark.slow
def test_effectiveness_over_a_random_design_of_a_control_and_a_parameter(hawkmoth):
    d = flapjax.random_design(hawkmoth, 8, names=("alpha_amp", "mass"), key=3,
                              ranges={"mass": (1.2e-3, 1.8e-3)})
    strata = np.floor((d.points - [np.deg2rad(20), 1.2e-3]) / [np.deg2rad(50) / 8, 0.6e-3 / 8])
    for col in strata.T:  # Latin hypercube: one point in each of the 8 strata of each range
        assert sorted(col.astype(int)) == list(range(8))
    ds = flapjax.study(hawkmoth, d, "effectiveness", n_samples=N, progress=False)
    assert ds["B"].dims == ("design", "output", "input") and ds["mass"].attrs["units"] == "kg"
    # each point's vehicle is the preset rebuilt with its mass: inertia and CoM move with it
    k = int(np.argmax(d.points[:, 1]))
    v = flapjax.vehicle("hawkmoth", mass=float(d.points[k, 1]))
    u = np.asarray(v.controls.nominal).copy()
    u[v.controls.index("alpha_amp")] = d.points[k, 0]
    b = flapjax.control_effectiveness(v, u, N).matrix
    # the traced rebuild sums in another order: entries that are round-off zeros differ at 1e-15
    np.testing.assert_allclose(ds["B"].values[k], b, rtol=1e-12, atol=1e-15 * np.abs(b).max())
    assert not np.allclose(ds["B"].values[k], flapjax.control_effectiveness(hawkmoth, u, N).matrix,
                           rtol=1e-6, atol=0)


def test_bad_input_is_one_line_and_leaves_the_file_alone(tmp_path, hawkmoth, reference, capsys):
    out = tmp_path / "s.zarr"
    assert main(["study", "--grid", "phi_amp=0.8:1.0:4", "--samples", str(N),
                 "--out", str(out)]) == 0  # 4 points: the reference's compiled chunk
    capsys.readouterr()
    before = _digest(out)
    cases = {
        ("--grid", "wing_span=0.04:0.05:2", "--out", str(tmp_path / "x.zarr")): "wing_span",
        ("--grid", "phi_amp=0.8:1.0:0", "--out", str(tmp_path / "x.zarr")): "COUNT must be",
        ("--grid", "phi_amp=0.8:1.0:5", "--out", str(out), "--resume"):
            "written for another design (stored: grid phi_amp[4]; this call: grid phi_amp[5])",
        ("--grid", "phi_amp=0.8:1.0:4", "--analysis", "effectiveness", "--out", str(out),
         "--resume"): "written for another analysis",
        ("--grid", "phi_amp=0.8:1.0:4", "--out", str(out)): "exists; add --resume",
    }
    for args, text in cases.items():
        assert main(["study", *args, "--samples", str(N)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and text in err, err
    assert _digest(out) == before and not (tmp_path / "x.zarr").exists()
    with pytest.raises(ValueError, match="another vehicle"):
        flapjax.study(flapjax.vehicle("hawkmoth", mass=1.5e-3), flapjax.grid(
            phi_amp=np.linspace(0.8, 1.0, 4)), out=out, resume=True, n_samples=N)
    with pytest.raises(ValueError, match="grid axis alpha0 is empty"):
        flapjax.grid(alpha0=[])
    with pytest.raises(ValueError, match="COUNT must be a positive integer, got -2"):
        parse_axis("alpha0=0:1:-2")
    with pytest.raises(ValueError, match="needs ranges=.*'mass'"):
        flapjax.random_design(hawkmoth, 4, names=("mass",))
    with pytest.raises(ValueError, match="changes the structure of hawkmoth"):
        flapjax.study(hawkmoth, flapjax.grid(n_strips=[3, 4]), n_samples=N)  # array shapes
    with pytest.raises(ValueError, match=r"differs from flapjax.vehicle\('hawkmoth'\)"):
        flapjax.study(hawkmoth.replace(mass=np.asarray(2e-3)), flapjax.grid(wing_length=[0.05]))
    assert flapjax.vehicles.registry.provenance(flapjax.vehicle("hawkmoth", mass=2e-3)) == (
        "hawkmoth", {"mass": 2e-3})
    assert _digest(out) == before
    assert main(["study", "--info", str(out), "--json"]) == 0
    assert '"points_done": 4' in capsys.readouterr().out


def test_study_stays_a_function_when_its_package_loads():
    import flapjax.study.run  # noqa: F401  (the submodule loads after the public name)

    assert callable(flapjax.study) and flapjax.study.__name__ == "study"
    assert callable(flapjax.grid) and callable(flapjax.open_study)
