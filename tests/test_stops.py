"""engine/stops.py: the C loop's stop codes are fat_loop.h's, and one formatter writes every reason."""

import math
import re
from pathlib import Path

import pytest

from fatcosim.engine import stops

HEADER = Path(stops.__file__).resolve().parent / "native" / "fat_loop.h"


def test_the_stop_codes_are_the_headers():
    text = HEADER.read_text()
    block = re.search(r"/\* Why fl_run returned \(FatLoop\.stop\)\. \*/\s*enum \{(.*?)\};", text, re.S).group(1)
    codes = {name: int(value) for name, value in re.findall(r"FL_([A-Z0-9_]+)\s*=\s*(\d+)", block)}
    assert codes == {name: i for i, name in enumerate(stops.STOP_CODES)}
    assert (stops.FORCE, stops.FMI3_STOPPED) == (codes["FORCE"], codes["FMI3_STOPPED"])


def test_the_reasons_name_the_value_and_the_limit():
    assert stops.stop_reason(stops.OUTPUT_NONFINITE, bad_outputs=["f_e", "x"]) == "non-finite plant output f_e, x"
    assert stops.stop_reason(stops.FORCE, f_e=-1234.56, max_force=1000.0) == \
        "|f_e| = 1235 N exceeds run.max_force = 1000 N"
    assert stops.stop_reason(stops.TORQUE_NONFINITE) == "non-finite torque command"
    assert stops.stop_reason(stops.TORQUE, tau=(512.345, -3.0), max_torque=500.0) == \
        "torque command (512.3, -3) N m exceeds run.max_torque = 500 N m"
    assert stops.stop_reason(stops.POSITION, max_position_error=0.05) == \
        "position error exceeds run.max_position_error = 0.05 m"
    assert math.isfinite(stops.FMI)
    with pytest.raises(ValueError, match="FMI"):
        stops.stop_reason(stops.FMI)
