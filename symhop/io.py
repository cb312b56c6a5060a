"""Atomic file output: the one writer every layer uses (core layer: imports nothing of symhop).

A file is written to a temporary sibling and renamed into place (``os.replace``), so a
reader never sees a half-written file and an error leaves the previous file intact.
A folder is built the same way (:func:`staged_directory`): in a temporary sibling that
is renamed onto the target only when everything in it was written.

Permissions: ``tempfile`` creates private files (``0600``) and folders (``0700``); the
files written here get the mode an ordinary ``open(path, "w")`` would give,
``0666 & ~umask`` (folders ``0777 & ~umask``), so a generated report or C folder is
readable by whoever could read one written by hand.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path
from typing import IO, Iterator, Sequence

from . import interrupt

__all__ = ["MAX_INPUT_BYTES", "InputFileError", "atomic_path", "atomic_paths",
           "check_output", "check_output_folder", "open_atomic", "read_bounded",
           "read_text_bounded", "staged_directory", "umask", "write_bytes", "write_text"]

_PREFIX = ".tmp-"
#: the temporary files of the atomic writes under way: a writer that writes into one (a
#: trajectory saved into the temporary of a command's outputs) has written no output yet
_staging: set[Path] = set()


def umask() -> int:
    """The process's file-mode creation mask (read without changing it where possible)."""
    try:
        with open("/proc/self/status") as fh:  # Linux: no window in which the mask is 0
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _default_mode(directory: bool = False) -> int:
    return (0o777 if directory else 0o666) & ~umask()


def _named(exc: OSError, message: str) -> OSError:
    """``exc``'s class and errno with ``message`` as its whole text."""
    out = type(exc)(message)
    out.errno = exc.errno
    return out


def _make_parent(target: Path) -> None:
    """Create ``target``'s parent folder; errors name ``target`` and what is in the way.

    ``mkdir(parents=True)`` reports a file where a folder should be as "File exists",
    which reads as if the output itself existed.
    """
    for folder in (target.parent, *target.parent.parents):
        if folder.exists():
            if not folder.is_dir():
                raise _named(NotADirectoryError(),
                             f"cannot write {target}: {folder} is a file, not a folder")
            break
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _named(exc, f"cannot create the folder {target.parent} for {target}: "
                          f"{exc.strerror}") from None


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary path next to ``path``, renamed onto it when the block succeeds.

    For writers that want a file name (``fig.savefig(tmp)``, ``np.savez(tmp)``).  The
    parent folder is created.  On an exception the temporary file is removed and
    ``path`` keeps its previous content.
    """
    with atomic_paths([path]) as (tmp,):
        yield tmp


@contextlib.contextmanager
def atomic_paths(paths: Sequence[str | os.PathLike[str]]) -> Iterator[tuple[Path, ...]]:
    """Temporary paths next to each of ``paths``, all renamed into place when the block
    succeeds: one failed or interrupted output leaves every one of them as it was.

    A path that is a symbolic link is followed (the file it points to is replaced, the
    link kept).  Before the first rename a recorded Ctrl-C (:func:`symhop.interrupt.check`)
    raises, so an interrupted command replaces nothing.
    """
    targets = [_followed(Path(p)) for p in paths]
    tmps: list[Path] = []
    try:
        for target in targets:
            _make_parent(target)
            try:
                fd, name = tempfile.mkstemp(dir=target.parent, prefix=_PREFIX,
                                            suffix=target.suffix)
            except OSError as exc:  # else the message names the temporary file
                raise _named(exc, f"cannot write {target}: {exc.strerror}") from None
            os.close(fd)
            tmps.append(Path(name))
            _staging.add(tmps[-1])
        try:
            yield tuple(tmps)
        except OSError as exc:  # the writer's error names the temporary file: the user's
            text = str(exc)
            for tmp, given in zip(tmps, paths):
                text = text.replace(str(tmp), os.fspath(given)).replace(tmp.name,
                                                                        os.fspath(given))
            if text == str(exc):
                raise
            raise _named(exc, text) from None
        for tmp in tmps:
            os.chmod(tmp, _default_mode())
        interrupt.check()
        for tmp, target, given in zip(tmps, targets, paths):
            os.replace(tmp, target)
            if target not in _staging and not any(part.startswith(_PREFIX)
                                                  for part in target.parent.parts):
                interrupt.wrote(given)  # an output, not a file of a folder being built
    finally:
        for tmp in tmps:
            _staging.discard(tmp)
            if tmp.exists():
                tmp.unlink()


def _followed(target: Path) -> Path:
    """``target``, or the path its symbolic link points to (a link is never replaced)."""
    return Path(os.path.realpath(target)) if target.is_symlink() else target


@contextlib.contextmanager
def open_atomic(path: str | os.PathLike[str], mode: str = "w") -> Iterator[IO]:
    """``open(path, mode)`` into a temporary sibling, renamed onto ``path`` on success.

    ``mode`` is ``"w"`` (text) or ``"wb"`` (binary).
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    with atomic_path(path) as tmp, open(tmp, mode) as fh:
        yield fh


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically; returns ``path`` as a :class:`~pathlib.Path`."""
    with open_atomic(path, "w") as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path`` as a :class:`~pathlib.Path`."""
    with open_atomic(path, "wb") as fh:
        fh.write(data)
    return Path(path)


