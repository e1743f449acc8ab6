"""Sweep files: a base case, the parameters to vary, and the points they expand to.

A sweep file is TOML (docs/sweeps.md)::

    [sweep]
    base = "../demo.toml"        # the base case, relative to this file
    study = "run"                # "run": NL-ROM speed-up (nlrom run); "lumped-runup" (nlrom lumped --study runup)
    name = "demo_torque_web"     # default: the file stem

    [set]                        # one value each, applied to every point
    "manoeuvre.duration_s" = 0.2

    [parameters]                 # full factorial: every combination of these lists
    torque_Nm = [15.0, 50.0]
    "gear.web_thickness_mm" = [4.0, 8.0]
    "pair.backlash_um" = {start = 50, stop = 150, num = 3}    # or {start, stop, step}

    [zip]                        # equal-length lists varied together: one more axis of the factorial
    "gear.web_thickness_mm" = [4.0, 8.0]
    "gear.hub_width_mm" = [6.0, 10.0]

Keys address the case file as ``section.key`` with the key's unit suffix; ``torque_Nm`` is the
pinion torque of the run (written as ``[manoeuvre] torques_Nm = [T]``). When the torque is not
varied and the base case (or ``[set] "manoeuvre.torques_Nm"``) lists several torques, they become
one more axis.

Each point is a full case: the base case's TOML with the point's values, written as
``points/<hash>.toml`` in the sweep folder, so that ``nlrom run`` reruns it alone. Its hash is the
case's inputs hash with the study, so an unchanged point keeps its name when the sweep is
extended and a finished point is never run twice. The ROM of an NL-ROM point's geometry tabulates
every torque the geometry's points run at: the point's ``[contact] torques_Nm`` is that table
(:func:`share_torque_tables`).

A sweep file that cannot be read (unknown key, a value of the wrong type, a malformed range,
zip lists of unequal length) raises :class:`SweepError`: the whole sweep is refused. A point
whose values make an invalid case (out of range, web wider than the face, impossible geometry)
is only marked failed with the case's message: the other points run.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nlrom.case import (
    SCHEMA,
    Case,
    CaseError,
    Key,
    NlromInputError,
    check_value,
    content_hash,
    parse_case,
    study_torques,
)
from nlrom.case.parse import read_text

SWEEP_FORMAT_VERSION = 1
STUDIES = ("run", "lumped-runup")
TORQUE = "torque_Nm"
TORQUE_ALIASES = (TORQUE, "manoeuvre.torques_Nm")
SWEEP_KEYS = ("base", "study", "name", "description")
TABLES = ("sweep", "set", "parameters", "zip")
MAX_POINTS = 10000
RANGE_KEYS = frozenset({"start", "stop", "num", "step"})
_TORQUE_KEY = Key(TORQUE, float, 0, 1e6, lo_open=True, doc="pinion torque of the point")


class SweepError(NlromInputError):
    """A sweep file that cannot be accepted (the CLI prints it and exits 2)."""


@dataclass(frozen=True)
class Parameter:
    """One varied key and its values (file units, as written into the point files)."""

    key: str
    values: tuple


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file."""

    path: str
    name: str
    description: str
    study: str
    base_path: str
    base_data: dict
    fixed: dict  #: key -> value of [set]
    axes: tuple  #: tuple of axes; an axis is a tuple of Parameters varied together
    text: str

    @property
    def parameters(self) -> list[str]:
        """The varied keys, in expansion order (first slowest)."""
        return [p.key for axis in self.axes for p in axis]

    @property
    def size(self) -> int:
        return math.prod(len(axis[0].values) for axis in self.axes)


@dataclass
class Point:
    """One point of a sweep: its values, its full case and where its files go."""

    index: int
    values: dict  #: varied key -> value
    data: dict  #: the full case TOML data
    torque: float | None
    case: Case | None = None
    error: str | None = None
    hash: str = ""
    geometry: str | None = None  #: preprocessing group (NL-ROM points with the same ROM inputs)
    case_file: Path | None = None
    meta: dict = field(default_factory=dict)

    def label(self) -> str:
        return ", ".join(f"{k} = {_format_value(v)}" for k, v in self.values.items())


