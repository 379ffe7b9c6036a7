"""The system C compiler: one rule for every place that compiles the exported C."""

from __future__ import annotations

import os
import shutil

__all__ = ["find_compiler"]


def find_compiler(names=None) -> str | None:
    """``$CC``, else ``cc``, else ``gcc`` on the PATH (or the first of ``names``); None if
    there is none."""
    for name in names if names is not None else (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None