@contextlib.contextmanager
def staged_directory(path: str | os.PathLike[str], *, overwrite: bool = False
                     ) -> Iterator[Path]:
    """Build a folder in a temporary sibling; rename it onto ``path`` when the block succeeds.

    Parameters
    ----------
    path : path-like
        The folder to create (or, with ``overwrite``, to replace as a whole).
    overwrite : bool
        If ``False`` an existing ``path`` raises :class:`FileExistsError` before anything is
        written.  If ``True`` the old folder is renamed aside, the new one renamed into
        place, then the old one deleted; should the second rename fail, the old folder is
        put back.  (Two renames: a reader may briefly find no folder, never a mixed one.)

    Yields
    ------
    Path
        The staging folder to write into.  On an exception it is deleted and ``path`` is
        left as it was.
    """
    given = Path(path)
    target = _followed(given)  # a link to a folder: the folder is rebuilt, the link kept
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(f"{given} exists and is not a folder")
    if target.exists() and not overwrite:
        raise FileExistsError(f"{given} already exists")
    _make_parent(target)
    try:
        stage = Path(tempfile.mkdtemp(dir=target.parent, prefix=_PREFIX + target.name + "-"))
    except OSError as exc:
        raise _named(exc, f"cannot create {target}: {exc.strerror}") from None
    try:
        yield stage
        os.chmod(stage, _default_mode(directory=True))
        interrupt.check()  # an interrupted command replaces nothing
        if target.exists():
            if not overwrite:
                raise FileExistsError(f"{given} appeared while it was being built")
            old = Path(tempfile.mkdtemp(dir=target.parent, prefix=_PREFIX + "old-"))
            os.rmdir(old)  # reserve a fresh name, then move the old folder there
            os.replace(target, old)
            try:
                os.replace(stage, target)
            except BaseException:
                os.replace(old, target)
                raise
            interrupt.wrote(given)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage, target)
            interrupt.wrote(given)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)


# -- validate, then write ----------------------------------------------------------------