def _format_value(value: Any) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_format_value(v) for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


# ----------------------------------------------------------------------------- parsing


def _schema_key(where: str, key: str) -> Key:
    """The case-schema entry a parameter key addresses (``torque_Nm`` included)."""
    if key in TORQUE_ALIASES:
        return _TORQUE_KEY
    section, _, name = key.partition(".")
    sections = [s for s in SCHEMA if s != "case"]
    if not name or section not in sections:
        raise SweepError(
            f"{where} {key}: unknown parameter; allowed: {TORQUE!r} or 'section.key' with a section "
            f"of {', '.join(sections)}"
        )
    keys = {k.name: k for k in SCHEMA[section]}
    if name not in keys:
        raise SweepError(f"{where} {key}: unknown key of [{section}]; known keys: {', '.join(keys)}")
    return keys[name]


def _check_type(where: str, key: str, schema: Key, value: Any) -> Any:
    """Type check one value with the case's own check; its range is left to the point's case."""
    section = key.partition(".")[0] if "." in key else ""
    where = f"{where} [{section}]" if section else where
    try:
        check_value(where, schema, value)
    except CaseError as err:
        try:  # the same value against the key without its range: a type error refuses the sweep
            check_value(where, dataclasses.replace(schema, lo=None, hi=None, choices=None), value)
        except CaseError:
            raise SweepError(str(err)) from None
    return value


def _clean(value: float) -> float:
    """Drop the round-off of range arithmetic (0.30000000000000004 -> 0.3)."""
    return float(f"{value:.12g}")


def _range_values(where: str, key: str, schema: Key, spec: dict) -> list:
    """``{start, stop, num}`` (ends included) or ``{start, stop, step}`` (start + k step <= stop)."""

    def bad(why: str) -> SweepError:
        return SweepError(
            f"{where} {key} = {spec!r}: {why}; allowed: {{start, stop, num}} with num >= 1 or "
            "{start, stop, step} with step > 0 (numbers, start <= stop)"
        )

    if schema.kind is str or schema.is_list:
        raise bad(f"a range needs a number key ({key} is {schema.allowed()})")
    unknown = set(spec) - RANGE_KEYS
    if unknown or "start" not in spec or "stop" not in spec or ("num" in spec) == ("step" in spec):
        raise bad("malformed range")
    start, stop = spec["start"], spec["stop"]
    if (
        any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in (start, stop))
        or start > stop
    ):
        raise bad("start and stop must be numbers with start <= stop")
    if "num" in spec:
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_POINTS:
            raise bad(f"num = {num!r} must be an integer in [1, {MAX_POINTS}]")
        if num == 1:
            values = [start] if start == stop else None
            if values is None:
                raise bad("num = 1 needs start == stop")
        else:
            values = [start + (stop - start) * i / (num - 1) for i in range(num)]
    else:
        step = spec["step"]
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0:
            raise bad(f"step = {step!r} must be a number > 0")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        if count > MAX_POINTS:
            raise bad(f"{count} values, more than {MAX_POINTS}")
        values = [start + i * step for i in range(count)]
    if schema.kind is int:
        if not all(abs(v - round(v)) < 1e-9 for v in values):
            raise bad(f"the range gives non-integer values for an integer key ({schema.allowed()})")
        return [int(round(v)) for v in values]
    return [_clean(float(v)) for v in values]


def _flatten(where: str, table: Any) -> dict[str, Any]:
    """``{"gear": {"web_thickness_mm": ...}}`` (an unquoted dotted TOML key) -> ``{"gear.web_thickness_mm": ...}``."""
    if not isinstance(table, dict):
        raise SweepError(f"{where}: must be a table")
    out: dict[str, Any] = {}
    for key, value in table.items():
        items = (
            [(f"{key}.{k}", v) for k, v in value.items()]
            if isinstance(value, dict) and key in SCHEMA
            else [(key, value)]
        )
        for name, v in items:
            if name in out:
                raise SweepError(f"{where} {name}: given twice")
            out[name] = v
    return out


