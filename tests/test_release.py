"""The package is ready to release: license file and SPDX metadata agree, the version is
one number everywhere (pyproject, installed metadata, ``ascent_opt.__version__``,
CITATION.cff, CHANGELOG.md), and the wheel ships the ``py.typed`` marker and the license."""

import importlib.metadata
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import ascent_opt

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]
VERSION = PROJECT["version"]


def repository_file(name):
    """A file of the repository; skipped where it is not shipped (an unpacked sdist
    carries the package, its tests and LICENSE, not every file of the repository)."""
    path = ROOT / name
    if not path.exists() and not (ROOT / ".git").exists():
        pytest.skip(f"{name} is not in this source distribution")
    assert path.is_file(), f"{name} is missing"
    return path


def test_license_file_is_mit_and_matches_pyproject():
    assert PROJECT["license"] == "MIT"  # an SPDX expression, not the deprecated table
    assert PROJECT["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n")
    assert re.search(r"^Copyright \(c\) \d{4} ascent_opt developers$", text, re.M)
    assert "Permission is hereby granted, free of charge" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS"' in text
    # an SPDX license expression and a license classifier may not be given together
    assert not [c for c in PROJECT["classifiers"] if c.startswith("License ::")]


def test_metadata_names_no_person():
    assert PROJECT["authors"] == [{"name": "ascent_opt developers"}]
    assert "Typing :: Typed" in PROJECT["classifiers"]


def test_version_is_the_installed_distribution_version():
    assert ascent_opt.__version__ == importlib.metadata.version("ascent-opt") == VERSION
    assert "__version__" in ascent_opt.__all__


def read_citation(path):
    """CITATION.cff as a dict: with PyYAML if it is installed, else its top-level
    ``key: value`` lines."""
    text = path.read_text()
    try:
        import yaml
    except ImportError:
        out = {}
        for line in text.splitlines():
            m = re.match(r"^([A-Za-z][\w-]*):\s*(.*?)\s*$", line)
            if m:
                out[m[1]] = m[2].strip("\"'")
        return out
    return yaml.safe_load(text)


def test_citation_file_is_cff_1_2_0_of_this_version():
    cff = read_citation(repository_file("CITATION.cff"))
    assert str(cff["cff-version"]) == "1.2.0"
    assert cff["title"] == "ascent_opt"
    assert str(cff["version"]) == VERSION
    assert cff["license"] == PROJECT["license"]
    for key in ("message", "authors", "abstract", "references"):
        assert key in cff, key
    text = (ROOT / "CITATION.cff").read_text()
    assert "Stengel" in text and "Betts" in text and "6.15" in text


def test_citation_file_parses_as_yaml_with_its_references():
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load(repository_file("CITATION.cff").read_text())
    assert cff["type"] == "software"
    assert cff["authors"] == [{"name": "ascent_opt developers"}]
    refs = {r["authors"][0]["family-names"]: r for r in cff["references"]}
    assert set(refs) == {"Stengel", "Betts"}
    assert refs["Betts"]["type"] == "book" and refs["Betts"]["year"] == 2010
    assert "Example 6.15" in refs["Betts"]["notes"]
    assert "MAE 342" in refs["Stengel"]["notes"]


def test_changelog_has_the_current_version():
    text = repository_file("CHANGELOG.md").read_text()
    assert text.startswith("# Changelog\n")
    assert "Keep a Changelog" in text and "## [Unreleased]" in text
    assert re.search(rf"^## \[{re.escape(VERSION)}\] - \d{{4}}-\d{{2}}-\d{{2}}$", text, re.M)


def test_py_typed_is_package_data():
    assert (Path(ascent_opt.__file__).parent / "py.typed").is_file()
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    assert "py.typed" in data["ascent_opt"] and "*.toml" in data["ascent_opt.problems"]
    assert "*.json" in data["ascent_opt.schemas"]


def test_wheel_ships_py_typed_license_and_metadata(tmp_path):
    """Build the wheel from a copy of the sources (the work tree stays clean)."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "ascent_opt", src / "ascent_opt",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    run = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q",
                          "-w", str(tmp_path / "dist")], capture_output=True, text=True)
    if run.returncode and re.search(r"No matching distribution|Could not find a version",
                                    run.stdout + run.stderr):
        pytest.skip("no package index to fetch the build backend from")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "license` as a TOML table is deprecated" not in run.stdout + run.stderr
    (wheel,) = (tmp_path / "dist").glob("ascent_opt-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        dist_info = f"ascent_opt-{VERSION}.dist-info"
        metadata = z.read(f"{dist_info}/METADATA").decode()
    assert "ascent_opt/py.typed" in names
    assert "ascent_opt/problems/ascent200.toml" in names
    assert "ascent_opt/studies/ascent200_q_tw.toml" in names
    assert "ascent_opt/schemas/problem.schema.json" in names
    assert "is absent from the `packages` configuration" not in run.stdout + run.stderr
    assert f"{dist_info}/licenses/LICENSE" in names
    assert f"\nVersion: {VERSION}\n" in metadata
    assert "\nLicense-Expression: MIT\n" in metadata
    assert "\nAuthor: ascent_opt developers\n" in metadata
