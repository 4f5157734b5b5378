"""`fatcosim report`: parallel runs, report.md / summary.json / figures.json, verdicts, exit statuses."""
import json
import os
import re
import shutil
import subprocess
from html import unescape as html_unescape
from pathlib import Path

import pytest

from fatcosim.cli import main
from fatcosim.studies.report import (FigureSpec, claim_bound, collect_files, generate_report, make_figure,
                             markdown_to_html, verdict)

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper"
S40K = PAPER / "4.1_ke40k.toml"
PAPER_GAINS_40K = ROOT / "scenarios" / "paper-gains" / "4.1_ke40k.toml"


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory, plant_fmu):
    out = tmp_path_factory.mktemp("report")
    status = generate_report([PAPER], out, jobs=2, fmu=plant_fmu)
    return out, status


def _table_rows(md: str) -> dict[str, list[str]]:
    rows = {}
    results = md.split("## Results", 1)[1].split("\n## ", 1)[0]
    for line in results.splitlines():
        m = re.match(r"\| `([^`]+)` \|", line)
        if m:
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
            rows[m.group(1)] = cells
    return rows


def test_paper_folder_ok_and_files(paper_report):
    out, status = paper_report
    assert status.ok and status.folder == out and status.finished == status.planned == 20
    for f in ("report.md", "report.html", "summary.json", "figures/figures.json"):
        assert (out / f).is_file(), f
    html = (out / "report.html").read_text()
    assert "<table>" in html and re.search(r'<img [^>]*src="figures/fig04_error.png"', html)


def test_one_row_per_scenario_numbers_match_summary_and_metrics(paper_report):
    out, _ = paper_report
    md = (out / "report.md").read_text()
    rows = _table_rows(md)
    names = sorted(p.stem for p in PAPER.glob("*.toml"))
    assert sorted(rows) == names
    summary = json.loads((out / "summary.json").read_text())["scenarios"]
    assert sorted(summary) == names
    for name, cells in rows.items():
        m = summary[name]["metrics"]
        assert m == json.loads((out / "runs" / name / "metrics.json").read_text())
        assert m["stable"] is True
        assert cells[2] == f"{m['max_abs_ef']:.4f}"
        assert cells[3] == f"{m['rms_ef']:.4f}"
        assert cells[4] == f"{m['max_abs_ef_contact']:.4f}"
        assert cells[5] == f"{1e3 * m['max_abs_ey']:.3f}"
        assert cells[-1].replace("\\|", "|") == summary[name]["verdict"]


def test_verdicts_in_the_table(paper_report):
    out, _ = paper_report
    rows = _table_rows((out / "report.md").read_text())
    assert rows["4.1_ke40k"][-1].startswith("agrees (\\|diff\\| <= 0.001 N)")
    assert "paper claim (max \\|e_f\\| < 0.1 N) holds" in rows["4.1_ke40k"][-1]
    assert "does not hold" in rows["4.2.3_case3"][-1]
    assert rows["4.3_norobust_nb3"][-1] == "no reference figure"


def test_notes_list_the_differing_rows(paper_report):
    out, _ = paper_report
    md = (out / "report.md").read_text()
    notes = md.split("## Notes on differences")[1].split("\n## ")[0]
    assert "reproduction.md" in notes
    listed = notes.split("The explanations")[0]  # before the included docs/reproduction.md
    summary = json.loads((out / "summary.json").read_text())["scenarios"]
    for name, s in summary.items():
        tol = s["metrics"].get("expected_tol") or 1e-3
        big = any(d is not None and abs(d) > tol for d in (s["diff_max_abs_ef"], s["diff_rms_ef"]))
        assert (f"`{name}`" in listed) == big, name


def test_every_paper_case_with_an_independent_figure_agrees(paper_report):
    """The 1 ms figures of docs/equations.md §7 are taken on the same 1 ms samples as ours (issue 12)."""
    out, _ = paper_report
    summary = json.loads((out / "summary.json").read_text())["scenarios"]
    with_figure = [n for n, s in summary.items() if s["metrics"].get("expected_max_abs_ef") is not None]
    assert len(with_figure) == 17
    for name in with_figure:
        assert summary[name]["verdict"].startswith("agrees"), (name, summary[name]["verdict"])
    assert summary["4.4_robust4_nb3"]["verdict"].startswith("agrees (|diff| <= 0.02 N)")
    assert "No figure differs from docs/equations.md §7" in (out / "report.md").read_text()


