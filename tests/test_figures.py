"""Every figure the package draws: labelled axes with units, labelled colour bars, a title."""

import numpy as np
import pytest

from flapjax import figures
from flapjax.analysis.effectiveness import WRENCH_NAMES, WRENCH_UNITS, Effectiveness
from flapjax.analysis.linearize import LinearModel
from flapjax.analysis.modes import modes


def _check(fig):
    """Each visible panel: y label with a unit; an x label with a unit where x ticks show."""
    title = fig.get_suptitle() or " ".join(ax.get_title() for ax in fig.axes)
    assert title.strip(), "figure without a title"
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        assert "(" in ax.get_ylabel() and ")" in ax.get_ylabel(), ("y label", ax.get_ylabel())
        shown = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
        if shown and ax.get_xlabel() == "" and ax.xaxis.get_visible():
            raise AssertionError(f"x ticks without a label on {ax.get_ylabel()!r}")
        if ax.get_xlabel():
            assert "(" in ax.get_xlabel(), ("x label", ax.get_xlabel())


def _check_drawn(fig):
    """Image-level checks: no empty visible panel, every line's data inside its axes' limits,
    each legend's entries the labels of the lines (and bands) it stands for."""
    for ax in fig.axes:
        if not ax.get_visible() or ax.get_label() == "<colorbar>":
            continue
        assert ax.get_lines() or ax.get_images() or ax.collections, f"empty panel {ax.get_ylabel()!r}"
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        for line in ax.get_lines():
            x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
            if line.get_transform() != ax.transData:
                continue  # axhline / axvline span the axes
            assert np.all((x >= x0) & (x <= x1)) and np.all((y >= y0) & (y <= y1)), (
                line.get_label(), (x0, x1, y0, y1))
        legend = ax.get_legend()
        if legend is not None:
            shown = [t.get_text() for t in legend.get_texts()]
            drawn = [h.get_label() for h in ax.get_lines() + ax.collections
                     if not h.get_label().startswith("_")]
            assert shown == drawn, (shown, drawn)


def _effectiveness():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(6, 3)) * 1e-3
    m[0, 1] = 1e-19  # round-off
    return Effectiveness(m, ("phi_amp", "phi0", "f"), tuple(WRENCH_NAMES), ("rad", "rad", "Hz"),
                         tuple(WRENCH_UNITS), np.zeros(3), np.zeros(6))


def test_heatmap_labels_colour_bar_and_writes_round_off_as_zero():
    fig = figures.heatmap_figure(_effectiveness(), "test: control effectiveness")
    fig.canvas.draw()
    _check(fig)
    bar = [ax for ax in fig.axes if "unit group" in ax.get_ylabel()]
    assert bar, "colour bar must say what is normalised"
    texts = [t for t in fig.axes[0].texts]
    assert texts[1].get_text() == "0"  # the 1e-19 entry
    colours = {t.get_color() for t in texts}
    assert colours <= {"black", "white"}


def _robobee_like():
    """An effectiveness whose Mz row is round-off (1.8e-16 mN·mm/rad) beside real entries."""
    m = np.zeros((6, 3))
    m[2] = [2.1e-3, 0.0, 0.0]  # Fz per phi_p (N/rad)
    m[3] = [0.0, 0.0, 4.0e-6]  # Mx
    m[4] = [0.0, 3.3e-6, 0.0]  # My
    m[5] = [1.8e-22, -1.1e-22, 6e-23]  # Mz: round-off of the 1e-6 N·m moments
    m[0, 1] = 7e-4
    return Effectiveness(m, ("phi_p", "phi_0", "phi_r"), tuple(WRENCH_NAMES), ("rad", "rad", "-"),
                         tuple(WRENCH_UNITS), np.zeros(3), np.zeros(6))


def test_heatmap_colours_round_off_as_zero_on_one_scale_per_unit_group():
    eff = _robobee_like()
    fig = figures.heatmap_figure(eff, "test: round-off")
    image = np.asarray(fig.axes[0].get_images()[0].get_array())
    np.testing.assert_array_equal(image[5], 0.0)  # the Mz row is drawn as zeros
    assert [t.get_text() for t in fig.axes[0].texts][15:18] == ["0", "0", "0"]
    # one scale per unit group, not per row: Fx/phi_0 (7e-4 N/rad) is coloured against the
    # largest force per rad (Fz/phi_p, 2.1e-3), not against its own row (which would give 1)
    shown, colour = figures.heatmap_data(eff)
    assert colour[2, 0] == 1.0
    np.testing.assert_allclose(colour[0, 1], 7e-4 / 2.1e-3)
    np.testing.assert_allclose(colour[4, 1], 1.0)  # My/phi_0 leads the moments per rad
    np.testing.assert_allclose(colour[3, 2], 1.0)  # Mx/phi_r: alone in moments per (-)
    # row-by-row scaling would make the Mz row ±1; a real small entry keeps its size
    m = eff.matrix.copy()
    m[1, 0] = 2.1e-5  # Fy, 1 % of Fz on the same unit
    _, colour = figures.heatmap_data(Effectiveness(m, *[getattr(eff, k) for k in (
        "inputs", "outputs", "input_units", "output_units", "u0", "wrench0")]))
    np.testing.assert_allclose(colour[1, 0], 0.01)


