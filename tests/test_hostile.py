"""Hostile inputs (issue 20, deliverable 7): each is a one-line error, a refusal with its
reason, a warning with the numbers, or a correct result - never a traceback or a hang."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from swingspring_mj.cli import main as cli_main

ENV = {**os.environ, "MUJOCO_GL": "egl"}


def run(capsys, *argv):
    code = cli_main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_console(*argv, env=None, timeout=120, cwd=None):
    """The console script in a subprocess (for environment variables and process hooks)."""
    return subprocess.run(
        [sys.executable, "-m", "swingspring_mj", *argv],
        capture_output=True,
        text=True,
        env={**ENV, **(env or {})},
        timeout=timeout,
        cwd=cwd,
    )


# ------------------------------------------------------------- 1. --length 0, MPLBACKEND=bogus


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        (["--length", "0"], "--length"),
        (["--length", "-0.4"], "--length"),
        (["--length", "nan"], "--length"),
        (["--length", "0.6", "--gravity", "0"], "--gravity"),
        (["--length", "0.6", "--mass", "-2"], "--mass"),
    ],
)
def test_measure_refuses_a_length_that_is_not_positive(capsys, flags, named):
    code, out, err = run(capsys, "measure", "--sample", *flags)
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1 and named in err and "positive and finite" in err


def test_measure_plot_ignores_a_bogus_mplbackend(tmp_path):
    """The figure is drawn on Agg: an unknown MPLBACKEND does not matter."""
    png = tmp_path / "fig.png"
    res = run_console("measure", "--sample", "--plot", str(png), env={"MPLBACKEND": "no-such"})
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------- 2. header units against --units


def _clip_with_header(tmp_path, header: str, sep: str = ","):
    """A short clean swing whose columns carry ``header`` (times s, positions in mm)."""
    import numpy as np

    t = np.arange(0.0, 40.0, 1.0 / 25.0)
    x = 80.0 * np.cos(2 * np.pi * 0.7 * t)
    y = 30.0 * np.sin(2 * np.pi * 0.7 * t)
    path = tmp_path / "clip.csv"
    body = "\n".join(f"{a:.4f}{sep}{b:.4f}{sep}{c:.4f}" for a, b, c in zip(t, x, y, strict=True))
    path.write_text(header + "\n" + body + "\n")
    return path


@pytest.mark.parametrize(
    ("header", "flags", "stated", "given"),
    [
        ("time,x (mm),y (mm)", ["--units", "cm"], "'mm'", "'cm'"),
        ("time,X [cm],Y [cm]", ["--units", "m"], "'cm'", "'m'"),
        ("t_ms,x,y", ["--time-units", "s"], "'ms'", "'s'"),
    ],
)
def test_a_unit_flag_that_contradicts_the_header_is_refused(
    capsys, tmp_path, header, flags, stated, given
):
    path = _clip_with_header(tmp_path, header)
    code, out, err = run(capsys, "measure", str(path), *flags)
    assert code == 2 and out == ""
    assert err.count("\n") == 1
    assert "states the" in err and stated in err and given in err
    assert flags[0] in err


def test_a_unit_flag_that_agrees_with_the_header_is_accepted(tmp_path):
    from swingspring_mj.measure._tabular import read_tabular

    path = _clip_with_header(tmp_path, "time,x (mm),y (mm)")
    got = read_tabular(path, units="mm")
    plain = read_tabular(path)
    assert got.settings["units"]["x"] == "mm"
    assert float(got.pos[0, 0]) == pytest.approx(0.08)
    assert (got.pos[:, :2] == plain.pos[:, :2]).all()


# ------------------------------------------------------------- 3. devices, FIFOs, huge, deep


def _fifo(tmp_path, name):
    path = tmp_path / name
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("command", ["measure", "sweep"])
@pytest.mark.parametrize("kind", ["device", "symlink", "fifo"])
def test_a_file_that_is_not_regular_is_refused_before_reading(capsys, tmp_path, command, kind):
    """/dev/zero has no end and a FIFO without a writer blocks: both refused, neither read."""
    ext = ".csv" if command == "measure" else ".toml"
    if kind == "device":
        path, named = "/dev/zero", "a character device"
    elif kind == "symlink":
        path = tmp_path / f"zero{ext}"
        path.symlink_to("/dev/zero")
        named = "a character device"
    else:
        path, named = _fifo(tmp_path, f"pipe{ext}"), "a pipe (FIFO)"
    code, out, err = run(capsys, command, str(path))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and named in err and "not a regular file" in err


def test_a_npz_that_is_a_fifo_is_refused(capsys, tmp_path):
    path = _fifo(tmp_path, "run.npz")
    code, _, err = run(capsys, "measure", str(path))
    assert code == 2 and "a pipe (FIFO)" in err


def test_files_over_the_size_limits_are_refused_unread(capsys, tmp_path):
    from swingspring_mj.core import _io

    table = tmp_path / "huge.csv"
    with open(table, "wb") as fh:  # sparse: its size without its bytes
        fh.truncate(_io.MAX_TABLE_BYTES + 1)
    code, _, err = run(capsys, "measure", str(table))
    assert code == 2 and "256 MiB" in err and "more than" in err
    sweep = tmp_path / "huge.toml"
    sweep.write_text("# padding\n" * (_io.MAX_SWEEP_BYTES // 10 + 10))
    code, _, err = run(capsys, "sweep", str(sweep))
    assert code == 2 and "1 MiB" in err and "sweep file" in err


def test_a_sweep_nested_too_deeply_is_refused(capsys, tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("[sweep]\nname = " + "[" * 600 + "]" * 600 + "\n")
    code, out, err = run(capsys, "sweep", str(path))
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "nested too deeply" in err


# ------------------------------------------------------------- 4. long names, failing sweeps


@pytest.mark.parametrize("keep_suffix", [False, True])
def test_a_255_byte_output_name_is_written(tmp_path, keep_suffix):
    """Only the temporary's name was too long: it is cut to fit NAME_MAX, the output is not."""
    from swingspring_mj.core._io import NAME_MAX, atomic_path

    name = "\u00e9" * 60 + "b" * (NAME_MAX - 120 - 4) + ".mp4"  # 2-byte characters too
    assert len(os.fsencode(name)) == NAME_MAX
    target = tmp_path / name
    with atomic_path(target, keep_suffix=keep_suffix) as tmp:
        assert len(os.fsencode(tmp.name)) <= NAME_MAX
        assert tmp.name.endswith(".mp4") == keep_suffix
        tmp.write_bytes(b"frames")
    assert target.read_bytes() == b"frames"
    assert os.listdir(tmp_path) == [name]


