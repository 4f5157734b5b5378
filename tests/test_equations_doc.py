"""docs/equations.md (issue 23, item 5): it exists, every "equations.md §N" citation in the
project names one of its sections, the equation numbers the controller's comments cite are
on it, and the plant's ReadMe gives commands that exist."""
from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import fatcosim.data as data
from fatcosim.plant import build

ROOT = Path(__file__).resolve().parents[1]
EQUATIONS = ROOT / "docs" / "equations.md"

#: Where citations live: what users read (README, docs, CLI help and reports from src/, the
#: shipped scenarios, the FMU's ReadMe) and the tests' comments.
CITING = ("README.md", "docs", "src", "scenarios", "tests", "plant_src", ".ci", "benchmarks")


def _tracked_text_files():
    out = subprocess.run(["git", "ls-files", *CITING], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout.split()
    for name in out:
        path = ROOT / name
        if path.suffix in {".md", ".py", ".toml", ".c", ".h", ""} and path.is_file():
            yield path, path.read_text(errors="replace")


def _sections() -> set[str]:
    return set(re.findall(r"^## (\d+)\. ", EQUATIONS.read_text(), flags=re.M))


def test_sections_are_numbered_one_to_seven():
    # the numbering the project has cited since the design note: §2 plant, §3 references,
    # §4 controller, §6 sampling, §7 independent figures
    assert _sections() == {str(i) for i in range(1, 8)}
    text = EQUATIONS.read_text()
    for n, title in (("2", "plant"), ("3", "References"), ("4", "controller"),
                     ("5", "slips"), ("6", "sampling"), ("7", "independent")):
        assert re.search(rf"^## {n}\. .*{title}", text, flags=re.M), (n, title)


def test_every_citation_names_a_section_that_exists():
    sections = _sections()
    cited, bad = 0, []
    for path, text in _tracked_text_files():
        for m in re.finditer(r"equations\.md §(\d+)", text):
            cited += 1
            if m.group(1) not in sections:
                bad.append(f"{path.relative_to(ROOT)}: §{m.group(1)}")
    assert cited > 100  # the scenarios alone cite it several times each
    assert not bad, bad


def test_citations_point_at_the_project_file():
    # "../shared/design/equations.md" was a folder users never see; a bare "equations.md" in a
    # scenario or the CLI help does not say where it is. The one exception: docs/paper-cases.md's
    # section about the design note the page was written from (report.py copies it by title).
    bad = []
    for path, text in _tracked_text_files():
        if path in (EQUATIONS, Path(__file__).resolve()):  # the page, and this module's patterns
            continue
        for m in re.finditer(r"(\S*)equations\.md", text):
            if m.group(1).endswith("docs/") or m.group(1).endswith("`docs/"):
                continue
            line = text[text.rfind("\n", 0, m.start()) + 1: text.find("\n", m.end())]
            if "Where equations.md is wrong" in line:
                continue
            bad.append(f"{path.relative_to(ROOT)}: {line.strip()[:80]}")
    assert not bad, bad


def test_the_controller_s_equation_numbers_are_on_the_page():
    # the comments of the controller cite the paper's numbers, e.g. "# (53), (54)"; "O(1)" or
    # "np.ones(1)" are not citations (a word character before the parenthesis)
    page = set(re.findall(r"\((\d{1,2})\)", EQUATIONS.read_text()))
    control = ROOT / "src" / "fatcosim" / "control"
    files = [control / f"{n}.py" for n in ("adaptive", "basis", "control_law", "controller",
                                           "impedance", "fast", "sensed")]
    files += sorted((control / "fast_kernel").glob("*.[ch]"))
    cited = set()
    for f in files:
        cited |= set(re.findall(r"(?<![\w])\((\d{1,2})\)", f.read_text()))
    assert {"8", "9", "10", "27", "32", "35", "36", "47", "53", "54", "55", "56", "57", "58"} <= cited
    assert cited <= page, sorted(cited - page, key=int)


def test_the_page_is_shipped_as_package_data():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    shipped = pyproject["tool"]["setuptools"]["package-data"]["fatcosim.data.docs"]
    assert "equations.md" in shipped or "*.md" in shipped
    assert data.docs_dir() == ROOT / "docs" and (data.docs_dir() / "equations.md").is_file()


def test_docs_dir_outside_a_checkout(monkeypatch):
    monkeypatch.setattr(data, "checkout_root", lambda: None)
    assert data.docs_dir() == Path(data.__file__).resolve().parent / "docs"


def _commands(text: str) -> list[str]:
    return re.findall(r"`((?:python -m |fatcosim )[^`]*)`", text)


def test_the_plant_readme_gives_commands_that_exist():
    readme = (build.MODEL_DIR / "ReadMe.md").read_text()
    # the committed ReadMe is the template's output: every fixed line of the template is in it
    for line in build._README.splitlines():
        if "{" not in line:
            assert line in readme.splitlines(), line
    commands = _commands(readme)
    assert "python -m fatcosim.plant.build --regen-reference" in commands
    assert all(not c.startswith("python -m fatcosim.build") for c in commands)
    for command in commands:
        words = command.split()
        if words[0] == "python":
            argv = [sys.executable, "-m", words[2], "--help"]
        else:
            argv = [sys.executable, "-m", "fatcosim.cli", words[1], "--help"]
        proc = subprocess.run(argv, capture_output=True, text=True, cwd=ROOT)
        assert proc.returncode == 0, (command, proc.stderr)
        for flag in (w for w in words if w.startswith("--")):
            assert flag in proc.stdout, (command, flag)
