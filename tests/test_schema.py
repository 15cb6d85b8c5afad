"""The schema (core/_schema.py): one description of every input, validated once at the boundary.

The generated tables must match what the library checks, and a value of the wrong type (a
string, a bool, a dict) is an InputError naming the argument, never a raw TypeError.
"""

from __future__ import annotations

import argparse

import pytest

import swingspring_mj as ss
from swingspring_mj.analysis.sweep import spec
from swingspring_mj.cli._common import FLAGS, add_options, add_params, command_flags
from swingspring_mj.core._schema import (
    MASSIVE_COIL_SEGMENTS,
    STANDARD_AIR,
    RunSettings,
    default_segments,
    option_table,
    options_of,
)
from swingspring_mj.core.real_spring.options import SpringOptions


@pytest.mark.parametrize(
    "call, parameter",
    [
        (lambda: ss.simulate("mujoco", "paper", duration=1.0), "state"),
        (lambda: ss.simulate("mujoco", ss.PAPER_STATE, {"m": 1}, duration=1.0), "params"),
        (lambda: ss.SpringParams(m=True), "m"),
        (lambda: ss.SpringParams(k="40"), "k"),
        (lambda: ss.simulate("exact", duration=True), "duration"),
        (lambda: ss.simulate("exact", duration="10"), "duration"),
        (lambda: ss.simulate("exact", duration=1.0, sample_dt=False), "sample_dt"),
        (lambda: ss.simulate("mujoco", duration=1.0, dt="0.001"), "dt"),
        (lambda: ss.PAPER_STATE.scaled("2"), "factor"),
        (lambda: ss.InitialState(("a", 0, 0)), "state"),
        (lambda: ss.simulate("mujoco", duration=1.0, nthread=-2), "nthread"),
        (lambda: ss.simulate("mujoco", duration=1.0, options={"spring_mass_kg": 0.1}), "options"),
        (lambda: ss.simulate("mujoco", duration=1.0, allow_long=1), "allow_long"),
        (lambda: ss.simulate(3, duration=1.0), "engine"),
        (lambda: SpringOptions(segments=2.0, spring_mass_kg=0.1), "segments"),
        (lambda: SpringOptions(segments=True), "segments"),
        (lambda: SpringOptions(bob_shape=1), "bob_shape"),
        (lambda: RunSettings(duration=-1.0), "duration"),
    ],
)
def test_a_value_of_the_wrong_type_is_an_input_error_naming_the_argument(call, parameter):
    with pytest.raises(ss.InputError) as info:
        call()
    assert info.value.parameter == parameter
    assert isinstance(info.value, ValueError) and not isinstance(info.value, ss.RunFailed)


def test_the_sweep_tables_are_the_schema():
    for cls in (ss.SpringParams, RunSettings, SpringOptions):
        for name, (opt, _) in options_of(cls).items():
            if opt.sweep_key is None:
                continue
            if opt.kind in ("float", "int"):
                assert spec.UNITS[opt.sweep_key] == opt.cf_unit
                assert (opt.sweep_key in spec.POSITIVE) == (opt.bound == "positive")
            if cls is SpringOptions:
                assert spec.OPTION_FIELDS[opt.sweep_key] == name
    assert spec.BOB_SHAPES == options_of(SpringOptions)["bob_shape"][0].choices
    assert spec.INTEGRATORS[0] == "RK4"


def test_the_flags_and_the_help_are_the_schema():
    parser = argparse.ArgumentParser()
    add_params(parser)
    add_options(parser, SpringOptions)
    text = parser.format_help()
    for cls in (ss.SpringParams, SpringOptions):
        for name, (opt, _) in options_of(cls).items():
            assert FLAGS[name] == opt.flag and opt.flag in text
    assert "bob mass, kg (1)" in text and "mass of the coil, kg (0: massless)" in text
    assert dict(parser.parse_args([]).__dict__)["segments"] is None  # decided from the mass


def test_the_flag_map_is_built_with_the_parser_not_on_import():
    with pytest.raises(TypeError):
        FLAGS["x"] = "--x"  # read-only
    assert "exaggerate" not in FLAGS and command_flags()["exaggerate"] == "--exaggerate"


def test_one_home_for_the_shared_constants():
    from swingspring_mj.cli._spring_options import spring_options_from
    from swingspring_mj.cli.simulate import register

    assert default_segments(0.1) == MASSIVE_COIL_SEGMENTS and default_segments(0.0) == 1
    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)
    args = sub.choices["simulate"].parse_args(
        ["--out", "x.npz", "--spring-mass", "0.1", "--bob-radius", "0.02", "--air"]
    )
    options = spring_options_from(args)
    assert options.segments == MASSIVE_COIL_SEGMENTS
    assert options.air_density_kg_m3 == STANDARD_AIR["density_kg_m3"]
    assert options.air_viscosity_pa_s == STANDARD_AIR["viscosity_pa_s"]
    assert "`--spring-mass`" in option_table(SpringOptions)