def _values(where: str, key: str, value: Any) -> tuple:
    schema = _schema_key(where, key)
    if isinstance(value, dict):
        return tuple(_range_values(where, key, schema, value))
    if not isinstance(value, list) or not value:
        raise SweepError(
            f"{where} {key} = {value!r}: must be a non-empty list of values or a range "
            f"{{start, stop, num|step}}; allowed values: {schema.allowed()}"
        )
    return tuple(_check_type(where, key, schema, v) for v in value)


def _canonical(key: str) -> str:
    return TORQUE if key in TORQUE_ALIASES else key


def parse_sweep(text: str, file: str = "<sweep>") -> SweepSpec:
    """Parse a sweep file's text (``file`` locates the base case and names errors)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SweepError(f"{file}: not valid TOML: {err}") from None
    for table in data:
        if table not in TABLES:
            raise SweepError(f"{file}: [{table}]: unknown table; known tables: {', '.join(TABLES)}")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise SweepError(f'{file}: [sweep]: missing table (with base = "CASE.toml")')
    for key in head:
        if key not in SWEEP_KEYS:
            raise SweepError(f"{file}: [sweep] {key}: unknown key; known keys: {', '.join(SWEEP_KEYS)}")
    base = head.get("base")
    if not isinstance(base, str) or not base:
        raise SweepError(f"{file}: [sweep] base = {base!r}: must name the base case file")
    study = head.get("study", "run")
    if study not in STUDIES:
        raise SweepError(
            f"{file}: [sweep] study = {study!r}: unknown study; allowed: one of " + ", ".join(repr(s) for s in STUDIES)
        )
    name = head.get("name", Path(file).stem)
    if not isinstance(name, str) or not name or any(c in name for c in "/\\") or name.startswith("."):
        raise SweepError(f"{file}: [sweep] name = {name!r}: must be a plain file name")
    description = head.get("description", "")
    if not isinstance(description, str):
        raise SweepError(f"{file}: [sweep] description = {description!r}: must be a string")
    base_path = Path(base) if Path(base).is_absolute() else Path(os.path.normpath(Path(file).parent / base))
    try:
        base_text = base_path.read_bytes().decode("utf-8")
    except OSError as err:
        raise SweepError(f"{file}: [sweep] base = {base!r}: cannot read {base_path}: {err.strerror}") from None
    except UnicodeDecodeError:
        raise SweepError(f"{file}: [sweep] base = {base!r}: {base_path} is not a UTF-8 text file") from None
    base_case = parse_case(base_text, str(base_path))  # a bad base case refuses the whole sweep
    base_data = tomllib.loads(base_text)
    base_data.setdefault("case", {})["name"] = base_case.name  # every point keeps the base's name

    seen: dict[str, str] = {}

    def claim(key: str, table: str) -> None:
        canonical = _canonical(key)
        if canonical in seen:
            raise SweepError(f"{file}: [{table}] {key}: already given in [{seen[canonical]}]")
        seen[canonical] = table

    fixed = {}
    for key, value in _flatten(f"{file}: [set]", data.get("set", {})).items():
        claim(key, "set")
        if key == "manoeuvre.torques_Nm" and isinstance(value, list):  # the torques to run, as in a case file
            schema = next(k for k in SCHEMA["manoeuvre"] if k.name == "torques_Nm")
            fixed[key] = _check_type(f"{file}: [set]", key, schema, value)
            continue
        fixed[_canonical(key)] = _check_type(f"{file}: [set]", key, _schema_key(f"{file}: [set]", key), value)
    axes = []
    for key, value in _flatten(f"{file}: [parameters]", data.get("parameters", {})).items():
        claim(key, "parameters")
        axes.append((Parameter(_canonical(key), _values(f"{file}: [parameters]", key, value)),))
    zipped = _flatten(f"{file}: [zip]", data.get("zip", {}))
    if zipped:
        group = []
        for key, value in zipped.items():
            claim(key, "zip")
            group.append(Parameter(_canonical(key), _values(f"{file}: [zip]", key, value)))
        lengths = {p.key: len(p.values) for p in group}
        if len(set(lengths.values())) > 1:
            raise SweepError(
                f"{file}: [zip]: the lists must have equal lengths; got "
                + ", ".join(f"{k}: {n}" for k, n in lengths.items())
            )
        axes.append(tuple(group))
    if TORQUE not in [p.key for axis in axes for p in axis]:
        torques = (
            [fixed[TORQUE]]
            if TORQUE in fixed
            else list(fixed.pop("manoeuvre.torques_Nm", base_data.get("manoeuvre", {}).get("torques_Nm", [])))
        )
        if len(torques) > 1:  # several torques: one run each
            axes.append((Parameter(TORQUE, tuple(torques)),))
        elif len(torques) == 1:
            fixed[TORQUE] = torques[0]
        elif study == "run" and not base_data.get("manoeuvre", {}).get("torque_table_Nm"):
            raise SweepError(
                f"{file}: torque_Nm: no torque; vary torque_Nm in [parameters], set it in [set] or "
                f"give [manoeuvre] torques_Nm in {base_path}; allowed: numbers > 0 (N m)"
            )
    if not axes:
        raise SweepError(f"{file}: [parameters]: nothing to vary; give at least one key with a list of values")
    spec = SweepSpec(
        path=file,
        name=name,
        description=description,
        study=study,
        base_path=str(base_path),
        base_data=base_data,
        fixed=fixed,
        axes=tuple(axes),
        text=text,
    )
    if spec.size > MAX_POINTS:
        raise SweepError(f"{file}: {spec.size} points: allowed: at most {MAX_POINTS}")
    return spec


def load_sweep(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file."""
    path = Path(path)
    return parse_sweep(read_text(path, "sweep", SweepError), str(path))


