"""`fatcosim inspect` (issue 11, item 1) on our FMU, the PythonFMU finger and the stub."""
from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.plant.fmu import CONTRACT, PlantError
from fatcosim.plant.inspect import DEFAULT_LINKS, PlantSetup, _tokens, inspect_fmu
from fatcosim.scenario import schema
from fatcosim.plant.environment import env_parameters
from fatcosim.scenario.schema import PlantVariable, load_scenario

ROOT = Path(__file__).resolve().parents[1]
PY_SCENARIO = ROOT / "scenarios" / "examples" / "4.1_ke40k_pythonfmu.toml"
KE40K = ROOT / "scenarios" / "paper" / "4.1_ke40k.toml"
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fmu_edit import rewrite_model_description  # noqa: E402

pytest.importorskip("pythonfmu")
DEG = math.pi / 180


def setup_of(s):
    return PlantSetup(s.plant.parameters, s.plant.variables, s.plant.parameter_names,
                      env_parameters(s), tuple(s.controller.kinematics), "s.toml",
                      s.plant.interface, s.plant.rtol)


@pytest.mark.parametrize("name, tokens", [
    ("tip_vx", ("tip", "vx")), ("angle1", ("angle", "1")), ("der(q1)", ("der", "q", "1")),
    ("tipForceX", ("tip", "force", "x")), ("wall_x_t[3]", ("wall", "x", "t", "3")),
])
def test_tokens(name, tokens):
    assert _tokens(name) == tokens


def test_default_links_are_the_schemas():
    assert DEFAULT_LINKS == (schema.DEFAULT_L1, schema.DEFAULT_L2)


def test_lists_every_variable(py_plants):
    from fmpy import read_model_description
    ins = inspect_fmu(py_plants["finger"])
    md = read_model_description(str(py_plants["finger"]))
    assert [v.name for v in ins.variables] == [v.name for v in md.modelVariables]
    row = {v.name: v for v in ins.variables}["link_1"]
    assert (row.causality, row.variability, row.type, row.start) == ("parameter", "fixed", "Real", "0.045")
    text = "\n".join(ins.lines())
    assert all(f"  {v.name} " in text for v in md.modelVariables)


def test_proposes_the_example_mapping_except_what_it_marks(py_plants):
    """The draft, with its CHECK points settled as the marks say (the sign), is the mapping
    that a person wrote by hand in scenarios/examples/4.1_ke40k_pythonfmu.toml."""
    ins = inspect_fmu(py_plants["finger"], probe=True)
    by = {p.contract.name: p for p in ins.proposals}
    hand = load_scenario(PY_SCENARIO).plant
    assert {k: p.fmu_name for k, p in by.items()} == {k: v.name for k, v in hand.variables.items()}
    # degrees: settled by the probe's forward kinematics (no units declared)
    assert ins.probe.angles == "deg" and ins.probe.tip_error["deg"] < 1e-12
    assert ins.probe.tip_error["rad"] > 1e-2
    for k in ("q1", "q2", "dq1", "dq2"):
        assert by[k].factor == DEG and "degrees" not in by[k].uncertain
    # the sign cannot be known from the description: marked, not guessed
    assert by["f_e"].uncertain == ["sign"] and by["f_e"].factor == 1.0
    draft = tomllib.loads(ins.draft())
    variables = draft["plant"]["variables"]
    variables["f_e"] = {"name": variables["f_e"], "factor": -1.0}  # the CHECK sign, settled
    drafted = {k: PlantVariable(v) if isinstance(v, str) else PlantVariable(v["name"], v["factor"])
               for k, v in variables.items()}
    assert drafted == hand.variables
    # [plant.parameter_names]: the wall and the link lengths, as written by hand
    assert draft["plant"]["parameter_names"] == {k: v for k, v in hand.parameter_names.items()
                                                 if k != "h_int"}
    assert "# CHECK sign" in ins.draft() and ins.environment == "renamed"


def test_without_probe_degrees_are_marked_uncertain(py_plants):
    by = {p.contract.name: p for p in inspect_fmu(py_plants["finger"]).proposals}
    for k in ("q1", "q2", "dq1", "dq2"):
        assert by[k].factor == 1.0 and by[k].uncertain == ["degrees"]
    assert by["tau1"].uncertain == [] and by["x"].uncertain == []


def test_our_fmu_needs_no_mapping(plant_fmu):
    ins = inspect_fmu(plant_fmu, probe=True)
    assert all(p.how == "same name" and p.fmu_name == p.contract.name for p in ins.proposals)
    # its f_e description says "exerts on the wall": no sign doubt
    assert all(p.uncertain == [] for p in ins.proposals)
    assert ins.environment == "all" and ins.parameter_names == {}
    assert ins.probe.angles == "rad" and ins.probe.tip_error["rad"] < 1e-15
    assert "[plant.variables]\n# every contract variable has its own name" in ins.draft()


