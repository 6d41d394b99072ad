"""Tick numbers drawn as line strokes, so that they sit exactly at their ticks at every zoom.

The viewer hangs every text label a fixed number of screen pixels below its
anchor, which no position in data units can compensate at all zoom levels.
Strokes are geometry: a number drawn here stays where it is put. Only the
characters of ``f"{value:g}"`` are needed: digits, ``.``, ``-``, ``+``, ``e``.
"""

from __future__ import annotations

import numpy as np

#: Glyph height in font units; every glyph's strokes lie in [0, width] x [0, HEIGHT] (y up).
HEIGHT = 6.0
#: Character -> (advance in font units, strokes as point lists).
GLYPHS: dict[str, tuple[float, tuple[tuple[tuple[float, float], ...], ...]]] = {
    "0": (5.0, (((1, 0), (3, 0), (4, 1), (4, 5), (3, 6), (1, 6), (0, 5), (0, 1), (1, 0)),)),
    "1": (5.0, (((1, 5), (2, 6), (2, 0)), ((1, 0), (3, 0)))),
    "2": (5.0, (((0, 5), (1, 6), (3, 6), (4, 5), (4, 4), (0, 0), (4, 0)),)),
    "3": (5.0, (((0, 5), (1, 6), (3, 6), (4, 5), (4, 4), (3, 3), (1.5, 3)),
                ((3, 3), (4, 2), (4, 1), (3, 0), (1, 0), (0, 1)))),
    "4": (5.0, (((3, 0), (3, 6), (0, 2), (4, 2)),)),
    "5": (5.0, (((4, 6), (0, 6), (0, 3.5), (3, 3.5), (4, 2.5), (4, 1), (3, 0), (1, 0), (0, 1)),)),
    "6": (5.0, (((3.5, 6), (1, 6), (0, 5), (0, 1), (1, 0), (3, 0), (4, 1), (4, 2.5), (3, 3.5), (1, 3.5),
                 (0, 2.5)),)),
    "7": (5.0, (((0, 6), (4, 6), (1.5, 0)),)),
    "8": (5.0, (((1, 3), (0, 4), (0, 5), (1, 6), (3, 6), (4, 5), (4, 4), (3, 3), (1, 3), (0, 2), (0, 1),
                 (1, 0), (3, 0), (4, 1), (4, 2), (3, 3)),)),
    "9": (5.0, (((0.5, 0), (3, 0), (4, 1), (4, 5), (3, 6), (1, 6), (0, 5), (0, 3.5), (1, 2.5), (3, 2.5),
                 (4, 3.5)),)),
    ".": (2.5, (((0.6, 0), (1.4, 0), (1.4, 0.8), (0.6, 0.8), (0.6, 0)),)),
    "-": (4.5, (((0.5, 3), (3.5, 3)),)),
    "+": (4.5, (((0.5, 3), (3.5, 3)), ((2, 1.5), (2, 4.5)))),
    "e": (5.0, (((0, 2), (4, 2), (4, 3), (3, 4), (1, 4), (0, 3), (0, 1), (1, 0), (3.5, 0)),)),
}


def width(text: str, height: float) -> float:
    """Return the width of ``text`` drawn ``height`` tall (the last glyph's gap excluded)."""
    if not text:
        return 0.0
    scale = height / HEIGHT
    return scale * (sum(GLYPHS[c][0] for c in text) - 1.0)


def strokes(text: str, x: float, y: float, height: float, anchor: str) -> list[np.ndarray]:
    """Return the strokes of ``text``, ``height`` tall, as (k, 2) point arrays placed at (x, y).

    ``anchor`` says which point of the text's box is at (x, y): ``"top"`` (the
    middle of its top edge) or ``"right"`` (the middle of its right edge).
    Coordinates are in the units of ``x``, ``y`` and ``height``, y up.
    """
    unknown = sorted(set(text) - set(GLYPHS))
    if unknown:
        raise ValueError(f"no glyph for {unknown} in {text!r}; the tick font has {''.join(GLYPHS)}")
    scale = height / HEIGHT
    w = width(text, height)
    if anchor == "top":
        left, bottom = x - w / 2, y - height
    elif anchor == "right":
        left, bottom = x - w, y - height / 2
    else:
        raise ValueError(f"anchor {anchor!r}: expected 'top' or 'right'")
    out = []
    for c in text:
        advance, lines = GLYPHS[c]
        out += [np.array([(left + scale * px, bottom + scale * py) for px, py in line]) for line in lines]
        left += scale * advance
    return out
