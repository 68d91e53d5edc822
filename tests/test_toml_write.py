"""The one TOML writer (core.tomlwrite, through tomlkit): scenarios and sweeps written out read back equal, whatever
their strings hold (a newline in a description, quotes, backslashes and control characters in names and paths), and
keep their units as comments from the config classes' field metadata."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import vphri_mj
from vphri_mj.core.errors import ConfigError
from vphri_mj.core.tomlwrite import TomlWriter
from vphri_mj.scenario import config as C
from vphri_mj.scenario import parts
from vphri_mj.scenario.fields import field_doc
from vphri_mj.scenario.resolve import resolve
from vphri_mj.scenario.toml import (
    PYTHON_ONLY,
    SECTIONS,
    TOP_LEVEL,
    load_scenario_file,
    preset_names,
    scenario_from_dict,
)
from vphri_mj.scenario.write import scenario_to_toml
from vphri_mj.studies.sweep.directory import sweep_to_toml
from vphri_mj.studies.sweep.spec import load_sweep, sweep_from_dict

#: Any text a Python string holds that UTF-8 can encode (lone surrogates cannot be in any file).
TEXT = st.text(st.characters(exclude_categories=("Cs",)), max_size=40)
#: A name: at least one character.
NAME = st.text(st.characters(exclude_categories=("Cs",)), min_size=1, max_size=20)
#: A file path: no control characters (the loader refuses those in robot.model).
PATH = st.text(st.characters(exclude_categories=("Cs", "Cc")), min_size=1, max_size=40)
NUMBER = st.floats(allow_nan=False, allow_infinity=False, width=64)
#: A body part's coordinate: a file may give at most 10 m (scenario/parts.py MM_SUSPECT_M: more is a value in mm).
XYZ = st.floats(-10.0, 10.0, width=64)


def test_a_description_with_a_newline_reads_back(tmp_path):
    """The bug: a description holding a newline wrote a scenario.toml tomllib refused ("Illegal character")."""
    cfg = dataclasses.replace(vphri_mj.preset("paper-B"), description='two\nlines, a "quote", a \\ and a \t tab')
    path = tmp_path / "scenario.toml"
    path.write_text(scenario_to_toml(resolve(cfg), provenance=True))
    assert load_scenario_file(path).description == cfg.description


#: A name that names a file or a column (the scenario's, a body part's): letters, digits and -_. only.
SAFE_NAME = st.from_regex(r"[A-Za-z0-9_.-]{1,20}", fullmatch=True).filter(lambda n: n not in (".", "..", "wall"))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(description=TEXT, joints=st.lists(NAME, min_size=6, max_size=6, unique=True), site=NAME, model=PATH,
       links=st.lists(NAME, min_size=1, max_size=3, unique=True), geom=NAME, name=SAFE_NAME, part=SAFE_NAME,
       pos=st.tuples(XYZ, XYZ, XYZ), damping=st.floats(0, 1e9), kp=st.lists(st.floats(0, 1e12), min_size=6,
                                                                                    max_size=6))
def test_every_string_and_number_round_trips(description, joints, site, model, links, geom, name, part, pos, damping,
                                             kp):
    """Every string field of a scenario (description, names, paths, link and geom names) and numbers of any
    magnitude: written by scenario_to_toml, read by tomllib and the loader, the same config."""
    doc = {"description": description, "model": model, "name": name,
           "body": [{"name": part, "pos": list(pos), "damping": damping}],
           "trajectory": {"q0": [0.0] * 6, "qf": [0.1] * 6},
           "robot": {"model": model, "joints": joints, "flange_site": site},
           "controller": {"kp": kp},
           "wall": {"pos": list(pos), "damping": damping},
           "cover": [{"links": links, "thickness_mm": 10.0, "shore_a": 30.0, "material": "solid"}],
           "surface": [{"geom": geom, "shape": "flat", "area_cm2": 0.5}]}
    cfg = scenario_from_dict(doc)
    text = scenario_to_toml(cfg)
    assert scenario_from_dict(tomllib.loads(text)) == cfg


@settings(max_examples=60, deadline=None)
@given(key=NAME, value=st.one_of(TEXT, NUMBER, st.booleans(), st.integers(-2**63, 2**63 - 1), st.lists(NUMBER),
                                 st.lists(TEXT)), comment=TEXT, doc=TEXT)
def test_the_writer_round_trips_any_key_value_and_comment(key, value, comment, doc):
    """The writer itself: any key (quoted where TOML needs it), any value TOML holds, and any comment (a line break
    in it becomes a blank, never a key) give a document that reads back as the values given."""
    out = TomlWriter()
    out.comment(comment)
    out.value(key, value, comment)
    out.unset("unset_key", comment)
    out.table("table", doc)
    out.value(key, value, comment)
    out.array_table("rows", comment)
    out.value(key, value)
    assert tomllib.loads(out.text()) == {key: value, "table": {key: value}, "rows": [{key: value}]}


def test_non_finite_numbers_are_refused_naming_the_key():
    out = TomlWriter()
    with pytest.raises(ConfigError, match="wall.damping: cannot write a non-finite number inf"):
        out.value("wall.damping", math.inf)


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_written_out_reloads_identical(name, tmp_path):
    """The scenario.toml of every preset (the resolved record beside a run) loads back to the identical
    resolved config."""
    cfg = vphri_mj.preset(name)
    path = tmp_path / "scenario.toml"
    path.write_text(scenario_to_toml(resolve(cfg), provenance=True))
    assert resolve(load_scenario_file(path)).config == resolve(cfg).config


def test_units_are_comments_where_a_reader_sees_them():
    """Readable as before: each key's unit as a comment after it, a table's description under its header, an unset
    key as a commented-out line."""
    text = scenario_to_toml(resolve(vphri_mj.preset("paper-B")), provenance=True)
    lines = text.splitlines()
    assert "t_final = 2.0  # T_f [s]" in lines
    assert "timestep = 0.001  # physics and control period [s]" in lines
    assert any(line.startswith("d_low = ") and line.endswith("# Eq. 11 lower threshold [rad]") for line in lines)
    assert "# torque_limit = ...  # motor torque limits [Nm]; unset: the actuators' force ranges" in lines
    assert lines[lines.index("[joint]") + 1] == "# The virtual flexible joint of case B (Eq. 9-11). Ignored in case A."


def test_units_are_field_metadata_on_every_key():
    """Every key a file can set has its description as metadata (no source comment is read), and its unit, where it
    has one, stands in brackets in that description: the sweep figures' axis unit is the metadata's."""
    classes = {**SECTIONS, "body": parts.BodyConfig}
    for section, cls in classes.items():
        for f in dataclasses.fields(cls):
            if (section, f.name) in PYTHON_ONLY:
                continue
            unit, doc = field_doc(cls, f.name)
            assert doc, f"{section}.{f.name} has no description"
            assert unit is None or f"[{unit}]" in doc, f"{section}.{f.name}: unit {unit!r} not in {doc!r}"
    for key in TOP_LEVEL:
        if key != "description":
            assert field_doc(C.ScenarioConfig, key)[1], key
    assert field_doc(parts.WallConfig, "stiffness")[0] == "N/m"
    assert field_doc(C.JointConfig, "kmin")[0] == "Nm/rad"
    assert field_doc(C.ScenarioConfig, "case")[0] is None


@settings(max_examples=30, deadline=None)
@given(description=TEXT, name=st.from_regex(r"[A-Za-z0-9_.-]{1,20}", fullmatch=True))
def test_a_sweep_file_round_trips_any_description(description, name):
    """sweep.toml goes through the same writer: its name and a description with any characters read back."""
    sweep = dataclasses.replace(load_sweep("speed-envelope"), description=description, name=name)
    doc = tomllib.loads(sweep_to_toml(sweep))
    doc["base"] = sweep.base
    back = sweep_from_dict(doc)
    assert (back.description, back.name, back.axes) == (description, name, sweep.axes)
