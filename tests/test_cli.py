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


@pytest.mark.slow
def test_effectiveness_table_and_json(capsys):
    rc, out, _ = run(capsys, "effectiveness", "hawkmoth", "--samples", "32")
    assert rc == 0
    assert "phi_amp [/deg]" in out and "Fz [mN]" in out and "My [mN*mm]" in out
    rc, out, _ = run(capsys, "effectiveness", "hawkmoth", "--samples", "32", "--json")
    doc = json.loads(out)
    m = np.array(doc["matrix"])
    assert m.shape == (6, 12) and doc["output_units"][0] == "N" and doc["input_units"][0] == "rad"


@pytest.mark.slow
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
    (["effectiveness", "moth"], "unknown vehicle 'moth'; valid vehicles: bat, hawkmoth"),
    (["sweep", "hawkmoth", "--input", "alpha_amp", "--values", "95"], "alpha_amp = 95 deg is outside"),
])
def test_bad_input_gives_one_line_and_nonzero_exit(capsys, argv, needle):
    rc, out, err = run(capsys, *argv)
    assert rc == 2
    assert needle in err and len(err.strip().splitlines()) == 1


_UNIT_SUFFIXES = ("_N", "_s", "_rad", "_m", "_kg", "_deg", "_Hz", "_m_s", "_rad_s", "_to_weight",
                  "_per_beat", "_max", "_m2",
                  "_kg_m3")


def _numeric(x):
    if isinstance(x, bool):
        return False
    if isinstance(x, (int, float)):
        return True
    return isinstance(x, list) and bool(x) and all(_numeric(e) for e in x)


def _without_units(doc, where=""):
    """Numeric entries of a JSON document with no unit: no unit suffix, no ``KEY_units``,
    not named in its ``units`` map (nested maps are checked the same way)."""
    missing = []
    units = doc.get("units", {}) if isinstance(doc.get("units"), dict) else {}
    for key, x in doc.items():
        if isinstance(x, dict) and key not in ("units",) and not key.endswith("_units"):
            if all(_numeric(e) for e in x.values()) and (f"{key}_units" in doc or key in units):
                continue
            missing += _without_units(x, f"{where}{key}.")
        elif _numeric(x) and not (key.endswith(_UNIT_SUFFIXES) or f"{key}_units" in doc
                                  or key in units or key in ("iterations", "num_steps")):
            missing.append(where + key)
    return missing


def _refuse(constant):
    raise ValueError(f"not strict JSON: {constant}")


def strict_files(folder):
    """Every ``*.json`` of ``folder`` parsed by a strict parser (NaN, Infinity refused)."""
    docs = {p.name: json.loads(p.read_text(), parse_constant=_refuse)
            for p in sorted(folder.glob("*.json"))}
    assert docs, f"no JSON files in {folder}"
    return docs


def test_strict_dumps_writes_null_with_its_reason():
    from flapjax.text import dumps

    doc = json.loads(dumps({"a": [1.0, float("nan")], "b": {"c": float("inf")},
                            "d": np.array([2.0])}), parse_constant=_refuse)
    assert doc["a"] == [1.0, None] and doc["b"]["c"] is None and doc["d"] == [2.0]
    assert set(doc["null_reasons"]) == {"a[1]", "b.c"}
    assert "not a number" in doc["null_reasons"]["a[1]"]


