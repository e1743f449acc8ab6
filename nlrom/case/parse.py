"""Case files read and checked: TOML tables with unit-suffixed keys -> values in SI.

Every key carries its unit as a suffix (``module_mm``, ``backlash_um``, ``speed_start_rpm``);
the suffix is converted once here (:mod:`nlrom.units`) and the value's name is the key without
its suffix, in SI (``module_mm = 3`` becomes ``module == 0.003`` metres, angles in radians,
speeds in rad/s). Unknown keys, missing keys, wrong types and out-of-range values raise
:class:`nlrom.errors.CaseError` naming the file, the section, the key, the value and the allowed
range. :mod:`nlrom.case.model` builds the case's dataclasses from the values.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Any

from nlrom.case.schema import REQUIRED, SCHEMA, Key
from nlrom.errors import CaseError
from nlrom.units import split_suffix, to_si


def check_value(where: str, key: Key, value: Any) -> Any:
    """Type- and range-check one value in file units; returns it converted to SI."""

    def bad(why: str) -> CaseError:
        return CaseError(f"{where} {key.name} = {value!r}: {why}; allowed: {key.allowed()}")

    def one(v: Any) -> Any:
        if key.kind is str:
            if not isinstance(v, str):
                raise bad("must be a string")
            if key.choices and v not in key.choices:
                raise bad("unknown choice")
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise bad(f"must be {'an integer' if key.kind is int else 'a number'}")
        if key.kind is int and not isinstance(v, int):
            raise bad("must be an integer")
        if not math.isfinite(v):
            raise bad("must be finite")
        if key.lo is not None and (v < key.lo or (key.lo_open and v == key.lo)):
            raise bad("out of range")
        if key.hi is not None and (v > key.hi or (key.hi_open and v == key.hi)):
            raise bad("out of range")
        return v if key.kind is int else to_si(float(v), split_suffix(key.name)[1])

    if key.is_list:
        if not isinstance(value, list):
            raise bad("must be a list")
        return tuple(one(v) for v in value)
    return one(value)


def _parse_section(file: str, section: str, table: dict[str, Any]) -> dict[str, Any]:
    where = f"{file}: [{section}]"
    keys = {k.name: k for k in SCHEMA[section]}
    for name in table:
        if name not in keys:
            raise CaseError(f"{where} {name}: unknown key; known keys: {', '.join(keys)}")
    out: dict[str, Any] = {}
    for key in keys.values():
        if key.name in table:
            out[key.field] = check_value(where, key, table[key.name])
        elif key.default == REQUIRED:
            raise CaseError(f"{where} {key.name}: missing key; allowed: {key.allowed()}")
        else:
            default = key.default
            out[key.field] = to_si(default, split_suffix(key.name)[1]) if isinstance(default, float) else default
    return out


def _gear_from(file: str, name: str, v: dict[str, Any]) -> dict[str, Any]:
    """The gear's values with the derived defaults (hub, rim), checked against each other."""
    where = f"{file}: [{name}]"
    module, face = v["module"], v["face_width"]
    derived = {k for k in ("hub_diameter", "rim_thickness") if v[k] is None}
    if v["hub_diameter"] is None:
        v["hub_diameter"] = 1.6 * v["bore_diameter"]
    if v["hub_width"] is None:
        v["hub_width"] = face
    if v["rim_thickness"] is None:
        v["rim_thickness"] = 3.0 * module
    transverse_module = module / math.cos(v["helix_angle"])
    root_radius = transverse_module * v["teeth"] / 2 + module * (v["profile_shift"] - v["dedendum_factor"])
    rim_inner = root_radius - v["rim_thickness"]
    mm = 1e3
    if v["web_thickness"] > face:
        raise CaseError(
            f"{where} web_thickness_mm = {v['web_thickness'] * mm:g}: must not exceed face_width_mm = {face * mm:g}"
        )
    if v["hub_width"] < v["web_thickness"]:
        raise CaseError(
            f"{where} hub_width_mm = {v['hub_width'] * mm:g}: must be at least "
            f"web_thickness_mm = {v['web_thickness'] * mm:g}"
        )
    reach = abs(v["web_offset"]) + v["web_thickness"] / 2
    if reach > min(face, v["hub_width"]) / 2 + 1e-12:
        raise CaseError(
            f"{where} web_offset_mm = {v['web_offset'] * mm:g}: the web (thickness "
            f"{v['web_thickness'] * mm:g} mm) must stay within the face and the hub; allowed: |web_offset_mm| <= "
            f"{(min(face, v['hub_width']) - v['web_thickness']) / 2 * mm:g}"
        )
    if v["hub_diameter"] <= v["bore_diameter"]:
        raise CaseError(
            f"{where} hub_diameter_mm = {v['hub_diameter'] * mm:g}: must exceed "
            f"bore_diameter_mm = {v['bore_diameter'] * mm:g}"
        )
    if v["hub_diameter"] / 2 >= rim_inner:
        _refuse_hub_in_rim(where, v, transverse_module, root_radius, derived)
    return v


