"""The output folder of ``symhop codegen``: built whole, and never the user's files clobbered.

An export is written into a temporary sibling of ``out`` and renamed into place
(:func:`symhop.io.staged_directory`), so an interrupted or failed export leaves the
previous folder as it was.  The folder records what the export owns in
:data:`MANIFEST`: the generated files and the build products of its Makefile (objects,
the example binary).  The rules:

* ``out`` missing or empty: written.
* ``out`` holds a manifest (an earlier export): the files it lists are removed or
  replaced; every other file in the folder (the user's) is kept.  Sources and objects
  of another controller are thus never left mixed with the new ones.
* ``out`` non-empty without a manifest: refused (:class:`FolderNotOwnedError`) unless
  ``force``; then the export's own files replace same-named ones and nothing else in
  the folder is touched.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import Iterable, Iterator

from ..io import read_text_bounded, staged_directory, write_text

#: The file in which an export lists the files it owns.
MANIFEST = ".symhop-manifest"
#: the largest manifest read (an export's lists ~40 names)
MAX_MANIFEST_BYTES = 2**20
_HEADER = ("# Written by `symhop codegen`: the files of this folder the next export "
           "removes or replaces.\n# Every other file here is kept.\n")


class FolderNotOwnedError(FileExistsError):
    """``out`` is not empty and no earlier export wrote it (no :data:`MANIFEST`)."""


def owned_files(folder: Path) -> set[str] | None:
    """The names ``folder``'s manifest lists, or ``None`` if it has none."""
    manifest = folder / MANIFEST
    if not os.path.lexists(manifest):
        return None
    # bounded and non-blocking: a FIFO or a device named like the manifest is refused
    lines = read_text_bounded(manifest, "codegen manifest", MAX_MANIFEST_BYTES).splitlines()
    return {ln.strip() for ln in lines if ln.strip() and not ln.startswith("#")} | {MANIFEST}


def check_folder(out: Path, force: bool) -> None:
    """Raise before any work if ``out`` may not be exported into (module docstring)."""
    if out.exists() and not out.is_dir():
        raise NotADirectoryError(f"--out {out} is a file, not a folder")
    if out.is_dir() and any(out.iterdir()) and owned_files(out) is None and not force:
        raise FolderNotOwnedError(
            f"--out {out} is not empty and was not written by symhop codegen (no "
            f"{MANIFEST}); choose a new or empty folder, or pass --force to write the "
            "export's files into it (other files are kept)")


@contextlib.contextmanager
def export_folder(out: str | os.PathLike[str], force: bool = False) -> Iterator[Path]:
    """A staging folder for an export into ``out``; see the module docstring.

    The caller writes the export into the yielded folder and then calls
    :func:`write_manifest` on it; on leaving the block the user's files of the old
    ``out`` are copied in and the staging folder replaces ``out``.
    """
    target = Path(out)
    check_folder(target, force)
    with staged_directory(target, overwrite=True) as stage:
        yield stage
        if target.is_dir():
            owned = owned_files(target) or set()
            for entry in target.iterdir():
                if entry.name in owned or (stage / entry.name).exists():
                    continue  # the old export's file, or replaced by the new one
                if entry.is_dir() and not entry.is_symlink():
                    shutil.copytree(entry, stage / entry.name, symlinks=True)
                else:
                    shutil.copy2(entry, stage / entry.name, follow_symlinks=False)


def write_manifest(stage: Path, names: Iterable[str]) -> Path:
    """List ``names`` (files of the export and the products of its Makefile)."""
    return write_text(stage / MANIFEST, _HEADER + "".join(f"{n}\n" for n in sorted(set(names))))
