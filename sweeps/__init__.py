"""The example sweep files, shipped inside the package as ``swingspring_mj.sweeps`` (package data).

The folder stays the repository's top-level ``sweeps/`` (the TOML files and ``README.md``, the
format of a sweep file); ``pyproject.toml`` maps it into the package, so ``swingspring sweep
--example NAME`` finds a file by its name from any folder, a wheel's included, through
``importlib.resources``. An example's name is its file's stem (``amplitude`` is
``amplitude.toml``).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from swingspring_mj.core._errors import InputError

__all__ = ["example_description", "example_names", "example_path", "examples_dir", "readme_path"]


def examples_dir() -> Path:
    """The folder of the shipped example sweeps (and their ``README.md``)."""
    # installed as plain files (a wheel or an editable install), like the MJCF files of
    # swingspring_mj.models, so the folder is a real path a user can copy from
    return Path(str(resources.files(__name__)))


def readme_path() -> Path:
    """``README.md`` of the example sweeps: the sweep file's format, the results file."""
    return examples_dir() / "README.md"


def example_names() -> tuple[str, ...]:
    """The names of the shipped example sweeps (file stems), sorted."""
    return tuple(sorted(p.stem for p in examples_dir().glob("*.toml")))


def example_path(name: str) -> Path:
    """The file of the shipped example sweep ``name`` (e.g. ``"amplitude"``).

    Raises
    ------
    InputError
        For a name that is no shipped example; the message lists the known ones.
    """
    names = example_names()
    if name not in names:
        raise InputError(
            f"no example sweep is called {name!r}; the shipped examples are "
            f"{', '.join(names)} (swingspring sweep --list-examples describes them)",
            parameter="example",
        )
    return examples_dir() / f"{name}.toml"


def example_description(name: str) -> str:
    """The ``[sweep] description`` of the example ``name`` (empty if it has none)."""
    with example_path(name).open("rb") as fh:
        data = tomllib.load(fh)
    description = data.get("sweep", {}).get("description", "")
    return description if isinstance(description, str) else ""
