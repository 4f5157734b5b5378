"""The FAT controller as an FMI 2.0 or 3.0 co-simulation FMU, built from C (docs/export.md).

``plant_src/FatController/`` holds the model (``model.c``: the parameters, the reference profiles
and the kernel's state derived from them) and the FMI layers (``fc_fmu.c`` on the framework shared with the plant, ``plant_src/common/``,
and ``fmi2_glue.c`` / ``fmi3_glue.c``); the control sample
is the kernel fatcosim's own master runs (``control/fast_kernel/fat_kernel.c``), compiled into the
FMU with its symbols hidden. This module writes the model description, with the scenario's values
as the start values of the parameters, and builds the FMU with the plant's build machinery
(`fatcosim.plant.build.pack_fmu`).

Variables (value references: inputs from 1, outputs from 10, Real parameters from 100, Integer
parameters from 1000, in the order of the enums of ``model.h``, which :data:`REALS` and
:data:`INTEGERS` repeat):

- inputs ``q1 q2 dq1 dq2 f_e`` (the tip x, y, vx, vy follow from q, dq and l1, l2 inside);
- outputs ``tau1 tau2`` and, for plots, ``f_d x_d y_d e_f`` and the recorded controller state;
- parameters: every gain, the adaptation gains Q^-1, sigma, the robust term, the basis, k'_e and
  x'_e, the law variant, the sample period h, the contact threshold, and each reference profile
  by its defining numbers (a linear table of up to 32 rows ``<p>_t[i]``, ``<p>_v[i]``, offset, a
  sinusoid, up to 4 more, a chirp; or a quintic ``<p>_v0 .. <p>_t1``). The FMU derives what the
  kernel needs from them (slopes, angular frequencies, the free-space roots, the weights' rate
  constants) at initialization, as `fatcosim.control.fast` does.
"""

from __future__ import annotations

import math
import xml.sax.saxutils as su
from pathlib import Path

from ..scenario.profiles import Profile, Quintic
from ..scenario.schema import Scenario
from . import ExportError

__all__ = ["start_header", "REALS", "INTEGERS", "INPUTS", "OUTPUTS", "MAX_ROWS", "MAX_SINES", "MAX_BASIS",
           "MODEL_IDENTIFIER", "GENERATION_TOOL", "guid", "CARRIED_LAWS", "start_values", "model_description",
           "build_controller_fmu", "controller_dir"]

MODEL_IDENTIFIER = "FatController"
#: generationTool of the controller FMU's model description (how an FMU of ours is recognised).
GENERATION_TOOL = "fatcosim export controller"
MAX_ROWS, MAX_SINES, MAX_BASIS = 32, 4, 64  # model.h FC_MAX_ROWS, FC_MAX_SINES, FC_MAX_BASIS
#: controller.law values the FMU carries (impedance: FAT with every Q^-1 = 0, as fatcosim runs B0).
CARRIED_LAWS = ("fat", "impedance")

INPUTS = (("q1", "rad", "joint 1 angle"), ("q2", "rad", "joint 2 angle"),
          ("dq1", "rad/s", "joint 1 rate"), ("dq2", "rad/s", "joint 2 rate"),
          ("f_e", "N", "measured contact force (positive pushing)"))
OUTPUTS = (("tau1", "N.m", "joint 1 torque command"), ("tau2", "N.m", "joint 2 torque command"),
           ("f_d", "N", "desired force (0 before contact)"), ("x_d", "m", "desired x"),
           ("y_d", "m", "desired y"), ("e_f", "N", "force error f_e - f_d (f_e before contact)"),
           ("contact", "1", "1 from the first sample with f_e above the threshold"),
           ("xr_dot", "m/s", "reference velocity x (58)"), ("yr_dot", "m/s", "reference velocity y"),
           ("z_x", "m/s", "Z x (58)"), ("z_y", "m/s", "Z y"),
           ("omega_sum", "m", "sum of the compensators Omega (9)"),
           ("w_norm", "1", "norm of all weights"), ("w6_norm", "1", "|W6| or ||W6v||"))

