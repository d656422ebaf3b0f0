"""Names of the checked quantities (the fits, width tables and reference file share them) and of the
claims' default rows: ``"<name>[<label>=<value>,...]"``, e.g. ``"s0[b=0.4611]"`` (b in /mm) or
``"fwhm[b=0.4611,x=50]"`` (x in mm); numbers with ``:g``, so the same float always gives the same name.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "C_EFF",
    "C_EFF_RATIO",
    "DEFAULT_MARK",
    "FWHM",
    "S0",
    "K",
    "collect_quantities",
    "is_default",
    "quantity_name",
]

S0 = "s0"
"""Fitted shift of the model curve, mean free paths (the paper: 8)."""
K = "k"
"""Fitted factor on the raw variance of Premoze et al. 2004, eq. 1 (the paper: 2/3)."""
C_EFF = "c_eff"
"""Effective axial attenuation coefficient, 1/mm."""
C_EFF_RATIO = "c_eff_over_c"
"""c_eff / c (the paper: about 0.45 for c = 0.4614 /mm)."""
FWHM = "fwhm"
"""FWHM of the cross-section at a distance x (mm), in mm."""
DEFAULT_MARK = "(default)"
"""How a claim row's definition ends when it uses the default estimator (the compact table's row)."""


def is_default(row: dict) -> bool:
    """Whether a claim row uses the default estimator (its definition ends with :data:`DEFAULT_MARK`)."""
    return row["definition"].endswith(DEFAULT_MARK)


def quantity_name(name: str, **labels: float | str) -> str:
    """The canonical name of a quantity with labels, in the order given.

    >>> quantity_name("s0", b=0.4611)
    's0[b=0.4611]'
    >>> quantity_name("fwhm", b=0.4611, x=50.0)
    'fwhm[b=0.4611,x=50]'
    >>> quantity_name("k")
    'k'
    """
    if not name or any(ch in name for ch in "[],="):
        raise ValueError(f"name = {name!r} is not valid; expected a non-empty name without '[],='")
    if not labels:
        return name
    parts = [
        f"{key}={value:g}" if isinstance(value, (int, float)) else f"{key}={value}"
        for key, value in labels.items()
    ]
    return f"{name}[{','.join(parts)}]"


def collect_quantities(*parts: Any, interval: str = "batches") -> dict[str, Any]:
    """Merge ``{name: Estimate}`` mappings and fit results (their ``quantities(interval)``) into one
    dict for the regression check; ValueError for a name given twice.

    >>> collect_quantities({"s0[b=0.1]": 8.0}, {"k[b=0.1]": 0.66})
    {'s0[b=0.1]': 8.0, 'k[b=0.1]': 0.66}
    """
    out: dict[str, Any] = {}
    for part in parts:
        items = part.quantities(interval) if hasattr(part, "quantities") else part
        for name, value in dict(items).items():
            if name in out:
                raise ValueError(f"quantity {name!r} is given twice")
            out[name] = value
    return out
