"""Reading the files a user names (trim files, aircraft data, linear models) with bounded resources.

One reader for every kind: `read_regular_file` refuses what is not a regular file (a FIFO, a device such
as ``/dev/zero``, a folder, a socket) before opening it, so that nothing blocks or reads without end; it
opens the file without blocking, checks again that what it opened is a regular file, and refuses a file
larger than the limit of its kind before reading it. `parse_json` and `parse_toml` turn a parser's
failures (including a nesting too deep for the parser) into the kind's file error naming the file, and
`read_npz` reads the arrays of an ``.npz`` archive after checking every member's declared size against a
limit, before anything is inflated.
"""

from __future__ import annotations

import io
import json
import math
import os
import reprlib
import stat
import struct
import tokenize
import tomllib
import zipfile
import zlib
from collections.abc import Iterable
from typing import Any

import numpy as np

from .errors import ParameterError, ParameterTypeError, one_line

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)
"""How a file that is not a regular file is named in messages."""

_NPY_MAGIC = b"\x93NUMPY"
_ZIP_MAGIC = b"PK\x03\x04"
_NPZ_ERRORS = (
    ValueError,
    TypeError,
    KeyError,
    IndexError,
    SyntaxError,
    tokenize.TokenError,
    RecursionError,
    EOFError,
    OverflowError,
    NotImplementedError,
    RuntimeError,
    struct.error,
    zlib.error,
    zipfile.BadZipFile,
)
"""What zipfile, zlib and numpy's header parser raise for a damaged or forged archive (a forged header is
parsed by numpy's ``ast.literal_eval`` and ``tokenize``; an encrypted member raises RuntimeError)."""


class _Brief(reprlib.Repr):
    """reprlib's bounded repr, with numpy arrays by dtype and shape and numpy scalars as plain numbers."""

    def repr1(self, x: Any, level: int) -> str:
        if isinstance(x, np.ndarray):
            return f"array of dtype {x.dtype} and shape {x.shape}"
        if isinstance(x, np.generic):
            return repr(x.item())
        return super().repr1(x, level)


_SHORT = _Brief()
_SHORT.maxstring = _SHORT.maxother = 80
_SHORT.maxlist = _SHORT.maxtuple = 12
_SHORT.maxdict = 6


def brief(value: object) -> str:
    """A one-line, bounded repr of a value read from a file or given by a user (long containers elided)."""
    return " ".join(_SHORT.repr(value).split())


def size_text(size: int) -> str:
    """A byte count for messages, e.g. ``'1048576 bytes (1 MiB)'``."""
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if size >= scale:
            return f"{size} bytes ({size / scale:.3g} {unit})"
    return f"{size} bytes"


def checked_path(path: object, valid: str = "a str or a path (os.PathLike)") -> str | os.PathLike[str]:
    """``path`` if it is a str or an ``os.PathLike`` that is not empty: the one check of a file name a user gives.

    Every reader and writer of a user's file checks its path here (`read_regular_file`,
    `beaver_cas._build.atomic_writer`, the batch file's reader and writer).

    Parameters
    ----------
    path : object
        The file name as given.
    valid : str
        What a path must be, as the message says it: ``"path = 5 must be <valid>, got int"``.

    Raises
    ------
    ParameterTypeError
        ``path`` is neither a str nor an ``os.PathLike`` (or its ``__fspath__`` returns neither str nor bytes).
    ParameterError
        ``path`` is empty (an empty name is no file).
    """
    wrong = ParameterTypeError("path", path, f"path = {brief(path)} must be {valid}, got {type(path).__name__}")
    if not isinstance(path, (str, os.PathLike)):
        raise wrong
    try:
        name = os.fspath(path)
    except TypeError:
        raise wrong from None
    if not name:
        raise ParameterError("path", path, f"path = {brief(path)} is empty: give the name of a file")
    return path