def test_round_off_rule_is_relative_to_the_unit_group():
    from flapjax.text import zero_roundoff

    x = np.array([[1.0, 1e-13], [5e-9, 1e-22]])
    np.testing.assert_array_equal(zero_roundoff(x, np.array([[0, 0], [1, 1]])),
                                  [[1.0, 0.0], [5e-9, 0.0]])
    np.testing.assert_array_equal(zero_roundoff(x), [[1.0, 0.0], [5e-9, 0.0]])
    np.testing.assert_array_equal(zero_roundoff(np.zeros(3)), np.zeros(3))


def test_sweeps_draw_forces_and_moments_apart_with_the_weight_and_no_noise():
    values = np.linspace(-0.3, 0.3, 7)
    w = np.zeros((7, 6))
    w[:, 2] = 1e-3 * (10 + values)  # Fz about 10 mN
    w[:, 4] = 1e-6 * values  # My
    w[:, 0] = 1e-17 * np.cos(40 * values)  # Fx: round-off noise
    fig = figures.sweep_grid_figure([("phi_p", "rad", values, w)], "test", weight=0.0115)
    _check(fig)
    force, moment = [ax for ax in fig.axes if ax.get_visible()]
    assert "force" in force.get_ylabel() and "moment" in moment.get_ylabel()
    labels = [ln.get_label() for ln in force.get_lines()]
    assert labels[-1].startswith("weight") and all("(mN)" in x for x in labels[:3])
    assert all("mN·mm" in ln.get_label() for ln in moment.get_lines())
    fx = force.get_lines()[0].get_ydata()
    np.testing.assert_array_equal(fx, 0.0)  # noise drawn as exact zero
    weight = force.get_lines()[-1].get_ydata()
    np.testing.assert_allclose(weight, 11.5)
    lo, hi = force.get_ylim()
    assert lo <= 0.0 and hi >= 11.5  # the weight line and every curve inside
    assert force.get_title(loc="right") == "zero throughout: Fx, Fy"
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [
        ln.get_label() for ln in force.get_lines() + moment.get_lines()]


def test_text_colour_follows_the_cell():
    assert figures.text_colour((0.02, 0.19, 0.38, 1.0)) == "white"
    assert figures.text_colour((0.97, 0.97, 0.97, 1.0)) == "black"
    assert figures.cell_text(1e-17, 1.0) == "0" and figures.cell_text(0.034, 1.0) == "0.034"


@pytest.mark.parametrize("n,shape", [(1, (1, 1)), (3, (1, 3)), (12, (3, 4))])
def test_sweep_layout_fits_the_panel_count(n, shape):
    values = np.linspace(-0.2, 0.2, 5)
    w = np.outer(values, np.arange(1, 7)) * 1e-3
    fig = figures.sweep_grid_figure([(f"in{k}", "rad", values, w) for k in range(n)], "test")
    assert figures.grid_shape(n) == shape
    visible = [ax for ax in fig.axes if ax.get_visible() and "moment" not in ax.get_ylabel()]
    assert len(visible) == n
    assert sum(ax.get_visible() and "moment" in ax.get_ylabel() for ax in fig.axes) == n
    _check(fig)
    assert any("moment (mN·mm)" in ax.get_ylabel() for ax in fig.axes)


def test_eigenvalue_markers_inside_and_repeats_counted():
    a = np.diag([0.0, 0.0, 0.0, 0.0, -510.0, -3.0, 4.0, -20.0, -1.0, -2.0, -5.0, -6.0])
    a[0, 1], a[1, 0] = 5.0, -5.0
    md = modes(LinearModel(a, np.zeros((12, 1))))
    fig = figures.eigenvalue_figure(md, "test: hover modes")
    _check(fig)
    ax = fig.axes[0]
    lo, hi = ax.get_xlim()
    assert lo < -510 and hi > 4.0
    assert any(t.get_text() == "0 (×2)" for t in ax.texts)
    _check_drawn(fig)
    fig.canvas.draw()
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert "-100" in ticks and "1" in ticks and not any("^" in t for t in ticks), ticks
    # the unstable root sits at least a quarter decade inside the right edge
    assert np.log10(hi) - np.log10(4.0) >= 0.25


