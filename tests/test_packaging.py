"""What an installed (not editable) package carries: every data file its modules read is
declared as package data."""

import fnmatch
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tracked_data_files() -> list[str]:
    listed = subprocess.run(["git", "ls-files", "fdem", "shapes", "studies"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout.split()
    return [name for name in listed if not name.endswith(".py")]


def test_every_data_file_of_the_packages_is_declared_as_package_data():
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]
    files = _tracked_data_files()
    assert files, "the packages hold no data file: the test has nothing to check"
    undeclared = []
    for name in files:
        parts = Path(name).parts
        matched = False
        for package, patterns in declared.items():
            prefix = package.split(".")
            if list(parts[:len(prefix)]) == prefix:
                rest = "/".join(parts[len(prefix):])
                matched |= any(fnmatch.fnmatch(rest, pattern) for pattern in patterns)
        if not matched:
            undeclared.append(name)
    assert not undeclared, f"not in [tool.setuptools.package-data]: {undeclared}"
