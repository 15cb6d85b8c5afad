"""``swingspring info`` prints the theory: the numbers ``precession`` gives (issue 20).

For the point mass, those of ``precession --engine closed-form`` (the first-order closed form,
the second order, their error estimates and the domain warnings). Beside a real spring, those
of its equivalent point mass (the true l with the real spring's two frequencies), which
``precession`` on the MuJoCo run sets beside its measurement and ``precession --engine
closed-form`` gives when asked for that point mass by its parameters.
"""

from __future__ import annotations

import json
import re

import pytest

from swingspring_mj.cli import main

# re-tuned with `swingspring tune --stiffness 39.4784176 --rest-length 0.75 --gravity 9.8696044
# --spring-mass 0.1 --segments 4` (tuning 1 - 9e-11: the closed form applies)
TUNED_COIL = (
    "--mass", "0.9500073768", "--length", "1.000001844", "--stiffness", "39.4784176",
    "--gravity", "9.8696044", "--spring-mass", "0.1", "--segments", "4",
)  # fmt: skip
# four times the paper's amplitude and a shortish modulation: still resonant, warned past a bound
LARGE = ("--ic", "0.2", "0", "0.1", "0", "0.05", "0")


def _json(capsys, *argv: str) -> dict:
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def _text(capsys, *argv: str) -> str:
    assert main(list(argv)) == 0
    return capsys.readouterr().out


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("ic", [(), LARGE], ids=["paper", "large"])
def test_info_gives_the_numbers_of_precession_closed_form(capsys, ic):
    info = _json(capsys, "info", "--json", *ic)
    formula = _json(capsys, "precession", "--engine", "closed-form", "--json", *ic)
    assert info["theory"] == formula["theory"]  # every key, bit for bit
    assert info["theory_model"] is None and info["real_spring"] is None
    theory = info["theory"]
    assert (theory["domain_warnings"] != []) == bool(ic)  # the large state is warned
    text = _text(capsys, "info", *ic)
    first = re.search(r"1st order = ([\d.]+) s, ([+-][\d.]+) deg per cycle", text)
    second = re.search(r"2nd order = ([\d.]+) s, ([+-][\d.]+) deg per cycle", text)
    assert first and second
    assert float(first[1]) == pytest.approx(theory["modulation_period_s"], abs=6e-5)
    assert float(first[2]) == pytest.approx(theory["precession_per_cycle_deg"], abs=6e-6)
    assert float(second[1]) == pytest.approx(theory["second_order_modulation_period_s"], abs=6e-5)
    assert float(second[2]) == pytest.approx(
        theory["second_order_precession_per_cycle_deg"], abs=6e-6
    )
    for order in ("1st order", "2nd order"):
        line = next(x for x in text.splitlines() if x.startswith(f"  {order}"))
        assert "estimated error +-" in line
    assert text.count("  domain    : ") == len(theory["domain_warnings"])
    if not ic:  # the paper's state: the README's numbers
        assert first[1] == "167.2009" and second[2] == "+29.74479"


def test_a_retuned_coil_gets_the_closed_form_of_its_equivalent_point_mass(capsys):
    info = _json(capsys, "info", "--json", *TUNED_COIL)
    eq = info["real_spring"]["equivalent_point_mass"]
    assert eq["l"] == pytest.approx(1.000001844)  # the true length, not g / omega_R^2
    assert info["theory_model"].startswith("equivalent point mass")
    as_point_mass = [f"--{k}={v!r}" for k, v in (("mass", eq["m"]), ("length", eq["l"]))]
    as_point_mass += [f"--gravity={eq['g']!r}", f"--stiffness={eq['k']!r}"]
    formula = _json(capsys, "precession", "--engine", "closed-form", "--json", *as_point_mass)
    assert formula["params"] == eq
    assert info["theory"] == formula["theory"]
    # the coil's frequencies move the numbers: not the point mass of the same m, l, k
    assert info["theory"]["modulation_period_s"] == pytest.approx(165.947, abs=1e-3)
    assert "1st order = 165.9472 s" in _text(capsys, "info", *TUNED_COIL)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_detuned_real_spring_gets_the_theory_precession_sets_beside_its_run(capsys):
    # a massive coil on the paper's k (tuning 0.976) and a finite bob (its swing inertia moves
    # the length to sqrt(l^2 + rho^2)): the second order only, as precession's MuJoCo run has it
    spring = ("--spring-mass", "0.1", "--segments", "2", "--bob-radius", "0.05")
    info = _json(capsys, "info", "--json", *spring)
    run = _json(capsys, "precession", "--json", "--duration", "130", *spring)
    assert info["theory"] == run["theory"]
    assert info["real_spring"]["equivalent_point_mass"] == run["theory_params"]
    assert run["theory_params"]["l"] == pytest.approx((1 + 0.4 * 0.05**2) ** 0.5, rel=1e-12)
    assert info["theory"]["modulation_period_s"] is None  # off resonance: no closed form
    text = _text(capsys, "info", *spring)
    assert "1st order = none: the closed form assumes the 2:1 resonance" in text
    step = info["theory"]["second_order_precession_per_cycle_deg"]
    assert f"{step:+.5f} deg per cycle" in text.split("2nd order = ")[1]


def test_a_state_the_theory_refuses_is_described_with_the_reason(capsys):
    far = ("--ic", "5", "0", "0", "0", "0", "0")  # 5 m out on a 1 m spring
    info = _json(capsys, "info", "--json", *far)
    assert info["invariants"]["N"] == pytest.approx(25.0)
    theory = info["theory"]
    assert theory.keys() == _json(capsys, "info", "--json")["theory"].keys()  # the same keys
    assert all(v is None for k, v in theory.items() if k != "domain_warnings")
    assert len(theory["domain_warnings"]) == 1 and "beyond" in theory["domain_warnings"][0]
    text = _text(capsys, "info", *far)
    assert "  none      : the state's envelope amplitude 5 m" in text
    assert "1st order" not in text
