"""The hand-written Reference-layout bouncing ball: its FMU with the event file of a variant.

As in the Reference FMUs, the listed source ``all.c`` includes the FMI layer, ``model.c`` and
the file with ``getEventIndicators`` and ``eventUpdate`` (``events.c``; the refusal tests swap it
for a variant); ``fmi2Unsupported.c`` gives the standard's functions the model does not offer.
"""

from __future__ import annotations

from pathlib import Path

from models.fmubuild import build_fmu

INCLUDED = ("config.h", "model.h", "fmi2Functions.c", "model.c")
#: The input of the ``events_ground.c`` variant (the ground's height), for its model description.
GROUND_INPUT = {"  </ModelVariables>": '    <ScalarVariable name="ground" valueReference="8" causality="input" '
                                       'variability="continuous"><Real start="0"/></ScalarVariable>\n'
                                       "  </ModelVariables>"}


def bouncing_ball(dest: Path, events: str = "events.c", *, binary: bool = True, identifier: str = "BouncingBall",
                  replace: dict[str, str] | None = None) -> Path:
    """Return the path of a bouncing-ball FMU (FMI 2, model exchange) whose event functions are in ``events``.

    ``replace`` rewrites text in the model description (``GROUND_INPUT`` for ``events_ground.c``).
    """
    all_c = "".join(f'#include "{name}"\n' for name in ("fmi2Functions.c", "model.c", events))
    return build_fmu("bouncing", "modelDescription.xml", ["all.c", "fmi2Unsupported.c"], dest, identifier=identifier,
                     headers=INCLUDED + (events,), binary=binary, generated={"all.c": all_c}, replace=replace)