_PROFILE_REALS = (["offset", "amplitude", "period", "phase", "start", "chirp_amplitude",
                   "chirp_f0", "chirp_rate", "chirp_t0", "v0", "v1", "t0", "t1"]
                  + [f"t[{i}]" for i in range(1, MAX_ROWS + 1)]
                  + [f"v[{i}]" for i in range(1, MAX_ROWS + 1)]
                  + [f"sine_{k}[{i}]" for k in ("amplitude", "period", "phase")
                     for i in range(1, MAX_SINES + 1)])
PROFILES = ("xd", "yd", "fd")
#: Real parameters in value-reference order (model.h R_*, then the three profiles' P_*).
REALS = tuple(["h", "l1", "l2", "contact_threshold", "k_e_guess", "x_e_guess", "k_f",
               "B_d_x", "B_d_y", "K_d_x", "K_d_y", "M_d_x", "M_d_y",
               "K_x", "K_y", "K1_x", "K1_y", "K2_x", "K2_y", "K3_x", "K3_y", "dz_x", "dz_y",
               "Q1", "Q2", "Q3", "Q4", "Q6", "Q6v", "Q7v", "sigma", "sigma6",
               "rob_delta", "rob_delta_ef", "basis_period"]
              + [f"{p}_{n}" for p in PROFILES for n in _PROFILE_REALS])
#: Integer parameters in value-reference order (model.h I_*, then the profiles' PI_*).
INTEGERS = tuple(["n_basis", "variant", "root_x", "root_y", "rob_sgn"]
                 + [f"{p}_{n}" for p in PROFILES for n in ("kind", "n", "sines_n")])

_DESCRIPTIONS = {
    "h": "sample period = the master's communication step [s]",
    "l1": "link 1 length of the kinematics [m]", "l2": "link 2 length [m]",
    "contact_threshold": "contact latches at the first f_e above it [N]",
    "k_e_guess": "k'_e, the designer's stiffness guess [N/m]", "x_e_guess": "x'_e [m]",
    "k_f": "force gain of the target impedance (53)", "basis_period": "T_F of the basis Z(t) [s]",
    "n_basis": "terms of the Fourier basis Z(t)",
    "variant": "0 constant stiffness (8)-(10), 1 time-varying stiffness (35)-(36)",
    "root_x": "free-space root of x: 0 slow, 1 fast (55)", "root_y": "as root_x, for y",
    "rob_sgn": "robust term (31): 0 continuous, 1 sgn", "rob_delta": "robust gain delta (31)",
    "rob_delta_ef": "boundary layer of the continuous robust term [N]",
    "sigma": "sigma-modification (32) of the linear laws", "sigma6": "sigma of the stiffness law",
}
_UNITS = {"h": "s", "l1": "m", "l2": "m", "contact_threshold": "N", "k_e_guess": "N/m",
          "x_e_guess": "m", "basis_period": "s"}


def controller_dir() -> Path:
    """``plant_src/FatController`` (of the checkout, or of the installed package's data)."""
    from ..plant.build import PLANT_SRC
    return PLANT_SRC / MODEL_IDENTIFIER