def test_the_cut_temporary_of_a_killed_run_is_cleaned_up(tmp_path):
    from swingspring_mj.core._io import NAME_MAX, _temp_stem, atomic_output

    name = "c" * (NAME_MAX - 4) + ".csv"
    dead = 2**31 - 7  # no such process
    stale = tmp_path / f".{_temp_stem(name, '')}.{dead}.0123abcd.part"
    stale.write_bytes(b"half")
    with atomic_output(tmp_path / name, "w") as fh:
        fh.write("t,x,y\n")
    assert sorted(os.listdir(tmp_path)) == [name]


def test_a_long_name_through_the_command_line(capsys, tmp_path):
    out = tmp_path / ("r" * 251 + ".npz")
    code, _, err = run(capsys, "simulate", "--duration", "0.5", "--out", str(out))
    assert code == 0, err
    assert out.stat().st_size > 0


_BIG_BOB_SWEEP = """
[sweep]
name = "big_bob"
engines = ["mujoco"]

[base]
duration = 5.0
sample_dt = 0.05
{option}

[axes]
scale = [0.5, 1.0]
"""


@pytest.mark.parametrize(
    ("option", "key"),
    [
        ("bob_radius = 0.7", "[base] bob_radius"),
        ('bob_shape = "cylinder"\nbob_radius = 0.02\nbob_height = 1.2', "[base] bob_height"),
    ],
)
def test_a_sweep_with_a_bob_too_large_is_refused_up_front(capsys, tmp_path, option, key):
    """As simulate refuses it: before any run, at the key that sets it (l = 1 m here)."""
    path = tmp_path / "big.toml"
    path.write_text(_BIG_BOB_SWEEP.format(option=option))
    code, out, err = run(capsys, "sweep", str(path), "--check")
    assert code == 2 and out == ""
    assert key in err and "too large" in err and err.count("\n") == 1


