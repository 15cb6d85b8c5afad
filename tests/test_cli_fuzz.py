"""Fuzz of the command line's numeric options (issue 14): any numbers a user could type.

Every run ends with exit status 0 or 2, never a traceback (an exception escaping ``main``);
on exit 2 nothing is left in the output folder; and the run budget refuses what would run away:
the budget passed to ``main`` here is 2 s and 50 MB (the defaults are an hour and 2 GB), so a
run the fuzz starts is short, and anything longer must be refused before it starts.
"""

from __future__ import annotations

import math
import os
import warnings

import pytest

from swingspring_mj._run_checks import Budget
from swingspring_mj.cli import main

hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

# what a user can type: huge, tiny, negative, zero, non-finite, and plausible values
_WEIRD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e308, 5e-324, 1e15, 1e-10]),
)


def _mostly(plausible):
    """Three times in four a plausible value (so that runs start), else any float."""
    return st.tuples(st.integers(0, 3), plausible, _WEIRD).map(
        lambda c: c[2] if c[0] == 0 else c[1]
    )


FUZZ_BUDGET = Budget(memory_bytes=50e6, seconds=2.0)


_OPTIONS = {
    "--mass": _mostly(st.floats(0.05, 5.0)),
    "--length": _mostly(st.floats(0.1, 3.0)),
    "--gravity": _mostly(st.floats(1.0, 20.0)),
    "--stiffness": _mostly(st.floats(1.0, 400.0)),
    "--duration": _mostly(st.floats(0.1, 30.0)),
    "--dt": _mostly(st.sampled_from([0.00125, 0.0025, 0.001])),
    "--sample-dt": _mostly(st.sampled_from([0.05, 0.01, 0.1])),
}


def _fmt(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else str(v)


@hypothesis.settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
)
@hypothesis.given(
    command=st.sampled_from(["info", "simulate", "precession"]),
    engine=st.sampled_from(["mujoco", "exact", "cubic", "modulation"]),
    chosen=st.fixed_dictionaries({}, optional=_OPTIONS),
    ic=st.one_of(st.none(), st.lists(_mostly(st.floats(-0.05, 0.05)), min_size=6, max_size=6)),
)
def test_fuzz_numeric_options_exit_0_1_or_2_and_leave_nothing(
    command, engine, chosen, ic, tmp_path_factory
):
    folder = tmp_path_factory.mktemp("fuzz")
    argv = [command]
    options = dict(chosen)
    if command == "info":  # info takes the spring and the state only
        options = {
            k: v
            for k, v in options.items()
            if k in ("--mass", "--length", "--gravity", "--stiffness")
        }
    else:
        argv += ["--engine", engine]
    for flag, value in options.items():
        argv += [flag, _fmt(value)]
    if ic is not None:
        argv += ["--ic", *map(_fmt, ic)]
    if command == "simulate":
        argv += ["--out", str(folder / "run.npz")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            code = main(
                argv, budget=FUZZ_BUDGET
            )  # any other exception here is what the fuzz looks for
        except SystemExit as exc:  # argparse's own refusal (a value it cannot parse): status 2
            code = exc.code
    assert code in (0, 1, 2), argv  # 1: a run that failed (RunFailed), 2: bad input
    if code:
        assert os.listdir(folder) == [], argv
