"""The hand-written Reference-layout pendulum: its FMU variants and its equations in closed form.

As in the Reference FMUs, the one translation unit is ``all.c``, which includes the FMI layer,
``model.c`` and ``cosimulation.c``; the pendulum's equations are in a file of their own (also
included), so that the refusal tests can swap them for a variant. FMI 3 builds also compile
``fmi3Unsupported.c``, the standard's functions the model does not offer.
"""

from __future__ import annotations

from pathlib import Path

import mpmath

from models.fmubuild import build_fmu


def all_c(fmi: int, equations: str = "equations.c") -> str:
    """Return the ``all.c`` of the pendulum for FMI ``fmi`` with its equations in ``equations``."""
    names = [f"fmi{fmi}Functions.c", "model.c", equations, "cosimulation.c"]
    # strdup is POSIX, not C99
    return (f"#define _POSIX_C_SOURCE 200809L\n#define FMI_VERSION {fmi}\n"
            + "".join(f'#include "{name}"\n' for name in names))


def pendulum(dest: Path, fmi: int = 2, *, binary: bool = True, equations: str = "equations.c",
             replace: dict[str, str] | None = None, identifier: str = "Pendulum",
             defines: tuple[str, ...] = ()) -> Path:
    """Return the path of a pendulum FMU (FMI ``fmi``) whose equations are in ``equations``."""
    sources = ["all.c"] + (["fmi3Unsupported.c"] if fmi == 3 else [])
    included = ("config.h", "model.h", f"fmi{fmi}Functions.c", "model.c", equations, "cosimulation.c")
    description = "modelDescription2.xml" if fmi == 2 else "modelDescription3.xml"
    return build_fmu("reference", description, sources, dest, identifier=identifier, headers=included,
                     binary=binary, build_description="buildDescription.xml" if fmi == 3 else None,
                     replace=replace, defines=defines, generated={"all.c": all_c(fmi, equations)})


def closed_form(env: dict) -> dict:
    """Return der(theta), der(omega) of the pendulum at ``env`` with 50-digit arithmetic."""
    g, L, m, d = (mpmath.mpf(env[k]) for k in ("g", "L", "m", "d"))
    theta, omega, u = (mpmath.mpf(env[k]) for k in ("theta", "omega", "u"))
    return {"theta": omega, "omega": -(g / L) * mpmath.sin(theta) - d * omega + u / (m * L * L)}
