"""Certificate files: JSON with exact rationals as ``"p/q"`` strings, written atomically.

Layout (``format = "symhop-sos-certificate/1"``)::

    system      state names; per mode the flow and the domain polynomials; per guard
                the guard polynomial and the reset (problem data)
    functions   per function name, per mode, the Lyapunov polynomial
    conditions  one record per condition: its definition (kind, mode, margins, ...),
                the claim in words, the status, and
                  proof           (certified) multipliers (basis + Gram, or polynomial)
                                  and the main Gram matrix with its basis
                  counterexample  (refuted) a rational point, or an equilibrium

A polynomial is a list of ``[exponents, "p/q"]`` terms.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Mapping

from symhop.io import write_text

if TYPE_CHECKING:
    from hashlib import _Hash as Hash


def write_certificate(data: Mapping[str, object], path: str | os.PathLike[str]) -> Path:
    """Write ``data`` as JSON to ``path`` atomically (temp file + ``os.replace``)."""
    return write_text(Path(path), json.dumps(data, indent=1) + "\n")


def read_certificate(path: str | os.PathLike[str]) -> dict[str, object]:
    """Parse a certificate file (no checking: see :func:`certify.sos.files.verify.verify_file`)."""
    try:
        data = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not JSON: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: a certificate is a JSON object")
    return data


def source_files() -> list[Path]:
    """Every source file of :mod:`certify.sos`, its sub-packages too (the kinds of claim),
    in a fixed order: the checker's code."""
    root = Path(__file__).parents[1]  # certify/sos
    return sorted(root.rglob("*.py"), key=lambda p: p.relative_to(root).as_posix())


def hash_sources(h: Hash) -> Hash:
    """``h`` updated with each of :func:`source_files`: its path below :mod:`certify.sos`,
    a NUL byte, its bytes."""
    root = Path(__file__).parents[1]  # certify/sos
    for path in source_files():
        h.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return h


def source_digest() -> str:
    """The checker's code version (in a certificate's ``origin``): 16 hex digits of the
    SHA-256 of :func:`hash_sources`, the files the claim cache's keys hash too."""
    return hash_sources(hashlib.sha256()).hexdigest()[:16]
