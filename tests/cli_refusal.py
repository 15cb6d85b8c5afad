"""The check every hostile-input test makes of a refused command line: exit status 2, one line
on stderr that starts ``swingspring: error: `` and carries no traceback, with the given words
in it. The tests import it (``from cli_refusal import refusal``)."""

from __future__ import annotations

from swingspring_mj.cli import main


def refusal(capsys, argv, *words: str) -> str:
    """Run ``swingspring`` with ``argv`` (any values, made strings) and return its one error
    line, after checking the exit status, the line and that each of ``words`` is in it."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert code == 2, (code, out, err)
    assert err.count("\n") == 1 and err.startswith("swingspring: error: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    return err
