"""The engine table (swingspring_mj/_engines.py): one descriptor per engine, dispatch through it.

An option an engine does not take is refused with that engine's own list, never passed on as a
raw TypeError nor silently ignored.
"""

from __future__ import annotations

import inspect

import pytest

import swingspring_mj as ss
from swingspring_mj._engines import ENGINE_INFO, ENGINES, check_engine_options
from swingspring_mj.core.real_spring.options import SpringOptions

RUN = {"state", "states", "params", "duration", "sample_dt", "dt"}


@pytest.mark.parametrize("name", ENGINES)
def test_each_descriptor_lists_exactly_what_its_runner_takes(name):
    info = ENGINE_INFO[name]
    taken = set(inspect.signature(info.runner).parameters) - RUN
    assert taken == set(info.options)
    assert ("dt" in inspect.signature(info.runner).parameters) == (info.time_step == "fixed")


def test_an_unknown_option_is_refused_with_the_engines_own_list():
    with pytest.raises(ss.InputError, match="the exact engine takes no option 'rtoll'") as info:
        ss.simulate("exact", duration=10.0, rtoll=1e-9)
    assert "rtol" in str(info.value) and info.value.parameter == "rtoll"
    with pytest.raises(ss.InputError, match="closed-form engine takes no option 'rtol'; it"):
        ss.simulate("closed-form", duration=10.0, rtol=1e-9)


@pytest.mark.parametrize("name", [e.name for e in ENGINE_INFO.values() if e.time_step is None])
def test_a_time_step_is_refused_by_an_engine_without_one(name):
    with pytest.raises(ss.InputError, match=f"the {name} engine takes no time step") as info:
        ss.simulate(name, duration=10.0, dt=0.001)
    assert info.value.parameter == "dt"


def test_the_attributes_match_the_runs():
    for name in ("exact", "modulation", "closed-form"):
        traj = ss.simulate(name, duration=20.0)
        assert (traj.envelopes is not None) == ENGINE_INFO[name].envelopes
    assert [e.name for e in ENGINE_INFO.values() if e.real_spring] == ["mujoco"]
    check_engine_options("mujoco", SpringOptions(spring_mass_kg=0.1, segments=2))
    with pytest.raises(ss.InputError, match="need the mujoco engine"):
        check_engine_options("cubic", SpringOptions(spring_mass_kg=0.1, segments=2))
