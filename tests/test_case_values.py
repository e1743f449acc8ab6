"""Case.with_values: a case with values changed is the case of a file with those values, checked
as the parser checks a file (ranges, types, derived defaults, checks across sections)."""

import tomllib
from pathlib import Path

import pytest

from nlrom.case import Case, CaseError, load_case, parse_case

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "nlrom" / "data" / "demo.toml"
SPUR = ROOT / "cases" / "hcr_spur.toml"


def _edited(path: Path, section: str, key: str, value) -> Case:
    """The case of ``path``'s text with one line of ``[section]`` replaced or added: the
    independent route, through the file."""
    lines, inside, done = [], False, False
    for line in path.read_text().splitlines():
        if line.strip().startswith("["):
            if inside and not done:
                lines.append(f"{key} = {value!r}".replace("'", '"'))
                done = True
            inside = line.strip() == f"[{section}]"
        if inside and line.split("=")[0].strip() == key:
            line, done = f"{key} = {value!r}".replace("'", '"'), True
        lines.append(line)
    if not done:  # the last section, or one the file does not have
        lines += ([] if inside else ["", f"[{section}]"]) + [f"{key} = {value!r}".replace("'", '"')]
    text = "\n".join(lines) + "\n"
    assert tomllib.loads(text)[section][key] == value
    return parse_case(text, str(path))


@pytest.mark.parametrize(
    "section, key, value",
    [
        ("contact", "torques_Nm", [20.0, 40.0]),
        ("gear", "bore_diameter_mm", 30.0),
        ("dynamics", "mesh_damping_ratio", 0.05),
        ("rom", "hub", "bearing"),
        ("mesh", "dim", 3),
    ],
)
def test_with_values_gives_the_case_of_the_edited_file(section, key, value):
    case = load_case(SPUR)
    changed = case.with_values({f"{section}.{key}": value})
    assert changed == _edited(SPUR, section, key, value)
    assert changed.inputs_hash == _edited(SPUR, section, key, value).inputs_hash != case.inputs_hash


def test_with_values_derives_the_defaults_again():
    """A changed module moves the flank element size that defaults to a quarter of it (the demo
    gives its size; hcr_spur's [mesh] does not), and a bore the hub that defaults to 1.6 bores."""
    case = load_case(SPUR)
    assert "flank_element_size_mm" not in case.data.get("mesh", {})
    coarser = case.with_values({"pinion.module_mm": 4.0, "gear.module_mm": 4.0})
    assert coarser.mesh.flank_element_size == pytest.approx(4e-3 / 4)
    assert case.mesh.flank_element_size == pytest.approx(case.pinion.module / 4)
    if "hub_diameter_mm" not in case.data["gear"]:
        bored = case.with_values({"gear.bore_diameter_mm": 30.0})
        assert bored.gear.hub_diameter == pytest.approx(1.6 * 30e-3)


def test_none_removes_a_key_and_its_default_applies():
    case = load_case(DEMO)
    assert case.data["mesh"]["flank_element_size_mm"] == 1.0
    default = case.with_values({"mesh.flank_element_size_mm": None})
    assert default.mesh.flank_element_size == pytest.approx(case.pinion.module / 4)


@pytest.mark.parametrize(
    "values, words",
    [
        ({"contact.torques_Nm": [-2.0]}, ["[contact] torques_Nm = [-2.0]", "out of range", "allowed"]),
        ({"contact.torque_Nm": [2.0]}, ["torque_Nm", "unknown key", "torques_Nm"]),
        ({"kontakt.torques_Nm": [2.0]}, ["'kontakt.torques_Nm'", "allowed", "contact"]),
        ({"torques_Nm": [2.0]}, ["'torques_Nm'", "section.key"]),
        ({"gear.module_mm": 4.0}, ["module_mm", "must equal the pinion's"]),  # the check across sections
    ],
)
def test_bad_values_are_refused_naming_the_key_value_and_range(values, words):
    with pytest.raises(CaseError) as err:
        load_case(SPUR).with_values(values)
    for word in words:
        assert word in str(err.value)


def test_with_values_leaves_the_case_unchanged():
    case = load_case(SPUR)
    before = dict(case.data["contact"])
    case.with_values({"contact.torques_Nm": [99.0]})
    assert case.data["contact"] == before and case == load_case(SPUR)
