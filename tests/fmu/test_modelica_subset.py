"""docs/modelica.md as tests: every accepted example exports to an FMU that fmpy validates, whose equations
(the hybrid automaton of a model with when-equations) are extracted and pass the cross-check and whose binary
gives the closed-form derivatives (the closed-form event times); every refused example gives exactly the
message the page shows."""

from __future__ import annotations

import math
import re
from contextlib import contextmanager
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract as unzip
from fmpy.validation import validate_fmu
from lxml import etree

from fmireach.errors import InputError
from fmireach.fmu import archive, export, modelica, read_model_description
from fmireach.fmu.extract import cross_check, extract
from fmireach.fmu.extract.crosscheck import _Binary
from fmireach.fmu.extract.hybrid import extract_hybrid
from fmireach.fmu.extract.hybrid_crosscheck import cross_check_hybrid

DOC = Path(__file__).parents[2] / "docs" / "modelica.md"
_BLOCK = re.compile(r"<!-- (example|refused): (\w+) -->\n```modelica\n(.*?)```\n(?:```text\n(.*?)\n```)?", re.DOTALL)


def _examples() -> dict[str, dict[str, tuple[str, str | None]]]:
    """Return the page's examples: kind (example, refused) -> name -> (Modelica text, message or None)."""
    found: dict[str, dict[str, tuple[str, str | None]]] = {"example": {}, "refused": {}}
    for kind, name, text, message in _BLOCK.findall(DOC.read_text(encoding="utf-8")):
        assert name not in found[kind], f"docs/modelica.md: example {name!r} twice"
        found[kind][name] = (text, message or None)
    return found


EXAMPLES = _examples()


def _model(name: str) -> modelica.Model:
    return modelica.parse(EXAMPLES["example"][name][0], f"{name}.mo")


def _variables(fmu: Path) -> dict[str, etree._Element]:
    root = etree.fromstring(archive.read_member(fmu, "modelDescription.xml"))
    return {v.get("name"): v for v in root.iter("ScalarVariable", "Float64")}


@contextmanager
def _binary(fmu: Path, tmp_path: Path, parameters: dict[str, float] | None = None):
    """Yield the FMU's binary in continuous-time mode, with ``parameters`` set."""
    info = read_model_description(fmu)
    binary = _Binary(Path(unzip(str(fmu), str(tmp_path / f"{fmu.stem}.d"))), info, parameters or {})
    try:
        yield binary
    finally:
        binary.close()


def _derivatives(binary: _Binary, t: float, state: list[float], inputs: dict[str, float]) -> list[float]:
    return list(binary.derivatives(t, np.array(state), inputs))


def _points(n: int, seed: int, dims: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-2.0, 2.0, (n, dims))


# closed forms, in the C code's own order of operations, so the binary's doubles equal them exactly


def _basic(fmu, tmp_path):
    with _binary(fmu, tmp_path) as binary:
        for x, v, u in _points(30, 1, 3):
            assert _derivatives(binary, 0.0, [x, v], {"u": u}) == [v, -(2.0 * x) - 0.3 * v + u]


def _time(fmu, tmp_path):
    with _binary(fmu, tmp_path) as binary:
        for t, (x,) in zip((0.0, 0.75, 2.5, 40.0), _points(4, 2, 1)):
            assert _derivatives(binary, t, [x], {}) == [-x + math.sin(t)]


def _decay(fmu, tmp_path):
    with _binary(fmu, tmp_path) as binary:
        for (x,) in _points(10, 3, 1):
            assert _derivatives(binary, 0.0, [x], {}) == [-x]


def _annotations(fmu, tmp_path):
    model = modelica.read(fmu.with_suffix(".mo"))
    assert model.description == "annotations are read and ignored"
    assert [d.description for d in model.declarations] == ["rate", None]
    with _binary(fmu, tmp_path) as binary:
        for (x,) in _points(10, 4, 1):
            assert _derivatives(binary, 0.0, [x], {}) == [-(1.5 * x)]


def _constants(fmu, tmp_path):
    # constants are no variables of the FMU: their values stand in the equations
    assert set(_variables(fmu)) == {"time", "h", "der(h)", "v", "der(v)"}
    with _binary(fmu, tmp_path) as binary:
        for h, v in _points(10, 5, 2):
            assert _derivatives(binary, 0.0, [h, v], {}) == [v, -9.81]


def _attributes(fmu, tmp_path):
    variables = _variables(fmu)
    ranges = {}
    for name in ("k", "u", "x"):
        element = variables[name]
        real = element.find("Real") if element.find("Real") is not None else element
        ranges[name] = (real.get("min"), real.get("max"), real.get("unit"))
    assert ranges == {"k": ("0.0", "10.0", "1/s"), "u": ("-1.0", "1.0", "m/s"), "x": ("-100.0", "100.0", "m")}
    with _binary(fmu, tmp_path) as binary:
        for x, u in _points(10, 6, 2):
            assert _derivatives(binary, 0.0, [x], {"u": u}) == [-(0.5 * x) + u]


