"""The preset registry and the metadata presets attach to their vehicles."""

import dataclasses

import pytest

import flapjax
from flapjax.analysis.optimize import default_design_inputs
from flapjax.analysis.trim import default_free
from flapjax.vehicles import hawkmoth, registry, samara


def test_builtin_presets_in_order():
    assert flapjax.vehicles.names() == ("bat", "hawkmoth", "robobee", "samara", "split_cycle_mav")
    assert registry.preset("samara").cli == "flapjax.vehicles.samara.cli"
    assert registry.preset("hawkmoth").cli is None
    assert registry.preset("samara").reference == {"spin_rate": samara.PUBLISHED["hover_spin_rate"]}


def test_unknown_name_lists_the_valid_ones():
    valid = "bat, hawkmoth, robobee, samara, split_cycle_mav"
    with pytest.raises(ValueError, match=f"unknown vehicle 'moth'; valid vehicles: {valid}"):
        flapjax.vehicle("moth")


def test_presets_describe_themselves(hawkmoth):
    assert hawkmoth.info.title == registry.preset("hawkmoth").title
    assert hawkmoth.info.sections == registry.preset("hawkmoth").sections
    assert default_free(hawkmoth) == ("phi_amp", "phi0", "alpha0")
    s = samara.vehicle(n_strips=4)
    assert default_free(s) == ("spin_rate", "thrust")
    assert s.info.trim_equations == ("Fz", "Mz")
    assert "stability" in s.info.sections
    assert s.info.title.startswith("Samara-inspired revolving-wing drone")


def test_a_renamed_vehicle_keeps_its_defaults():
    moth = hawkmoth.passive_pitch_vehicle()
    assert moth.name == "hawkmoth-passive-pitch"
    assert default_free(moth) == hawkmoth.TRIM_FREE
    assert "passively pitching" in moth.info.title
    # no design inputs declared: every symmetric input
    assert default_design_inputs(moth) == ("phi_amp", "phi0", "alpha0", "theta_amp", "theta0")


def test_register_and_build_with_overrides():
    preset = registry.Preset(name="heavy-moth", builder=lambda **kw: hawkmoth.vehicle(
        mass=2e-3, **kw), title="a heavier hawkmoth")
    try:
        registry.register(preset)
        assert "heavy-moth" in registry.names()
        v = flapjax.vehicle("heavy-moth", n_strips=3)
        assert float(v.mass) == pytest.approx(2e-3) and v.wing.r.shape == (3,)
    finally:
        registry._PRESETS.pop("heavy-moth", None)
    with pytest.raises(TypeError):
        registry.register("hawkmoth")


def test_design_inputs_come_from_the_vehicle(hawkmoth):
    v = dataclasses.replace(hawkmoth, info=hawkmoth.info.replace(design_inputs=("phi_amp",)))
    assert default_design_inputs(v) == ("phi_amp",)
