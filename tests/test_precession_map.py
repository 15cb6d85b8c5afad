"""The precession map: values, realisations, symmetries, jumps, MuJoCo spot checks, command.

The map is Lynch's Theta per modulation period from the closed form over ``Jc = 2J/N`` and
``h = H / H_max(Jc)``; the grids here are small (a few hundred cells, < 1 s). The one MuJoCo
test runs two spot checks (~520 s of simulated time each, one after the other).
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest
from reference import FIRST_ORDER_PERIOD_S, FIRST_ORDER_STEP_DEG

import swingspring_mj as ss
from swingspring_mj import cli
from swingspring_mj.analysis import precession_map as pm
from swingspring_mj.analysis._map_defaults import SUGGESTED_SPOT_CHECKS
from swingspring_mj.theory._qcubic import q_roots_from_invariants

PAPER_DEG = FIRST_ORDER_STEP_DEG  # Lynch's Theta per period of the paper's case


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def grid24():
    return pm.compute(grid=24, spot_checks=0)


# ----------------------------------------------------------------------------- values
def test_paper_point_value():
    jc, h = pm.paper_point()
    # Jc = 2J/N = 2 x 9.3392e-6 / 6.1442e-4; h = H / H_max with H_max = 2.928e-6 m^3
    assert jc == pytest.approx(0.030400, abs=1e-6)
    assert h == pytest.approx(0.137613, abs=1e-6)
    assert pm.precession_at(jc, h)[0] == pytest.approx(PAPER_DEG, abs=1e-4)
    # on a map whose axes pass through the paper's point
    data = pm.compute(jc=[jc - 0.01, jc, jc + 0.01], h=[h - 0.01, h, h + 0.01], spot_checks=0)
    assert data.theta_deg[1, 1] == pytest.approx(PAPER_DEG, abs=1e-4)
    assert data.paper_deg == pytest.approx(PAPER_DEG, abs=1e-4)
    # and the scaled period gives the paper's 167.2 s: T = tau_T / (kappa sqrt(N))
    p = ss.PAPER_PARAMS
    assert data.period_scaled[1, 1] / (p.kappa * math.sqrt(6.14422803e-4)) == pytest.approx(
        FIRST_ORDER_PERIOD_S, abs=1e-3
    )


def test_grid_cells_bracket_the_paper_value():
    # On a 40 x 40 map the four cells round the paper's point bracket its value. (The field is
    # steep there - dTheta/dJc ~ 900 deg near J = 0 - so interpolating a coarse grid is good to
    # ~1 deg only; the exact value comes from computing the point itself, as above.)
    data = pm.compute(grid=40, spot_checks=0)
    jc, h = pm.paper_point()
    j = int(np.searchsorted(data.jc, jc))
    i = int(np.searchsorted(data.h, h))
    box = data.theta_deg[i - 1 : i + 1, j - 1 : j + 1]
    assert not data.mask[i - 1 : i + 1, j - 1 : j + 1].any()
    assert box.min() < PAPER_DEG < box.max()


# ----------------------------------------------------------------------------- realisations
POINTS = [(0.3, 0.5), (-0.6, -0.2), (0.05, 0.9), (0.8, -0.7), (-0.15, 0.3)]


@pytest.mark.parametrize(("jc", "h"), POINTS)
def test_any_realisation_gives_the_same_step(jc, h):
    step1, period1, kind1 = pm.precession_at(jc, h)
    env1 = pm.realise(jc, h)
    assert pm.scaled_invariants(env1) == pytest.approx((jc, h), abs=1e-12)
    # a different point of the same orbit: Q between the turning points, Q decreasing, the
    # horizontal plane turned and the fast phase shifted; and a physical scale N
    N = 2.3e-4
    H = h * pm.h_max(jc, N)
    e1, e2, _ = q_roots_from_invariants(H, 0.5 * jc * N, N)
    q = e1 + 0.3 * (e2 - e1)
    env2 = pm.realise(jc, h, N, q=q, descending=True, rotation=0.7, phase=-1.1)
    assert pm.scaled_invariants(env2) == pytest.approx((jc, h), abs=1e-10)
    assert not np.allclose(env2 / math.sqrt(N), env1)
    kappa = ss.PAPER_PARAMS.kappa
    sol = ss.theory.ClosedFormSolution(env2, kappa)
    assert sol.kind == kind1 == "elliptic"
    assert float(pm.principal_deg(math.degrees(sol.precession_per_period))) == pytest.approx(
        step1, abs=1e-8
    )
    assert sol.period_s * kappa * math.sqrt(N) == pytest.approx(period1, rel=1e-9)


def test_realise_refuses_points_off_the_orbit():
    with pytest.raises(ss.SwingSpringError, match="outside"):
        pm.realise(1.0, 0.2)
    with pytest.raises(ss.SwingSpringError, match="outside"):
        pm.realise(0.2, 1.5)
    with pytest.raises(ss.SwingSpringError, match="turning points"):
        pm.realise(0.2, 0.9, q=0.02)  # Q = 0.02 is below the orbit's lower turning point


def test_map_errors_name_the_quantity_and_the_cli_adds_the_flag():
    from swingspring_mj.cli._common import describe_error

    cli.build_parser("precession-map")  # registers the command's flags
    for kwargs, parameter, flag in (
        ({"grid": 1}, "grid", "--grid"),
        ({"grid": 4, "spot_checks": -1}, "spot_checks", "--spot-checks"),
    ):
        with pytest.raises(ss.SwingSpringError) as info:
            pm.compute(**kwargs)
        assert info.value.parameter == parameter and "--" not in str(info.value)
        assert describe_error(info.value).endswith(f"(set with {flag})")
    with pytest.raises(ss.SwingSpringError) as info:
        pm.run_spot_checks([(0.3, 0.5)], sqrt_N=0.5)
    assert info.value.parameter == "sqrt_N"


# ----------------------------------------------------------------------------- symmetry
def test_map_is_odd_in_J_and_in_H():
    full = pm.compute(grid=10, spot_checks=0, symmetric=False)
    t = full.theta_deg
    assert np.allclose(t[:, ::-1], -t, atol=1e-9)  # J -> -J
    assert np.allclose(t[::-1, :], -t, atol=1e-9)  # H -> -H
    assert np.allclose(full.period_scaled[::-1, ::-1], full.period_scaled, rtol=1e-12)
    fast = pm.compute(grid=10, spot_checks=0)  # one quadrant, mirrored
    assert np.allclose(fast.theta_deg, t, atol=1e-9)
    assert np.allclose(fast.period_scaled, full.period_scaled, rtol=1e-12)


def test_symmetries_are_the_physical_ones():
    env = pm.realise(0.35, 0.45, 3e-4, q=None, rotation=0.3, phase=0.2)
    a, b, c = env
    kappa = ss.PAPER_PARAMS.kappa
    base = ss.theory.ClosedFormSolution(env, kappa)
    # the mirror y -> -y: J -> -J, H unchanged, the swing plane turns the other way
    mirror = ss.theory.ClosedFormSolution(np.array([a, -b, c]), kappa)
    assert mirror.J == pytest.approx(-base.J) and mirror.H == pytest.approx(base.H)
    assert mirror.precession_per_period == pytest.approx(-base.precession_per_period, abs=1e-12)
    # (a, b, c) -> (i a, i b, c): H -> -H, J unchanged. H is the Hamiltonian of the modulation
    # equations, so this maps the motion onto its time reversal: env'(t) = (i, i, 1) env(-t)
    # (checked on the closed form), and each step is undone: Theta -> -Theta.
    flip = ss.theory.ClosedFormSolution(np.array([1j * a, 1j * b, c]), kappa)
    assert flip.H == pytest.approx(-base.H) and flip.J == pytest.approx(base.J)
    t = np.linspace(0.0, 300.0, 7)
    expected = base.envelopes(-t) * np.array([1j, 1j, 1.0])
    assert np.allclose(flip.envelopes(t), expected, rtol=0, atol=1e-12)
    assert flip.precession_per_period == pytest.approx(-base.precession_per_period, abs=1e-12)


# ----------------------------------------------------------------------------- jumps
def test_masked_cells_are_beside_H_zero_and_round_the_origin(grid24):
    d = grid24
    jj, hh = np.meshgrid(d.jc, d.h)
    cell = 2.0 / 24
    beside_h0 = np.abs(hh) < cell  # the two rows either side of H = 0
    near_origin = np.hypot(jj, hh) < 2.5 * cell
    # every masked cell is one of those, and no other cell is masked
    assert np.all(beside_h0 | near_origin | ~d.mask)
    # the rows beside H = 0 are masked all the way across (jump ~180 deg away from J = 0)
    assert np.all(d.mask[beside_h0])
    # the value really jumps there: just above H = 0 it is near +90 for J > 0, below near -90
    i_up, i_dn = 12, 11  # h = +1/24, -1/24
    assert np.all(d.theta_deg[i_up, d.jc > 0.2] > 60) and np.all(
        d.theta_deg[i_dn, d.jc > 0.2] < -60
    )
    # elsewhere the drawn field is continuous: steps between unmasked neighbours above 20 deg
    # occur only across J = 0, where Theta changes sign steeply but continuously (it is odd in
    # J and linear through 0, dTheta/dJc ~ 1000 deg at small h)
    t = np.ma.array(d.theta_deg, mask=d.mask)
    steep = np.argwhere(np.abs(np.diff(t, axis=1)).filled(0.0) > 20.0)
    assert steep.size and np.all(np.abs(d.jc[steep[:, 1]]) < 0.15)
    assert np.all(np.abs(d.jc[steep[:, 1] + 1]) < 0.15)
    assert np.ma.max(np.abs(np.diff(t, axis=0))) < 20.0


def test_H_zero_limits_J_zero_continuity_and_monodromy():
    # H -> 0+- at fixed J > 0: +-90 deg (equal modulo 180); on H = 0 the rigid-body branch
    # reports the turn through the circle, 90 deg of undefined sense (issue 14)
    assert pm.precession_at(0.3, 1e-7)[0] == pytest.approx(90.0, abs=1e-4)
    assert pm.precession_at(0.3, -1e-7)[0] == pytest.approx(-90.0, abs=1e-4)
    assert (
        pm.precession_at(0.3, 0.0)[:1] == (90.0,) and pm.precession_at(0.3, 0.0)[2] == "rigid-body"
    )
    # J = 0 is no jump: Theta is odd in J and linear through 0 (slope ~500 deg per unit Jc)
    vals = [pm.precession_at(x, 0.3)[0] for x in (-1e-3, -1e-6, 1e-6, 1e-3)]
    assert vals[1] == pytest.approx(-vals[2]) and abs(vals[2]) < 1e-3
    assert vals[3] == pytest.approx(1000 * vals[2], rel=1e-3)
    # an odd grid has J = 0 and H = 0 lines: Theta = 0 on the first, the second masked
    odd = pm.compute(grid=25, spot_checks=0)
    assert np.all(odd.theta_deg[:, 12] == 0.0) and np.all(odd.mask[12, :])
    assert not np.isfinite(odd.period_scaled[12, 12])  # the homoclinic orbit J = H = 0
    # monodromy: round (0, 0) counter-clockwise Theta's continuous lift changes by -360 deg
    assert pm.monodromy_lift_change_deg() == pytest.approx(-360.0, abs=1e-6)
    assert pm.monodromy_lift_change_deg(radius=0.2, n=48) == pytest.approx(-360.0, abs=1e-6)


def test_figure(grid24):
    fig = pm.draw(grid24)
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(axes) >= 2
    for ax in axes[:2]:
        assert ax.get_xlabel().startswith("scaled angular momentum")
        assert ax.get_ylabel().startswith("scaled energy")


# ----------------------------------------------------------------------------- spot checks + CLI
def test_spot_checks_against_mujoco_from_the_command_line(tmp_path):
    # Two MuJoCo runs at sqrt(N) = 0.015 m. The full motion departs from the averaged theory by
    # a relative O(sqrt(N)/l): measured +0.30 and -0.30 deg here (0.18-0.43 deg over the ten
    # default points), within the stated 0.5 deg.
    out = tmp_path / "map.png"
    code, text, err = _run(
        ["precession-map", "--out", str(out), "--grid", "8", "--spot-checks", "2", "--json"]
    )
    assert code == 0, err
    data = json.loads(text)
    # progress on stderr, one log line per run here (not a terminal; each run > 10 s apart
    # or the last), ending with the count; stdout stays one JSON object
    assert err.splitlines()[-1].startswith("2 spot checks (") and "2/2 runs done" in err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert data["grid"] == [8, 8] and data["paper_point"]["theta_deg"] == pytest.approx(
        PAPER_DEG, abs=1e-4
    )
    assert data["monodromy_lift_change_deg"] == pytest.approx(-360.0, abs=1e-6)
    # the paper's point mass: no real-spring options, the stated tolerance claimed
    assert data["spring_options"] is None and data["spot_tolerance_deg"] == pm.SPOT_TOLERANCE_DEG
    checks = data["spot_checks"]
    assert len(checks) == 2 and data["spot_failures"] == 0
    for c, (jc, h) in zip(checks, pm.spot_check_points(2), strict=True):
        assert (c["Jc"], c["h"]) == pytest.approx((jc, h))
        assert c["duration_s"] >= 2.5 * c["theory_period_s"]
        assert abs(c["difference_deg"]) < pm.SPOT_TOLERANCE_DEG
        assert c["mujoco_period_s"] == pytest.approx(c["theory_period_s"], rel=0.01)
        st = ss.InitialState.from_array(c["ic"])
        inv = ss.theory.invariants(ss.theory.envelopes_from_state(st.pos, st.vel, math.pi))
        assert math.sqrt(inv.N) == pytest.approx(pm.SPOT_SQRT_N_M, rel=1e-9)


def test_output_file_rules(tmp_path):
    out = tmp_path / "map.png"
    code, text, err = _run(
        ["precession-map", "--out", str(out), "--grid", "4", "--spot-checks", "0"]
    )
    assert code == 0, err and out.exists()
    assert "paper's point" in text and f"{FIRST_ORDER_STEP_DEG:.4f}" in text
    assert "spot checks" not in err  # no runs, no progress line
    before = out.read_bytes()
    code, _, err = _run(["precession-map", "--out", str(out), "--grid", "4", "--spot-checks", "0"])
    assert code != 0 and "already exists" in err and "--force" in err
    assert out.read_bytes() == before
    code, _, err = _run(
        ["precession-map", "--out", str(out), "--grid", "6", "--spot-checks", "0", "--force"]
    )
    assert code == 0, err
    for bad, message in (
        (["--out", str(tmp_path / "map.txt")], "extension"),
        (["--out", str(tmp_path / "m.png"), "--grid", "1"], "--grid"),
        (["--out", str(tmp_path / "m.png"), "--spot-checks", "-1"], "--spot-checks"),
        (["--out", str(tmp_path / "m.png"), "--amplitude", "0.5"], "--amplitude"),
        (["--out", str(tmp_path / "missing" / "m.png")], "does not exist"),
    ):
        code, _, err = _run(["precession-map", *bad])
        assert code != 0 and message in err, (bad, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.png"]  # nothing else written


def test_default_is_the_map_alone(tmp_path):
    # the spot checks are minutes of MuJoCo: made on request only
    assert pm.DEFAULT_SPOT_CHECKS == 0
    code, text, err = _run(["precession-map", "--out", str(tmp_path / "m.png"), "--grid", "4"])
    assert code == 0, err
    assert f"--spot-checks {SUGGESTED_SPOT_CHECKS}" in text and "spot checks" not in err


@pytest.mark.slow  # ten MuJoCo runs, ~41 s of CPU
def test_suggested_spot_checks_against_mujoco():
    # the ten points the help suggests (4,885 s of MuJoCo time, 41 s of CPU): measured
    # |MuJoCo - theory| from 0.18 to 0.44 deg at sqrt(N) = 0.015 m
    data = pm.compute(grid=8, spot_checks=SUGGESTED_SPOT_CHECKS, progress=False)
    assert len(data.spot_checks) == 10
    for c in data.spot_checks:
        assert c.error is None, c
        assert abs(c.difference_deg) < pm.SPOT_TOLERANCE_DEG, c