# ----------------------------------------------------------------------------- points


def _apply(data: dict, key: str, value: Any) -> None:
    if key == TORQUE:
        data.setdefault("manoeuvre", {})["torques_Nm"] = [value]
        return
    section, _, name = key.partition(".")
    data.setdefault(section, {})[name] = value


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return (
            repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
        )
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def case_toml(data: dict, header: str = "") -> str:
    """TOML text of a case's data (sections in the schema's order); it parses back to ``data``."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for section in [s for s in SCHEMA if s in data] + [s for s in data if s not in SCHEMA]:
        lines += ["", f"[{section}]"] + [f"{key} = {_toml_value(v)}" for key, v in data[section].items()]
    text = "\n".join(lines).lstrip("\n") + "\n"
    assert tomllib.loads(text) == data, "point TOML does not round-trip"
    return text


def expand_points(spec: SweepSpec) -> list[Point]:
    """Every point of the sweep (first axis slowest), each with its case checked; for NL-ROM
    studies the stiffness table of each geometry's ROM covers every torque its points run at
    (:func:`share_torque_tables`).

    A point whose values do not make a valid case keeps the case's message in ``error``."""
    points = []
    for index, combination in enumerate(itertools.product(*[range(len(axis[0].values)) for axis in spec.axes])):
        values = {p.key: p.values[i] for axis, i in zip(spec.axes, combination) for p in axis}
        data = copy.deepcopy(spec.base_data)
        for key, value in list(spec.fixed.items()) + list(values.items()):
            _apply(data, key, value)
        torque = values.get(TORQUE, spec.fixed.get(TORQUE))
        point = Point(index=index, values=values, data=data, torque=None if torque is None else float(torque))
        _check_point(spec, point)
        points.append(point)
    if spec.study == "run":
        share_torque_tables(spec, points)
    return points


