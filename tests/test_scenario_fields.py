"""The scenario keys declared once (fatcosim.scenario.config, fields): every declared key is
allowed, bounded, defaulted and written as its declaration says, through the loader."""

from __future__ import annotations

import dataclasses
import re

import pytest

from fatcosim.scenario.config import (AdaptationConfig, AdaptivePIDConfig, ControllerConfig,
                                      PlantConfig, RobustConfig, RunConfig, Scenario,
                                      SwitchedStiffnessConfig)
from fatcosim.scenario.fields import key, keys, write_fields
from fatcosim.scenario.schema import ScenarioError, load_scenario, scenario_to_dict
from test_scenario import MINIMAL, write

#: dotted table -> the dataclass declaring its keys
TABLES = {"run": RunConfig, "controller": ControllerConfig,
          "controller.adaptation": AdaptationConfig, "controller.robust": RobustConfig,
          "controller.adaptive_pid": AdaptivePIDConfig,
          "controller.switched_stiffness": SwitchedStiffnessConfig}


def declared(cls):
    return [f for f in dataclasses.fields(cls) if "scenario" in f.metadata]


@pytest.mark.parametrize("table", TABLES)
def test_an_unknown_key_lists_the_declared_keys_in_order(tmp_path, table):
    path = write(tmp_path, MINIMAL)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, [f"{table}.bogus=1"])
    assert str(info.value) == (f"{path}: {table}.bogus: unknown key; allowed: "
                               + ", ".join(keys(TABLES[table])) + " (from --set)")


def test_the_top_level_allows_the_declared_keys_and_expected(tmp_path):
    path = write(tmp_path, MINIMAL)
    with pytest.raises(ScenarioError, match=re.escape("allowed: " + ", ".join(keys(Scenario))
                                                      + ", expected_*")):
        load_scenario(path, ["bogus=1"])


@pytest.mark.parametrize("table", TABLES)
def test_every_lower_bound_is_enforced(tmp_path, table):
    """Each declared number with a constant lower bound refuses a value just below it, with
    the bound in the message; a value at or above it (as the declaration allows) loads."""
    path = write(tmp_path, MINIMAL)
    checked = 0
    for f in declared(TABLES[table]):
        spec = f.metadata["scenario"]
        lo = {op: v for op, v in spec.bounds.items() if op in ("gt", "ge") and not isinstance(v, str)}
        if spec.kind != "number" or not lo:
            continue
        ((op, bound),) = lo.items()
        below = bound - 1.0 if bound <= 0.0 else bound / 10.0
        with pytest.raises(ScenarioError) as info:
            load_scenario(path, [f"{table}.{f.name}={below!r}"])
        sign = ">" if op == "gt" else ">="
        assert f"{table}.{f.name}: must be {sign} " in str(info.value)
        ok = (bound * 2.0 if bound > 0.0 else 0.5) if op == "gt" else bound
        if table == "run":
            continue  # the run's times are checked against each other as well
        s = load_scenario(path, [f"{table}.{f.name}={ok!r}"])
        node = s
        for part in table.split("."):
            node = getattr(node, part)
        assert getattr(node, f.name) == ok
        checked += 1
    assert checked > 0 or table == "run"


@pytest.mark.parametrize("table", TABLES)
def test_an_absent_key_gets_its_declared_default(tmp_path, table):
    s = load_scenario(write(tmp_path, MINIMAL))
    node = s
    for part in table.split("."):
        node = getattr(node, part)
    text = MINIMAL
    for f in declared(TABLES[table]):
        if f.default is dataclasses.MISSING or f.metadata["scenario"].kind == "table":
            continue
        if re.search(rf"^{re.escape(f.name)} = ", text, re.M) and table in ("run", "controller"):
            continue  # the minimal file gives it
        assert getattr(node, f.name) == f.default, f.name


def test_written_keys_follow_the_declared_write_rule(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    d = scenario_to_dict(s)
    # "changed" keys at their default and "given" keys at None are left out; the rest written
    assert list(d["run"]) == ["stop_time", "step", "start_time", "t_eval", "max_force",
                              "max_torque", "max_position_error", "output_every"]
    assert "interface" not in d["plant"] and "rtol" not in d["plant"]
    assert "sigma6" not in d["controller"]["adaptation"]
    run = dataclasses.replace(s.run, strict=True, timeout=5.0, coupling="jacobi")
    assert write_fields(run)["strict"] is True and write_fields(run)["timeout"] == 5.0
    assert write_fields(run)["coupling"] == "jacobi"
    assert write_fields(dataclasses.replace(s.plant, rtol=1e-6)) == {"rtol": 1e-6}
    assert write_fields(PlantConfig()) == {}


def test_a_declaration_names_a_known_kind():
    with pytest.raises(ValueError, match="bad declaration"):
        key("float", 1.0)
    with pytest.raises(ValueError, match="bad declaration"):
        key("number", 1.0, write="sometimes")