def _profile_values(key: str, prefix: str, p) -> tuple[dict, dict]:
    reals: dict[str, float] = {f"{prefix}_period": 1.0, f"{prefix}_start": -math.inf,
                               f"{prefix}_t1": 1.0}
    reals.update({f"{prefix}_sine_period[{i}]": 1.0 for i in range(1, MAX_SINES + 1)})
    ints = {f"{prefix}_kind": 1, f"{prefix}_n": 0, f"{prefix}_sines_n": 0}
    if type(p) is Quintic:
        ints[f"{prefix}_kind"] = 2
        reals.update({f"{prefix}_v0": p.v0, f"{prefix}_v1": p.v1, f"{prefix}_t0": p.t0,
                      f"{prefix}_t1": p.t1})
        return reals, ints
    if type(p) is not Profile:
        raise ExportError(f"{key}: a {type(p).__name__} profile cannot be carried by the "
                          "controller FMU (a table, sinusoids and a chirp, or a quintic)")
    if p.interpolation != "linear":
        raise ExportError(f"{key}.interpolation: {p.interpolation!r} cannot be carried by the "
                          "controller FMU (its tables are linear)")
    if len(p.table) > MAX_ROWS:
        raise ExportError(f"{key}: a table of {len(p.table)} rows cannot be carried by the "
                          f"controller FMU (at most {MAX_ROWS})")
    if len(p.sines) > MAX_SINES:
        raise ExportError(f"{key}.sines: {len(p.sines)} sinusoids cannot be carried by the "
                          f"controller FMU (at most {MAX_SINES} beyond the first)")
    ints[f"{prefix}_n"], ints[f"{prefix}_sines_n"] = len(p.table), len(p.sines)
    for i, (t, v) in enumerate(p.table, 1):
        reals[f"{prefix}_t[{i}]"], reals[f"{prefix}_v[{i}]"] = t, v
    for i, s in enumerate(p.sines, 1):
        reals[f"{prefix}_sine_amplitude[{i}]"] = s.amplitude
        reals[f"{prefix}_sine_period[{i}]"] = s.period
        reals[f"{prefix}_sine_phase[{i}]"] = s.phase
    reals.update({f"{prefix}_offset": p.offset, f"{prefix}_amplitude": p.amplitude,
                  f"{prefix}_period": p.period, f"{prefix}_phase": p.phase,
                  f"{prefix}_start": p.start})
    if p.chirp is not None:
        reals.update({f"{prefix}_chirp_amplitude": p.chirp.amplitude,
                      f"{prefix}_chirp_f0": p.chirp.f0, f"{prefix}_chirp_rate": p.chirp.rate,
                      f"{prefix}_chirp_t0": p.chirp.t0})
    return reals, ints


def start_values(scenario: Scenario) -> tuple[dict[str, float], dict[str, int]]:
    """The FMU's parameters for ``scenario``: (Real values, Integer values) by name, every one
    of :data:`REALS` and :data:`INTEGERS`.

    Raises
    ------
    ExportError
        For what the FMU cannot carry: a law without a C kernel, a force-sensor model (the
        FMU takes f_e as measured), a profile other than a linear table with sinusoids and a
        chirp or a quintic, or more rows, sinusoids or basis terms than the FMU holds.
    """
    from ..control.sensor import ForceSensor

    c, a, r = scenario.controller, scenario.controller.adaptation, scenario.references
    if c.law not in CARRIED_LAWS:
        raise ExportError(f"controller.law: {c.law!r} cannot be carried by the controller FMU "
                          f"(it holds the C kernel of {' and '.join(CARRIED_LAWS)})")
    sensor = ForceSensor(scenario.sensor, scenario.run.step)
    if not sensor.perfect:
        raise ExportError("sensor: a force-sensor model cannot be carried by the controller FMU "
                          "(its input f_e is the measured force: model the sensor in the "
                          "importing tool)")
    if c.n_basis > MAX_BASIS:
        raise ExportError(f"controller.n_basis: {c.n_basis} cannot be carried by the controller "
                          f"FMU (at most {MAX_BASIS})")
    q = {k: getattr(a, k) for k in ("Q1", "Q2", "Q3", "Q4", "Q6", "Q6v", "Q7v")}
    if c.law == "impedance":  # B0: the FAT law with every adaptation gain 0 (control/fast.py)
        q = dict.fromkeys(q, 0.0)
    reals: dict[str, float] = {
        "h": scenario.run.step, "l1": c.kinematics.l1, "l2": c.kinematics.l2,
        "contact_threshold": sensor.threshold, "k_e_guess": c.k_e_guess,
        "x_e_guess": c.x_e_guess, "k_f": c.k_f, "basis_period": c.basis_period,
        "sigma": a.sigma, "sigma6": a.sigma if a.sigma6 is None else a.sigma6,
        "rob_delta": c.robust.delta, "rob_delta_ef": c.robust.delta_ef, **q}
    for name in ("B_d", "K_d", "M_d", "K", "K1", "K2", "K3", "dz"):
        reals[f"{name}_x"], reals[f"{name}_y"] = getattr(c, name)
    ints = {"n_basis": c.n_basis, "variant": 1 if c.variant == "varying_stiffness" else 0,
            "root_x": 1 if c.free_space_root[0] == "fast" else 0,
            "root_y": 1 if c.free_space_root[1] == "fast" else 0,
            "rob_sgn": 1 if c.robust.function == "sgn" else 0}
    for key, prefix, p in (("references.x_d", "xd", r.x_d), ("references.y_d", "yd", r.y_d),
                           ("references.f_d", "fd", r.f_d)):
        pr, pi = _profile_values(key, prefix, p)
        for name in _PROFILE_REALS:
            reals.setdefault(f"{prefix}_{name}", 0.0)
        reals.update(pr)
        ints.update(pi)
    assert set(reals) == set(REALS) and set(ints) == set(INTEGERS)
    return reals, ints


