"""The command line's own behaviour: version and usage errors."""

import subprocess
import sys

import fmireach
from fmireach.cli import main


def test_version_matches_package(capsys):
    try:
        main(["--version"])
    except SystemExit as exc:
        assert exc.code == 0
    assert capsys.readouterr().out.strip() == f"fmireach {fmireach.__version__}"


def test_version_is_the_installed_distributions():
    from importlib.metadata import version

    assert fmireach.__version__ == version("fmireach")


def test_no_command_is_a_usage_error():
    assert main([]) == 2


def test_console_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "fmireach.cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.startswith("fmireach ")


def test_a_reader_that_goes_away_stops_verify_quietly_after_its_report(tmp_path):
    # `fmireach verify ... | head -c 0`: the pipe is closed before the verdict is printed
    import json
    from pathlib import Path

    problem = Path(__file__).parents[1] / "examples" / "single_pendulum" / "problem_2021-2023.toml"
    report = tmp_path / "r.json"
    p = subprocess.Popen([sys.executable, "-m", "fmireach.cli", "verify", str(problem), "--jobs", "1",
                          "--report", str(report)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141 and err == ""
    assert json.loads(report.read_text())["verdict"] == "violated"


def test_version_and_help_import_no_command():
    # the parser of a run holds the arguments of its own command only: --version and --help import none
    code = ("import sys\nfrom fmireach.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in sys.modules if m.startswith('fmireach.') and m not in "
            "('fmireach.cli', 'fmireach.commands', 'fmireach.errors', 'fmireach.version') "
            "or m.split('.')[0] in ('numpy', 'fmpy', 'onnxruntime', 'onnx', 'scipy', 'rerun', 'lxml')))")
    for argv in (["--version"], ["--help"]):
        out = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True)
        assert out.stdout.strip().splitlines()[-1] == "[]", argv


def test_every_command_has_its_arguments_and_help(capsys):
    from fmireach.commands import COMMANDS

    for name in COMMANDS:
        try:
            main([name, "--help"])
        except SystemExit as exc:
            assert exc.code == 0
        assert capsys.readouterr().out.startswith(f"usage: fmireach {name} "), name