@pytest.mark.slow
def test_report_writes_every_artifact(capsys, tmp_path):
    import warnings

    out_dir = tmp_path / "rep"
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no warning leaks to the terminal
        rc, out, err = run(capsys, "report", "hawkmoth", "--out", str(out_dir), "--samples", "16")
    assert rc == 0
    assert "Warning" not in err
    docs = strict_files(out_dir)
    sd = docs["stability_derivatives.json"]
    assert sd["reference"]["U_ref_m_s"] > 0 and "2 Phi f R" in sd["reference"]["U_ref_is"]
    assert all(x is not None for x in sd["nondimensional_derivatives"].values())
    assert "hover" in docs["summary.json"]["operating_point"]
    for name in ("effectiveness.csv", "effectiveness.json", "effectiveness.png", "sweeps.png",
                 "sweeps.json", "summary.json"):
        assert (out_dir / name).stat().st_size > 0, name
    summary = json.loads((out_dir / "summary.json").read_text())
    # nominal lift and weight side by side, of the same order
    assert 0.3 < summary["lift_to_weight"] < 3.0
    assert "nominal lift" in out and "weight" in out
    assert not list(out_dir.glob(".*"))  # no temporary files left behind
    for path in out_dir.glob("*.json"):
        missing = _without_units(json.loads(path.read_text()))
        assert not missing, f"{path.name}: no units for {missing}"
    trim = json.loads((out_dir / "trim.json").read_text())
    np.testing.assert_allclose(  # the Euler angles are those of the attitude it solved for
        trim["attitude_euler_zyx_rad"]["pitch"],
        -np.arcsin(np.clip(trim["attitude_wb"][2][0], -1, 1)), atol=1e-12)
    csv = (out_dir / "effectiveness.csv").read_text().splitlines()
    assert csv[0].startswith("output,unit,phi_amp [rad]") and len(csv) == 7


def check_report_is_strict_json(capsys, tmp_path, vehicle):
    """``flapjax report VEHICLE --samples 16``: every file strict JSON, every null with its reason."""
    import warnings

    out_dir = tmp_path / vehicle
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        rc, _, err = run(capsys, "report", vehicle, "--out", str(out_dir), "--samples", "16")
    assert rc == 0, err
    docs = strict_files(out_dir)
    assert docs["summary.json"]["operating_point"]
    for name, doc in docs.items():  # a null says why
        nulls = [k for k, x in doc.items() if x is None and k != "trim_converged"]
        assert not nulls or "null_reasons" in doc, (name, nulls)
    return docs


# the RoboBee's report is checked in test_robobee.py, where its trim, effectiveness and flights
# are compiled once for that file's own checks
@pytest.mark.slow
@pytest.mark.parametrize("vehicle", ["samara", "split_cycle_mav", "bat"])
def test_every_report_file_is_strict_json(capsys, tmp_path, monkeypatch, vehicle):
    # the split-cycle report's manoeuvre flown for 2 s, not 20: the files, not the flight,
    # are under test (the 20 s flights are the benchmark's and tests/test_split_cycle_loop.py's)
    monkeypatch.setattr("flapjax.vehicles.split_cycle_mav.manoeuvre.DURATION", 2.0)
    check_report_is_strict_json(capsys, tmp_path, vehicle)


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


@pytest.mark.parametrize("argv", [["--help"], ["vehicles"], ["vehicles", "--json"], ["study", "--help"]])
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


@pytest.mark.slow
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


@pytest.fixture()
def a_file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("x")
    return path


