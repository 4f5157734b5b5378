"""Print pip requirements that pin every runtime dependency of pyproject.toml to its lower bound
(``numpy>=1.24`` -> ``numpy==1.24``), for the CI job that tests the lowest versions fatcosim
says it supports (issue 23, item 10). Fails if a dependency has no lower bound."""
import re
import sys
import tomllib
from pathlib import Path

project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]
for dep in project["dependencies"]:
    m = re.match(r"\s*([A-Za-z0-9_.\-]+(?:\[[^\]]*\])?)\s*(.*)", dep)
    name, spec = m.group(1), m.group(2)
    low = re.search(r">=\s*([0-9][^,;\s]*)", spec)
    if low is None:
        sys.exit(f"pyproject.toml: dependency {dep!r} has no lower bound (>=)")
    print(f"{name}=={low.group(1)}")
