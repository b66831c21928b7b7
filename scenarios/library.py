"""Bundled scenario files: found by name (``paper/map2``) in an installed Tether."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from scenarios.errors import ScenarioError
from scenarios.model import Scenario, load_file, load_text

_PACKAGE = "scenarios"


def bundled_names() -> list[str]:
    """Names of the bundled scenarios, e.g. ``["paper/map1", "paper/map2", ...]``."""
    root = resources.files(_PACKAGE)
    names: list[str] = []

    def walk(node: resources.abc.Traversable, prefix: str) -> None:
        for child in node.iterdir():
            if child.is_dir() and not child.name.startswith(("_", ".")):
                walk(child, f"{prefix}{child.name}/")
            elif child.name.endswith(".toml"):
                names.append(prefix + child.name[: -len(".toml")])

    walk(root, "")
    return sorted(names)


def load(name_or_path: str | Path) -> Scenario:
    """Load a scenario from a file path, or else from the bundled scenario of that name."""
    p = Path(name_or_path)
    # anything there (even a broken link, a loop or a FIFO) is a file to read and judge
    if os.path.lexists(p) or str(name_or_path).endswith(".toml") or p.is_absolute():
        return load_file(p)
    name = str(name_or_path)
    if name in bundled_names():
        res = resources.files(_PACKAGE).joinpath(*f"{name}.toml".split("/"))
        return load_text(res.read_text(encoding="utf-8"), f"bundled:{name}")
    raise ScenarioError(name, None, "no such file or bundled scenario (see 'tether scenario list')")
