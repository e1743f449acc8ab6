"""The errors nlrom raises for bad input, and the check of an output path before any work.

:class:`NlromInputError` is every refusal of what a user gave (case file, option, file): the CLI
prints it on one line and exits 2 (docs/cli.md); :class:`CaseError` is one of a case file.
"""

from __future__ import annotations

import os
from pathlib import Path


class NlromInputError(ValueError):
    """Bad input (case file, geometry, options): the CLI prints it on one line and exits 2."""


class CaseError(NlromInputError):
    """A case file that cannot be accepted."""


def check_writable(path: str | Path, option: str, *, folder: bool = False) -> None:
    """Refuse an output path before any work is done for it.

    Parameters
    ----------
    path : a file to write (``folder=False``) or a folder to write into, created if missing.
    option : how the user gave it (``-o``, ``--png``), named in the message.
    folder : whether ``path`` is a folder.

    Raises
    ------
    NlromInputError
        When ``path`` is a folder where a file is wanted (or a file where a folder is), or when
        its nearest existing parent is a file or a folder this process cannot write into.
    """
    path = Path(path)
    if path.exists() and path.is_dir() != folder:
        wanted = "a folder" if folder else "a file name"
        raise NlromInputError(f"{option} {path}: is {'a file' if folder else 'a folder'}; allowed: {wanted}")
    probe = path if folder else path.parent
    while not probe.exists():  # also False below a regular file
        probe = probe.parent
    if not probe.is_dir():
        raise NlromInputError(f"{option} {path}: {probe} is a file, not a folder; allowed: a path in a writable folder")
    if not os.access(probe, os.W_OK):
        raise NlromInputError(f"{option} {path}: {probe} is not writable; allowed: a path in a writable folder")
