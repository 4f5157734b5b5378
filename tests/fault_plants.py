"""Fault-injection plants: copies of plant_src/ with model.c patched to misbehave from t = FAULT_T.

``build_fault_fmu(kind, out_dir)`` compiles one with `fatcosim.plant.build.build_fmu`
(its source folder pointed at the patched copy for the duration of the build). Kinds:

- ``nan``: f_e is NaN from FAULT_T on (the plant lies);
- ``error``: fmi2DoStep returns fmi2Error from FAULT_T on;
- ``segv``: the process gets SIGSEGV in doStep at FAULT_T;
- ``exit``: the plant calls ``exit(3)`` in doStep at FAULT_T (3 is our "build failed" status);
- ``hang``: doStep never returns from FAULT_T on (an endless loop, deaf to signals);
- ``oom``: doStep allocates memory without end from FAULT_T on (and aborts when malloc fails);
- ``slow``: each doStep from FAULT_T on takes 20 ms of wall time (for the signal tests:
  a run that is still going when the signal comes, but gives control back);
- ``crawl`` (not in KINDS, built on demand): each doStep takes 0.5 s of wall time, and
  appends the wall-clock time it ended to the file named by ``$FATCOSIM_TEST_STAMPS``.

``at`` moves the fault to another time.
"""

from __future__ import annotations

import shutil
from pathlib import Path

#: Time from which the patched plants misbehave [s].
FAULT_T = 0.3

_ADVANCE = "ModelStatus model_advance(ModelData *m, double h, char *err, size_t errlen) {"
_DECLS = "    long n, k;\n    double s[4];\n    int i;\n"
_OUTPUTS_END = "    m->in_contact = m->out_f_e > 0.0;\n}"

# "@T" is the time the fault starts (FAULT_T unless asked otherwise)
_PATCH = {
    "error": ("advance", 'if (m->time >= @T) return fail(err, errlen, "injected fault at t = %g", m->time);'),
    "segv": ("advance", "if (m->time >= @T) raise(SIGSEGV);"),
    "exit": ("advance", "if (m->time >= @T) exit(3);"),
    "hang": ("advance", "if (m->time >= @T) for (;;) { }"),
    "slow": ("advance", "if (m->time >= @T) { struct timespec ts = {0, 20000000L}; nanosleep(&ts, NULL); }"),
    "nan": ("outputs", "if (m->time >= @T) m->out_f_e = NAN;"),
    "oom": ("advance", "if (m->time >= @T) for (;;) { char *p = malloc(1 << 20); if (!p) abort(); "
                       "memset(p, 1, 1 << 20); }"),
    # 0.5 s of wall time a step, then the wall-clock time the step ended appended to the file
    # $FATCOSIM_TEST_STAMPS (to measure how late each row reaches disk)
    "crawl": ("advance", "if (m->time >= @T) { struct timespec ts = {0, 500000000L}; nanosleep(&ts, NULL); "
                         "const char *fn = getenv(\"FATCOSIM_TEST_STAMPS\"); FILE *f = fn ? fopen(fn, \"a\") : NULL; "
                         "if (f) { clock_gettime(CLOCK_REALTIME, &ts); "
                         "fprintf(f, \"%.6f\\n\", (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec); fclose(f); } }"),
}
KINDS = tuple(k for k in _PATCH if k != "crawl")


def patch_model(src: str, kind: str, at: float = FAULT_T) -> str:
    """model.c with the fault ``kind`` injected from t = ``at``."""
    where, code = _PATCH[kind]
    code = code.replace("@T", repr(float(at)))
    head = ("#define _POSIX_C_SOURCE 200809L\n#include <signal.h>\n#include <stdio.h>\n#include <stdlib.h>\n"
            "#include <time.h>\n")
    if where == "advance":
        assert _ADVANCE in src and _DECLS in src
        i = src.index(_ADVANCE)
        j = src.index(_DECLS, i) + len(_DECLS)
        src = src[:j] + f"    {code}\n" + src[j:]
    else:
        assert _OUTPUTS_END in src
        src = src.replace(_OUTPUTS_END, f"    m->in_contact = m->out_f_e > 0.0;\n    {code}\n}}")
    return head + src


def build_fault_fmu(kind: str, out_dir: Path, fmi_version: int = 2, at: float = FAULT_T) -> Path:
    """Build the fault plant ``kind`` (misbehaving from t = ``at``) into
    ``out_dir/<kind>/FingerPlant.fmu`` (FMI 2.0), or with ``fmi_version=3`` into
    ``out_dir/<kind>-3/FingerPlant3.fmu``."""
    import fatcosim.plant.build as build

    src_root = out_dir / f"src-{kind}-{fmi_version}"
    shutil.copytree(build.PLANT_SRC, src_root)
    model_dir = src_root / build.MODEL_IDENTIFIER
    model_c = model_dir / "model.c"
    model_c.write_text(patch_model(model_c.read_text(), kind, at))
    saved = build.MODEL_DIR
    build.MODEL_DIR = model_dir
    try:
        if fmi_version == 3:
            return build.build_fmu3(out_dir / f"{kind}-3" / "FingerPlant3.fmu", force=True)
        return build.build_fmu(out_dir / kind / "FingerPlant.fmu", force=True)
    finally:
        build.MODEL_DIR = saved