def _refuse_hub_in_rim(where: str, v: dict[str, Any], transverse_module: float, root_radius: float, derived) -> None:
    """The hub does not fit inside the rim: too few teeth for the bore (the tooth count named),
    else a hub too large (named, with the default it took when ``derived`` holds it); both
    with the fewest teeth that fit."""
    mm = 1e3
    default = {"hub_diameter": " (default: 1.6 x bore_diameter_mm)", "rim_thickness": " (default: 3 x module_mm)"}
    hub, rim = (
        f"{key}_mm = {v[key] * mm:g}{default[key] if key in derived else ''}"
        for key in ("hub_diameter", "rim_thickness")
    )
    rim_inner = root_radius - v["rim_thickness"]
    dedendum = v["module"] * (v["profile_shift"] - v["dedendum_factor"])
    fewest = math.floor(2 * (v["hub_diameter"] / 2 + v["rim_thickness"] - dedendum) / transverse_module + 1e-9) + 1
    if rim_inner <= v["bore_diameter"] / 2:
        raise CaseError(
            f"{where} teeth = {v['teeth']}: the root diameter {2 * root_radius * mm:.3f} mm leaves no room for the "
            f"rim ({rim}) and the hub ({hub}) around bore_diameter_mm = {v['bore_diameter'] * mm:g}; allowed: "
            f"teeth >= {fewest} with these, or a thinner rim and a smaller bore and hub"
        )
    raise CaseError(
        f"{where} {hub}: must be below the rim inner diameter {2 * rim_inner * mm:.3f} mm (root diameter "
        f"{2 * root_radius * mm:.3f} mm minus twice {rim}); allowed: hub_diameter_mm < {2 * rim_inner * mm:.3f}, "
        f"or teeth >= {fewest}"
    )


_CASE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


def _case_name(file: str, name: str) -> str:
    """The case name names folders (meshes/<name>, results/<name>): one plain path component."""
    if not _CASE_NAME.fullmatch(name) or name in (".", ".."):
        raise CaseError(
            f"{file}: [case] name = {name!r}: allowed: letters, digits, '_', '-', '.', starting with a "
            "letter or digit, at most 100 characters (it becomes a folder name)"
        )
    return name


def read_text(path: Path, kind: str = "case", error: type[Exception] = CaseError) -> str:
    """The UTF-8 text of a ``kind`` file (``case``, ``sweep``); ``error`` naming the file when it
    cannot be read or is not UTF-8 text."""
    try:
        return path.read_bytes().decode("utf-8")
    except OSError as err:
        raise error(f"{path}: cannot read {kind} file: {err.strerror}") from None
    except UnicodeDecodeError as err:
        raise error(f"{path}: not a UTF-8 text file (byte {err.start}); allowed: a TOML {kind} file") from None