def test_eigenvalue_markers_close_together_are_told_apart():
    a = np.diag([-19.15, -20.85, -3.0, -1.0, -2.0, -5.0])
    md = modes(LinearModel(a, np.zeros((6, 1)), state_names=("x", "y", "z", "u", "v", "w")))
    fig = figures.eigenvalue_figure(md, "test: two close roots")
    labels = {t.get_text(): t for t in fig.axes[0].texts}
    assert "-19.1" in labels and "-20.9" in labels  # each root says its value
    assert labels["-19.1"].xyann[1] != labels["-20.9"].xyann[1]  # neighbours offset apart
    styles = {ln.get_label(): (ln.get_marker(), ln.get_fillstyle()) for ln in fig.axes[0].get_lines()
              if not ln.get_label().startswith("_")}
    assert styles["longitudinal"] != styles["lateral"]


def test_trajectory_and_samara_figures_are_labelled():
    from flapjax.simulate import Trajectory
    from flapjax.vehicles.samara.closed_loop import step_figure

    t = np.linspace(0, 0.1, 11)
    y = np.zeros((11, 13))
    y[:, 3] = 1.0
    y[:, 0] = t ** 2
    fig = figures.trajectory_figure(Trajectory(t, y, np.zeros((11, 1)), tuple(f"s{i}" for i in
                                                                             range(13))), "t")
    _check(fig)
    _check_drawn(fig)
    run = {"t": t, "y": np.zeros((11, 12)), "reference": np.zeros((11, 3)),
           "thrusts": np.full((11, 2), 0.05)}
    run["y"][:, 6] = 1.0
    run["reference"][5:, 0] = 0.2
    fig = step_figure(run)
    _check(fig)
    assert "200 mm lateral step" in fig.get_suptitle()


def test_attitude_is_tilt_and_heading_without_gimbal_lock_and_wingbeat_means():
    from flapjax.simulate import Trajectory

    t = np.linspace(0.0, 0.4, 401)  # 10 beats of 40 ms, 40 samples per beat
    pitch = np.radians(120.0) * t / t[-1] + np.radians(3.0) * np.sin(2 * np.pi * 25 * t)
    yaw = np.radians(30.0)  # fixed heading; Euler ZYX would jump by 180° at 90° of pitch
    cy, sy, cp, sp = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(pitch / 2), np.sin(pitch / 2)
    y = np.zeros((t.size, 13))
    y[:, 3:7] = np.stack([cy * cp, -sy * sp, cy * sp, sy * cp], axis=1)  # q_yaw ⊗ q_pitch
    y[:, 0] = 0.01 * t
    tr = Trajectory(t, y, np.zeros((t.size, 1)), tuple(f"s{i}" for i in range(13)))
    from flapjax.frames import tilt_heading

    tilt, heading = tilt_heading(tr.quat_wb)
    np.testing.assert_allclose(tilt, np.abs(pitch - pitch[0]), atol=1e-9)
    np.testing.assert_allclose(heading, 0.0, atol=1e-9)
    fig = figures.trajectory_figure(tr, "test: pitching through 90 deg", period=0.04)
    _check(fig)
    _check_drawn(fig)
    att = fig.axes[2]
    heading_line = [ln for ln in att.get_lines() if ln.get_label().startswith("heading")][0]
    assert heading_line.get_label() == "heading (wingbeat mean)" and len(heading_line.get_xdata()) == 10
    np.testing.assert_allclose(heading_line.get_ydata(), 0.0, atol=1e-7)
    assert att.collections, "the in-wingbeat range is drawn as a band"
    for ax in fig.axes[1::2]:
        assert ax.get_aspect() == 1.0  # paths in space to equal scale