def not_regular(mode: int) -> str | None:
    """What a file of st_mode ``mode`` is, if it is not a regular file."""
    if stat.S_ISREG(mode):
        return None
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def read_regular_file(path: str | os.PathLike[str], what: str, limit: int, error: type[Exception]) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them; else ``error`` naming the file.

    Parameters
    ----------
    path : the file; a symlink is followed.
    what : the kind of file with its article, as in "cannot read ``what``" (e.g. ``'a trim file'``).
    limit : the largest size accepted [bytes].
    error : the exception type raised (e.g. `TrimFileError`), with the message
        ``"<path>: cannot read <what>: <reason>"``.

    A path that is not a regular file (a FIFO, a device, a folder, a socket) is refused before it is
    opened; the file is opened without blocking and checked again, and a file above ``limit`` is
    refused before it is read (also one that grows while it is read).

    Raises
    ------
    ParameterTypeError, ParameterError
        ``path`` is neither a str nor an ``os.PathLike``, or it is empty (`checked_path`).
    """
    path = checked_path(path)

    def fail(reason: str) -> Exception:
        return error(f"{os.fspath(path)}: cannot read {what}: {reason}")

    try:
        kind = not_regular(os.stat(path).st_mode)
        if kind is not None:
            raise fail(f"it is {kind}, not a regular file")
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise fail(exc.strerror or str(exc)) from exc
    with os.fdopen(fd, "rb", buffering=0) as fh:
        try:
            st = os.fstat(fd)
            kind = not_regular(st.st_mode)
            if kind is not None:  # replaced between the check and the open
                raise fail(f"it is {kind}, not a regular file")
            if st.st_size > limit:
                raise fail(f"its {size_text(st.st_size)} exceed the limit of {size_text(limit)} for {what}")
            chunks, size = [], 0
            while size <= limit:  # the size it has, then in blocks if it grows (never a buffer of the limit)
                chunk = fh.read(min(limit + 1 - size, max(st.st_size + 1 - size, 1 << 16)))
                if not chunk:
                    break
                chunks.append(chunk)
                size += len(chunk)
        except OSError as exc:
            raise fail(exc.strerror or str(exc)) from exc
    if size > limit:
        raise fail(f"it grew beyond the limit of {size_text(limit)} for {what} while it was read")
    return b"".join(chunks)


def decode_text(data: bytes, path: str | os.PathLike[str], error: type[Exception]) -> str:
    """``data`` decoded as UTF-8, else ``error`` naming the file and the first bad byte."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{os.fspath(path)}: not a UTF-8 text file (byte {exc.start}: {exc.reason})") from exc


def parse_json(text: str, path: str | os.PathLike[str], what: str, error: type[Exception]) -> Any:
    """The JSON value of ``text``; a syntax error or a nesting too deep to parse is ``error`` naming the file."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{os.fspath(path)}: cannot read {what}: not valid JSON: {exc}") from exc
    except RecursionError as exc:
        raise error(f"{os.fspath(path)}: cannot read {what}: nested too deeply to parse") from exc


def parse_toml(text: str, path: str | os.PathLike[str], error: type[Exception]) -> dict[str, Any]:
    """The TOML document ``text``; a syntax error or a nesting too deep to parse is ``error`` naming the file."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{os.fspath(path)}: not valid TOML: {exc}") from exc
    except RecursionError as exc:
        raise error(f"{os.fspath(path)}: not valid TOML: nested too deeply to parse") from exc


def _what_it_is(data: bytes) -> str:
    """What a file that is not a zip archive holds, for the message that refuses it as an ``.npz``."""
    if not data:
        return "an empty file"
    if data.startswith(_NPY_MAGIC):
        return "a single .npy array, not an .npz archive"
    if data[:1] == b"\x80" and data[1:2] in {bytes([k]) for k in range(2, 6)}:
        return "pickled Python objects (never loaded), not an .npz archive"
    try:
        data[:4096].decode("utf-8")
    except UnicodeDecodeError:
        return "not a zip archive"
    return "a text file, not an .npz archive"


