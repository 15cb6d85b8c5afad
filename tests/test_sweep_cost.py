"""What a sweep's processes import and compute besides the runs (issue 24.5): the pool's
forkserver preload loads scipy's integrator once and no GL, the parent reads MuJoCo's version
without importing it, and a run's record takes only what it needs from the measurement, with the
same numbers and warnings as the full report gave."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

from swingspring_mj import PAPER_PARAMS, PAPER_STATE, InitialState, simulate
from swingspring_mj.analysis.sweep import chunk

REPORT_KEYS = (
    "modulation_period_s",
    "precession_per_cycle_deg",
    "precession_step_std_deg",
    "cycles",
    "azimuth_total_deg",
    "azimuth_series_change_deg",
    "degenerate_triples_bridged",
)


def _python(code: str, **env: str | None) -> str:
    full = {**os.environ, **env}
    for name, value in env.items():
        if value is None:
            full.pop(name)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=full)
    assert out.returncode == 0, out.stderr[-500:]
    return out.stdout.strip()


def test_the_forkserver_preload_imports_the_integrator_once_and_no_gl():
    # scipy.integrate (the reference engines' solve_ivp) once in the forkserver, inherited by
    # every worker; no GL (the workers never render); the measurement's scipy.ndimage not at all
    code = (
        "import os, sys; import swingspring_mj.analysis.sweep._preload; "
        "print('scipy.integrate' in sys.modules, 'scipy.ndimage' in sys.modules, "
        "'glfw' in sys.modules, 'swingspring_mj.measure._measure' in sys.modules, "
        "os.environ.get('MUJOCO_GL'))"
    )
    assert _python(code, MUJOCO_GL="egl") == "True False False True egl"  # the user's value back
    assert _python(code, MUJOCO_GL=None).endswith("None")  # and an unset one stays unset


def test_the_parent_reads_mujocos_version_without_importing_it():
    code = (
        "import sys; from swingspring_mj.core._io import software_versions; "
        "v = software_versions()['mujoco']; print('mujoco' in sys.modules); "
        "import mujoco; print(v == mujoco.__version__ == software_versions()['mujoco'])"
    )
    assert _python(code).split() == ["False", "True"]


def _reported(traj):
    """The record's numbers as the full report gives them, and the warnings it issues."""
    from swingspring_mj.measure._measure import measure_precession, precession_report

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = measure_precession(traj)
        report = precession_report(traj, result)
    values = {
        k: int(report[k]) if k in chunk.INT_VARIABLES else chunk.num(report[k]) for k in REPORT_KEYS
    }
    return values, list(dict.fromkeys(str(w.message) for w in caught))


@pytest.mark.parametrize(
    ("engine", "scale", "duration"),
    [("modulation", 1.0, 400.0), ("cubic", 6.0, 100.0), ("exact", 6.0, 100.0)],
)
def test_a_records_numbers_and_warnings_are_the_reports(engine, scale, duration):
    state = InitialState.from_array(np.array([*PAPER_STATE.pos, *PAPER_STATE.vel]) * scale)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traj = simulate(engine, state, PAPER_PARAMS, duration=duration)
    expected, expected_notes = _reported(traj)
    chunk._THEORY_WARNINGS.clear()
    for _ in range(2):  # computed, then taken from the memo: the same warnings
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            values, _, status = chunk._measure(traj)
        assert status == "ok"
        got = {k: values[k] for k in REPORT_KEYS}
        assert repr(got) == repr(expected)  # NaN included
        assert list(dict.fromkeys(str(w.message) for w in caught)) == expected_notes
    if scale > 1.0:
        assert any("the theory beside this run" in n for n in expected_notes)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chunk._measure(traj, theory_notes=False)
    assert not any("the theory beside this run" in str(w.message) for w in caught)
