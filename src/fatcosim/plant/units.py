"""Units of an FMU's variables against the plant contract's: one home for `fmu` (the contract
check) and `inspect` (the proposed mapping).

FMI writes a unit's relation to SI as ``base = factor * value + offset`` with the SI exponents of
its ``BaseUnit``; a contract unit (``"N.m"``, ``"rad/s"``, ...) is matched by name or by those
exponents.
"""

from __future__ import annotations

__all__ = ["unit_of", "unit_conversion", "same_unit", "CONTRACT_SI", "SI_BASE"]

#: The SI base units of FMI's ``BaseUnit`` (plus rad), in its attribute names.
SI_BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
#: SI exponents of the contract's units, to accept an FMU's differently named unit with the
#: same base unit (factor 1, offset 0), e.g. "Nm" for "N.m".
CONTRACT_SI = {"N.m": {"kg": 1, "m": 2, "s": -2}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
               "m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "N": {"kg": 1, "m": 1, "s": -2},
               "N/m": {"kg": 1, "s": -2}}


def unit_of(v) -> str | None:
    """The unit of an fmpy model variable: its own, else its declared type's (None without one)."""
    unit = getattr(v, "unit", None)
    if unit is None and getattr(v, "declaredType", None) is not None:
        unit = getattr(v.declaredType, "unit", None)
    return unit


def unit_conversion(unit: str | None, want: str, units: dict) -> tuple[float, float] | None:
    """(factor, offset) that turn a value in ``unit`` into the contract's ``want``, when the
    model description's unit definitions ``units`` (name -> fmpy Unit) give it (FMI: base =
    factor * value + offset); None when the unit is unknown or of another kind."""
    if unit is None:
        return None
    if unit == want:
        return 1.0, 0.0
    u = units.get(unit)
    if u is None or u.baseUnit is None:
        return None
    b = u.baseUnit
    si = CONTRACT_SI[want]
    if not all(int(getattr(b, k)) == si.get(k, 0) for k in SI_BASE):
        return None
    return float(b.factor), float(b.offset)


def same_unit(have: str, want: str, units: dict) -> bool:
    """Equal names, or ``have`` has the contract unit ``want``'s SI exponents with factor 1 and
    offset 0 (no conversion needed)."""
    return unit_conversion(have, want, units) == (1.0, 0.0)