def _real(v: float) -> str:
    if v == -math.inf:
        return "-INF"
    return repr(float(v))


def guid(scenario: Scenario, fmi: int = 2, feedthrough: bool = False) -> str:
    """The FMU's guid (FMI 3.0: instantiationToken): a hash of its sources, start values, FMI
    version and variant, so that FMUs exported with other values (or from other sources, or
    of the other variant) never share one (tools cache FMUs by guid)."""
    from ..native import sha256

    digest = sha256(start_header(scenario, with_guid=False).encode())
    if (fmi, feedthrough) != (2, False):  # the FMI 2.0 default variant keeps its guid
        digest.update(f"fmi{fmi} feedthrough={int(feedthrough)}".encode())
    src = controller_dir()
    kernel = Path(__file__).resolve().parents[1] / "control" / "fast_kernel"
    common = src.parent / "common"
    for f in [*(src / n for n in (*SOURCES, *HEADERS, "fmi3_glue.c")),
              *(common / n for n in (*COMMON, *COMMON3)),
              kernel / "fat_kernel.c", kernel / "fat_kernel.h"]:
        digest.update(f.read_bytes())
    h = digest.hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def _common_elements(scenario: Scenario, units, rows) -> str:
    """What the FMI 2.0 and 3.0 model descriptions share between the interface element and
    ModelStructure: the units, the log categories, the default experiment, the variables."""
    unit_defs = "\n".join(f"    <Unit name={su.quoteattr(u)}/>" for u in units)
    r = scenario.run
    return f"""  <UnitDefinitions>
{unit_defs}
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
    <Category name="logAll"/>
  </LogCategories>
  <DefaultExperiment startTime="{r.start_time!r}" stopTime="{r.stop_time!r}" stepSize="{r.step!r}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>"""