def test_fmi3_fmu(tmp_path):
    from fatcosim.plant.build import build_fmu3
    fmu = build_fmu3(tmp_path / "FingerPlant3.fmu", force=True)
    ins = inspect_fmu(fmu, probe=True)
    assert ins.fmi_version == "3.0" and ins.interfaces == ["Co-Simulation"]
    assert all(p.how == "same name" for p in ins.proposals)
    assert ins.probe.angles == "rad" and ins.probe.values["x"] == 0.034


def test_model_exchange_only_fmu(plant_fmu, tmp_path):
    import re
    me = rewrite_model_description(plant_fmu, tmp_path / "me.fmu", lambda x: re.sub(
        r"\s*<CoSimulation.*?</CoSimulation>", "", x, flags=re.S))
    ins = inspect_fmu(me, probe=True)
    assert ins.interfaces == ["Model Exchange"]
    assert all(p.how == "same name" for p in ins.proposals)
    assert ins.probe.error == "the probe needs a co-simulation interface"


def test_scenario_check_uses_the_scenarios_interface(plant_fmu, tmp_path, capsys):
    """`inspect --scenario` checks the interface the run would drive: [plant] interface = "cs" on
    an FMU that offers only Model Exchange is refused before a run, as the run refuses it."""
    import re
    from fatcosim.cli import main
    me = rewrite_model_description(plant_fmu, tmp_path / "me.fmu", lambda x: re.sub(
        r"\s*<CoSimulation.*?</CoSimulation>", "", x, flags=re.S))
    cs = load_scenario(KE40K, [f"plant.fmu='{me}'", 'plant.interface="cs"'])
    assert inspect_fmu(me, setup_of(cs)).check == [
        "has no co-simulation interface (it offers Model Exchange); fatcosim runs FMI 2.0/3.0 "
        "co-simulation and FMI 2.0 Model Exchange FMUs"]
    auto = load_scenario(KE40K, [f"plant.fmu='{me}'"])
    assert inspect_fmu(me, setup_of(auto)).check == []  # "auto" takes Model Exchange
    assert main(["inspect", str(me), "--scenario", str(KE40K), "--set", 'plant.interface="cs"']) != 0
    assert "has no co-simulation interface" in capsys.readouterr().out


def test_declared_units_give_the_factor(plant_fmu, tmp_path):
    deg = rewrite_model_description(plant_fmu, tmp_path / "deg.fmu", lambda x: x.replace(
        '<Unit name="rad"><BaseUnit rad="1"/></Unit>',
        '<Unit name="rad"><BaseUnit rad="1"/></Unit><Unit name="deg"><BaseUnit rad="1" '
        'factor="0.017453292519943295"/></Unit>').replace(
        'description="joint 1 angle from +x">\n      <Real unit="rad"/>',
        'description="joint 1 angle from +x">\n      <Real unit="deg"/>'))
    by = {p.contract.name: p for p in inspect_fmu(deg).proposals}
    assert by["q1"].factor == 0.017453292519943295 and by["q1"].uncertain == []
    assert "factor from the FMU's unit 'deg'" in by["q1"].notes


def test_stub_explains_what_is_wrong(py_plants):
    ins = inspect_fmu(py_plants["stub"])
    by = {p.contract.name: p for p in ins.proposals}
    assert all(by[c.name].fmu_name is None for c in CONTRACT)
    assert "the FMU's 'tau1' is a Real output, not a Real input" in by["tau1"].notes
    assert "the FMU's 'q1' is an Integer output, not a Real output" in by["q1"].notes
    assert "the FMU's 'f_e' is a Real parameter, not a Real output" in by["f_e"].notes
    assert ins.environment == "none"
    # nothing of the contract fits, so no word on a wall of its own (issue 23: BouncingBall was told
    # it "brings its own wall"); the verdict gives the reasons instead
    assert "Leave [environment] out" not in ins.draft()
    assert ins.verdict.text.startswith("not a finger plant: no Real input fits tau1, tau2")