def test_a_sweep_whose_every_run_failed_exits_1(capsys, tmp_path, monkeypatch):
    from swingspring_mj.analysis.sweep.runner import SweepOutcome
    from swingspring_mj.cli import sweep as sweep_cli

    path = tmp_path / "ok.toml"
    path.write_text(_BIG_BOB_SWEEP.format(option=""))

    def outcome(runs_ok):
        def fake(spec, out, **kw):
            return SweepOutcome(
                tmp_path / "r.nc", tmp_path / "r.csv", 2, runs_ok, 2, (0, 1), 0.1, "x"
            )

        return fake

    monkeypatch.setattr(sweep_cli, "run_sweep", outcome(0))
    code, out, err = run(capsys, "sweep", str(path), "--out", str(tmp_path / "r.nc"))
    assert code == 1
    assert "2 runs, 0 ok, 2 failed" in out
    assert "none of the 2 runs gave a result" in err and "status" in err
    monkeypatch.setattr(sweep_cli, "run_sweep", outcome(1))
    code, out, err = run(capsys, "sweep", str(path), "--out", str(tmp_path / "r.nc"))
    assert code == 0 and "1 ok, 1 failed" in out and "runs failed" not in err


# ------------------------------------------------------------- 5. geometry, coil mass, air


def test_tune_refuses_a_cylinder_taller_than_its_length(capsys):
    """A 5 m cylinder 0.75 m below the pivot: refused like a sphere of radius l/2."""
    base = ["tune", "--rest-length", "0.75", "--stiffness", "20", "--bob-radius", "0.05"]
    code, out, err = run(capsys, *base, "--bob-shape", "cylinder", "--bob-height", "5")
    assert code == 2 and out == ""
    assert "bob height 5 m is too large" in err and "--bob-height" in err
    code, out, err = run(capsys, *base, "--bob-shape", "cylinder", "--bob-height", "0.2")
    assert code == 0 and "tuning" in out, err


def test_the_cylinder_check_is_the_sphere_check_on_its_half_height():
    from swingspring_mj.core._errors import InputError
    from swingspring_mj.core._params import SpringParams
    from swingspring_mj.core.real_spring.geometry import check_bob_size
    from swingspring_mj.core.real_spring.options import SpringOptions

    params = SpringParams(m=0.4, l=0.6, g=9.81, k=30.0)

    def cyl(h):
        return SpringOptions(bob_radius_m=0.01, bob_shape="cylinder", bob_height_m=h)

    check_bob_size(params, cyl(0.599))
    with pytest.raises(InputError, match=r"bob height 0\.6 m"):
        check_bob_size(params, cyl(0.6))
    check_bob_size(params, SpringOptions(bob_radius_m=0.299))
    with pytest.raises(InputError, match=r"bob radius 0\.3 m"):
        check_bob_size(params, SpringOptions(bob_radius_m=0.3))


@pytest.mark.parametrize("mass", ["1e-15", "3e-9"])
def test_a_coil_too_light_for_mujoco_is_refused_with_the_least_mass(capsys, mass):
    code, out, err = run(capsys, "info", "--spring-mass", mass)
    assert code == 2 and out == ""
    assert "too light" in err and "at least 8.1e-09 kg" in err and "--spring-mass" in err
    assert "mjMINVAL" not in err and err.count("\n") == 1


def test_the_least_coil_mass_builds(capsys):
    from swingspring_mj.core.real_spring.options import SpringOptions

    code, out, err = run(capsys, "info", "--spring-mass", "8.1e-9")
    assert code == 0 and "spring mass 8.1e-09 kg" in out, err

    # the bound scales with the segments and the coil radius: 4 segments of radius 0.05 m
    SpringOptions(spring_mass_kg=1.01 * 4 * 1e-13 * 2 / 0.05**2, segments=4, coil_radius_m=0.05)
    with pytest.raises(Exception, match="at least"):
        SpringOptions(spring_mass_kg=0.99 * 4 * 1e-13 * 2 / 0.05**2, segments=4, coil_radius_m=0.05)


