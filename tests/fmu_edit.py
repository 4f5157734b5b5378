"""Test helper: copy an FMU with its modelDescription.xml edited (for contract and negative tests)."""
from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Callable


def rewrite_model_description(src: Path, dst: Path, edit: Callable[[str], str]) -> Path:
    """Write ``dst``, a copy of the FMU ``src`` whose modelDescription.xml is ``edit(xml)``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return Path(dst)