def test_samara_stability_maps_share_one_labelled_colour_scale():
    from flapjax.vehicles.samara.stability import stability_figure

    base = {"I_d": 3.601e-4, "I_z": 7.042e-4, "Omega": -24.88, "c": 5.825e-3, "b": 2.496e-2,
            "m": 0.0351, "l_cp": 0.01446, "kappa": 7.034e-4}
    x, y = np.linspace(-0.02, 0.05, 4), -np.linspace(10.0, 60.0, 3)
    grid = np.outer(np.linspace(0.5, -0.5, 3), np.ones(4))
    mp = {"x_name": "l_cp", "x": x, "y_name": "Omega", "y": y, "max_real": grid,
          "max_real_drag_dominated": grid - 0.1, "closed_form": grid < 0, "base": base}
    fig = stability_figure([mp, {**mp, "max_real": 6 * grid}])
    _check(fig)
    bars = [ax for ax in fig.axes if "reduced model" in ax.get_ylabel()]
    assert len(bars) == 1  # one colour scale for both panels
    assert all("nominal: unstable" in ax.get_title() for ax in fig.axes if ax.get_title())


def test_robobee_figures_are_labelled(tmp_path):
    from flapjax.simulate import Trajectory
    from flapjax.vehicles.robobee.flight import flight_figure, tilt_deg
    from flapjax.vehicles.robobee.response import response_figure

    t = np.linspace(0, 0.5, 51)
    y = np.zeros((51, 13))
    y[:, 3], y[:, 4] = np.cos(0.5 * t), np.sin(0.5 * t)  # rolling at 1 rad/s about x
    tr = Trajectory(t, y, np.zeros((51, 3)), tuple(f"s{i}" for i in range(13)))
    np.testing.assert_allclose(tilt_deg(tr), np.degrees(t), atol=1e-9)
    fig = flight_figure({"none": tr, "pid": tr}, "robobee")
    _check(fig)
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["open loop",
                                                                          "cascaded PID"]
    fig.savefig(tmp_path / "flight.png")
    f = np.array([60.0, 120.0, 180.0])
    resp = {k: np.array([0.3, 0.6, 0.4]) for k in ("stroke_amplitude", "pitch_amplitude",
                                                   "pitch_peak")}
    fig = response_figure(f, resp, np.array([0.3, 0.6, 0.4]))
    _check(fig)
    fig.savefig(tmp_path / "response.png")


def test_results_print_as_short_tables(trim):
    a = np.diag([0.0, 0.0, -3.0, 4.0, -20.0, -1.0, -2.0, -5.0, -6.0, -7.0, -8.0, -9.0])
    a[0, 1], a[1, 0] = 5.0, -5.0
    md = modes(LinearModel(a, np.zeros((12, 1))))
    text = repr(md)
    assert "eigenvalue (1/s)" in text and "verdict: unstable (largest Re λ: 4 1/s)" in text
    assert len(text.splitlines()) < 20 and "e-01j" not in text  # no raw eigenvectors
    assert repr(md[0]).startswith("Mode(") and len(repr(md[0])) < 120
    eff = _robobee_like()
    text = repr(eff)
    assert text.startswith("Effectiveness (SI):") and "Mz [N*m]" in text
    assert text.splitlines()[-1].split()[2:] == ["0", "0", "0"]  # round-off written 0
    text = repr(trim)
    assert text.startswith("TrimResult(hawkmoth") and "phi_amp" in text and "residual" in text
    assert len(text.splitlines()) < 20


def test_robobee_flight_shows_wingbeat_means_not_a_solid_band():
    from flapjax.simulate import Trajectory
    from flapjax.vehicles.robobee.flight import flight_figure

    t = np.linspace(0.0, 0.1, 2001)  # 12 beats at 120 Hz, ~167 samples each
    roll = np.radians(2.0) * t / t[-1] + np.radians(4.0) * np.sin(2 * np.pi * 120 * t) ** 2
    y = np.zeros((t.size, 13))
    y[:, 3], y[:, 4] = np.cos(roll / 2), np.sin(roll / 2)
    tr = Trajectory(t, y, np.zeros((t.size, 3)), tuple(f"s{i}" for i in range(13)))
    fig = flight_figure({"pid": tr}, "robobee", period=1 / 120)
    _check(fig)
    _check_drawn(fig)
    tilt = fig.axes[1].get_lines()[0]
    assert tilt.get_label() == "cascaded PID (wingbeat mean)" and len(tilt.get_xdata()) == 12
    # the mean follows the slow drift plus the mean of the oscillation (2 deg), not its peaks
    expected = np.degrees(np.radians(2.0) * tilt.get_xdata() / t[-1]) + 2.0
    np.testing.assert_allclose(tilt.get_ydata(), expected, atol=0.05)
    assert "wingbeat means" in fig.get_suptitle()


