"""The trial store: finished trials in an SQLite file, one committed row each.

The runner writes every trial the moment it finishes, in its own
transaction, in WAL mode; a campaign killed at any instant (even by
SIGKILL) leaves a valid store holding every trial finished before the kill,
and the next run skips them. ``synchronous=NORMAL``: a power cut may lose
the last few trials, never the file.
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from pathlib import Path

from surrogate.errors import InputError

__all__ = ["TrialStore", "SCHEMA_VERSION"]

SCHEMA_VERSION = 1

_SCHEMA = """
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY,        -- surrogate.doe.keys.trial_key
    trial TEXT NOT NULL,         -- JSON of the factors
    row TEXT NOT NULL,           -- JSON of the dataset row
    status TEXT NOT NULL,
    message TEXT NOT NULL,
    elapsed_s REAL NOT NULL,     -- wall time of the trial on its worker
    worker TEXT NOT NULL,        -- host:pid (local pool) or the Dask worker address
    finished_utc TEXT NOT NULL
)
"""


def _utc_now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


class TrialStore:
    """Finished trials of campaigns, keyed by trial key.

    Parameters
    ----------
    path : str or Path
        The SQLite file (created if missing).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with TrialStore(pathlib.Path(tmp) / "s.sqlite") as store:
    ...         store.put("k1", {"ho_m": 0.02}, {"status": "ok", "message": ""}, 0.1, "w")
    ...         store.rows(["k1", "k2"])
    {'k1': {'status': 'ok', 'message': ''}}
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self._db = sqlite3.connect(str(self.path), timeout=60.0, isolation_level=None)
            version = self._db.execute("PRAGMA user_version").fetchone()[0]
            tables = {r[0] for r in self._db.execute(
                "SELECT name FROM sqlite_master WHERE type='table'")}
        except sqlite3.DatabaseError as exc:
            raise InputError(
                f"trial store {str(self.path)!r} cannot be opened ({exc}); pass another --store"
            ) from None
        if (tables and "trials" not in tables) or version not in (0, SCHEMA_VERSION):
            self._db.close()
            raise InputError(
                f"{self.path} is not a trial store of this version (schema {version}); "
                f"pass another --store"
            )
        try:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.execute(_SCHEMA)
            self._db.execute(f"PRAGMA user_version={SCHEMA_VERSION}")
        except sqlite3.OperationalError as exc:
            self._db.close()
            raise InputError(
                f"trial store {str(self.path)!r} is not writable ({exc}); pass another --store"
            ) from None

    @contextlib.contextmanager
    def _guard(self, action: str):
        """Turn an SQLite error while ``action`` into a one-line InputError."""
        try:
            yield
        except sqlite3.OperationalError as exc:
            text = str(exc)
            if "full" in text or "disk I/O" in text:
                raise InputError(
                    f"trial store {str(self.path)!r}: cannot {action} ({text}); free disk "
                    "space and run again (finished trials are kept)"
                ) from None
            raise InputError(f"trial store {str(self.path)!r}: cannot {action} ({text}); "
                             "check the file or pass another --store") from None
        except sqlite3.DatabaseError as exc:
            raise InputError(f"trial store {str(self.path)!r} is damaged ({exc}); delete it "
                             "or pass another --store") from None

    def _query(self, sql: str, params=(), action: str = "read the stored trials") -> list:
        with self._guard(action):
            return self._db.execute(sql, params).fetchall()

    # context manager -----------------------------------------------------
    def __enter__(self) -> TrialStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the connection (the file stays valid at every instant anyway)."""
        self._db.close()

    # reading -------------------------------------------------------------
    def __len__(self) -> int:
        return self._query("SELECT COUNT(*) FROM trials")[0][0]

    def keys(self) -> set[str]:
        """Keys of every stored trial."""
        return {r[0] for r in self._query("SELECT key FROM trials")}

    def rows(self, keys: Iterable[str]) -> dict[str, dict]:
        """``{key: row}`` for those of ``keys`` that are stored."""
        out = {}
        for k, r, *_ in self.records(keys):
            try:
                row = json.loads(r)
            except (TypeError, ValueError):
                row = None
            if not isinstance(row, dict):
                raise InputError(f"trial store {str(self.path)!r}: the stored row of trial "
                                 f"{str(k)[:16]} is not a JSON object; delete the store or "
                                 "pass another --store")
            out[k] = row
        return out

    def records(self, keys: Iterable[str]) -> list[tuple[str, str, str, float, str, str]]:
        """``(key, row_json, status, elapsed_s, worker, finished_utc)`` of stored ``keys``."""
        wanted = list(dict.fromkeys(keys))
        out = []
        for i in range(0, len(wanted), 500):
            chunk = wanted[i:i + 500]
            marks = ",".join("?" * len(chunk))
            out.extend(self._query(
                "SELECT key, row, status, elapsed_s, worker, finished_utc FROM trials "
                f"WHERE key IN ({marks})", chunk))
        return out

    def statuses(self, keys: Iterable[str]) -> dict[str, str]:
        """``{key: status}`` for those of ``keys`` that are stored."""
        return {k: s for k, _r, s, *_ in self.records(keys)}

    # writing -------------------------------------------------------------
    def put(self, key: str, trial: Mapping, row: Mapping, elapsed_s: float, worker: str) -> None:
        """Store one finished trial, committed before returning (replaces an older row)."""
        row_json = json.dumps(dict(row), allow_nan=True)
        with self._guard("store a finished trial"):
            self._put(key, trial, row, row_json, elapsed_s, worker)

    def _put(self, key, trial, row, row_json, elapsed_s, worker) -> None:
        self._db.execute(
            "INSERT OR REPLACE INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (
                key,
                json.dumps(dict(trial), sort_keys=True),
                row_json,
                str(row.get("status", "")),
                str(row.get("message", "") or ""),
                float(elapsed_s),
                str(worker),
                _utc_now(),
            ),
        )

    def check(self) -> str:
        """SQLite's integrity check: ``"ok"`` for a sound file."""
        return self._query("PRAGMA integrity_check")[0][0]
