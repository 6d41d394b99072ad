"""``fmireach export MODEL.mo -o MODEL.fmu [--fmi 2|3]``: a flat Modelica-subset model as a source-code FMU.

The exporter itself is ``fmireach.fmu.export``. Exit 0 when the FMU is written,
2 when the model or the output path cannot be used.
"""

from __future__ import annotations

import argparse

from fmireach.fmu.export import SOLVER_STEP, export_file


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Return nothing; add the arguments of ``export`` to its sub-parser."""
    parser.description = ("Export a flat Modelica-subset model as an FMU with model exchange, co-simulation "
                          "(fixed-step RK4), C sources and a linux64 binary. The subset it accepts is described "
                          "in docs/modelica.md: every construct with an example, and the message for each one "
                          "outside it.")
    parser.add_argument("model", help="the .mo file, in the subset of docs/modelica.md")
    parser.add_argument("-o", "--output", required=True, help="the .fmu file to write")
    parser.add_argument("--fmi", choices=("2", "3"), default="2", help="FMI version (default 2)")
    parser.add_argument("--step", type=float, default=SOLVER_STEP,
                        help=f"largest internal step of the co-simulation RK4 integrator (default {SOLVER_STEP})")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Return 0 after writing the FMU and saying where."""
    out = export_file(args.model, args.output, args.fmi, args.step)
    print(f"wrote {out}")
    return 0
