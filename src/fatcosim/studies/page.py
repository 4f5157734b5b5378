"""The page of a report: ``report.md`` from the runs' results, verdicts and figures (with the docs it
includes), and ``report.html`` from it with Python-Markdown (tables, fenced code)."""

from __future__ import annotations

import html
import re
import sys
from pathlib import Path

from .. import __version__
from .verdicts import AGREE_TOL, _g, _num, _regime, agree_tol, diffs, meant_to_diverge, verdict

__all__ = ["TABLE_HEADER", "markdown_to_html"]


def _section(text: str, title_prefix: str) -> str | None:
    """The ``## title...`` section of a markdown text (to the next ``## ``), or None."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("## ") and line[3:].startswith(title_prefix):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("## "):
                j += 1
            return "\n".join(lines[i:j]).rstrip()
    return None


def _intro(text: str) -> str:
    """The text before the first ``## `` heading, without the ``# `` title."""
    out = []
    for line in text.splitlines():
        if line.startswith("## "):
            break
        if not line.startswith("# "):
            out.append(line)
    return "\n".join(out).strip()


def _demote(text: str, levels: int = 1) -> str:
    """Headings one level down (outside code fences); the text itself unchanged."""
    out, fence = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fence = not fence
        if not fence and re.match(r"#{1,5} ", line):
            line = "#" * levels + line
        out.append(line)
    return "\n".join(out)


def _docs_dir() -> Path:
    from ..data import docs_dir
    return docs_dir()


def _plant_table(fmu: Path | None) -> str:
    """The plant FMU's physical parameters (start values of its modelDescription)."""
    if fmu is None or not Path(fmu).is_file():
        return "(plant FMU not available to read its parameters)"
    try:
        from fmpy import read_model_description
        md = read_model_description(str(fmu))
    except Exception as exc:  # pragma: no cover - a broken FMU would have failed the runs
        return f"(could not read {fmu}: {exc})"
    keep = ("l1", "l2", "m1", "m2", "lc1", "lc2", "I1", "I2", "g", "b1", "b2", "Jm1", "Jm2", "d_e", "h_int",
            "x0", "y0")
    rows = ["| parameter | value | unit | meaning |", "|---|---|---|---|"]
    for v in md.modelVariables:
        if v.causality == "parameter" and v.name in keep:
            rows.append(f"| `{v.name}` | {v.start} | {v.unit or '-'} | {v.description or ''} |")
    return "\n".join(rows)


# --------------------------------------------------------------------------- the report


def _versions() -> dict:
    import matplotlib
    import numpy
    try:
        import fmpy
        fv = fmpy.__version__
    except Exception:  # pragma: no cover
        fv = "not installed"
    return {"fatcosim": __version__, "fmpy": fv, "numpy": numpy.__version__, "matplotlib": matplotlib.__version__,
            "python": sys.version.split()[0]}


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _row(s, r: dict) -> str:
    m = r["metrics"]
    claim = s.paper_claim or "-"
    exp = (f"{_g(m.get('expected_max_abs_ef'))} / {_g(m.get('expected_rms_ef'))}"
           if m.get("expected_max_abs_ef") is not None or m.get("expected_rms_ef") is not None else "-")
    if meant_to_diverge(m):
        exp = "diverges" if exp == "-" else exp + ", diverges"
    v = verdict(m, s.paper_claim)
    h = f"{s.run.step:g}"
    if not m.get("stable"):
        nums = ["—"] * 4
        diff = "—"
    else:
        nums = [_num(m.get("max_abs_ef")), _num(m.get("rms_ef")), _num(m.get("max_abs_ef_contact")),
                _num(None if m.get("max_abs_ey") is None else 1e3 * m["max_abs_ey"], 3)]
        d = diffs(m)
        diff = (f"{'-' if d['max_abs_ef'] is None else format(d['max_abs_ef'], '+.4f')} / "
                f"{'-' if d['rms_ef'] is None else format(d['rms_ef'], '+.4f')}")
        if d["max_abs_ef"] is None and d["rms_ef"] is None:
            diff = "-"
    cells = [f"`{s.name}`", h, *nums, claim, exp, diff, v]
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