def read_toml(text: str, file: str = "<case>") -> dict[str, Any]:
    """The TOML text of a case file as its tables (file units); ``file`` names it in errors."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CaseError(f"{file}: not valid TOML: {err}") from None


def checked_values(data: dict[str, Any], file: str = "<case>") -> dict[str, dict[str, Any]]:
    """Every section's values of the case tables ``data`` in SI, each key type- and
    range-checked (:func:`check_value`), the defaults and derived values filled in and the
    sections checked against each other; ``driveline`` None where the file has no such section."""
    for section in data:
        if section not in SCHEMA:
            raise CaseError(f"{file}: [{section}]: unknown section; known sections: {', '.join(SCHEMA)}")
        if not isinstance(data[section], dict):
            raise CaseError(f"{file}: {section}: must be a [section] table")
    for section in ("pinion", "gear", "pair", "material"):
        if section not in data:
            raise CaseError(f"{file}: [{section}]: missing section")
    values = {s: _parse_section(file, s, data.get(s, {})) for s in SCHEMA}
    _combine_tip_reliefs(values["contact"])
    values["pinion"] = _gear_from(file, "pinion", values["pinion"])
    values["gear"] = _gear_from(file, "gear", values["gear"])
    pinion = values["pinion"]
    _check_pair_consistency(file, pinion, values["gear"])
    m = values["mesh"]
    m["flank_element_size"] = m["flank_element_size"] or pinion["module"] / 4
    m["body_element_size"] = m["body_element_size"] or 1.5 * pinion["module"]
    m["axial_element_size"] = m["axial_element_size"] or m["body_element_size"]
    man = values["manoeuvre"]
    if man["speed_end"] is None:
        man["speed_end"] = man["speed_start"]
    if man["kind"] == "constant" and man["speed_end"] != man["speed_start"]:
        raise CaseError(f"{file}: [manoeuvre] speed_end_rpm: must equal speed_start_rpm for kind 'constant'")
    _check_tables(file, man)
    values["case"]["name"] = _case_name(file, values["case"]["name"] or Path(file).stem)
    values["driveline"] = _check_driveline(file, values["driveline"]) if "driveline" in data else None
    return values


def _combine_tip_reliefs(contact: dict) -> None:
    """``tip_relief``: one depth for both bodies, or (pinion, gear) where
    ``pinion_tip_relief_um`` or ``gear_tip_relief_um`` make them differ."""
    pinion, gear = contact.pop("pinion_tip_relief"), contact.pop("gear_tip_relief")
    depths = tuple(contact["tip_relief"] if d is None else d for d in (pinion, gear))
    contact["tip_relief"] = depths[0] if depths[0] == depths[1] else depths


def _check_driveline(file: str, v: dict) -> dict:
    """A side of the drive-line needs its shaft: an inertia without its shaft stiffness is refused."""
    for inertia, shaft in (("motor_inertia", "input_shaft_stiffness"), ("load_inertia", "output_shaft_stiffness")):
        if v[inertia] is not None and v[shaft] is None:
            raise CaseError(
                f"{file}: [driveline] {inertia}_kg_m2 = {v[inertia]:g}: given without {shaft}_Nm_per_rad; "
                "allowed: both keys of a side, or neither"
            )
    return v


def _check_tables(file: str, man: dict) -> None:
    """Speed and torque tables share time_table_s: same lengths, times from 0 and increasing."""
    times = man["time_table"]
    if man["kind"] == "table" and len(man["speed_table"]) < 2:
        raise CaseError(
            f"{file}: [manoeuvre] speed_table_rpm: kind 'table' needs at least two speeds (with time_table_s)"
        )
    for key, table in (("speed_table_rpm", man["speed_table"]), ("torque_table_Nm", man["torque_table"])):
        if table and len(table) != len(times):
            raise CaseError(
                f"{file}: [manoeuvre] {key}: {len(table)} values for {len(times)} time_table_s entries; "
                "allowed: one per time"
            )
    if man["speed_table"] and man["kind"] != "table":
        raise CaseError(
            f"{file}: [manoeuvre] speed_table_rpm: given for kind '{man['kind']}'; allowed with kind 'table'"
        )
    if times:
        if times[0] != 0 or any(b <= a for a, b in zip(times, times[1:])):
            raise CaseError(f"{file}: [manoeuvre] time_table_s = {list(times)}: allowed: from 0, strictly increasing")
        man["duration"] = times[-1]  # a torque table over a ramp spans the whole manoeuvre
        if man["kind"] == "table":
            man["speed_start"], man["speed_end"] = man["speed_table"][0], man["speed_table"][-1]


def _check_pair_consistency(file: str, pinion: dict, gear: dict) -> None:
    """The two gears of an external pair share module and pressure angle, opposite hands."""
    deg = 180 / math.pi
    if not math.isclose(pinion["module"], gear["module"], rel_tol=1e-9):
        raise CaseError(
            f"{file}: [gear] module_mm = {gear['module'] * 1e3:g}: must equal the pinion's "
            f"module_mm = {pinion['module'] * 1e3:g}"
        )
    if not math.isclose(pinion["pressure_angle"], gear["pressure_angle"], rel_tol=1e-9):
        raise CaseError(
            f"{file}: [gear] pressure_angle_deg = {gear['pressure_angle'] * deg:g}: must equal "
            f"the pinion's pressure_angle_deg = {pinion['pressure_angle'] * deg:g}"
        )
    if not math.isclose(pinion["helix_angle"], -gear["helix_angle"], abs_tol=1e-12):
        raise CaseError(
            f"{file}: [gear] helix_angle_deg = {gear['helix_angle'] * deg:g}: an external pair "
            f"needs the opposite hand of the pinion's helix_angle_deg = "
            f"{pinion['helix_angle'] * deg:g}, i.e. {-pinion['helix_angle'] * deg:g}"
        )
