"""Preprocessing and parsing: file:line of every node, GNU syntax defined away, clear errors."""

from __future__ import annotations

import pytest

from fmireach.errors import FMUError
from fmireach.fmu.extract.preprocess import parse_file, where


def test_line_markers_map_nodes_to_their_files(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "inc.h").write_text("\n\nstatic inline double twice(double x) { return 2 * x; }\n")
    (tmp_path / "main.c").write_text('#include "inc.h"\n\ndouble f(double x)\n{\n  return twice(x);\n}\n')
    unit = parse_file(tmp_path / "main.c", tmp_path, {})
    assert where(unit.functions["twice"]) == "inc.h:3"
    assert where(unit.functions["f"].body.block_items[0]) == "main.c:5"


def test_gnu_annotations_and_defines(tmp_path):
    (tmp_path / "g.c").write_text(
        "#include <stdint.h>\n#include <stdbool.h>\n"
        "__extension__ typedef long long wide;\n"
        "static __inline int __attribute__((unused)) g(int *__restrict p) { return SCALE * *p; }\n"
        "bool b = true; int32_t i = INT32_MAX;\n")
    unit = parse_file(tmp_path / "g.c", tmp_path, {"SCALE": "3"})
    assert "g" in unit.functions and "wide" in unit.typedefs


def test_missing_header_is_an_fmu_error(tmp_path):
    (tmp_path / "m.c").write_text('#include "absent.h"\n')
    with pytest.raises(FMUError, match=r"m.c: cannot preprocess: .*absent.h"):
        parse_file(tmp_path / "m.c", tmp_path, {})


def test_unknown_system_headers_are_empty_stand_ins(tmp_path):
    (tmp_path / "r.c").write_text("#include <omc_platform/threads.h>\n#include <pthread.h>\n"
                                  "pthread_mutex_t lock;\ndouble f(double x) { return x; }\n")
    unit = parse_file(tmp_path / "r.c", tmp_path, {})
    assert "f" in unit.functions


def test_declarations_missing_from_a_stand_in_header_are_refused_with_file_line(tmp_path):
    (tmp_path / "s.c").write_text("#include <gc.h>\nGC_word counter;\n")
    with pytest.raises(FMUError, match=r"unsupported C construct: s.c:2"):
        parse_file(tmp_path / "s.c", tmp_path, {})