def test_scenario_check_without_running(py_plants):
    good = load_scenario(PY_SCENARIO, [f"plant.fmu={py_plants['finger']}"])
    ins = inspect_fmu(py_plants["finger"], setup_of(good))
    assert ins.check == [] and "  OK: the mapping meets the plant contract" in ins.lines()
    bad = load_scenario(KE40K, [f"plant.fmu={py_plants['finger']}"])
    ins = inspect_fmu(py_plants["finger"], setup_of(bad))
    assert len(ins.check) == 11 and ins.check[0].startswith("tau1: missing")
    assert "  11 problem(s): the run would be refused" in ins.lines()
    # the kinematics comparison a run would make, before it
    kin = load_scenario(PY_SCENARIO, [f"plant.fmu={py_plants['finger']}",
                                      "controller.kinematics.l2=0.04"])
    ins = inspect_fmu(py_plants["finger"], setup_of(kin))
    assert ins.check == [] and ins.check_notes == [
        "controller.kinematics.l2 = 0.04 m, but the plant's link_2 is 0.035"]


def test_contract_error_points_to_inspect(py_plants):
    from fatcosim.plant.fmu import FMUPlant
    with pytest.raises(PlantError) as info:
        FMUPlant(py_plants["finger"])
    e = info.value
    assert f"`fatcosim inspect {py_plants['finger']}` lists the FMU's variables" in str(e)
    # one problem a line for the terminal, each with the FMU's likely name
    assert e.lines()[1] == ("  - tau1: missing (expected a Real input [N.m], the FMU has no "
                            "variable 'tau1'; maybe 'torque_1'?)")
    assert len(e.lines()) == 12


def test_cli_inspect(py_plants, capsys):
    fmu = str(py_plants["finger"])
    assert main(["inspect", fmu]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{fmu}: FMI 2.0 Co-Simulation, model 'FingerPlantPy', made by PythonFMU")
    assert "Draft for the scenario file" in out
    assert main(["inspect", fmu, "--draft"]) == 0
    tomllib.loads(capsys.readouterr().out)  # valid TOML, to redirect into a file
    assert main(["inspect", "--scenario", str(PY_SCENARIO), "--set", f"plant.fmu={fmu}"]) == 0
    assert "OK: the mapping meets the plant contract" in capsys.readouterr().out
    assert main(["inspect", fmu, "--scenario", str(KE40K)]) == 1
    assert main(["inspect", str(py_plants["finger"]) + ".missing"]) == 2
    assert "no such FMU file" in capsys.readouterr().err
    assert main(["inspect"]) == 2


def test_cli_inspect_help(capsys):
    with pytest.raises(SystemExit):
        main(["inspect", "--help"])
    out = capsys.readouterr().out
    assert "exit status" in out and "--probe" in out and "CHECK" in out


def test_probe_failure_is_reported_not_raised(py_plants, tmp_path):
    # a binary that cannot be loaded: the child fails, the inspection goes on
    broken = rewrite_model_description(py_plants["finger"], tmp_path / "b.fmu",
                                       lambda x: x.replace('modelIdentifier="FingerPlantPy"',
                                                           'modelIdentifier="Nope"'))
    ins = inspect_fmu(broken, probe=True)
    assert ins.probe.error and ins.probe.angles == "unknown"
    assert any(line.startswith("Probe (initialised in a child process): failed:") for line in ins.lines())


# --------------------------------------------------------------------------- the verdict (issue 23, item 3)
# FMUs that are not fingers, written here as bare model descriptions (inspect reads nothing else
# without --probe): the shapes of the Reference FMUs BouncingBall (outputs h, v, no inputs),
# StateSpace (array input u and output y) and Clocks (Scheduled Execution with an input clock).

_FMI3 = ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="3.0" '
         'modelName="{name}" instantiationToken="{{00000000-0000-0000-0000-000000000000}}">\n{body}\n'
         '</fmiModelDescription>\n')
_BOUNCING = """<ModelExchange modelIdentifier="BouncingBall"/><CoSimulation modelIdentifier="BouncingBall"/>
<ModelVariables>
 <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
 <Float64 name="h" valueReference="1" causality="output" variability="continuous" initial="exact" start="1"/>
 <Float64 name="der(h)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
 <Float64 name="v" valueReference="3" causality="output" variability="continuous" initial="exact" start="0"/>
 <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" derivative="3"/>
 <Float64 name="g" valueReference="5" causality="parameter" variability="fixed" start="-9.81"/>
</ModelVariables>
<ModelStructure><Output valueReference="1"/><Output valueReference="3"/>
 <ContinuousStateDerivative valueReference="2"/><ContinuousStateDerivative valueReference="4"/>
 <InitialUnknown valueReference="2"/><InitialUnknown valueReference="4"/></ModelStructure>"""
