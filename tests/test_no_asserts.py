"""No bare ``assert`` outside tests/: ``python -O`` removes them, so a check that
must hold in the package, the validation registry, the models/ scripts or the benchmarks is an
``if not ...: raise ...`` with a message that says what failed.  Tests keep ``assert`` (pytest
rewrites it, and it survives -O)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: folders whose code must not rely on assert
CHECKED = ("vbi_exudyn", "validation", "models", "benchmarks")


def bare_asserts(path: Path) -> list[str]:
    """``file:line`` of every assert statement in ``path``."""
    tree = ast.parse(path.read_text(), filename=str(path))
    return [f"{path.relative_to(ROOT)}:{n.lineno}" for n in ast.walk(tree) if isinstance(n, ast.Assert)]


def test_no_bare_assert_outside_tests():
    found = [hit for folder in CHECKED for path in sorted((ROOT / folder).rglob("*.py"))
             for hit in bare_asserts(path)]
    assert not found, "replace by `if not ...: raise ...(message)`: " + ", ".join(found)


def test_the_scan_finds_an_assert(tmp_path, monkeypatch):
    import sys

    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    path = tmp_path / "m.py"
    path.write_text("x = 1\nif x:\n    assert x == 1, 'one'\n")
    assert bare_asserts(path) == ["m.py:3"]
