"""Case files: TOML with unit-suffixed keys -> frozen dataclasses in SI.

A case file has the sections ``[case] [pinion] [gear] [pair] [material] [mesh] [rom]
[contact] [manoeuvre] [dynamics] [driveline] [lumped]``; every key carries its unit as a suffix
(``module_mm``, ``backlash_um``, ``speed_start_rpm``), converted once to SI (docs/case-reference.md
lists them all). The package along its data flow:

* :mod:`nlrom.case.schema`: every key with its type, unit, range, default and meaning;
* :mod:`nlrom.case.parse`: the TOML read and checked into SI values (errors name the file, the
  section, the key, the value and the allowed range);
* :mod:`nlrom.case.model`: the dataclasses (:class:`Case` and its sections), :func:`load_case`,
  :func:`parse_case`, :meth:`Case.with_values` and the torque rule :func:`study_torques`.

The errors are in :mod:`nlrom.errors`; they are importable from here as well.
"""

from nlrom.case.model import (
    TORQUE_PURPOSES,
    Case,
    ContactSpec,
    DrivelineSpec,
    DynamicsSpec,
    GearSpec,
    LumpedSpec,
    ManoeuvreSpec,
    MaterialSpec,
    MeshSpec,
    PairSpec,
    RomSpec,
    content_hash,
    load_case,
    parse_case,
    study_torques,
)
from nlrom.case.parse import check_value
from nlrom.case.schema import REQUIRED, SCHEMA, Key
from nlrom.errors import CaseError, NlromInputError, check_writable

__all__ = [
    "Case",
    "CaseError",
    "ContactSpec",
    "DrivelineSpec",
    "DynamicsSpec",
    "GearSpec",
    "Key",
    "LumpedSpec",
    "ManoeuvreSpec",
    "MaterialSpec",
    "MeshSpec",
    "NlromInputError",
    "PairSpec",
    "REQUIRED",
    "RomSpec",
    "SCHEMA",
    "TORQUE_PURPOSES",
    "check_value",
    "check_writable",
    "content_hash",
    "load_case",
    "parse_case",
    "study_torques",
]