def _check_point(spec: SweepSpec, point: Point) -> None:
    """Parse the point's data into its case and set its hash and (NL-ROM) geometry; a value
    that makes no valid case sets ``point.error`` instead."""
    from nlrom.reduction.rom import check_reducible, rom_inputs_hash

    where = f"{spec.path}: point {point.index} ({point.label()})"
    point.hash, point.geometry = "", None
    try:
        point.case = parse_case(case_toml(point.data), where)
        point.hash = content_hash(
            {"study": spec.study, "case": point.case.inputs_hash, "format": SWEEP_FORMAT_VERSION}
        )[:12]
        if spec.study == "run":
            if point.case.manoeuvre.torque_table:  # the run follows the case's torque table
                if point.torque is not None:
                    raise NlromInputError(
                        f"{where}: torque_Nm = {point.torque!r} with a [manoeuvre] "
                        "torque_table_Nm; allowed: one of the two"
                    )
            elif not point.torque or point.torque <= 0:
                raise NlromInputError(f"{where}: torque_Nm = {point.torque!r}: allowed: numbers > 0 (N m)")
            check_reducible(point.case)
            positions = point.case.rom.positions_per_mesh
            point.geometry = rom_inputs_hash(point.case, positions)[:12]  # the hash covers the table torques
    except NlromInputError as err:
        point.error = str(err)
        point.hash = (
            point.hash or content_hash({"study": spec.study, "data": point.data, "format": SWEEP_FORMAT_VERSION})[:12]
        )


def _run_torques(point: Point) -> tuple[float, ...]:
    """The torques an NL-ROM point runs at: its torque, or the ends of its torque table."""
    table = point.case.manoeuvre.torque_table
    return (point.torque,) if point.torque is not None else (min(table), max(table))


def _geometry_without_torques(case: Case) -> tuple[str, tuple[float, ...]]:
    """What a point's ROM is built from but for the torques it runs at: the ROM inputs hash with
    a placeholder stiffness table, and the ``[contact] torques_Nm`` the case states."""
    from nlrom.reduction.rom import rom_inputs_hash

    placeholder = case.with_values({"contact.torques_Nm": [1.0]})
    return rom_inputs_hash(placeholder, case.rom.positions_per_mesh), case.contact.torques


def share_torque_tables(spec: SweepSpec, points: list[Point]) -> None:
    """Give the points of each geometry one ROM whose stiffness table holds every torque they run at.

    Points whose ROM inputs differ only in the torques they run at form a group; each point's
    ``[contact] torques_Nm`` becomes the group's table: the union (sorted, without repeats) of
    the table each point's case gives (:func:`nlrom.case.study_torques`) and the torques the
    points run at. The table is in every point's case file, so ``nlrom run`` of a point alone
    builds the same ROM, and in its hash and geometry (the ROM inputs hash covers the table)."""
    groups: dict[tuple, list[Point]] = {}
    for p in points:
        if p.error is None:
            groups.setdefault(_geometry_without_torques(p.case), []).append(p)
    for members in groups.values():
        table = sorted({t for p in members for t in study_torques(p.case, purpose="table") + _run_torques(p)})
        for p in members:
            p.data.setdefault("contact", {})["torques_Nm"] = list(table)
            _check_point(spec, p)


def _write_if_changed(path: Path, text: str) -> None:
    """Write ``text`` atomically, leaving an identical file (and its time stamp) alone."""
    if path.exists() and path.read_text() == text:
        return
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_points(spec: SweepSpec, points: list[Point], output: Path) -> None:
    """Write each point's case as ``output/points/<hash>.toml`` and the sweep file as
    ``output/sweep.toml``; sets ``Point.case_file``."""
    folder = output / "points"
    folder.mkdir(parents=True, exist_ok=True)
    _write_if_changed(output / "sweep.toml", spec.text)
    for p in points:
        p.case_file = folder / f"{p.hash}.toml"
        if spec.study == "run":
            rerun = (
                f"nlrom run points/{p.hash}.toml --mesh-dir preprocessing/{p.geometry} -o {p.hash}.h5"
                if p.geometry
                else f"nlrom run points/{p.hash}.toml"
            )
        else:
            rerun = f"nlrom lumped points/{p.hash}.toml --study runup --json"
        header = (
            f"nlrom sweep {spec.name}, point {p.index}: {p.label()}\n"
            f"base case {spec.base_path}; study {spec.study}; point {p.hash}\n"
            f"rerun alone, from {output}:\n  {rerun}\n" + (f"invalid point: {p.error}\n" if p.error else "")
        )
        _write_if_changed(p.case_file, case_toml(p.data, header))