def _probe(folder: Path, what: str) -> None:
    """Raise ``OSError`` naming ``what`` unless a file can be created in ``folder`` (a
    private temporary file, removed at once: the one test that also holds for root, a
    read-only mount and an ACL)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=_PREFIX + "probe-")
    except OSError as exc:
        raise _named(exc, f"{what}: cannot write in {folder}: "
                          f"{exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(name)


def _writable_ancestor(target: Path, what: str) -> None:
    """The nearest existing folder above ``target`` is a folder and can be written to
    (the missing ones between are created when the output is written)."""
    for folder in (target.parent, *target.parent.parents):
        if folder.exists():
            if not folder.is_dir():
                raise NotADirectoryError(f"{what}: {folder} is a file, not a folder")
            _probe(folder, what)
            return


def check_output(path: str | os.PathLike[str], option: str) -> Path:
    """Raise ``OSError`` (one line naming ``option`` and ``path``) unless the file
    ``path`` can be written; called for every output before any work is done.

    Accepted: a new file in a folder that exists or can be created, an existing regular
    file (or a link to one), which is then replaced.  Nothing is left behind.
    """
    given = Path(path)
    what = f"{option} {given}"
    target = _followed(given)
    if target.is_dir():
        raise IsADirectoryError(f"{what} is a folder; give a file name")
    if target.exists() and not target.is_file():
        raise OSError(errno.EINVAL, f"{what} is not a regular file")
    _writable_ancestor(target, what)
    return given


def check_output_folder(path: str | os.PathLike[str], option: str) -> Path:
    """Like :func:`check_output` for an output folder (built beside it and renamed):
    ``path`` is a folder, a link to one, or missing, and its parent can be written;
    errors name ``option``."""
    given = Path(path)
    what = f"{option} {given}"
    target = _followed(given)
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(f"{what} is a file, not a folder")
    _writable_ancestor(target, what)
    return given


# -- bounded input -------------------------------------------------------------------------

#: the largest input file read (models, certificates, parameters, trajectories)
MAX_INPUT_BYTES = 256 * 2**20


class InputFileError(OSError):
    """An input file cannot be read: missing, not a regular file, or too large.  Its
    text is the one-line message alone (``OSError`` would prefix ``[Errno N]``)."""

    def __init__(self, code: int | None, message: str) -> None:
        super().__init__(message)
        self.errno = code

    def __str__(self) -> str:
        return str(self.args[0])


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def read_bounded(path: str | os.PathLike[str], what: str = "file",
                 max_bytes: int = MAX_INPUT_BYTES, follow: bool = True) -> bytes:
    """The bytes of ``path``, if it is a regular file (or, with ``follow``, a link to
    one) of at most ``max_bytes``; otherwise :class:`InputFileError` with one line
    naming ``what`` and ``path`` and saying what it is.

    The file is opened without blocking (a FIFO would wait for a writer forever) and
    checked on the open descriptor (nothing can be swapped in between); a device such
    as ``/dev/zero`` is refused, not read until memory runs out.  The SOS cache reads
    its entries with it (``follow=False``).
    """
    name = f"{what} {os.fspath(path)}"
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)
    if not follow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise InputFileError(errno.ENOENT, f"{name} does not exist") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP and not follow:
            raise InputFileError(exc.errno, f"{name} is a symbolic link, not followed"
                                 ) from None
        raise InputFileError(exc.errno, f"cannot read {name}: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError(errno.EINVAL, f"{name} is {_kind(info.st_mode)}, not a file")
        limit = f"larger than {max_bytes / 2**20:g} MiB, the most symhop reads"
        if info.st_size > max_bytes:
            raise InputFileError(errno.EFBIG, f"{name} is {limit} "
                                              f"({info.st_size / 2**20:.0f} MiB)")
        chunks: list[bytes] = []
        size = 0
        while size <= max_bytes:  # the file may have grown since fstat
            try:
                chunk = os.read(fd, 1 << 20)
            except OSError as exc:
                raise InputFileError(exc.errno, f"cannot read {name}: "
                                                f"{exc.strerror or exc}") from None
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)
            size += len(chunk)
        raise InputFileError(errno.EFBIG, f"{name} is {limit}")
    finally:
        os.close(fd)


def read_text_bounded(path: str | os.PathLike[str], what: str = "file",
                      max_bytes: int = MAX_INPUT_BYTES) -> str:
    """:func:`read_bounded` of ``path`` (``what``, ``max_bytes``: the same) decoded as
    UTF-8; an undecodable file is an :class:`InputFileError` naming it."""
    data = read_bounded(path, what, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(errno.EINVAL, f"cannot read {what} {os.fspath(path)}: not "
                                           f"UTF-8 text (byte {exc.start})") from None