def test_paper_cases_typo_section_copied(paper_report):
    out, _ = paper_report
    md = (out / "report.md").read_text()
    assert "### Typo resolutions used" in md
    assert "-3e5 t + 8.5e4" in md  # (66) resolution, from docs/paper-cases.md
    assert "| `l1` | 0.045 | m |" in md  # plant parameters from the FMU


def test_figure_manifest(paper_report):
    out, _ = paper_report
    manifest = json.loads((out / "figures" / "figures.json").read_text())
    by_id = {f["id"]: f for f in manifest}
    for f in manifest:
        assert (out / f["file"]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f["caption"].startswith("Paper Fig. ") or f["paper_figure"] is None
    papers = {f["paper_figure"] for f in manifest}
    assert papers >= set(range(2, 14))
    fig4 = by_id["fig04_error"]
    assert len(fig4["runs"]) == 6 and len(fig4["curves"]) == 6
    assert fig4["runs"][0] == "4.1.1_kg20k" and fig4["runs"][-1] == "4.1.1_kg120k"
    assert len(by_id["fig12_error"]["runs"]) == 3
    assert by_id["fig06_4.2.1_case1_position"]["source"] == "position.png"
    # every run of Sec. 4 is in some paper figure; only others (e.g. 4.x_sigma_*) get their own
    in_paper = {r for f in manifest if f["paper_figure"] for r in f["runs"]}
    for p in PAPER.glob("4.[1-4]*.toml"):
        assert p.stem in in_paper, p.stem
    own = {r for f in manifest if f["paper_figure"] is None for r in f["runs"]}
    assert not own & in_paper
    if any("sigma" in p.stem for p in PAPER.glob("*.toml")):
        assert by_id["weights_sigma"]["kind"] == "weights"
    md = (out / "report.md").read_text()
    for f in manifest:
        assert f"]({f['file']})" in md and f["caption"] in md


def test_fig4_remade_has_six_lines(paper_report):
    out, _ = paper_report
    f = next(f for f in json.loads((out / "figures" / "figures.json").read_text()) if f["id"] == "fig04_error")
    spec = FigureSpec(f["id"], f["caption"], f["kind"], f["runs"], f["labels"], f["signal"])
    fig = make_figure(spec, out)
    labels = [ln.get_label() for ln in fig.axes[0].get_lines() if not ln.get_label().startswith("_")]
    assert labels == f["labels"] and len(labels) == 6


def test_diverged_run_reported_without_numbers(tmp_path, plant_fmu, capsys):
    text = PAPER_GAINS_40K.read_text()
    text = re.sub(r'(?m)^name = .*$', 'name = "paper_gains_at_1ms"', text)
    text = re.sub(r'(?m)^step = .*$', 'step = 1e-3', text)
    text = re.sub(r'(?m)^output_every = .*$', 'output_every = 1', text)
    bad = tmp_path / "diverges.toml"
    bad.write_text(text)
    out = tmp_path / "out"
    status = generate_report([bad, S40K], out, jobs=2, fmu=plant_fmu)
    assert (status.complete, status.finished, status.failed, status.signum) == (True, 2, 1, None)
    err = capsys.readouterr().err
    assert re.search(r"\[\d/2\] paper_gains_at_1ms: diverged at t = ", err)
    rows = _table_rows((out / "report.md").read_text())
    cells = rows["paper_gains_at_1ms"]
    assert cells[-1].startswith("diverged at t = ")
    assert not re.search(r"\d\.\d{4}", " ".join(cells[2:6] + [cells[8]]))  # no figures for it
    assert cells[2:6] == ["—"] * 4
    summary = json.loads((out / "summary.json").read_text())["scenarios"]
    assert summary["paper_gains_at_1ms"]["metrics"]["stable"] is False
    # the lone 4.1 runs are in no complete paper figure: their own figures
    manifest = json.loads((out / "figures" / "figures.json").read_text())
    assert {f["id"] for f in manifest} >= {"run_paper_gains_at_1ms_force", "run_4.1_ke40k_force"}

    # the same file marked as meant to diverge: exit 0
    marked = tmp_path / "marked.toml"
    marked.write_text(text.replace('name = "paper_gains_at_1ms"',
                                   'name = "paper_gains_at_1ms"\nexpected_diverges = 1'))
    assert generate_report([marked], tmp_path / "out2", jobs=1, fmu=plant_fmu).ok
    rows = _table_rows((tmp_path / "out2" / "report.md").read_text())
    assert "meant to diverge" in rows["paper_gains_at_1ms"][-1]


def test_bad_scenario_exit_2_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(S40K.read_text().replace("k_f = 30.0", "k_f = -3.0"))
    out = tmp_path / "out"
    assert main(["report", str(S40K), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "controller.k_f" in err[0] and str(bad) in err[0]
    assert not out.exists()  # nothing ran


def test_missing_path_and_empty_dir_exit_2(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")]) == 2
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "no such file" in err[0] and "no *.toml" in err[1]


def test_duplicate_names_exit_2(tmp_path, capsys):
    (tmp_path / "a.toml").write_text(S40K.read_text())
    (tmp_path / "b.toml").write_text(S40K.read_text())
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "names must differ" in capsys.readouterr().err


def test_report_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["report", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "usage: fatcosim report" in out and "--jobs" in out and "exit status" in out


def test_collect_files_natural_order():
    names = [p.stem for p in collect_files([PAPER])]
    assert names.index("4.1.1_kg20k") < names.index("4.1.1_kg100k")
    assert len(names) == len(list(PAPER.glob("*.toml"))) >= 18


@pytest.mark.parametrize("claim, bound", [("max |e_f| < 0.1 N", 0.1),
                                          ("less than 0.5 N error for k'_e", 0.5),
                                          ("abstract: max |e_f| < 0.1 N in every case", 0.1),
                                          ("excellent tracking", None)])
def test_claim_bound(claim, bound):
    assert claim_bound(claim) == bound


def test_verdict_rules():
    base = {"stable": True, "max_abs_ef": 0.0925, "rms_ef": 0.059, "expected_max_abs_ef": 0.092,
            "expected_rms_ef": 0.059}
    assert verdict(base, "max |e_f| < 0.1 N") == \
        "agrees (|diff| <= 0.001 N); paper claim (max |e_f| < 0.1 N) holds"
    assert verdict({**base, "max_abs_ef": 0.12}, "max |e_f| < 0.1 N") == \
        "differs by +0.0280 N — see notes; paper claim (max |e_f| < 0.1 N) does not hold"
    assert verdict({**base, "stable": False, "t_fail": 0.003, "reason": "non-finite torque command"}) == \
        "diverged at t = 0.003 s: non-finite torque command"
    assert "did NOT diverge" in verdict({**base, "expected_diverges": 1.0})
    # a file's expected_tol replaces the default 1e-3 N (a figure quoted to fewer digits)
    chatter = {**base, "max_abs_ef": 9.0141, "expected_max_abs_ef": 9.01, "rms_ef": 3.7465, "expected_rms_ef": 3.75}
    assert verdict(chatter).startswith("differs by +0.0041 N")
    assert verdict({**chatter, "expected_tol": 0.005}) == "agrees (|diff| <= 0.005 N)"


def test_markdown_to_html_basics():
    h = markdown_to_html("# T\n\npara `a|b` **bold**\n\n| a | b |\n|---|---|\n| 1 \\| x | 2 |\n\n"
                         "- item\n- two\n\n![f](figures/x.png)\n\n```\ncode <x>\n```\n")
    assert "<h1>T</h1>" in h and "<code>a|b</code>" in h and "<strong>bold</strong>" in h
    assert "<td>1 | x</td>" in h and "<li>two</li>" in h
    assert re.search(r'<img (?=[^>]*alt="f")(?=[^>]*src="figures/x.png")', h)
    assert "code &lt;x&gt;" in h


def _outside_code(md: str) -> str:
    """The markdown without fenced blocks and code spans."""
    md = re.sub(r"```.*?```", "", md, flags=re.S)
    return re.sub(r"`[^`\n]*`", "", md)


def test_no_formula_asterisk_outside_code_spans(paper_report):
    """CommonMark reads `a*b ... c*d` as emphasis: formulas with * go in code spans (issue 12)."""
    out, _ = paper_report
    text = _outside_code((out / "report.md").read_text())
    bad = [m.group(0) for m in re.finditer(r".{0,20}(\w\s*\*\s*\w|\s\*\s).{0,20}", text)
           if not re.search(r"\*\*\w", m.group(0))]
    assert bad == []
    assert _outside_code("x `a*b` y") == "x  y"


# --------------------------------------------------------------------------- report.html in a browser

#: Debian's headless Chromium (.ci/run installs it); flags that work without a display or network
_CHROMIUM = next((p for p in (shutil.which("chromium"), shutil.which("chromium-browser")) if p), None)
_CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                   "--disable-background-networking", "--disable-component-update", "--disable-sync")

#: The test-only page: report.html with this script before </body>; once the page has loaded it
#: writes what the browser made of every image and table into the DOM, which --dump-dom prints.
#: (The shipped report.html has no script; test_report_html_in_chromium checks that too.)
_PROBE = """<script>
window.addEventListener("load", function () {
  var images = Array.from(document.images).map(function (i) {
    return {src: i.getAttribute("src"), width: i.naturalWidth, height: i.naturalHeight}; });
  var tables = Array.from(document.querySelectorAll("table")).map(function (t) {
    return {head: t.tHead ? t.tHead.rows.length : 0, body: t.tBodies.length ? t.tBodies[0].rows.length : 0,
            cells: t.rows.length ? t.rows[t.rows.length - 1].cells.length : 0}; });
  var out = document.createElement("pre");
  out.id = "fatcosim-probe";
  out.textContent = JSON.stringify({images: images, tables: tables});
  document.body.appendChild(out);
});
</script>"""


def _chromium(args, profile: Path) -> subprocess.CompletedProcess:
    return subprocess.run([_CHROMIUM, *_CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=180)


def _md_tables(md: str) -> list[tuple[int, int]]:
    """(header cells, body rows) of every pipe table of a Markdown text, outside code fences."""
    tables, block, fence = [], [], False
    for line in md.splitlines() + [""]:
        if line.lstrip().startswith("```"):
            fence = not fence
        if not fence and line.strip().startswith("|"):
            block.append(line.strip())
            continue
        if len(block) >= 2 and re.match(r"\|[-:| ]+\|?$", block[1]):
            tables.append((len(re.split(r"(?<!\\)\|", block[0].strip("|"))), len(block) - 2))
        block = []
    return tables


@pytest.mark.skipif(_CHROMIUM is None, reason="Debian's chromium is not installed (apt-get install chromium; "
                                              ".ci/run installs it): report.html not checked in a browser")
def test_report_html_in_chromium(paper_report, tmp_path):
    """Every figure of report.html loads (its naturalWidth is the PNG's own width, > 0), and every
    table has the rows and columns of its Markdown; a screenshot of the page is kept
    ($FATCOSIM_SCREENSHOT_DIR/report.png, .ci/run: report-ci/browser/, else the test's tmp folder)."""
    from PIL import Image

    out, _ = paper_report
    page = (out / "report.html").read_text()
    assert "<script" not in page  # the page users open runs nothing
    # the probe page beside a copy of the figures, so that figures/... resolve as in report.html
    shutil.copytree(out / "figures", tmp_path / "page" / "figures")
    probe = tmp_path / "page" / "probe.html"
    probe.write_text(page.replace("</body>", _PROBE + "</body>"))
    run = _chromium(["--run-all-compositor-stages-before-draw", "--virtual-time-budget=20000",
                     "--dump-dom", probe.as_uri()], tmp_path / "profile")
    found = re.search(r'<pre id="fatcosim-probe">(.*?)</pre>', run.stdout, re.S)
    assert found, f"chromium printed no probe result (exit {run.returncode}): {run.stderr[-500:]}"
    seen = json.loads(html_unescape(found.group(1)))
    manifest = json.loads((out / "figures" / "figures.json").read_text())
    assert [i["src"] for i in seen["images"]] == [f["file"] for f in manifest]
    for img in seen["images"]:
        with Image.open(out / img["src"]) as png:
            assert (img["width"], img["height"]) == png.size, img["src"]
        assert img["width"] > 0
    md = (out / "report.md").read_text()
    expected = _md_tables(md)
    assert [(t["cells"], t["body"]) for t in seen["tables"]] == expected
    assert all(t["head"] == 1 for t in seen["tables"])
    summary = json.loads((out / "summary.json").read_text())
    assert seen["tables"][0]["body"] == len(summary["scenarios"])  # the results table: a row a run
    shots = Path(os.environ.get("FATCOSIM_SCREENSHOT_DIR") or tmp_path)
    shots.mkdir(parents=True, exist_ok=True)
    shot = shots / "report.png"
    run = _chromium(["--run-all-compositor-stages-before-draw", "--virtual-time-budget=20000",
                     "--hide-scrollbars", "--window-size=1280,4000", f"--screenshot={shot}",
                     (out / "report.html").as_uri()], tmp_path / "profile2")
    assert shot.is_file(), f"no screenshot (exit {run.returncode}): {run.stderr[-500:]}"
    with Image.open(shot) as png:
        assert png.size == (1280, 4000)
        assert len(png.convert("L").getcolors(1 << 16) or ()) > 16  # not a blank page
    print(f"screenshot of report.html: {shot}")