@pytest.mark.slow
def test_manoeuvre_figure_has_no_blank_panel_without_the_study():
    from flapjax.vehicles.split_cycle_mav.flight import manoeuvre_figure
    from flapjax.vehicles.split_cycle_mav.manoeuvre import reference

    ts = np.linspace(0.0, 2.0, 41)
    (p_ref, _, _), (yaw_ref, _, _) = reference(ts)
    state = np.zeros((41, 13))
    state[:, :3] = np.asarray(p_ref) + 0.01
    yaw = np.asarray(yaw_ref) + np.radians(190.0)  # past ±180°: no wrap jump in the heading
    state[:, 3], state[:, 6] = np.cos(yaw / 2), np.sin(yaw / 2)
    run = {"t": ts[:-1], "period": 0.05, "t_state": ts[None], "state": state[None]}
    fig = manoeuvre_figure({"ideal drive": run}, title="test")
    _check(fig)
    _check_drawn(fig)
    assert all(ax.get_visible() and ax.axison for ax in fig.axes)
    heading = [ln for ln in fig.axes[1].get_lines() if ln.get_label() == "ideal drive"][0]
    assert np.max(np.abs(np.diff(heading.get_ydata()))) < 90.0


@pytest.mark.slow
def test_robobee_heat_map_draws_its_mz_row_as_zeros():
    import flapjax

    bee = flapjax.vehicle("robobee")
    eff = flapjax.control_effectiveness(bee, n_samples=16, method="trapezoid")
    raw = eff.display_matrix()
    assert np.max(np.abs(raw[5])) < 1e-12 * np.max(np.abs(raw[3:]))  # Mz: round-off only
    fig = figures.heatmap_figure(eff, "robobee")
    image = np.asarray(fig.axes[0].get_images()[0].get_array())
    np.testing.assert_array_equal(image[5], 0.0)
    assert [t.get_text() for t in fig.axes[0].texts][15:18] == ["0", "0", "0"]
    assert np.max(np.abs(image[3])) == 1.0  # Mx/phi_r, the largest moment, at full colour


def test_a_sweep_whose_moments_are_all_round_off_draws_zero():
    values = np.linspace(0.2, 0.7, 6)
    noisy = np.zeros((6, 6))
    noisy[:, 2] = 1e-3 * values  # Fz, mN
    noisy[:, 4] = -1.7e-20 * np.sin(7 * values)  # My: round-off alone (1.7e-14 mN·mm)
    real = noisy.copy()
    real[:, 4] = 6e-6 * values  # My 6 mN·mm in the other sweep
    fig = figures.sweep_grid_figure([("phi0", "rad", values, noisy), ("phi_p", "rad", values, real)],
                                    "test")
    moment_noisy = [ax for ax in fig.axes if "moment" in ax.get_ylabel()][0]
    np.testing.assert_array_equal(moment_noisy.get_lines()[1].get_ydata(), 0.0)
    # alone in its figure it needs the physical floor (weight x wing length) to be told apart
    alone = figures.sweep_figure("phi0", "rad", values, noisy, "test")
    my = [ax for ax in alone.axes if "moment" in ax.get_ylabel()][0].get_lines()[1].get_ydata()
    assert np.any(my != 0.0)
    alone = figures.sweep_figure("phi0", "rad", values, noisy, "test", scale=(7.8e-4, 1.2e-5))
    my = [ax for ax in alone.axes if "moment" in ax.get_ylabel()][0].get_lines()[1].get_ydata()
    np.testing.assert_array_equal(my, 0.0)
    from flapjax.report import sweep_table

    assert "-1.7e-14" not in sweep_table("phi0", "rad", values, noisy, scale=(7.8e-4, 1.2e-5))


def test_a_unit_group_of_round_off_alone_is_zero_against_the_physical_floor():
    eff = _robobee_like()
    m = eff.matrix.copy()
    m[:, 2] = 0.0
    m[3, 2] = 3e-22  # the only moment per (-): round-off of a 1e-6 N·m moment
    eff = Effectiveness(m, eff.inputs, eff.outputs, eff.input_units, eff.output_units,
                        eff.u0, eff.wrench0)
    _, colour = figures.heatmap_data(eff)
    assert colour[3, 2] == 1.0  # on its own it leads its group
    floor = figures.effectiveness_floor(eff, (7.8e-4, 1.2e-5), np.array([0.5, 0.26, 0.32]))
    _, colour = figures.heatmap_data(eff, floor)
    assert colour[3, 2] == 0.0 and colour[2, 0] == 1.0  # the real entries are unchanged
    fig = figures.heatmap_figure(eff, "test", floor)
    np.testing.assert_array_equal(np.asarray(fig.axes[0].get_images()[0].get_array())[3, 2], 0.0)
