"""Confinement of the C toolchain: includes that leave the sources are refused fast, and gcc runs within limits."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest

from fmireach.errors import FMUError
from fmireach.fmu import sandbox
from fmireach.fmu.extract.preprocess import parse_file

#: Seconds a refusal may take: it is decided before (or a limit stops) the preprocessor.
FAST = 5.0


def _refused(tmp_path: Path, text: str, match: str, seconds: float = FAST) -> None:
    (tmp_path / "model.c").write_text(text)
    start = time.monotonic()
    with pytest.raises(FMUError, match=match):
        parse_file(tmp_path / "model.c", tmp_path, {})
    assert time.monotonic() - start < seconds


def test_an_absolute_include_is_refused_naming_file_line_and_name(tmp_path):
    _refused(tmp_path, 'double x;\n#include "/etc/passwd"\n',
             r'^model\.c:2: #include "/etc/passwd" refused: the name is an absolute path; .*files they ship')


def test_a_device_is_refused_before_the_preprocessor_reads_it(tmp_path):
    _refused(tmp_path, '#include "/dev/zero"\n', r'^model\.c:1: #include "/dev/zero" refused: .*absolute path')


def test_dots_leaving_the_sources_are_refused(tmp_path):
    up = "../" * len(tmp_path.parts)
    _refused(tmp_path, f'#include <{up}etc/passwd>\n', rf"^model\.c:1: #include <{up}etc/passwd> refused: the name "
                                                         r"leaves the FMU's sources \('\.\.'\)")


def test_dots_inside_the_sources_are_fine(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "defs.h").write_text("#define K 3\n")
    (tmp_path / "sub" / "model.c").write_text('#include "../defs.h"\nint k = K;\n')
    assert parse_file(tmp_path / "sub" / "model.c", tmp_path, {}).globals


def test_symbolic_links_out_of_the_sources_are_refused_in_headers_too(tmp_path):
    (tmp_path / "secret.h").symlink_to("/etc/passwd")
    (tmp_path / "zero.inc").symlink_to("/dev/zero")
    (tmp_path / "model.h").write_text('\n#include "zero.inc"\n')
    _refused(tmp_path, '#include "secret.h"\n', r'^model\.c:1: #include "secret\.h" refused: the name resolves out of')
    _refused(tmp_path, '#include "model.h"\n', r'^model\.h:2: #include "zero\.inc" refused: the name resolves out of')


@pytest.mark.parametrize("text, line", [
    ('??=include "/etc/passwd"\n', 1),                       # trigraph for #
    ('int a;\n%:include "/etc/passwd"\n', 2),               # digraph for #
    ('/* a\n comment */ #include "/etc/passwd"\n', 2),      # after a comment
    ('int a;\n#inc\\\nlude "/etc/\\\npasswd"\n', 2),          # line splices
    ('#include </etc//passwd>\n', 1),                       # // inside <...> is no comment
])
def test_spellings_do_not_hide_an_include(tmp_path, text, line):
    _refused(tmp_path, text, rf"^model\.c:{line}: #include .*/etc/?/passwd. refused")


def test_a_name_spelt_by_a_macro_is_refused_after_preprocessing(tmp_path):
    _refused(tmp_path, '#define SECRET "/etc/passwd"\nint a;\n#include SECRET\n',
             r"^model\.c:3: an #include read /etc/passwd, a file outside the FMU's sources \(its name comes from a "
             r"macro\)")


def test_a_device_spelt_by_a_macro_is_stopped_by_the_memory_limit(tmp_path):
    _refused(tmp_path, '#define ZERO "/dev/zero"\n#include ZERO\n',
             r"^model\.c: cannot preprocess: .*out of memory.*\(the limit is \d+ bytes of address space\)", 20.0)


def test_the_directive_scanner_keeps_line_numbers_and_skips_computed_names(tmp_path):
    path = tmp_path / "f.c"
    path.write_text('// #include "commented.h"\n#define X 1 \\\n  + 2\n  #  include <a.h>\n#include X\n'
                    '#include_next "b.h" /* c */\n')
    assert [(i.line, i.text()) for i in sandbox.directives(path)] == [(4, "#include <a.h>"),
                                                                      (6, '#include_next "b.h"')]


def test_the_search_path_follows_gcc_order():
    search = sandbox.search_path(["gcc", "-Ia", "-I", "b", "-isystem", "c", "-idirafter", "d", "-iquote", "q"],
                                 [Path("/sys")])
    assert search.quote == tuple(map(Path, ["q", "a", "b", "c", "/sys", "d"]))
    assert search.angle == tuple(map(Path, ["a", "b", "c", "/sys", "d"]))


def test_run_gives_a_clean_environment(monkeypatch):
    monkeypatch.setenv("FMIREACH_SECRET", "x")
    out = sandbox.run(["env"], "probe")
    assert sorted(line.split("=", 1)[0] for line in out.splitlines()) == ["LANG", "PATH"]


def test_a_failure_raises_with_the_first_error_line():
    script = ("import sys; sys.stderr.write('note: first\\nfile.c:3: error: bad\\nfile.c:4: error: worse\\n'); "
              "sys.exit(1)")
    with pytest.raises(sandbox.ToolFailed, match="^probe failed: file.c:3: error: bad$") as caught:
        sandbox.run(_python(script), "probe")
    assert caught.value.first_error == "file.c:3: error: bad"


def _python(script: str) -> list[str]:
    return [sys.executable, "-I", "-S", "-c", script]


@pytest.mark.parametrize("command, limits, match", [
    (_python("while True: pass"), sandbox.Limits(cpu_seconds=1, wall_seconds=30),
     "probe used more than 1 s of CPU time"),
    (_python("import time; time.sleep(30)"), sandbox.Limits(wall_seconds=0.5), r"probe took longer than 0\.5 s"),
    # head, unlike Python, does not ignore SIGXFSZ: its output file is cut at the limit
    (["head", "-c", "10000000", "/dev/zero"], sandbox.Limits(file_bytes=10**6),
     "probe wrote a file larger than 1000000 bytes"),
    (_python("b = bytearray(2**31)"), sandbox.Limits(memory_bytes=2**30), "MemoryError"),
])
def test_limits_stop_the_process(command, limits, match):
    start = time.monotonic()
    with pytest.raises(FMUError, match=match):
        sandbox.run(command, "probe", limits=limits)
    assert time.monotonic() - start < 10


def test_run_all_runs_several_and_reports_each(tmp_path):
    commands = [_python(f"import sys; print({i}); sys.exit({i % 2})") for i in range(5)]
    done = sandbox.run_all(commands, "probe", jobs=2)
    assert [d.returncode for d in done] == [0, 1, 0, 1, 0]
    assert [d.stdout.strip() for d in done] == ["0", "1", "2", "3", "4"]


def test_a_missing_tool_is_an_fmu_error(tmp_path):
    with pytest.raises(FMUError, match="probe: cannot run no-such-tool"):
        sandbox.run([str(tmp_path / "no-such-tool")], "probe")


def test_the_compiler_reports_its_own_include_folders():
    gcc = sandbox.which("gcc", "this test")
    assert any(p.name == "include" and p.is_dir() for p in sandbox.system_include_dirs(gcc))
    assert os.path.isdir(sandbox.system_include_dirs(gcc)[0])
