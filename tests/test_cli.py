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
