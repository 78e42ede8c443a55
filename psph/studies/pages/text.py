"""How the generators write numbers in prose: ranges, short scientific notation, lists."""

from __future__ import annotations


def sci(x: float, digits: int = 1) -> str:
    """``x`` in scientific notation without padding: ``1.3e-2``, ``+5.6e3``."""
    mantissa, exponent = f"{x:.{digits}e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def span_of(values, spec) -> str:
    """``"low to high"`` of ``values`` in the format ``spec`` (a callable or a format
    spec), or one value where both read the same."""
    write = spec if callable(spec) else (lambda v: format(v, spec))
    low, high = write(min(values)), write(max(values))
    return low if low == high else f"{low} to {high}"


def names(values) -> str:
    """``"a, b and c"`` of ``values``, each once, in order."""
    values = list(dict.fromkeys(values))
    return values[0] if len(values) == 1 else ", ".join(values[:-1]) + " and " + values[-1]
