"""Output folders and atomic file writes, shared by every command that writes.

* :func:`check_out_dir` checks an output folder before any work starts, without
  creating anything: an existing file in its place, a parent that is a file, or a
  location that cannot be written (a read-only file system) is an
  :class:`~agclab.errors.OutputError` naming the path and the reason.
* :func:`make_out_dir` creates it (``mkdir -p``), with the same errors.
* :func:`atomic_write_text`, :func:`atomic_write_bytes`, :func:`atomic_file` and
  :func:`atomic_path` write a result file under a temporary name in the same folder
  (``.NAME.PID.tmp``), ``fsync`` it and rename it over the real name with
  ``os.replace``.  The rename is atomic, so a reader, a crash or a ``kill -9`` sees the
  old file or the new one, never a half-written file.  A write that fails (a full disk,
  a file-size limit) deletes its temporary file and raises an :class:`OutputError`.
* :func:`read_bytes_limited` reads an input file after checking that it is a regular
  file of a sensible size (a huge or sparse file is refused before it is read).
"""

from __future__ import annotations

import errno
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .errors import AgclabError, OutputError

__all__ = ["check_out_dir", "make_out_dir", "atomic_write_text", "atomic_write_bytes", "atomic_file",
           "atomic_path", "temp_name", "read_bytes_limited", "write_error"]


def _reason(e: OSError) -> str:
    if e.errno == errno.ENOSPC:
        return "no space left on the device"
    if e.errno == errno.EFBIG:
        return "file too large (a file-size limit)"
    return e.strerror or type(e).__name__


def write_error(path, e: OSError, option: str | None = None) -> OutputError:
    """The :class:`OutputError` of a failed write of ``path``."""
    where = f"{option} " if option else ""
    hint = ("free some space or write elsewhere" if e.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)
            else "choose another output folder")
    return OutputError(f"{where}{path}: cannot write ({_reason(e)}); {hint}")


def check_out_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """Check that ``path`` can be used as an output folder; create nothing.

    The folder may exist (then it must be a folder and writable) or not (then its
    nearest existing ancestor must be a writable folder).  Writability is tested by
    creating and deleting a small probe file, which also catches read-only file systems.

    Raises
    ------
    OutputError
    """
    p = Path(path)
    if str(path).strip() == "":
        raise OutputError(f"{option}: an empty path; give a folder")
    if p.exists() and not p.is_dir():
        raise OutputError(f"{option} {p}: is an existing file, not a folder; give a folder path")
    probe_in = p
    while not probe_in.exists():
        parent = probe_in.parent
        if parent == probe_in:
            break
        probe_in = parent
    if probe_in.exists() and not probe_in.is_dir():
        raise OutputError(f"{option} {p}: cannot create the folder: {probe_in} is a file")
    try:
        probe = probe_in / f".agclab-probe.{os.getpid()}.tmp"
        with open(probe, "wb") as fh:
            fh.write(b"0")
        probe.unlink()
    except OSError as e:
        verb = "write in the folder" if probe_in == p else f"create the folder in {probe_in}"
        raise OutputError(f"{option} {p}: cannot {verb} ({_reason(e)}); choose another folder") from None
    return p


def make_out_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """Create the output folder ``path`` (and its parents); :class:`OutputError` if not possible."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{option} {p}: is an existing file, not a folder; give a folder path")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{option} {p}: cannot create the folder ({_reason(e)}); choose another folder") \
            from None
    return p


def temp_name(path: Path) -> Path:
    """The temporary name a write of ``path`` uses: ``.NAME.PID.tmp`` beside it."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


def _fsync_path(path: Path) -> None:
    """fsync the file or folder ``path``; an :class:`OSError` is ignored (directories
    cannot be fsynced everywhere; a writer may have written nothing)."""
    try:
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def _discard(tmp: Path) -> None:
    try:
        tmp.unlink()
    except OSError:
        pass


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write; on success it is renamed to ``path``.

    For writers that take a file name (``Figure.savefig(tmp, format="png")``).  On an
    exception the temporary file is deleted; an :class:`OSError` becomes an
    :class:`OutputError`.
    """
    path = Path(path)
    tmp = temp_name(path)
    try:
        yield tmp
        _fsync_path(tmp)  # the writer may have written nothing (then replace fails below)
        os.replace(tmp, path)
    except OSError as e:
        _discard(tmp)
        raise write_error(path, e) from None
    except BaseException:
        _discard(tmp)
        raise
    _fsync_path(path.parent)


@contextmanager
def atomic_file(path: str | os.PathLike, mode: str = "w", **kw) -> Iterator:
    """Yield an open file; on success it is flushed, fsynced and renamed to ``path``.

    ``mode`` is ``"w"`` or ``"wb"``; ``kw`` go to :func:`open` (``newline=""``,
    ``encoding``).  On an exception nothing is left behind and ``path`` is unchanged.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_file: mode {mode!r}; use 'w' or 'wb'")
    if mode == "w":
        kw.setdefault("encoding", "utf-8")
    with atomic_path(path) as tmp:
        with open(tmp, mode, **kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see the module docstring)."""
    with atomic_file(path, "w", encoding=encoding) as fh:
        fh.write(text)
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_file(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def read_bytes_limited(path: str | os.PathLike, what: str, max_bytes: int,
                       error: type[AgclabError] = AgclabError) -> bytes:
    """The bytes of a regular file of at most ``max_bytes``, else ``error`` naming why.

    A folder, a missing file, a device or a file larger than ``max_bytes`` (a sparse
    terabyte is refused by its size, before anything is read) gets a one-line error.
    """
    p = Path(path)
    try:
        st = p.stat()
    except OSError as e:
        raise error(f"{p}: cannot read {what} ({e.strerror})") from None
    import stat as _stat

    if _stat.S_ISDIR(st.st_mode):
        raise error(f"{p}: is a folder, not a file; give the {what} file")
    if not _stat.S_ISREG(st.st_mode):
        raise error(f"{p}: not a regular file; give the {what} file")
    if st.st_size > max_bytes:
        from ._resources import fmt_bytes

        raise error(f"{p}: {fmt_bytes(st.st_size)}, larger than any {what} agclab reads "
                    f"({fmt_bytes(max_bytes)} at most)")
    try:
        with open(p, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as e:
        raise error(f"{p}: cannot read {what} ({e.strerror})") from None
    if len(data) > max_bytes:  # grew while being read
        raise error(f"{p}: larger than any {what} agclab reads")
    return data
