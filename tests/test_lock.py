"""requirements.lock and pyproject.toml agree: every declared package is locked at a
version its range admits, the lock pins every line exactly, and the tools the Makefile
needs to build symhop from the lock (setuptools, with no build isolation) are in it."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;]+)")


def _lock() -> dict[str, str]:
    pins: dict[str, str] = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        match = PIN.match(line)
        assert match, f"requirements.lock: not an exact pin: {line!r}"
        pins[canonicalize_name(match.group(1))] = match.group(2)
    return pins


def _declared() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    lines = list(project["dependencies"])
    for extra in ("test", "bench"):
        lines += project["optional-dependencies"][extra]
    return [Requirement(line) for line in lines]


def test_every_declared_package_is_locked_inside_its_range() -> None:
    pins = _lock()
    for req in _declared():
        name = canonicalize_name(req.name)
        assert name in pins, f"{req.name} is in pyproject.toml but not in requirements.lock"
        assert req.specifier.contains(pins[name], prereleases=True), (
            f"requirements.lock has {req.name}=={pins[name]}, outside pyproject's {req}: "
            "run `make lock`")


def test_lower_bounds_are_the_locked_versions() -> None:
    """A lower bound is a version that has been tried: the one CI runs."""
    pins = _lock()
    for req in _declared():
        lows = [s.version for s in req.specifier if s.operator == ">="]
        assert lows == [pins[canonicalize_name(req.name)]], (
            f"pyproject.toml: {req} should read >={pins[canonicalize_name(req.name)]}")


def test_the_lock_builds_symhop_without_build_isolation() -> None:
    build = tomllib.loads((ROOT / "pyproject.toml").read_text())["build-system"]
    pins = _lock()
    for line in build["requires"]:
        req = Requirement(line)
        name = canonicalize_name(req.name)
        assert name in pins and req.specifier.contains(pins[name]), (
            f"build requirement {req} must be satisfied by requirements.lock")


def test_license_is_an_spdx_string() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
