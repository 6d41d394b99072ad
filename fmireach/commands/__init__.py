"""The commands of ``fmireach``: the top layer, which drives the others and which none of them imports.

Each module here defines ``add_arguments(parser)``, which fills in the
sub-parser of its command and sets ``handler`` (a function of the parsed
arguments returning the exit code), and imports what its command needs. The
table below is the only wiring: ``fmireach.cli`` imports the module of the
command a run names and no other, so a run pays the imports of its own
command alone (``fmireach --version`` imports none).
"""

from __future__ import annotations

#: Command name -> (module, one line of help), in the order ``fmireach --help`` lists them.
COMMANDS: dict[str, tuple[str, str]] = {
    "verify": ("fmireach.commands.verify",
               "prove or refute the problem's specifications (reachability + falsification)"),
    "simulate": ("fmireach.commands.simulate",
                 "closed-loop FMU + onnxruntime simulations from corners and random points of X0"),
    "inspect": ("fmireach.commands.inspect", "show an FMU's variables, extracted equations and cross-check result"),
    "export": ("fmireach.commands.export", "export a flat Modelica-subset model (.mo) as a source-code FMU"),
    "bench": ("fmireach.commands.bench",
              "run the example benchmarks: verdicts, times, ratios to POLAR (--against: a peer table of times)"),
    "compare": ("fmireach.commands.compare", "compare two reports of one problem: verdict and tube widths"),
    "reach-ode": ("fmireach.commands.reach_ode", "validated Taylor-model reach tube of an ODE given as equations"),
}