def read_npz(
    data: bytes, names: Iterable[str], expected: str, limit: int, where: str, error: type[Exception]
) -> dict[str, np.ndarray]:
    """The arrays of the ``.npz`` archive ``data``, checked before anything is inflated; else ``error``.

    Parameters
    ----------
    data : the archive's bytes (from `read_regular_file`).
    names : the arrays the archive may hold; any other member is refused before any member is read.
    expected : how the messages describe the arrays expected (e.g. ``'A, B, C, D, meta (and x, u)'``).
    limit : the largest total size of the arrays, as declared by the archive and by each array's
        header [bytes].
    where : the start of every message (the file's path and what it should be).
    error : the exception type raised.

    Only members stored or deflated, unencrypted, each an ``.npy`` array of format 1.0 or 2.0 with a
    plain (not structured, not object) dtype are read; no pickle is ever loaded.
    """
    allowed = set(names)
    if not data.startswith(_ZIP_MAGIC):
        raise error(f"{where}: {_what_it_is(data)}")
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            infos = archive.infolist()
            _check_members(infos, allowed, expected, limit, where, error)
            arrays: dict[str, np.ndarray] = {}
            budget = limit
            for info in infos:
                key = info.filename.removesuffix(".npy")
                with archive.open(info) as fh:
                    arrays[key] = _read_member(fh, key, budget, where, error)
                budget -= arrays[key].nbytes
            return arrays
    except error:
        raise
    except _NPZ_ERRORS as exc:
        raise error(f"{where}: {one_line(exc)}") from exc


def _check_members(
    infos: list[zipfile.ZipInfo], allowed: set[str], expected: str, limit: int, where: str, error: type[Exception]
) -> None:
    """Refuse unknown, repeated, encrypted or oddly compressed members and a declared total above ``limit``."""
    keys = [i.filename.removesuffix(".npy") if i.filename.endswith(".npy") else i.filename for i in infos]
    if any(not i.filename.endswith(".npy") for i in infos) or not set(keys) <= allowed:
        raise error(f"{where}: arrays {sorted(keys)}, expected {expected}")
    repeated = sorted({k for k in keys if keys.count(k) > 1})
    if repeated:
        raise error(f"{where}: the archive holds {', '.join(repeated)} more than once")
    for info in infos:
        if info.flag_bits & 0x1:
            raise error(f"{where}: {info.filename} is encrypted")
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise error(
                f"{where}: {info.filename} uses compression method {info.compress_type}; only stored or "
                "deflated members are read"
            )
    declared = sum(i.file_size for i in infos)
    if declared > limit:
        raise error(
            f"{where}: its arrays declare {size_text(declared)} in all, more than the limit of {size_text(limit)}"
        )


def _read_member(fh: Any, key: str, budget: int, where: str, error: type[Exception]) -> np.ndarray:
    """One ``.npy`` member: header checked (format, dtype, size within ``budget`` bytes), then the data read."""
    try:
        version = np.lib.format.read_magic(fh)
        readers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
        if version not in readers:
            raise error(f"{where}: {key} is an .npy array of format {version}; formats 1.0 and 2.0 are read")
        shape, fortran, dtype = readers[version](fh)
    except error:
        raise
    except _NPZ_ERRORS as exc:
        raise error(f"{where}: {key} has no readable .npy header ({one_line(exc)})") from exc
    if dtype.hasobject:
        raise error(f"{where}: {key}: Object arrays cannot be loaded (no pickle is ever read)")
    if dtype.names is not None or dtype.subdtype is not None:
        raise error(f"{where}: {key} has the structured dtype {dtype}; only plain numbers and strings are read")
    if any(n < 0 for n in shape):
        raise error(f"{where}: {key} declares the shape {shape}")
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > budget:
        raise error(
            f"{where}: {key} declares shape {shape} of {dtype} ({size_text(nbytes)}), beyond what is "
            f"left of the limit ({size_text(budget)})"
        )
    raw = fh.read(nbytes + 1)  # one byte more, to see the end (and let zipfile check the CRC)
    if len(raw) != nbytes:
        raise error(f"{where}: {key} holds {len(raw)} bytes of data where its header declares {nbytes}")
    return np.frombuffer(raw, dtype=dtype).reshape(shape, order="F" if fortran else "C").copy()