_STATESPACE = """<CoSimulation modelIdentifier="StateSpace"/>
<ModelVariables>
 <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
 <UInt64 name="m" valueReference="1" causality="structuralParameter" variability="fixed" start="3"/>
 <Float64 name="u" valueReference="9" causality="input" start="1 2 3"><Dimension valueReference="1"/></Float64>
 <Float64 name="y" valueReference="10" causality="output"><Dimension valueReference="1"/></Float64>
</ModelVariables>
<ModelStructure><Output valueReference="10"/></ModelStructure>"""
_CLOCKS = """<ScheduledExecution modelIdentifier="Clocks"/>
<ModelVariables>
 <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
 <Clock name="inClock1" valueReference="1001" causality="input" intervalVariability="countdown"/>
 <Int32 name="ticks" valueReference="2001" causality="output" variability="discrete" clocks="1001"/>
</ModelVariables>
<ModelStructure><Output valueReference="2001"/></ModelStructure>"""


def _bare_fmu(path: Path, name: str, body: str) -> Path:
    import zipfile
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", _FMI3.format(name=name, body=body))
    return path


def test_verdict_of_our_fmu_is_usable(plant_fmu, capsys):
    ins = inspect_fmu(plant_fmu)
    assert ins.verdict.kind == "usable" and ins.verdict.serves
    assert main(["inspect", str(plant_fmu)]) == 0
    assert capsys.readouterr().out.rstrip().splitlines()[-1] == f"Verdict: {ins.verdict.text}"


def test_verdict_bouncing_ball_is_not_a_finger(tmp_path, capsys):
    fmu = _bare_fmu(tmp_path / "BouncingBall.fmu", "BouncingBall", _BOUNCING)
    ins = inspect_fmu(fmu)
    assert ins.verdict.kind == "not a finger plant"
    assert ins.verdict.text == ("not a finger plant: no Real input fits tau1, tau2; no Real output fits "
                                "q1, q2, dq1, dq2, x, y, vx, vy, f_e")
    out = "\n".join(ins.lines())
    assert "brings its own wall" not in out and "brings its own wall" not in ins.draft()
    assert main(["inspect", str(fmu)]) == 1
    assert capsys.readouterr().out.rstrip().splitlines()[-1].startswith("Verdict: not a finger plant: ")


def test_arrays_are_flagged_not_mapped(tmp_path):
    """StateSpace's array output ``y`` has a contract variable's name: it is flagged, and the
    contract's y is left unmapped (a run refuses an array)."""
    ins = inspect_fmu(_bare_fmu(tmp_path / "StateSpace.fmu", "StateSpace", _STATESPACE))
    by = {p.contract.name: p for p in ins.proposals}
    assert by["y"].fmu_name is None
    assert "the FMU's 'y' is an array; a contract variable is a scalar" in by["y"].notes
    assert [n for n, _ in ins.unmappable] == ["u", "y"]
    assert "same name, no entry needed: y" not in ins.draft()
    assert not ins.verdict.serves


def test_clocks_fmu_gives_its_reasons(tmp_path, capsys):
    fmu = _bare_fmu(tmp_path / "Clocks.fmu", "Clocks", _CLOCKS)
    assert main(["inspect", str(fmu)]) == 1
    out = capsys.readouterr().out
    assert "  inClock1: a clock" in out
    last = out.rstrip().splitlines()[-1]
    assert last.startswith("Verdict: not a finger plant: no co-simulation interface (it offers "
                           "Scheduled Execution)")


def test_verdict_needs_a_mapping_names_what_to_write(py_plants, capsys):
    """The PythonFMU finger has other names: a complete mapping is found (exit 0), and the verdict
    names the entries and what to check, as the draft does."""
    ins = inspect_fmu(py_plants["finger"])
    assert ins.verdict.kind == "needs mapping" and ins.verdict.serves
    entries = [p for p in ins.proposals if p.needs_entry]
    assert entries and all(f"{p.contract.name} = {p.fmu_name}" in ins.verdict.text for p in entries[:6])
    marked = [p.contract.name for p in ins.proposals if p.uncertain and p.fmu_name]
    assert ("CHECK" in ins.verdict.text) == bool(marked)
    assert main(["inspect", str(py_plants["finger"]), "--draft"]) == 0
    captured = capsys.readouterr()
    tomllib.loads(captured.out)  # stdout stays the TOML alone
    assert captured.err.strip() == f"verdict: {ins.verdict.text}"


def test_verdict_with_a_refused_scenario_mapping(py_plants):
    ins = inspect_fmu(py_plants["finger"], setup_of(load_scenario(KE40K)))
    assert ins.check and ins.verdict.kind == "mapping refused" and not ins.verdict.serves
    assert f"{len(ins.check)} problem(s)" in ins.verdict.text