@pytest.mark.parametrize("argv,needle", [
    (["report", "--out", "{file}"], "--out {file}: is a file, not a folder"),
    (["sweep", "--input", "alpha0", "--plot", "{file}/x.png"], "is a file, not a folder"),
    (["sweep", "--input", "alpha0", "--plot", "/proc/x.png"], "--plot /proc/x.png: "),
    (["sweep", "--input", "alpha0", "--plot", "/no/such/dir/x.png"],
     "folder /no/such/dir does not exist"),
    (["simulate", "hawkmoth", "--duration", "1e9"], "--duration 1e+09 s: the horizon is 2.6e+10"),
    (["simulate", "samara", "--duration", "1e9"], "--duration 1e+09 s: the horizon is"),
    (["simulate", "hawkmoth", "--duration", "-1"], "--duration must be a positive number"),
    (["simulate", "samara", "--step", "100"], "--step 100 m: the lateral reference step is in metres"),
    (["simulate", "hawkmoth", "--step", "0.1"], "--step 0.1: an option of samara's simulate"),
    (["simulate", "hawkmoth", "--controller", "ndi"],
     "--controller ndi is not hawkmoth's (it takes none, lqr); ndi flies samara"),
    (["simulate", "robobee", "--manoeuvre"], "--manoeuvre: an option of split_cycle_mav's"),
    (["simulate", "split_cycle_mav", "--controller", "pid"], "add --manoeuvre"),
    (["stability", "hawkmoth"], "stability is defined for samara only, got vehicle 'hawkmoth'"),
    (["montecarlo", "robobee"], "montecarlo is defined for bat only"),
    (["simulate", "samara", "--no-wing-inertia"], "--no-wing-inertia is for flappers"),
    (["floquet", "samara"], "floquet is not defined for samara"),
    (["trim", "--mass-g", "1e6"], "did not converge: phi_amp went to"),
    (["effectiveness", "--samples", "0"], "--samples: must be a positive integer, got 0"),
])
def test_every_bad_input_is_one_line_naming_it_exit_2(capsys, a_file, argv, needle):
    argv = [a.replace("{file}", str(a_file)) for a in argv]
    try:
        rc = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        rc = exit_.code
    out, err = capsys.readouterr()
    assert rc == 2, (out, err)
    assert needle.replace("{file}", str(a_file)) in err and len(err.strip().splitlines()) == 1, err
    assert len(err.strip()) < 250, err


def test_files_follow_the_umask_and_missing_folders_are_errors(tmp_path):
    import os

    from flapjax import report as rp

    old = os.umask(0o022)
    try:
        path = rp.write_json(tmp_path / "x.json", {"a": 1})
    finally:
        os.umask(old)
    assert (path.stat().st_mode & 0o777) == 0o644
    with pytest.raises(FileNotFoundError, match="does not exist") as info:
        rp.write_json(tmp_path / "missing" / "x.json", {})
    assert info.value.filename == str(tmp_path / "missing" / "x.json")  # not a temporary name
    assert not (tmp_path / "missing").exists()


def test_progress_writes_one_summary_line_off_a_terminal():
    import io

    from flapjax.progress import Progress

    stream = io.StringIO()
    with Progress(1000, "hawkmoth simulate", unit="ms", stream=stream) as bar:
        bar.stage("hover trim")
        bar.stage("integrating")
        for k in range(1, 27):
            bar.set(round(k / 26 * 1000))
    assert bar.updates == 26
    assert stream.getvalue().count("\n") == 1
    assert stream.getvalue().startswith("hawkmoth simulate: 1000/1000 ms in ")
    assert "(hover trim " in stream.getvalue() and ", integrating " in stream.getvalue()
    with Progress(10, "tqdm style", stream=io.StringIO()) as bar:
        bar.n = 4  # handlers written for tqdm assign n and refresh
        bar.refresh()
    assert bar.n == 4 and bar.updates == 1
    stream = io.StringIO()
    with pytest.raises(RuntimeError), Progress(10, "x", stream=stream):
        raise RuntimeError  # the error has its own line
    assert stream.getvalue() == ""


def test_public_functions_survive_their_submodules_loading():
    """The submodules flapjax/simulate.py and flapjax/vehicle.py load after the package here."""
    import flapjax
    import flapjax.simulate
    import flapjax.vehicle

    assert callable(flapjax.simulate) and callable(flapjax.vehicle)
    assert flapjax.simulate.__name__ == "simulate" and flapjax.vehicle.__name__ == "get"


