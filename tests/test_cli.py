import json

import numpy as np
import pytest

from flapjax.cli import main


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_vehicles(capsys):
    rc, out, _ = run(capsys, "vehicles")
    assert rc == 0 and "hawkmoth" in out
    rc, out, _ = run(capsys, "vehicles", "--json")
    assert any(v["name"] == "hawkmoth" for v in json.loads(out)["vehicles"])


def test_effectiveness_table_and_json(capsys):
    rc, out, _ = run(capsys, "effectiveness", "hawkmoth", "--samples", "32")
    assert rc == 0
    assert "phi_amp [/deg]" in out and "Fz [mN]" in out and "My [mN*mm]" in out
    rc, out, _ = run(capsys, "effectiveness", "hawkmoth", "--samples", "32", "--json")
    doc = json.loads(out)
    m = np.array(doc["matrix"])
    assert m.shape == (6, 12) and doc["output_units"][0] == "N" and doc["input_units"][0] == "rad"


def test_sweep_json_is_si_and_table_is_degrees(capsys, tmp_path):
    rc, out, _ = run(capsys, "sweep", "hawkmoth", "--input", "alpha0", "--values", "-10", "0", "10",
                     "--samples", "32", "--json")
    doc = json.loads(out)
    np.testing.assert_allclose(doc["values"], np.deg2rad([-10, 0, 10]))
    assert doc["input_unit"] == "rad" and len(doc["wrench"]) == 3
    fig = tmp_path / "s.png"
    rc, out, _ = run(capsys, "sweep", "hawkmoth", "--input", "alpha0", "--values", "-10", "10",
                     "--samples", "32", "--plot", str(fig))
    assert rc == 0 and "alpha0 [deg]" in out and fig.stat().st_size > 1000


@pytest.mark.parametrize("argv,needle", [
    (["sweep", "hawkmoth", "--input", "bogus"], "unknown input 'bogus'; valid inputs: phi_amp"),
    (["effectiveness", "moth"], "unknown vehicle 'moth'; valid vehicles: hawkmoth"),
    (["sweep", "hawkmoth", "--input", "alpha_amp", "--values", "95"], "alpha_amp = 95 deg is outside"),
])
def test_bad_input_gives_one_line_and_nonzero_exit(capsys, argv, needle):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert needle in err and len(err.strip().splitlines()) == 1


def test_report_writes_every_artifact(capsys, tmp_path):
    out_dir = tmp_path / "rep"
    rc, out, _ = run(capsys, "report", "hawkmoth", "--out", str(out_dir), "--samples", "16")
    assert rc == 0
    for name in ("effectiveness.csv", "effectiveness.json", "effectiveness.png", "sweeps.png",
                 "sweeps.json", "summary.json"):
        assert (out_dir / name).stat().st_size > 0, name
    summary = json.loads((out_dir / "summary.json").read_text())
    # nominal lift and weight side by side, of the same order
    assert 0.3 < summary["lift_to_weight"] < 3.0
    assert "nominal lift" in out and "weight" in out
    assert not list(out_dir.glob(".*"))  # no temporary files left behind
    csv = (out_dir / "effectiveness.csv").read_text().splitlines()
    assert csv[0].startswith("output,unit,phi_amp [rad]") and len(csv) == 7


_STARTUP = """
import json, sys, time
t = time.perf_counter()
from flapjax.cli import main
try:
    main({argv!r})
except SystemExit:
    pass
print(json.dumps({{"jax": "jax" in sys.modules, "matplotlib": "matplotlib" in sys.modules,
                  "seconds": time.perf_counter() - t}}))
"""


@pytest.mark.parametrize("argv", [["--help"], ["vehicles"], ["vehicles", "--json"]])
def test_help_and_vehicles_do_not_import_jax(argv):
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, "-c", _STARTUP.format(argv=argv)], env=env,
                          capture_output=True, text=True, check=True)
    doc = json.loads(proc.stdout.strip().splitlines()[-1])
    print(f"flapjax {' '.join(argv)}: {doc['seconds']:.3f} s in process")  # reported, not asserted
    assert not doc["jax"] and not doc["matplotlib"], doc


def test_import_flapjax_is_lazy_and_turns_on_x64():
    import os
    import subprocess
    import sys

    src = ("import sys, flapjax; assert 'jax' not in sys.modules; flapjax.hover_trim; "
           "import jax.numpy as jnp; print(jnp.ones(1).dtype)")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    env.pop("JAX_ENABLE_X64", None)
    proc = subprocess.run([sys.executable, "-c", src], env=env, capture_output=True, text=True,
                          check=True)
    assert proc.stdout.strip() == "float64"
