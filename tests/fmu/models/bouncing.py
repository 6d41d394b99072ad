"""The hand-written Reference-layout bouncing ball: its FMU with the event file of a variant.

As in the Reference FMUs, the listed source ``all.c`` includes the FMI layer, ``model.c`` and
the file with ``getEventIndicators`` and ``eventUpdate`` (``events.c``; the refusal tests swap it
for a variant); ``fmi2Unsupported.c`` gives the standard's functions the model does not offer.
"""

from __future__ import annotations

from pathlib import Path

from models.fmubuild import build_fmu

INCLUDED = ("config.h", "model.h", "fmi2Functions.c", "model.c")


def bouncing_ball(dest: Path, events: str = "events.c", *, binary: bool = True, identifier: str = "BouncingBall"
                  ) -> Path:
    """Return the path of a bouncing-ball FMU (FMI 2, model exchange) whose event functions are in ``events``."""
    all_c = "".join(f'#include "{name}"\n' for name in ("fmi2Functions.c", "model.c", events))
    return build_fmu("bouncing", "modelDescription.xml", ["all.c", "fmi2Unsupported.c"], dest, identifier=identifier,
                     headers=INCLUDED + (events,), binary=binary, generated={"all.c": all_c})