TABLE_HEADER = ("| scenario | h [s] | max \\|e_f\\| [N], t >= t_eval | RMS e_f [N], t >= t_eval | "
                "max \\|e_f\\| [N], whole contact | max \\|y - y_d\\| [mm] | paper claim | "
                "independent figure max / RMS [N] (docs/equations.md §7) | diff max / RMS [N] | verdict |\n"
                "|---|---|---|---|---|---|---|---|---|---|")


def _where_line(info: dict | None) -> str:
    if not info:
        return "- Ran on: (not recorded)."
    if info.get("engine") == "dask":
        kind = "a local Dask cluster" if info.get("local_cluster") else "the Dask scheduler"
        return f"- Ran on: {kind} at `{info.get('scheduler')}`, {info.get('workers')} worker(s), each run in a child process of its worker."
    return "- Ran on: a child process of the report's own process (no Dask)."


def _write_report(out: Path, scenarios, results: dict, manifest: list[dict], wall: float,
                  started: str, fmu: Path | None, inputs: list[str], *, interrupted: str | None = None,
                  engine_info: dict | None = None, n_planned: int | None = None) -> str:
    v = _versions()
    regimes: dict[str, list[str]] = {}
    for s in scenarios:
        regimes.setdefault(_regime(s), []).append(s.name)
    n_bad = sum(1 for s in scenarios if not results[s.name]["metrics"].get("stable"))
    L = ["# fatcosim report: the FAT force-tracking impedance controller against the finger plant FMU", ""]
    if interrupted:
        L += [f"**Interrupted** by {interrupted}: {len(scenarios)} of {n_planned} scenario(s) have a result "
              "(runs cut short are marked `interrupted`); the others were not run.", ""]
    not_ok = [(s.name, results[s.name]["metrics"].get("status")) for s in scenarios
              if results[s.name]["metrics"].get("status") not in (None, "complete", "diverged")]
    if not_ok:
        L += ["**Runs that did not end normally:** " + ", ".join(f"`{n}` ({st})" for n, st in not_ok)
              + " (see the verdict column and `summary.json`).", ""]
    L += [f"- Generated: {started}; total wall time {wall:.1f} s.",
          f"- Versions: fatcosim {v['fatcosim']}, fmpy {v['fmpy']}, numpy {v['numpy']}, "
          f"matplotlib {v['matplotlib']}, Python {v['python']}.",
          f"- Inputs: {', '.join(f'`{i}`' for i in inputs)}: {len(scenarios)} scenario(s), "
          f"{len(scenarios) - n_bad} ran to the end, {n_bad} stopped early.",
          f"- Plant FMU: `{fmu}`." if fmu else "- Plant FMU: as given by each scenario.",
          _where_line(engine_info),
          "- Gain regime (from the control period h and the gains):"]
    for k, names in regimes.items():
        L.append(f"  - {k}: {len(names)} scenario(s)" + ("" if len(names) > 6 else f" ({', '.join(names)})"))
    L += ["", "How to read this report: `docs/report.md`. Each run's files (result.csv, metrics.json, "
          "scenario.toml as run, force.png, position.png) are in `runs/<name>/`; all metrics in `summary.json`; "
          "the figure list in `figures/figures.json`.", ""]

    L += ["## Results", "",
          "Force error e_f = f_e - f_d over the contact samples from t_eval (0.15 s unless a file says "
          f"otherwise) and over the whole contact; y error over the whole run. All of them are taken on the control "
          "samples t_n = t0 + n h (every sample, also where result.csv is decimated): a peak between two control "
          "samples is not seen, as a controller sampling at 1/h does not see it either. \"agrees\" means both "
          f"our max and RMS are within {AGREE_TOL:g} N (or the file's `expected_tol`) of the independent figure "
          "of docs/equations.md §7 where it gives one.", "",
          TABLE_HEADER]
    for s in scenarios:
        L.append(_row(s, results[s.name]))
    L.append("")
    from .baselines import baseline_section  # non-FAT laws or a non-perfect sensor: a comparison table
    L += baseline_section(scenarios, results)

    L += ["## Figures", ""]
    for f in manifest:
        L += [f"![{f['id']}]({f['file']})", "", f"*{f['caption']}*", ""]
    if not manifest:
        L += ["(no figures: no run produced samples)", ""]

    L += ["## Notes on differences", ""]
    differ = []
    for s in scenarios:
        m = results[s.name]["metrics"]
        d = diffs(m)
        for key, exp in (("max_abs_ef", "expected_max_abs_ef"), ("rms_ef", "expected_rms_ef")):
            if d[key] is not None and abs(d[key]) > agree_tol(m):
                differ.append(f"- `{s.name}`: {'max |e_f|' if key == 'max_abs_ef' else 'RMS e_f'} ours "
                              f"{m[key]:.4f} N, docs/equations.md §7 {m[exp]:g} N, diff {d[key]:+.4f} N.")
        if not m.get("stable") and (m.get("expected_max_abs_ef") is not None) and not meant_to_diverge(m):
            differ.append(f"- `{s.name}`: stopped early ({verdict(m)}), where docs/equations.md §7 gives "
                          f"{m['expected_max_abs_ef']:g} N.")
    L += differ or [f"No figure differs from docs/equations.md §7 by more than {AGREE_TOL:g} N (or the file's own "
                    "`expected_tol`)."]
    L.append("")
    repro = _docs_dir() / "reproduction.md"
    if repro.is_file():
        L += ["The explanations, from `docs/reproduction.md` (included as it stands; headings two levels down):",
              "", _demote(repro.read_text(), 2).strip(), ""]
    else:
        L += ["The explanations of the differences will be in `docs/reproduction.md` (not written yet).", ""]

    L += ["## Typo resolutions and our choices", "",
          "Copied from `docs/paper-cases.md` at generation time (headings one level down).", ""]
    cases = _docs_dir() / "paper-cases.md"
    if cases.is_file():
        text = cases.read_text()
        intro = _intro(text)
        if intro:
            L += ["### Gain regimes and references (common to all cases)", "", intro, ""]
        for title in ("Typo resolutions", "Where equations.md is wrong"):
            sec = _section(text, title)
            if sec:
                L += [_demote(sec, 1), ""]
    else:
        L += ["(`docs/paper-cases.md` not found.)", ""]
    L += ["### Finger model", "",
          "The paper's finger model (its ref. [23]) is not available; ours is the 2-link planar finger of "
          "docs/equations.md §2 with the wall model of docs/architecture.md. Its parameters, read from the plant "
          "FMU's modelDescription (start values; a scenario's `[plant.parameters]` overrides them):", "",
          _plant_table(fmu), ""]
    overrides = [(s.name, s.plant.parameters) for s in scenarios if s.plant.parameters]
    if overrides:
        L += ["Overrides in the scenarios run:", ""]
        L += [f"- `{n}`: " + ", ".join(f"{k} = {v}" for k, v in p.items()) for n, p in overrides]
        L.append("")
    text = "\n".join(L).rstrip() + "\n"
    (out / "report.md").write_text(text)
    return text


# --------------------------------------------------------------------------- markdown -> html

#: The page's style: the report's wide tables in a small font, figures no wider than the page.
_STYLE = ("body{font-family:sans-serif;max-width:80em;margin:auto;padding:1em}"
          "table{border-collapse:collapse;font-size:small}td,th{border:1px solid #aaa;padding:2px 5px}"
          "img{max-width:100%}code{background:#f3f3f3}")


def markdown_to_html(md: str, title: str = "fatcosim report") -> str:
    """A standalone HTML page of the Markdown ``md``, converted by Python-Markdown with its
    ``tables`` and ``fenced_code`` extensions (the plant FMU's documentation is made the same way):
    headings, paragraphs, pipe tables (``\\|`` a literal bar in a cell), fenced code, lists, images,
    links, code spans, bold, italics. No script in the page."""
    import markdown

    body = markdown.markdown(md, extensions=["tables", "fenced_code"])
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>\n"
            f"<style>{_STYLE}</style></head><body>\n{body}\n</body></html>\n")