def _si_types(fmu, tmp_path):
    assert [d.kind for d in _model("si_types").declarations] == ["parameter", "parameter", "state", "state"]
    with _binary(fmu, tmp_path) as binary:
        for x, v in _points(10, 7, 2):
            assert _derivatives(binary, 0.0, [x, v], {}) == [v, -(8.0 / 2.0) * x]


def _bound_parameters(fmu, tmp_path):
    variables = _variables(fmu)
    for name in ("J", "mgl"):
        assert (variables[name].get("causality"), variables[name].get("variability"),
                variables[name].get("initial")) == ("calculatedParameter", "fixed", "calculated")
    # setting m recomputes J and mgl in the binary
    for m in (0.5, 2.0):
        with _binary(fmu, tmp_path / str(m), {"m": m}) as binary:
            for theta, omega, tau in _points(20, 8, 3):
                mgl, inertia = m * 9.81 * 0.5, m * 0.5**2
                assert _derivatives(binary, 0.0, [theta, omega], {"tau": tau}) == [
                    omega, (tau - mgl * math.sin(theta)) / inertia]
    # the extracted equations read m, and the gate holds with m set
    ode = extract(fmu, {"m": 2.0})
    assert set(ode.parameters) == {"m", "l"} and "m" in ode.derivatives["omega"].variables()
    assert cross_check(fmu, ode).passed


def _linear_der(fmu, tmp_path):
    with _binary(fmu, tmp_path) as binary:
        for w, x, v, tau in _points(30, 9, 4):
            assert _derivatives(binary, 0.0, [w, x, v], {"tau": tau}) == [(tau - 0.05 * w) / 0.2, v,
                                                                          -(3.0 * x) / 1.5]


def _bindings(fmu, tmp_path):
    model = _model("bindings")
    assert [(eq.target, eq.rhs) for eq in model.algebraic] == [
        ("y", modelica.Binary("*", modelica.Number(2.0, "2"), modelica.Name("x"))),
        ("e", modelica.Binary("^", modelica.Name("x"), modelica.Number(2.0, "2")))]
    with _binary(fmu, tmp_path) as binary:
        for (x,) in _points(10, 10, 1):
            assert _derivatives(binary, 0.0, [x], {}) == [-(0.7 * x) + 0.1 * x**2]


def _events(fmu: Path, names: list[str], stop_time: float) -> dict[str, np.ndarray]:
    """Return fmpy's model-exchange simulation (CVode, its event location) of ``names``."""
    return fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=stop_time, output=names,
                             relative_tolerance=1e-10, output_interval=0.01)


def _bouncing(fmu, tmp_path):
    # the ball falls from 1 m for t1 = sqrt(2/g); bounce k leaves at v_k = e^k g t1 and lands 2 e^k t1 later
    g, e = 9.81, 0.8
    result = _events(fmu, ["h", "v"], 2.7)
    t1 = math.sqrt(2 / g)
    bounces = [t1 + sum(2 * t1 * e**j for j in range(1, k + 1)) for k in range(5)]
    assert all(b < 2.7 for b in bounces)
    for k, bounce in enumerate(bounces):
        # right after the bounce the velocity is e^(k+1) g t1, less what gravity took since
        after = np.searchsorted(result["time"], bounce + 1e-9)
        velocity = e ** (k + 1) * g * t1 - g * (result["time"][after] - bounce)
        assert abs(result["v"][after] - velocity) < 1e-6, k


def _tank(fmu, tmp_path):
    # h(t) = 5 - 4.5 exp(-0.2 t) reaches 2 at ln(1.5)/0.2; then the valve is closed: h = 2 exp(-0.2 (t - t1))
    result = _events(fmu, ["h", "open"], 6.0)
    closes = np.nonzero(np.diff(result["open"]))[0]
    t1 = math.log(1.5) / 0.2
    assert len(closes) == 1 and abs(result["time"][closes[0] + 1] - t1) < 1e-6
    assert abs(result["h"][-1] - 2 * math.exp(-0.2 * (6.0 - t1))) < 1e-6


def _indicators(fmu: Path) -> int:
    return read_model_description(fmu).event_indicator_count


def _around(values, rng, n: int = 3) -> list[float]:
    """Return each value, its two neighbouring doubles and points 1e-9 and further away on both sides."""
    out = []
    for value in values:
        out += [value, np.nextafter(value, -np.inf), np.nextafter(value, np.inf)]
        out += [value + s * d for s in (-1, 1) for d in (1e-9, *rng.uniform(1e-3, 0.5, n))]
    return out


def _friction(fmu, tmp_path):
    # f is u saturated to [-1.5, 1.5]; Coulomb friction 0.6 sign(v), viscous 0.4 v, mass 2
    assert _indicators(fmu) == 4  # u > fmax, u < -fmax, v > 0, v < 0
    rng = np.random.default_rng(11)
    with _binary(fmu, tmp_path) as binary:
        for u in _around([-1.5, 1.5, 0.0], rng):
            for v in _around([0.0], rng, 1):
                x = rng.uniform(-2, 2)
                f = 1.5 if u > 1.5 else (-1.5 if u < -1.5 else u)
                friction = 0.6 if v > 0 else (-0.6 if v < 0 else 0.0)
                assert _derivatives(binary, 0.0, [x, v], {"u": u}) == [v, (f - 0.4 * v - friction) / 2.0]


