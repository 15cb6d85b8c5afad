"""``precession --engine closed-form`` is the formula (issue 24.4): the period and the step from
the invariants, no trajectory; ``--trajectory`` evaluates the motion and measures it."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from swingspring_mj.cli import main
from swingspring_mj.core._params import PAPER_PARAMS
from swingspring_mj.core._state import PAPER_STATE
from swingspring_mj.theory._closed_form_engine import closed_form_solution


def _json(capsys, *argv: str) -> dict:
    assert main(["precession", "--engine", "closed-form", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_the_formula_is_the_closed_form_and_agrees_with_the_measured_trajectory(capsys):
    rep = _json(capsys)
    sol = closed_form_solution(PAPER_STATE, PAPER_PARAMS)
    assert rep["method"] == "formula"
    assert rep["modulation_period_s"] == sol.period_s
    assert rep["precession_per_cycle_deg"] == pytest.approx(
        sol.precession_per_period * 180.0 / 3.141592653589793, rel=1e-15
    )
    assert "cycles" not in rep  # nothing measured
    measured = _json(capsys, "--trajectory")
    assert measured["cycles"] == 5
    # today's output measured 1000 s of the closed-form motion: the same numbers to the
    # measurement's resolution (0.0006 s of 167.2 s, 1e-5 deg)
    assert measured["modulation_period_s"] == pytest.approx(rep["modulation_period_s"], abs=2e-3)
    assert measured["precession_per_cycle_deg"] == pytest.approx(
        rep["precession_per_cycle_deg"], abs=1e-4
    )
    assert measured["theory"] == rep["theory"]


def test_the_formula_refuses_what_the_engine_refuses(capsys):
    code = main(["precession", "--engine", "closed-form", "--stiffness", "40"])
    assert code == 2
    assert "differs from 1" in capsys.readouterr().err


def test_the_formula_does_not_import_the_integrators():
    code = (
        "import sys; from swingspring_mj.cli import main; "
        "main(['precession', '--engine', 'closed-form']); "
        "print(sorted(m for m in ('scipy.integrate', 'scipy.signal', 'mujoco') "
        "if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_theory_entries_describe_a_refused_state_without_raising():
    """The theory beside a measurement never fails it: at 5 l (far beyond the second order's
    domain, where its near-identity map does not invert) every number is None and the one
    domain warning says why."""
    from swingspring_mj.core._state import InitialState
    from swingspring_mj.theory._prediction import theory_entries

    out = theory_entries(InitialState((5.0, 0.0, 0.0), (0.0, 0.0, 0.0)), PAPER_PARAMS)
    numbers = {k: v for k, v in out.items() if k not in ("domain", "domain_warnings")}
    assert all(v is None for v in numbers.values()), numbers
    assert out["domain"] is None
    assert len(out["domain_warnings"]) == 1
    assert "beyond the second-order normal form's domain" in out["domain_warnings"][0]


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--dt", "0.01"], "drop --dt"),
        (["--duration", "500"], "drop --duration"),
        (["--sample-dt", "0.1", "--duration", "500"], "drop --duration and --sample-dt"),
        (["--allow-long"], "drop --allow-long"),
    ],
)
def test_the_formula_refuses_the_run_flags_it_would_ignore(capsys, argv, named):
    # without --trajectory the formula evaluates no motion: a run's step, length, sampling or
    # budget given beside it changed nothing and exited 0 (session 9's docs audit)
    assert main(["precession", "--engine", "closed-form", *argv]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err
    if "--dt" not in argv:
        assert "add --trajectory" in err
    # the same flags with --trajectory run and measure the motion (--dt: the engine's refusal)
    if "--dt" not in argv and "--allow-long" not in argv:
        assert main(["precession", "--engine", "closed-form", "--trajectory", *argv]) == 0