@pytest.mark.parametrize("density", ["1e9", "2e4", "9000"])
def test_an_air_denser_than_the_bob_is_refused_by_name(capsys, tmp_path, density):
    """A 1 kg sphere of radius 0.03 m has a density 8842 kg/m^3: a denser fluid floats it."""
    out = tmp_path / "a.npz"
    argv = ["simulate", "--bob-radius", "0.03", "--air-density", density, "--duration", "1"]
    code, _, err = run(capsys, *argv, "--out", str(out))
    assert code == 2 and not out.exists()
    assert "air density" in err and "8842 kg/m^3" in err and "--air-density" in err
    assert "Nan, Inf" not in err and "time step" not in err
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and not os.path.exists("MUJOCO_LOG.TXT")


def test_a_dense_fluid_lighter_than_the_bob_runs(capsys, tmp_path):
    out = tmp_path / "w.npz"
    argv = ["simulate", "--bob-radius", "0.03", "--air-density", "1000", "--duration", "2"]
    code, _, err = run(capsys, *argv, "--out", str(out))
    assert code == 0, err
    assert out.stat().st_size > 0


# ------------------------------------------------------------- 6. a z without a bounce


def _sample_xy():
    from swingspring_mj.cli.measure import sample_path
    from swingspring_mj.measure._tabular import read_any

    tr = read_any(sample_path(), units="mm")
    return tr.t, tr.pos[:, 0], tr.pos[:, 1]


def _measure_with_z(z):
    import warnings

    from swingspring_mj.measure._tracked import measure_arrays

    t, x, y = _sample_xy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return measure_arrays(t, x, y, z(t))


@pytest.mark.parametrize(
    ("name", "z", "says"),
    [
        ("time", lambda t: t.copy(), "constant or a straight line"),
        ("constant", lambda t: np.full(t.size, 0.31), "constant or a straight line"),
        ("drift", lambda t: 0.2 + 1e-4 * t + 1e-9 * t**2, "% of its variation"),
        ("noise", lambda t: 2e-3 * np.random.default_rng(7).standard_normal(t.size), "% of"),
    ],
)
def test_a_z_without_a_bounce_gets_no_bounce_frequency(name, z, says):
    r = _measure_with_z(z)
    assert r.bounce_frequency_hz is None and r.tuning is None
    (note,) = [w for w in r.warnings if "no bounce" in w]
    assert says in note and f"{r.swing_frequency_hz:.4g} Hz" in note
    assert r.n_cycles >= 2  # the swing is still measured


def test_a_real_bounce_at_twice_the_swing_is_still_measured():
    f_swing = _measure_with_z(lambda t: np.zeros(t.size)).swing_frequency_hz
    fb = 2.0 * f_swing * 1.02
    rng = np.random.default_rng(11)
    r = _measure_with_z(
        lambda t: 0.6 + 4e-3 * np.cos(2 * np.pi * fb * t) + 5e-4 * rng.standard_normal(t.size)
    )
    assert not [w for w in r.warnings if "no bounce" in w]
    assert r.bounce_frequency_hz == pytest.approx(fb, rel=2e-3)
    assert r.tuning == pytest.approx(1.02, abs=3e-3)


def test_measure_cli_with_a_time_column_as_z(capsys, tmp_path):
    import json

    t, x, y = _sample_xy()
    path = tmp_path / "tz.csv"
    rows = "\n".join(f"{a:.4f},{b:.6f},{c:.6f},{a:.4f}" for a, b, c in zip(t, x, y, strict=True))
    path.write_text("t,x,y,z\n" + rows + "\n")
    code, out, err = run(capsys, "measure", str(path), "--json")
    assert code == 0 and "Traceback" not in err
    obj = json.loads(out)
    assert obj["bounce_frequency_hz"] is None and obj["tuning"] is None
    assert "no bounce" in err
