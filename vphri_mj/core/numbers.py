"""A number printed beside a limit with the digits that keep it on its side of that limit."""

from __future__ import annotations


def beside(value: float, limit: float, digits: int = 2, most: int = 12) -> str:
    """`value` printed with `digits` decimals, or as many more as it takes (at most `most`; the full repr beyond)
    for the printed number to read on the same side of `limit` as `value` itself: "0.5004", not "0.50", beside
    "> 0.5"; a ratio 1.004 to a limit of 1 never "1.00". A value at or below the limit may print as the limit
    ("1.00" for 0.9996 beside 1): above it is what the printed number must never falsely read, or fail to."""
    for d in range(digits, most + 1):
        text = f"{value:.{d}f}"
        if (float(text) > limit) == (value > limit):
            return text
    return repr(value)
