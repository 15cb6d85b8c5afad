"""``--model FILE.xml`` of ``swing-plane``, ``tune`` and ``monodromy``; ``sweep`` refuses it.

Each command given a ``swingspring model`` file does what it does with the same spring on the
command line: the same movie (byte for byte), the same tuning (every number of ``--json``),
the same loops handed to the analysis. Files a command cannot take, and options beside a
file, are refused with one line.
"""

from __future__ import annotations

import json

import pytest

import swingspring_mj as ss
from swingspring_mj.cli import main
from swingspring_mj.core._mjcf import model_xml, write_model
from swingspring_mj.core._model_file import load_model_file

REAL = ["--spring-mass", "0.1", "--segments", "2", "--bob-radius", "0.03"]
"""A cheap real spring: a 0.1 kg coil in two segments, a 3 cm sphere bob."""


def _json(capsys, argv) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    return err


@pytest.fixture
def real_file(tmp_path, capsys):
    path = tmp_path / "r.xml"
    assert main(["model", "--out", str(path), *REAL]) == 0
    capsys.readouterr()
    return path


def test_swing_plane_of_a_file_is_the_options_movie(tmp_path, capsys):
    path, _ = write_model(tmp_path / "p.xml")
    movie = ["swing-plane", "--duration", "6", "--speed", "2", "--fps", "2", "--width", "160"]
    movie += ["--height", "90"]
    assert main([*movie, "--model", str(path), "--out", str(tmp_path / "f.gif")]) == 0
    assert "model file" in capsys.readouterr().out
    assert main([*movie, "--out", str(tmp_path / "o.gif")]) == 0
    assert (tmp_path / "f.gif").read_bytes() == (tmp_path / "o.gif").read_bytes()
    err = _error(capsys, [*movie, "--model", str(path), "--mass", "1", "--out", "x.gif"])
    assert "--mass conflicts with --model" in err


def test_tune_of_a_file_is_the_tune_of_its_spring(real_file, capsys):
    mf = load_model_file(real_file)
    l0 = mf.params.l - (mf.params.m + 0.05) * mf.params.g / mf.params.k
    got = _json(capsys, ["tune", "--model", str(real_file), "--json"])
    spring = ["--stiffness", repr(mf.params.k), "--gravity", repr(mf.params.g)]
    want = _json(capsys, ["tune", "--rest-length", repr(l0), *spring, *REAL, "--json"])
    file = got.pop("model_file")
    assert got == want
    assert abs(got["tuning_ratio"] - 1.0) < 1e-9 and got["bob_mass_kg"] != mf.params.m
    info = _json(capsys, ["info", "--model", str(real_file), "--json"])["model_file"]
    assert file["tuning_ratio"] == info["tuning_ratio"]  # the file as it is, before re-tuning
    assert file["bob_mass_kg"] == mf.params.m
    tune = ["tune", "--model", str(real_file)]
    assert "--bob-mass conflicts with --model" in _error(capsys, [*tune, "--bob-mass", "1"])
    assert "--rest-length conflicts" in _error(capsys, [*tune, "--rest-length", "0.7"])
    assert "--gravity conflicts with --model" in _error(capsys, [*tune, "--gravity", "9.81"])
    assert "--spring-mass conflicts" in _error(capsys, [*tune, "--spring-mass", "0.1"])
    assert "give --rest-length L0" in _error(capsys, ["tune", "--stiffness", "40"])


class _Stop(Exception):
    """Raised by the stand-in of the analysis, once it has the loops' spring."""


def test_monodromy_of_a_file_runs_its_spring(tmp_path, real_file, capsys, monkeypatch):
    """The loops run the file's spring as they run the same options (the analysis is stopped
    before any point runs: its numbers follow from its arguments)."""
    from swingspring_mj.analysis import monodromy as mono

    calls = []

    def compute(**kwargs):
        calls.append(kwargs)
        raise _Stop

    monkeypatch.setattr(mono, "compute", compute)
    argv = ["monodromy", "--out", str(tmp_path / "m.png"), "--points", "12"]
    dt = repr(load_model_file(real_file).timestep)
    for extra in (["--model", str(real_file)], [*REAL, "--dt", dt]):
        with pytest.raises(_Stop):
            main([*argv, *extra])
    got, want = calls
    assert want.pop("run_params") is None  # None: the paper's spring
    assert got.pop("run_params") == ss.PAPER_PARAMS
    assert got == want and got["options"] == ss.SpringOptions(
        spring_mass_kg=0.1, segments=2, bob_radius_m=0.03
    )
    with pytest.raises(_Stop):  # another engine: the file's equivalent point mass
        main([*argv, "--model", str(real_file), "--engine", "exact"])
    assert calls[-1]["options"] is None
    assert calls[-1]["run_params"] == load_model_file(real_file).equivalent_point_mass()
    capsys.readouterr()  # the runs above announced their cost (a note on stderr); not an error
    err = _error(capsys, [*argv, "--model", str(real_file), "--retune"])
    assert "--retune conflicts with --model" in err
    assert "--segments conflicts" in _error(capsys, [*argv, "--model", str(real_file), *REAL[2:4]])
    # a fit's drag on the point bob: not a spring the workers can build from options
    import numpy as np

    from swingspring_mj.fit._shooting import fit_spec

    spec = fit_spec(1.0, 9.81, np.array([0.5, 1.002, 0.02, 1e-3, 0.0]))
    fit = tmp_path / "fit.xml"
    fit.write_text(model_xml(spec))
    err = _error(capsys, [*argv, "--model", str(fit)])
    assert "monodromy cannot run" in err and "air_viscosity_pa_s" in err
    assert len(calls) == 3


def test_precession_map_spot_checks_run_the_file(tmp_path, real_file, capsys, monkeypatch):
    """The spot checks run the file's spring as they run the same options (stopped before any
    run, as above); the map itself is the closed form either way."""
    from swingspring_mj.analysis import precession_map as pmap

    calls = []

    def compute(**kwargs):
        calls.append(kwargs)
        raise _Stop

    monkeypatch.setattr(pmap, "compute", compute)
    argv = ["precession-map", "--out", str(tmp_path / "m.png"), "--spot-checks", "2"]
    dt = repr(load_model_file(real_file).timestep)
    for extra in (["--model", str(real_file)], [*REAL, "--dt", dt]):
        with pytest.raises(_Stop):
            main([*argv, *extra])
    got, want = calls
    assert got.pop("params") == ss.PAPER_PARAMS and "params" not in want  # the default
    assert got == want and got["options"].segments == 2
    err = _error(capsys, [*argv, "--model", str(real_file), "--spring-mass", "0.2"])
    assert "--spring-mass conflicts with --model" in err


def test_sweep_refuses_a_model_file(real_file, capsys):
    err = _error(capsys, ["sweep", "--example", "amplitude", "--model", str(real_file)])
    assert "swingspring sweep does not take --model" in err and "[base]" in err
