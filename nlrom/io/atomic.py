"""Every file nlrom writes appears whole or not at all: it is written under a temporary name and
renamed when complete (:func:`atomic_path`)."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path: Path):
    """The temporary name ``<path>.partial`` to write ``path`` under: renamed to ``path`` when the
    block ends, removed when it raises, so that an interrupted write leaves no partial file."""
    tmp = path.with_name(path.name + ".partial")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