def _nonsmooth(fmu, tmp_path):
    assert _indicators(fmu) == 1  # x > 1; v < 0 is under noEvent, smooth() holds no relation
    rng = np.random.default_rng(12)
    with _binary(fmu, tmp_path) as binary:
        for x in _around([-0.5, 0.0, 0.5, 1.0], rng):
            for v, u in zip(_around([0.0], rng, 1), _around([-1.0, 1.0], rng, 1)):
                spring = x if x >= 0 else 0.1 * x
                sign = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
                push = -1.0 if x > 1 and not v < 0 else 0.0
                expected = min(max(u, -1.0), 1.0) - 3.0 * spring - 0.2 * sign * abs(v) + push + max(abs(x) - 0.5, 0.0)
                assert _derivatives(binary, 0.0, [x, v], {"u": u}) == [v, expected]


def _table(fmu, tmp_path):
    assert _indicators(fmu) == 0  # tables generate no events
    shown = re.search(r"```c\n(.*?)```", DOC.read_text(encoding="utf-8"), re.DOTALL).group(1)
    assert shown in archive.read_member(fmu, "sources/model.c").decode()  # the page shows the C as written

    def linear(h, xs, ys):
        i = max(0, min(len(xs) - 2, sum(1 for b in xs if b <= h) - 1))
        return ys[i] + (ys[i + 1] - ys[i]) * (h - xs[i]) / (xs[i + 1] - xs[i])

    rng = np.random.default_rng(13)
    with _binary(fmu, tmp_path) as binary:
        for h, T in zip(_around([-0.5, 0.0, 0.5, 1.0, 2.0, 3.0], rng), _around([10.0, 15.0, 20.0, 25.0, 30.0], rng)):
            qin = rng.uniform(0, 1)
            q = linear(h, (0.0, 0.5, 1.0, 2.0), (0.0, 0.4, 0.6, 0.8))
            power = 2.0 if T < 15 else (-1.0 if T > 25 else linear(T, (15.0, 20.0, 25.0), (2.0, 1.0, -1.0)))
            assert _derivatives(binary, 0.0, [h, T], {"qin": qin}) == [(qin - q) / 2.0, power - 0.05 * (T - 18)]


CLOSED_FORMS = {
    "basic": _basic,
    "time": _time,
    "within": _decay,
    "annotations": _annotations,
    "constants": _constants,
    "attributes": _attributes,
    "si_types": _si_types,
    "bound_parameters": _bound_parameters,
    "linear_der": _linear_der,
    "bindings": _bindings,
    "friction": _friction,
    "nonsmooth": _nonsmooth,
    "table": _table,
    "bouncing": _bouncing,
    "tank": _tank,
}

REFUSED = ("if_equation", "relation", "event_function", "table_data", "table_function", "elsewhen", "when_vector", "when_and",
           "when_in_if", "sample", "initial", "terminal", "reinit", "pre", "algorithm", "assignment", "initial_equation", "connect", "component", "extends", "array", "for",
           "integer", "boolean", "function", "package", "dotted_name", "two_ders", "nonlinear_der", "implicit",
           "parameter_cycle", "parameter_reads_state", "start_reads_parameter")


def test_the_page_shows_exactly_the_tested_examples():
    assert list(EXAMPLES["example"]) == list(CLOSED_FORMS)
    assert list(EXAMPLES["refused"]) == list(REFUSED)
    assert all(message is None for _, message in EXAMPLES["example"].values())
    assert all(message is not None for _, message in EXAMPLES["refused"].values())


@pytest.mark.parametrize("version", ["2", "3"])
@pytest.mark.parametrize("name", list(CLOSED_FORMS))
def test_accepted_example_exports_validates_extracts_and_computes_its_closed_form(tmp_path, name, version):
    text = EXAMPLES["example"][name][0]
    model_name = re.search(r"^model (\w+)", text, re.MULTILINE).group(1)
    source = tmp_path / f"{model_name}.mo"
    source.write_text(text, encoding="utf-8")
    fmu = export.export_file(source, tmp_path / f"{model_name}.fmu", version)
    assert validate_fmu(str(fmu)) == []
    model = modelica.read(source)
    if model.whens:
        if version == "2":  # the hybrid extraction drives FMI 2 model exchange
            automaton = extract_hybrid(fmu)
            assert cross_check_hybrid(fmu, automaton).max_rel_err == 0.0
    elif version == "2" or not model.relations:  # relations' event indicators are checked through FMI 2 too
        assert cross_check(fmu, extract(fmu)).passed
    CLOSED_FORMS[name](fmu, tmp_path)


@pytest.mark.parametrize("name", REFUSED)
def test_refused_example_gives_the_message_shown(name):
    text, message = EXAMPLES["refused"][name]
    source = message.split(":", 1)[0]
    with pytest.raises(InputError) as info:
        modelica.parse(text, source)
    assert str(info.value) == message