def model_description(scenario: Scenario, fmi: int = 2, feedthrough: bool = False) -> str:
    """``modelDescription.xml`` of the controller FMU with ``scenario``'s start values: FMI
    ``fmi`` (2 or 3); with ``feedthrough``, every output depends on every input (ModelStructure
    says so; see `build_controller_fmu`)."""
    if fmi == 3:
        return _model_description3(scenario, feedthrough)
    if fmi != 2:
        raise ExportError(f"--fmi: {fmi!r} is not an FMI version the controller FMU is built for "
                          "(2 or 3)")
    reals, ints = start_values(scenario)
    q = su.quoteattr
    rows, index = [], 0
    outputs, inputs = [], []

    def var(name, vr, causality, variability, body, description="", initial=None):
        nonlocal index
        index += 1
        ini = f" initial={q(initial)}" if initial else ""
        desc = f" description={q(description)}" if description else ""
        rows.append(f"    <ScalarVariable name={q(name)} valueReference=\"{vr}\" "
                    f"causality=\"{causality}\" variability=\"{variability}\"{ini}{desc}>\n"
                    f"      {body}\n    </ScalarVariable>")
        return index

    for k, (name, unit, desc) in enumerate(INPUTS):
        inputs.append(var(name, 1 + k, "input", "continuous",
                          f'<Real unit="{unit}" start="0.0"/>', desc))
    for k, (name, unit, desc) in enumerate(OUTPUTS):
        outputs.append(var(name, 10 + k, "output", "discrete", f'<Real unit="{unit}"/>', desc,
                           initial="calculated"))
    for k, name in enumerate(REALS):
        unit = _UNITS.get(name)
        u = f' unit="{unit}"' if unit else ""
        var(name, 100 + k, "parameter", "fixed", f"<Real{u} start=\"{_real(reals[name])}\"/>",
            _DESCRIPTIONS.get(name, ""), initial="exact")
    for k, name in enumerate(INTEGERS):
        var(name, 1000 + k, "parameter", "fixed", f"<Integer start=\"{ints[name]}\"/>",
            _DESCRIPTIONS.get(name, ""), initial="exact")
    units = sorted({u for _, u, _ in INPUTS + OUTPUTS} | set(_UNITS.values()))
    deps = " ".join(str(i) for i in inputs) if feedthrough else ""
    out_unknowns = "\n".join(f'      <Unknown index="{i}" dependencies="{deps}"/>' for i in outputs)
    init_unknowns = "\n".join(
        f'      <Unknown index="{i}" dependencies="{deps}"/>' if feedthrough else f'      <Unknown index="{i}"/>'
        for i in outputs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="{MODEL_IDENTIFIER}"
  guid="{guid(scenario, 2, feedthrough)}"
  description={q(_description(scenario, feedthrough))}
  author="fatcosim"
  license="MIT"
  generationTool="{GENERATION_TOOL}"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="{MODEL_IDENTIFIER}"
    canHandleVariableCommunicationStepSize="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    canNotUseMemoryManagementFunctions="false"/>
{_common_elements(scenario, units, rows)}
  <ModelStructure>
    <Outputs>
{out_unknowns}
    </Outputs>
    <InitialUnknowns>
{init_unknowns}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def _description(scenario: Scenario, feedthrough: bool) -> str:
    return (f"FAT adaptive force-tracking impedance controller of scenario {scenario.name}"
            + (" (direct feedthrough: the outputs at t_k from the inputs set at t_k)"
               if feedthrough else ""))


def _model_description3(scenario: Scenario, feedthrough: bool) -> str:
    """The FMI 3.0 ``modelDescription.xml``: the variables of the FMI 2.0 one (value
    references, names, units, start values), as Float64 and Int32."""
    reals, ints = start_values(scenario)
    q = su.quoteattr
    rows = []

    def var(tag, name, vr, causality, variability, attrs="", description="", initial=None):
        ini = f" initial={q(initial)}" if initial else ""
        desc = f" description={q(description)}" if description else ""
        rows.append(f"    <{tag} name={q(name)} valueReference=\"{vr}\" causality=\"{causality}\" "
                    f"variability=\"{variability}\"{ini}{attrs}{desc}/>")

    in_vrs = [1 + k for k in range(len(INPUTS))]
    out_vrs = [10 + k for k in range(len(OUTPUTS))]
    var("Float64", "time", 0, "independent", "continuous", ' unit="s"',
        "the controller's time t_start + k h (read only)")
    for k, (name, unit, desc) in enumerate(INPUTS):
        var("Float64", name, 1 + k, "input", "continuous", f' unit="{unit}" start="0.0"', desc)
    for k, (name, unit, desc) in enumerate(OUTPUTS):
        var("Float64", name, 10 + k, "output", "discrete", f' unit="{unit}"', desc,
            initial="calculated")
    for k, name in enumerate(REALS):
        unit = _UNITS.get(name)
        u = f' unit="{unit}"' if unit else ""
        var("Float64", name, 100 + k, "parameter", "fixed", f'{u} start="{_real(reals[name])}"',
            _DESCRIPTIONS.get(name, ""), initial="exact")
    for k, name in enumerate(INTEGERS):
        var("Int32", name, 1000 + k, "parameter", "fixed", f' start="{ints[name]}"',
            _DESCRIPTIONS.get(name, ""), initial="exact")
    units = sorted({u for _, u, _ in INPUTS + OUTPUTS} | set(_UNITS.values()) | {"s"})
    deps = f' dependencies="{" ".join(map(str, in_vrs))}"' if feedthrough else ' dependencies=""'
    structure = "\n".join(f'    <Output valueReference="{v}"{deps}/>' for v in out_vrs)
    structure += "\n" + "\n".join(
        f'    <InitialUnknown valueReference="{v}"{deps if feedthrough else ""}/>' for v in out_vrs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="{MODEL_IDENTIFIER}"
  instantiationToken="{guid(scenario, 3, feedthrough)}"
  description={q(_description(scenario, feedthrough))}
  author="fatcosim"
  license="MIT"
  generationTool="{GENERATION_TOOL}"
  variableNamingConvention="structured">
  <CoSimulation
    modelIdentifier="{MODEL_IDENTIFIER}"
    canHandleVariableCommunicationStepSize="false"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    hasEventMode="false"
    providesIntermediateUpdate="false"
    canReturnEarlyAfterIntermediateUpdate="false"
    fixedInternalStepSize="{scenario.run.step!r}"/>
{_common_elements(scenario, units, rows)}
  <ModelStructure>
{structure}
  </ModelStructure>
</fmiModelDescription>
"""


SOURCES = ("model.c", "fc_fmu.c", "fmi2_glue.c")
HEADERS = ("config.h", "model.h", "fc_fmu.h")
#: The FMI framework shared with the plant (plant_src/common).
COMMON = ("fmu_core.c", "fmu_core.h", "fmu_model.h", "fmu_entries.h")
#: ... and its FMI 3.0 entry points.
COMMON3 = ("fmi3_entries.h", "fmi3_unprovided.h")


def build_controller_fmu(scenario: Scenario, out: str | Path, *, platform: str = "native",
                         cc: str | None = None, fmi: int = 2, feedthrough: bool = False) -> Path:
    """Build the controller FMU of ``scenario`` at ``out`` (replaced atomically).

    Without ``feedthrough`` the outputs at a communication point t_k are the sample at t_k from
    the inputs held over the step that ended there (doStep from t_(k-1) computes them; no
    output depends on an input). With ``feedthrough`` they are the sample at t_k from the
    inputs set at t_k, computed when they are read (every output depends on every input, as
    ModelStructure declares), and doStep from t_k commits that sample (docs/export.md).

    Parameters
    ----------
    scenario : Scenario
    out : path-like
        The ``.fmu`` to write.
    platform : {"native", "win64", "all"}
        As `fatcosim.plant.build.build_fmu`.
    cc : str, optional
        C compiler command.
    fmi : {2, 3}
        FMI version (3: Float64 and Int32 variables with the FMI 2.0 build's value references).
    feedthrough : bool
        The direct-feedthrough variant.

    Returns
    -------
    Path

    Raises
    ------
    ExportError
        The scenario holds what the FMU cannot carry (`start_values`), or ``fmi`` is not 2 or 3.
    fatcosim.plant.build.BuildError
        The compiler failed.
    """
    import tempfile

    from ..plant.build import _stamp_model_description, pack_fmu

    xml = model_description(scenario, fmi, feedthrough)  # raises ExportError first: nothing is built
    xml = _stamp_model_description(xml)  # version and generationDateAndTime, as the plant's
    src = controller_dir()
    kernel = Path(__file__).resolve().parents[1] / "control" / "fast_kernel"
    with tempfile.TemporaryDirectory(prefix="fatcosim-export-") as tmp:
        start = Path(tmp) / "fc_start.h"
        start.write_text(start_header(scenario, fmi=fmi, feedthrough=feedthrough),
                         encoding="ascii")
        md = Path(tmp) / "modelDescription.xml"
        md.write_text(xml, encoding="utf-8")
        doc = Path(tmp) / "index.html"
        doc.write_text(_documentation(xml, scenario, fmi, feedthrough), encoding="utf-8")
        members = [(md, "modelDescription.xml"), (doc, "documentation/index.html")]
        sources = SOURCES if fmi == 2 else tuple(s.replace("fmi2", "fmi3") for s in SOURCES)
        common = COMMON if fmi == 2 else (*COMMON, *COMMON3)
        members += [(src / f, f"sources/{f}") for f in (*sources, *HEADERS)]
        members += [(src.parent / "common" / f, f"sources/{f}") for f in common]
        members.append((start, "sources/fc_start.h"))
        members += [(kernel / f, f"sources/{f}") for f in ("fat_kernel.c", "fat_kernel.h")]
        members += [(p, f"licenses/{p.name}") for p in sorted((src / "licenses").glob("*"))
                    if p.is_file()]
        return pack_fmu(Path(out), (*sources, str(src.parent / "common" / "fmu_core.c"),
                                    str(kernel / "fat_kernel.c")), members,
                        platform=platform, cc=cc, fmi=fmi, model_dir=src,
                        identifier=MODEL_IDENTIFIER,
                        extra=("-DFAT_EXPORT=", "-I", str(kernel), "-I", tmp))


def _c_double(v: float) -> str:
    if v == -math.inf:
        return "-HUGE_VAL"
    return float(v).hex()  # exact


def start_header(scenario: Scenario, with_guid: bool = True, fmi: int = 2,
                 feedthrough: bool = False) -> str:
    """``fc_start.h``: the parameters' start values compiled into the FMU (an importer that
    sets no parameter runs the scenario's controller), the same as the model description's,
    the FMU's guid (`guid` of ``fmi`` and ``feedthrough``; left out with ``with_guid=False``)
    and FC_FEEDTHROUGH (the variant, fc_fmu.c)."""
    reals, ints = start_values(scenario)
    r = ",\\\n    ".join(f"{_c_double(reals[n])} /* {n} */" for n in REALS)
    i = ",\\\n    ".join(f"{ints[n]} /* {n} */" for n in INTEGERS)
    return ("/* Written by fatcosim export controller: the start values of scenario "
            f"{scenario.name!r}. */\n#ifndef FC_START_H\n#define FC_START_H\n#define FC_START_REALS {{\\\n    {r}}}\n"
            f"#define FC_START_INTS {{\\\n    {i}}}\n"
            + (f'#define MODEL_GUID "{guid(scenario, fmi, feedthrough)}"\n'
               f"#define FC_FEEDTHROUGH {int(feedthrough)}\n" if with_guid else "") + "#endif\n")


def _documentation(xml: str, scenario: Scenario, fmi: int = 2, feedthrough: bool = False) -> str:
    """documentation/index.html: what the FMU is, its timing, and its variables."""
    import html
    import xml.etree.ElementTree as ET

    rows = []
    for v in ET.fromstring(xml).find("ModelVariables"):
        t = v if fmi == 3 else next(iter(v))  # FMI 3.0: the element is the type
        cells = [v.get("name"), v.get("valueReference"), v.get("causality"), t.tag,
                 t.get("unit", ""), t.get("start", ""), v.get("description", "")]
        rows.append("<tr>" + "".join(f"<td>{html.escape(c or '')}</td>" for c in cells) + "</tr>")
    do_step = f"fmi{fmi}DoStep"
    if feedthrough:
        timing = f"""<p><b>Timing (direct feedthrough).</b> The controller samples every <code>h</code>
seconds; each <code>{do_step}</code> must be one sample long and start at the sample the FMU is at.
The outputs at a communication point t_k are the sample at t_k computed from the inputs set at t_k:
they are computed when an output is read after an input was set, and <code>{do_step}</code> from
t_k commits that sample (its weight and integrator updates) and moves to t_(k+1). Every output
depends on every input (ModelStructure declares it; x_d and y_d are declared too, conservatively).
A master that honours the dependencies (sets the plant's outputs of t_k, then reads tau) applies
at t_k the torque of y(t_k), fatcosim's sequential loop; a Jacobi master reading the outputs
before it sets the inputs gets the torque of the inputs it set last. See fatcosim's
docs/export.md.</p>"""
    else:
        timing = f"""<p><b>Timing.</b> The controller samples every <code>h</code> seconds; each
<code>{do_step}</code> must be one sample long and start at the sample the FMU is at. The outputs
at a communication point t_k are the sample at t_k computed from the inputs held over the step
that ended there (those set at t_(k-1)); at the start time, from the inputs set in initialization
mode. No output depends directly on an input (ModelStructure declares no dependencies). A
Jacobi master thus applies at t_k a torque computed from the plant's outputs of t_(k-1); a
Gauss-Seidel master that steps the plant first and hands its new outputs to the controller
before stepping it applies the torque of y(t_k), fatcosim's sequential loop. See fatcosim's
docs/export.md.</p>"""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>FatController</title></head><body>
<h1>FatController: the FAT force-tracking impedance controller (FMI {fmi}.0 co-simulation{", direct feedthrough" if feedthrough else ""})</h1>
<p>Exported by fatcosim from scenario <code>{html.escape(scenario.name)}</code>; its values are
the parameters' start values. License: MIT (licenses/license.txt).</p>
{timing}
<table><thead><tr><th>name</th><th>value reference</th><th>causality</th><th>type</th>
<th>unit</th><th>start</th><th>description</th></tr></thead><tbody>
{chr(10).join(rows)}
</tbody></table></body></html>
"""
