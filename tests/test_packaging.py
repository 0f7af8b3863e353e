"""The repository's top-level ``validation/`` folder is the package ``vbi_exudyn.validation``.

Installed (pyproject's package-dir) and from an uninstalled checkout (vbi_exudyn/_checkout.py)
alike: nothing imports a top-level ``validation``, pyproject lists every package, and the
version is written once.
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import vbi_exudyn
from vbi_exudyn import _checkout
from vbi_exudyn._version import __version__

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
#: folders whose Python files must import the registry under the package's name
SOURCES = ("vbi_exudyn", "validation", "models", "benchmarks", "tests")
#: files allowed to fall back to the old name, and why
OLD_NAME_ALLOWED = {
    # compares snapshots with checkouts from before ``validation/`` moved under the package
    # (the grid baseline at 7933eab)
    "benchmarks/grid_snapshot.py",
}


def _packages_on_disk() -> set[str]:
    """Dotted names of the folders holding an __init__.py, validation/ under vbi_exudyn."""
    names = set()
    for top, prefix in (("vbi_exudyn", "vbi_exudyn"), ("validation", "vbi_exudyn.validation")):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / top).parts
            names.add(".".join((prefix, *rel)))
    return names


def test_pyproject_lists_every_package_and_maps_validation_under_the_package():
    setuptools = PYPROJECT["tool"]["setuptools"]
    assert set(setuptools["packages"]) == _packages_on_disk()
    assert setuptools["package-dir"] == {"vbi_exudyn.validation": "validation"}
    assert not [p for p in setuptools["packages"] if not p.startswith("vbi_exudyn")]


def _old_name_imports(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            mods = [node.module or ""]
        else:
            continue
        found += [f"{path.relative_to(ROOT)}:{node.lineno} {m}" for m in mods
                  if m == "validation" or m.startswith("validation.")]
    return found


def test_nothing_imports_a_top_level_validation():
    found = []
    for folder in SOURCES:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.relative_to(ROOT).as_posix() not in OLD_NAME_ALLOWED:
                found += _old_name_imports(path)
    assert not found, "import vbi_exudyn.validation instead: " + ", ".join(found)


def test_the_scan_finds_an_old_import(tmp_path, monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    path = tmp_path / "m.py"
    path.write_text("import os\nfrom validation.cross import GRID\nimport validation\n"
                    "from vbi_exudyn.validation import cross\n")
    assert _old_name_imports(path) == ["m.py:2 validation.cross", "m.py:3 validation"]


def test_checkout_without_install_imports_the_registry_under_the_package(tmp_path):
    """PYTHONPATH=<checkout> from another folder: the registry's modules come from validation/
    under their package name, and no top-level ``validation`` module is created."""
    code = ("import sys, vbi_exudyn.validation.registry as r, vbi_exudyn.validation.cross as c\n"
            "print(r.__file__); print(c.__name__); print('validation' in sys.modules)")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    assert Path(out[0]) == ROOT / "validation" / "registry.py"
    assert out[1:] == ["vbi_exudyn.validation.cross", "False"]


def test_the_checkout_finder_stays_out_of_an_installed_package(tmp_path):
    installed = tmp_path / "site-packages" / "vbi_exudyn"
    (installed / "validation").mkdir(parents=True)
    assert _checkout.checkout_validation_folder(installed) is None
    # a checkout: pyproject.toml and validation/__init__.py beside the package
    checkout = tmp_path / "repo"
    (checkout / "vbi_exudyn").mkdir(parents=True)
    assert _checkout.checkout_validation_folder(checkout / "vbi_exudyn") is None  # no validation/
    (checkout / "validation").mkdir()
    (checkout / "validation" / "__init__.py").write_text("")
    assert _checkout.checkout_validation_folder(checkout / "vbi_exudyn") is None  # no pyproject
    (checkout / "pyproject.toml").write_text("")
    assert _checkout.checkout_validation_folder(checkout / "vbi_exudyn") == checkout / "validation"


def test_the_version_is_written_once():
    assert "version" in PYPROJECT["project"]["dynamic"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {
        "attr": "vbi_exudyn._version.__version__"}
    assert vbi_exudyn.__version__ == __version__
