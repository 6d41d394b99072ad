"""``fmireach export --help``: it names the page that describes the accepted Modelica subset."""

from __future__ import annotations

from pathlib import Path

import pytest

from fmireach import cli

ROOT = Path(__file__).parents[2]


def test_help_names_the_page_of_the_subset(capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["export", "--help"])
    assert exit_info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "The subset it accepts is described in docs/modelica.md" in text
    assert (ROOT / "docs" / "modelica.md").is_file()
