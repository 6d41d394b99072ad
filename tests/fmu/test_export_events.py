"""Exported when-equations: event indicators and the event update in the model description and the binary (FMI 2
and 3), fmpy's event location against the closed form of a bouncing ball, the hybrid automaton extracted from it."""

import math

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu
from lxml import etree

from fmireach.fmu import archive, export, modelica
from fmireach.fmu.extract.hybrid import FALLING, extract_hybrid
from fmireach.fmu.extract.hybrid_crosscheck import cross_check_hybrid

BALL = """\
model Ball "a ball bouncing on the floor h = 0"
  parameter Real e = 0.8 "coefficient of restitution";
  parameter Real g = 9.81;
  discrete Real floor(start = 0) "a discrete variable the equations read";
  Real h(start = 1.0);
  Real v(start = 0.0);
equation
  der(h) = v;
  der(v) = -g + floor;
  when h < 0 then
    reinit(v, -e*pre(v));
    floor = pre(floor);
  end when;
end Ball;
"""
E, G, H0 = 0.8, 9.81, 1.0
STOP = 2.7


def _bounces(count: int) -> list[float]:
    """Return the closed-form bounce times: the fall takes t1 = sqrt(2 h0/g), bounce k then 2 e^k t1."""
    t1 = math.sqrt(2 * H0 / G)
    return [t1 + sum(2 * t1 * E**j for j in range(1, k + 1)) for k in range(count)]


@pytest.fixture(scope="module", params=["2", "3"])
def ball(request, tmp_path_factory):
    model = modelica.parse(BALL, "Ball.mo")
    return export.export(model, tmp_path_factory.mktemp("ball") / "Ball.fmu", request.param), request.param


def test_the_ball_validates_with_its_indicator_and_discrete_variable(ball):
    fmu, version = ball
    assert validate_fmu(str(fmu)) == []
    root = etree.fromstring(archive.read_member(fmu, "modelDescription.xml"))
    variables = {v.get("name"): v for v in root.iter("ScalarVariable", "Float64")}
    assert (variables["floor"].get("causality"), variables["floor"].get("variability")) == ("local", "discrete")
    assert variables["_z1"].get("variability") == "continuous"
    if version == "2":
        assert root.get("numberOfEventIndicators") == "1"
    else:
        (indicator,) = root.iter("EventIndicator")
        assert indicator.get("valueReference") == variables["_z1"].get("valueReference")


def test_fmpy_locates_the_bounces_of_the_closed_form(ball):
    fmu, _ = ball
    result = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=STOP, output=["h", "v"],
                               relative_tolerance=1e-10, output_interval=0.01)
    time, v = result["time"], result["v"]
    # fmpy records the instant of an event twice, before and after the update: v jumps from -w to e w at a
    # bounce (the ball's rise through h = 0 just after it is an event too, which changes nothing but the relation)
    jumps = [i for i in range(len(time) - 1) if time[i] == time[i + 1] and v[i] != v[i + 1]]
    bounces = _bounces(5)
    assert len(jumps) == len(bounces)
    for k, (i, bounce) in enumerate(zip(jumps, bounces)):
        assert abs(time[i] - bounce) < 1e-6, k
        arriving = E**k * G * math.sqrt(2 * H0 / G)
        assert abs(v[i] + arriving) < 1e-6 and v[i + 1] == -E * v[i], k


def test_co_simulation_handles_the_bounce_at_the_end_of_its_internal_step(ball):
    fmu, _ = ball
    result = fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=1.0, output=["h", "v"],
                               output_interval=0.01)
    first = _bounces(1)[0]
    after = np.searchsorted(result["time"], first + export.SOLVER_STEP)
    # the ball went up within one internal step of the bounce, at e times the speed it arrived with
    assert result["v"][after] == pytest.approx(E * G * first - G * (result["time"][after] - first), abs=0.02)


def test_the_ball_extracts_as_a_hybrid_automaton_that_passes_the_gate(tmp_path):
    fmu = export.export(modelica.parse(BALL, "Ball.mo"), tmp_path / "Ball.fmu", "2")
    automaton = extract_hybrid(fmu)
    initial = automaton.modes[automaton.initial]
    assert [z.to_string() for z in initial.indicators] == ["h"]
    (bounce,) = [t for t in automaton.transitions if t.source == automaton.initial]
    assert bounce.direction == FALLING and bounce.guard == ()
    assert {s: e.to_string() for s, e in bounce.resets.items()} == {"v": "-(e * v)"}
    assert cross_check_hybrid(fmu, automaton).max_rel_err == 0.0
