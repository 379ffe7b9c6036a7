"""The build cache of software in the loop: private to the user, keyed by all the build
depends on, every library checked before it is loaded.

The cache is :func:`cache_dir` (``$SURROGATE_SIL_CACHE``, else
``$XDG_CACHE_HOME/surrogate/sil``, else ``~/.cache/surrogate/sil``), created
with mode 0700; it, and each entry under it, must belong to the user and be
writable by no one else (:func:`check_private_dir`), or it is refused: a
library placed there by another account would run in this process. An entry
is named by :func:`build_key`, the digest of the C source and header, the
compiler's path, its resolved path and its ``--version`` output, and the
flags. Beside the library, a record (:func:`record_path`, a small JSON) holds
the digests of the source, the header and the library; :func:`entry_is_sound`
re-checks them, and that every file is a regular file of the user's that no
one else can write, before the entry is used. An entry that fails is built
again; a failed build leaves nothing.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import stat
import subprocess
import tempfile
from pathlib import Path

from surrogate._compiler import find_compiler
from surrogate.errors import InputError

__all__ = ["CACHE_ENV", "find_compiler", "cache_dir", "check_private_dir", "open_cache",
           "compiler_identity", "build_key", "record_path", "make_record", "entry_is_sound",
           "sha256_bytes", "new_build_dir"]

log = logging.getLogger(__name__)

CACHE_ENV = "SURROGATE_SIL_CACHE"
"""Environment variable naming the cache directory in place of the default."""

_FIX = f"set {CACHE_ENV} to a directory of your own"
_VERSIONS: dict = {}


def cache_dir() -> Path:
    """The cache directory: ``$SURROGATE_SIL_CACHE``, else ``$XDG_CACHE_HOME/surrogate/sil``,
    else ``~/.cache/surrogate/sil``.

    Examples
    --------
    >>> import os
    >>> from unittest import mock
    >>> with mock.patch.dict(os.environ, {CACHE_ENV: "/home/me/sil"}):
    ...     cache_dir().as_posix()
    '/home/me/sil'
    """
    own = os.environ.get(CACHE_ENV, "").strip()
    if own:
        return Path(own).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "surrogate" / "sil"


def _uid() -> int | None:
    return os.getuid() if hasattr(os, "getuid") else None


def check_private_dir(path: Path) -> None:
    """Refuse ``path`` unless it is a directory of the user's that no one else can write.

    Raises
    ------
    InputError
        Not a directory, another user's, or writable by group or others.
    """
    try:
        st = os.stat(path)
    except OSError as exc:
        raise InputError(f"SIL cache directory {str(path)!r} cannot be read "
                         f"({exc.strerror or exc}); {_FIX}") from None
    if not stat.S_ISDIR(st.st_mode):
        raise InputError(f"SIL cache {str(path)!r} is not a directory; remove it or {_FIX}")
    uid = _uid()
    if uid is not None and st.st_uid != uid:
        raise InputError(f"SIL cache directory {str(path)!r} belongs to user id {st.st_uid}, "
                         f"not to you ({uid}): a library there could be planted by another "
                         f"user; {_FIX}")
    if st.st_mode & 0o022:
        raise InputError(f"SIL cache directory {str(path)!r} is writable by group or others "
                         f"(mode {stat.S_IMODE(st.st_mode):04o}): a library there could be "
                         f"planted by another user; run chmod go-w {str(path)!r} or {_FIX}")


def open_cache(root=None) -> Path:
    """The cache directory, created with mode 0700 if missing, and checked
    (:func:`check_private_dir`)."""
    root = Path(root) if root is not None else cache_dir()
    if not root.exists():
        try:
            root.parent.mkdir(parents=True, exist_ok=True)
            root.mkdir(mode=0o700)
            os.chmod(root, 0o700)
        except FileExistsError:
            pass  # made by a concurrent build: checked below like any other
        except OSError as exc:
            raise InputError(f"SIL cache directory {str(root)!r} cannot be created "
                             f"({exc.strerror or exc}); {_FIX}") from None
    check_private_dir(root)
    return root


def compiler_identity(compiler: str) -> dict:
    """The compiler's path, resolved path, and ``--version`` exit code and output.

    Raises
    ------
    InputError
        When the compiler cannot be run at all.
    """
    real = os.path.realpath(compiler)
    try:
        st = os.stat(real)
    except OSError as exc:
        raise InputError(f"C compiler {compiler!r} cannot be read ({exc.strerror or exc}); "
                         "set CC to a working C compiler") from None
    memo = (compiler, real, st.st_mtime_ns, st.st_size)
    if memo not in _VERSIONS:
        try:
            proc = subprocess.run([compiler, "--version"], capture_output=True, text=True,
                                  timeout=60, errors="replace")
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise InputError(f"C compiler {compiler!r} cannot be run ({exc}); set CC to a "
                             "working C compiler") from None
        _VERSIONS[memo] = {"compiler": compiler, "resolved": real,
                           "version_exit_code": proc.returncode,
                           "version": (proc.stdout + proc.stderr).strip()}
    return dict(_VERSIONS[memo])


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def build_key(header: str, source: str, compiler: dict, flags) -> str:
    """The entry's name: the digest of the header, the source, the compiler's identity
    (:func:`compiler_identity`) and the flags."""
    blob = json.dumps({"header": header, "source": source, "compiler": compiler,
                       "flags": list(flags)}, sort_keys=True)
    return sha256_bytes(blob.encode())


def record_path(library: Path) -> Path:
    """The record beside a library: the same name with suffix ``.json``."""
    return Path(library).with_suffix(".json")


def make_record(key: str, header: str, source: str, library_bytes: bytes, compiler: dict,
                flags) -> dict:
    """The record written beside a library that was built."""
    return {"key": key, "source_sha256": sha256_bytes(source.encode()),
            "header_sha256": sha256_bytes(header.encode()),
            "library_sha256": sha256_bytes(library_bytes),
            "compiler": compiler, "flags": list(flags)}


def _private_file(path: Path) -> str | None:
    """Why ``path`` is not a regular file of the user's that no one else can write (None:
    it is)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return "missing"
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    uid = _uid()
    if not stat.S_ISREG(st.st_mode):
        return "not a regular file"
    if uid is not None and st.st_uid != uid:
        return f"owned by user id {st.st_uid}"
    if st.st_mode & 0o022:
        return f"writable by group or others (mode {stat.S_IMODE(st.st_mode):04o})"
    return None


def entry_is_sound(library: Path, header_path: Path, key: str, header: str,
                   source: str) -> bool:
    """Whether the cached library may be loaded: it, its header and its record are the
    user's own and unwritable by others, and the record's digests are those of this
    source and header and of the library file."""
    record = record_path(library)
    for p in (library, header_path, record):
        why = _private_file(p)
        if why is not None:
            if why != "missing" or p != library:
                log.info("SIL cache: %s is %s; building the library again", p, why)
            return False
    want = {"key": key, "source_sha256": sha256_bytes(source.encode()),
            "header_sha256": sha256_bytes(header.encode())}
    try:
        rec = json.loads(record.read_text())
        sound = (isinstance(rec, dict) and all(rec.get(k) == v for k, v in want.items())
                 and rec.get("library_sha256") == sha256_bytes(library.read_bytes())
                 and sha256_bytes(header_path.read_bytes()) == want["header_sha256"])
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        sound = False
    if not sound:
        log.info("SIL cache: the record of %s does not match it; building the library again",
                 library)
        return False
    return True


def new_build_dir(root: Path) -> Path:
    """A fresh private directory under ``root`` to build in (renamed into place, or
    removed)."""
    return Path(tempfile.mkdtemp(prefix=".build-", dir=root))
