"""Low-level helpers: atomic file writes, and C libraries compiled from CasADi Functions, cached on disk.

`build_library` generates C for a list of Functions, compiles it once into the cache folder
(`cache_dir`) and returns the shared library; `load_external` also loads it with
``casadi.external``. A cached library carries the SHA-256 of its bytes after its ELF data (the
loader ignores trailing bytes) and is checked before every use: a truncated or overwritten file
is rebuilt, never loaded (loading a truncated library kills the process with SIGBUS).

`atomic_writer` opens a file that replaces its target when its block ends (content written piece
by piece); `write_atomically` writes bytes given at once through it.

This module imports nothing of the model, trim or simulation, so every one of them may use it.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import secrets
import shutil
import stat
import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import BinaryIO

import casadi as ca

from ._files import checked_path
from .errors import CodegenError, one_line

_DIGEST_TAG = b"\0beaver_cas-sha256:"
"""What precedes the 32-byte SHA-256 appended to a cached library."""


@contextlib.contextmanager
def atomic_writer(path: str | os.PathLike[str], what: str = "file", mode: int = 0o666) -> Iterator[BinaryIO]:
    """A new file in ``path``'s folder, open for writing, that replaces ``path`` when the block ends.

    Readers see the old file or the new one, never a part: the bytes go to a temporary file in the
    target's folder, which is flushed to disk and renamed over the target when the block ends. A
    symlink is written through (its target is replaced; the link stays); an existing file keeps its
    permission bits, a new one gets ``mode`` less the umask. On any error in the block or in the
    write, or an interrupt, the temporary file is removed and the target is left as it was.

    Raises
    ------
    ParameterTypeError, ParameterError
        ``path`` is not a str or ``os.PathLike``, or it is empty (`beaver_cas._files.checked_path`).
    OSError
        The folder is missing or not writable, the target is a folder, or an OSError in the block;
        the message names ``what`` and the path the caller gave (not the temporary file).
    """
    target = Path(os.path.realpath(checked_path(path)))
    try:
        keep: int | None = stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        keep = None
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write the {what}: {exc.strerror}", str(path)) from exc
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write the {what}: {exc.strerror}", str(path)) from exc
    try:
        with os.fdopen(fd, "wb") as sink:
            yield sink
            sink.flush()
            os.fsync(sink.fileno())
        if keep is not None:
            os.chmod(tmp, keep)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, f"cannot write the {what}: {exc.strerror or one_line(exc)}", str(path)) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomically(path: str | Path, data: bytes, what: str = "file", mode: int = 0o666) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never a part.

    As `atomic_writer`: a temporary file in the target's folder, flushed to disk and renamed over
    the target; a symlink is written through, an existing file keeps its permission bits, a new one
    gets ``mode`` less the umask; on any failure the temporary file is removed.

    Raises
    ------
    ParameterTypeError, ParameterError
        ``path`` is not a str or ``os.PathLike``, or it is empty.
    OSError
        The folder is missing or not writable, or the target is a folder; the message names
        ``what`` and the path the caller gave (not the temporary file).
    """
    with atomic_writer(path, what, mode) as sink:
        sink.write(data)


def find_compiler() -> str | None:
    """Path of the C compiler for the generated code (``$CC`` if set, else ``gcc``), or None if there is none."""
    return _which(os.environ.get("CC", "gcc"))


@functools.lru_cache(maxsize=8)
def _which(name: str) -> str | None:
    return shutil.which(name)


def compile_library(source_dir: str | Path, library: str | Path) -> Path:
    """Compile ``beaver.c`` in ``source_dir`` into the shared library ``library`` with ``gcc -O2 -shared -fPIC``.

    The compiler is ``$CC`` if set, else ``gcc``. Raises `CodegenError` if it is missing or fails.
    """
    compiler = find_compiler()
    if compiler is None:
        raise CodegenError("no C compiler: set CC or install gcc to build the compiled model")
    library = Path(library)
    cmd = [compiler, "-O2", "-shared", "-fPIC", str(Path(source_dir) / "beaver.c"), "-o", str(library), "-lm"]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise CodegenError(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
    return library


def cache_dir() -> Path:
    """Where compiled models are kept.

    ``$BEAVER_CAS_CACHE``, else ``$XDG_CACHE_HOME/beaver_cas``, else ``~/.cache/beaver_cas``.
    """
    if "BEAVER_CAS_CACHE" in os.environ:
        return Path(os.environ["BEAVER_CAS_CACHE"])
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "beaver_cas"


def _intact(library: Path) -> bool:
    """True if ``library`` ends with the SHA-256 of the bytes before it (as `build_library` writes it)."""
    try:
        data = library.read_bytes()
    except OSError:
        return False
    n = len(_DIGEST_TAG) + 32
    body, tag, digest = data[:-n], data[-n:-32], data[-32:]
    return len(data) > n and tag == _DIGEST_TAG and hashlib.sha256(body).digest() == digest


def build_library(functions: Sequence[ca.Function], stem: str) -> Path:
    """Generate C for ``functions``, compile it once into the cache folder, return the library.

    The library is keyed by a hash of the generated source and the CasADi version, so the same
    graph is compiled once per machine. Each build happens in its own temporary folder and is
    renamed into place, so processes or threads building the same library at once each get a
    complete file. A cached file that is not intact (truncated, overwritten) is rebuilt.

    Parameters
    ----------
    functions : the CasADi Functions compiled. stem : the library's name, ``lib<stem>_<hash>.so``.
    """
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        cg = ca.CodeGenerator("beaver.c", {"with_header": True})
        for fn in functions:
            cg.add(fn)
        cg.generate(tmp + os.sep)
        source = (Path(tmp) / "beaver.c").read_bytes()
        key = hashlib.sha256(source + ca.__version__.encode()).hexdigest()[:16]  # type: ignore[attr-defined]
        library = folder / f"lib{stem}_{key}.so"
        if not _intact(library):
            body = compile_library(tmp, Path(tmp) / library.name).read_bytes()
            digest = hashlib.sha256(body).digest()
            write_atomically(library, body + _DIGEST_TAG + digest, "compiled library", 0o777)
    return library


def load_external(
    names: Sequence[str], functions: Sequence[ca.Function], stem: str
) -> tuple[dict[str, ca.Function], Path]:
    """Build ``functions`` (`build_library`) and load ``names`` from the library with ``casadi.external``.

    If loading fails (a library that passes the integrity check but not the loader), the file is
    deleted and built once more; a second failure raises `CodegenError`.

    Returns
    -------
    dict, Path
        The loaded Functions by name, and the library they come from.
    """
    library = build_library(functions, stem)
    try:
        return {name: ca.external(name, str(library)) for name in names}, library
    except RuntimeError:
        library.unlink(missing_ok=True)
    library = build_library(functions, stem)
    try:
        return {name: ca.external(name, str(library)) for name in names}, library
    except RuntimeError as exc:
        raise CodegenError(f"cannot load {', '.join(names)} from the freshly built {library}: {exc}") from exc
