"""The result of a lumped sweep point (HDF5, :func:`nlrom.sweep.runners.run_point`): the
run-up summary's scalars as attributes, the envelope (``speed_bins_rpm``, ``dte_amplitude_um``,
``acceleration_rms_m_s2``) and the order-tracked spectrogram (``spectrogram/speed_rpm``,
``spectrogram/harmonics_m_s2``) as datasets, format :data:`LUMPED_FORMAT_VERSION`; the writer
:func:`write_lumped_result` and the reader :func:`open_lumped_result`, which refuses another
format.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from nlrom.errors import NlromInputError
from nlrom.io.atomic import atomic_path

LUMPED_FORMAT_VERSION = 1


def write_lumped_result(path: Path, attrs: dict, arrays: dict) -> Path:
    """The result file ``path`` with ``attrs`` and the datasets ``arrays`` (name -> values, a
    name with "/" in a group); written as ``.partial`` and renamed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as partial, h5py.File(partial, "w") as f:
        f.attrs.update(attrs)
        f.attrs["format_version"] = LUMPED_FORMAT_VERSION
        for name, values in arrays.items():
            f[name] = values
    return path


@dataclass(frozen=True)
class LumpedResult:
    """A lumped point's result as :func:`open_lumped_result` found it."""

    path: Path
    attrs: dict

    def read(self, name: str) -> np.ndarray:
        with h5py.File(self.path, "r") as f:
            return f[name][()]


def open_lumped_result(path: Path | str) -> LumpedResult:
    """The lumped result ``path``; :class:`NlromInputError` naming the file when it is unreadable,
    no lumped result or of another format than :data:`LUMPED_FORMAT_VERSION`."""
    try:
        with h5py.File(path, "r") as f:
            attrs = dict(f.attrs)
    except OSError as err:
        raise NlromInputError(f"{path}: cannot read the lumped result: {err}") from None
    if attrs.get("study") != "lumped-runup":
        raise NlromInputError(f"{path}: not a lumped run-up result")
    if attrs.get("format_version") != LUMPED_FORMAT_VERSION:
        raise NlromInputError(
            f"{path}: lumped result format {attrs.get('format_version')}; allowed: format {LUMPED_FORMAT_VERSION} "
            "(run the sweep again to rewrite it)"
        )
    return LumpedResult(Path(path), attrs)