def _startup(argv):
    """``main(argv)`` in a fresh process: (stderr, whether JAX was imported)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.run([sys.executable, "-c", _STARTUP.format(argv=argv)], env=env,
                          capture_output=True, text=True, check=True)
    return proc.stderr, json.loads(proc.stdout.strip().splitlines()[-1])["jax"]


@pytest.mark.parametrize("argv", [
    ["effectiveness", "hawkmoth", "--plot", "x.jpeg2"],
    ["sweep", "hawkmoth", "--input", "alpha0", "--plot", "fig.pnj"],
    ["simulate", "hawkmoth", "--plot", "run.jpeg2"],
    ["linearize", "hawkmoth", "--plot", "eig.tex"],
])
def test_an_unknown_figure_format_is_refused_before_jax_loads(argv):
    err, jax_loaded = _startup(argv)
    assert "unknown figure format" in err and argv[-1] in err and len(err.strip().splitlines()) == 1
    assert not jax_loaded


def test_repeated_grid_options_add_their_axes(tmp_path):
    from flapjax.cli import build_parser
    from flapjax.cli.study import _design

    argv = ["study", "hawkmoth", "--grid", "phi_amp=0.6:1.3:5", "--grid", "alpha0=-0.4:0.4:5",
            "--out", str(tmp_path / "F")]
    design = _design(build_parser().parse_args(argv), None)
    assert design.size == 25 and set(design.names) == {"phi_amp", "alpha0"}
    one = build_parser().parse_args(["study", "--grid", "phi_amp=0.6:1.3:5", "alpha0=-0.4:0.4:5"])
    assert one.grid == ["phi_amp=0.6:1.3:5", "alpha0=-0.4:0.4:5"]


def test_resume_of_a_missing_store_is_refused_naming_it(capsys, tmp_path):
    store = tmp_path / "nothing.zarr"
    rc, _, err = run(capsys, "study", "hawkmoth", "--grid", "phi_amp=0.6:1.3:3", "--out",
                     str(store), "--resume")
    assert rc == 2 and f"no study store at {store}" in err and not store.exists()
    rc, _, err = run(capsys, "study", "hawkmoth", "--grid", "phi_amp=0.6:1.3:3", "--grid",
                     "phi_amp=0.1:0.2:3", "--out", str(store))
    assert rc == 2 and "--grid names phi_amp twice" in err


@pytest.mark.slow
def test_two_grid_options_run_the_product(capsys, tmp_path):
    rc, out, _ = run(capsys, "study", "hawkmoth", "--grid", "phi_amp=0.6:1.3:5", "--grid",
                     "alpha0=-0.4:0.4:5", "--out", str(tmp_path / "F"), "--samples", "16", "--json")
    doc = json.loads(out)
    assert rc == 0 and doc["points_done"] == 25 and doc["dims"] == {"phi_amp": 5, "alpha0": 5}


@pytest.mark.parametrize("argv,needle", [
    (["sweep", "hawkmoth", "--input", "alpha0", "--values", "190"], "alpha0 = 190 deg is outside"),
    (["sweep", "split_cycle_mav", "--input", "delta_l", "--values", "9000"],
     "delta_l = 9000 deg/s is outside"),
])
def test_values_are_checked_in_the_unit_the_cli_reads(capsys, argv, needle):
    rc, _, err = run(capsys, *argv)
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1, err


def test_help_states_the_unit_of_each_option(capsys):
    from flapjax.cli import build_parser

    sweep = build_parser()._subparsers._group_actions[0].choices["sweep"].format_help()
    assert "deg/s" in " ".join(sweep.split()) and "for rates (rad/s inputs)" in " ".join(sweep.split())
    study = build_parser()._subparsers._group_actions[0].choices["study"].format_help()
    assert "SI, radians for angles" in " ".join(study.split())


@pytest.mark.slow
def test_bat_effectiveness_is_at_its_flight_speed(capsys):
    rc, out, _ = run(capsys, "effectiveness", "bat", "--samples", "16", "--json")
    doc = json.loads(out, parse_constant=_refuse)
    assert rc == 0 and doc["operating_point"] == "level forward flight at 4.75 m/s"
    assert doc["body_velocity_m_s"] == [4.75, 0.0, 0.0]
    # the camber study's lift at 4.75 m/s is 0.272 N; at zero airspeed it was 0.038 of the weight
    assert 0.6 < doc["lift_to_weight"] < 1.0
    np.testing.assert_allclose(doc["lift_N"], doc["wrench0"][2], rtol=1e-12)  # level attitude
    rc, out, _ = run(capsys, "effectiveness", "bat", "--samples", "16")
    assert "level forward flight at 4.75 m/s" in out and "lift / weight 0.8" in out
