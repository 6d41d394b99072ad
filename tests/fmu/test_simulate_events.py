"""Simulation through events in model exchange: CVode's root finding on the FMU's event indicators, the FMU's
event update at each root and at time events, against closed forms, fmpy's own master algorithm and the corpus."""

import math
import os
from pathlib import Path

import fmpy
import numpy as np
import pytest

from fmireach.fmu import export, modelica
from fmireach.fmu.simulate import MAX_EVENTS, ClosedLoop, Simulator
from models.bouncing import INCLUDED
from models.fmubuild import build_fmu

REPO = Path(__file__).parents[2]
CORPUS = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
G, E = 9.81, 0.8
BALL = f"""\
model Ball
  parameter Real e = {E};
  parameter Real g = {G};
  Real h(start = 1.0);
  Real v(start = 0.0);
equation
  der(h) = v;
  der(v) = -g;
  when h < 0 then
    reinit(v, -e*pre(v));
  end when;
end Ball;
"""
PERIOD, PERIODS, POINTS = 0.25, 12, 25


def _bounces(h0: float, until: float) -> list[float]:
    """Return the closed-form bounce times before ``until``: the fall takes t1 = sqrt(2 h0/g), flight k 2 e^k t1."""
    t1 = math.sqrt(2 * h0 / G)
    times = [t1]
    while times[-1] + 2 * t1 * E ** len(times) < until:
        times.append(times[-1] + 2 * t1 * E ** len(times))
    return times


def _closed_form(h0: float, t: float) -> tuple[float, float]:
    """Return (h, v) at ``t`` of the ball dropped from ``h0``: a parabola per flight, take-off speed e^k g t1."""
    t1, start, speed = math.sqrt(2 * h0 / G), 0.0, 0.0
    for k, bounce in enumerate(_bounces(h0, t)):
        if bounce > t:
            break
        start, speed = bounce, E ** (k + 1) * G * t1
    if start == 0.0:
        return h0 - G * t**2 / 2, -G * t
    return speed * (t - start) - G * (t - start) ** 2 / 2, speed - G * (t - start)


def _flights(times: np.ndarray, h: np.ndarray, v: np.ndarray) -> list[tuple[float, float]]:
    """Return each flight's (take-off, landing) times, from the samples on it: h = -g/2 (t - a)(t - b) there."""
    flights: dict[float, tuple[float, float]] = {}
    for t, height, speed in zip(times, h, v):
        total = 2 * t + 2 * speed / G
        product = total * t - t**2 - 2 * height / G
        half = math.sqrt(max(total**2 / 4 - product, 0.0))
        a, b = total / 2 - half, total / 2 + half
        flights.setdefault(round(a, 6), (a, b))
    return sorted(flights.values())


@pytest.fixture(scope="module", params=["2", "3"])
def ball(request, tmp_path_factory):
    return export.export(modelica.parse(BALL, "Ball.mo"), tmp_path_factory.mktemp("ball") / "Ball.fmu", request.param)


# periods of 0.25 s sampled 25 times, and one of 3 s sampled 20 times: CVode's steps then span whole flights, and
# some bounce restarts with the indicator h exactly 0, whose rise CVode does not report as a root
@pytest.mark.parametrize("period, periods, points", [(PERIOD, PERIODS, POINTS), (3.0, 1, 20)])
def test_the_exported_ball_follows_the_closed_form_through_its_bounces(ball, period, periods, points):
    # the bounces accumulate at 9 t1 (e = 0.8), after the horizon of 3 s for these heights
    heights = np.array([1.0, 0.75, 2.0, 1.1, 0.9])
    with Simulator(ClosedLoop(ball, period, periods), points) as sim:
        assert sim.mode == "model exchange"
        run = sim.run(np.stack([heights, np.zeros(len(heights))], axis=1))
    assert run.errors == (None,) * len(heights)
    times, samples = run.times(), run.samples()
    for j, h0 in enumerate(heights):
        bounces = _bounces(h0, times[-1])
        assert len(bounces) >= 3
        for t, (h, v) in zip(times, samples[j]):
            assert np.allclose((h, v), _closed_form(h0, t), rtol=0, atol=1e-6), (h0, t)
        # every sampled flight starts at a bounce of the closed form (a short flight may hold no sample)
        flights = _flights(times, samples[j, :, 0], samples[j, :, 1])
        assert len(flights) > 3
        assert all(min(abs(a - b) for b in bounces) < 1e-6 for a, _ in flights[1:])


def test_the_exported_ball_simulates_as_fmpy_simulates_it(ball):
    with Simulator(ClosedLoop(ball, PERIOD, PERIODS), POINTS) as sim:
        run = sim.run(np.array([[1.0, 0.0]]))
    result = fmpy.simulate_fmu(str(ball), fmi_type="ModelExchange", stop_time=PERIOD * PERIODS, output=["h", "v"],
                               relative_tolerance=1e-10, output_interval=PERIOD / POINTS, record_events=False)
    assert np.allclose(result["time"], run.times(), rtol=0, atol=1e-12)
    assert np.allclose(np.stack([result["h"], result["v"]], axis=1), run.samples()[0], rtol=0, atol=1e-6)


def test_the_corpus_ball_bounces_when_fmpy_says():
    fmu = CORPUS / "FMUSDK_bouncingBall.fmu"
    if not fmu.is_file():
        pytest.skip(f"needs {fmu.name} of the corpus")
    with Simulator(ClosedLoop(fmu, PERIOD, 8), POINTS) as sim:
        assert sim.mode == "model exchange"
        run = sim.run(np.array([[1.0, 0.0]]))
    assert run.errors == (None,)
    samples = run.samples()[0]
    takeoffs = [a for a, _ in _flights(run.times(), samples[:, 0], samples[:, 1])[1:]]
    result = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=2.0, output=["h", "v"],
                               relative_tolerance=1e-10, output_interval=0.01)
    t, v = result["time"], result["v"]
    # fmpy records an event's instant twice, before and after the update: there v jumps
    bounces = [t[i] for i in range(len(t) - 1) if t[i] == t[i + 1] and v[i] != v[i + 1]]
    assert len(takeoffs) >= 3 and len(bounces) >= 3
    assert np.allclose(takeoffs[:3], bounces[:3], rtol=0, atol=1e-4)


# the Reference-layout ball with a constant indicator (no bounce) and a kick v := v + 1 at each time event
KICKS = """\
#include <math.h>
#include "model.h"

void getEventIndicators(ModelInstance *comp, double z[], size_t nz) {
    (void)comp;
    (void)nz;
    z[0] = 1;
}

void eventUpdate(ModelInstance *comp) {
    double n = floor(comp->time / 0.3 + 0.5);
    if (comp->time > 0 && fabs(comp->time - n * 0.3) < 1e-9) M(v) += 1;
    comp->valuesOfContinuousStatesChanged = comp->time > 0;
    comp->nextEventTimeDefined = true;
    comp->nextEventTime = (floor(comp->time / 0.3 + 1e-9) + 1) * 0.3;
}
"""


def test_time_events_come_at_the_time_the_fmu_gives(tmp_path):
    all_c = "".join(f'#include "{name}"\n' for name in ("fmi2Functions.c", "model.c", "kicks.c"))
    fmu = build_fmu("bouncing", "modelDescription.xml", ["all.c", "fmi2Unsupported.c"], tmp_path,
                    identifier="BouncingBall", headers=INCLUDED + ("kicks.c",),
                    generated={"all.c": all_c, "kicks.c": KICKS})
    with Simulator(ClosedLoop(fmu, PERIOD, 4), POINTS) as sim:
        run = sim.run(np.array([[1.0, 0.0]]))
    assert run.errors == (None,)
    for t, (h, v) in zip(run.times(), run.samples()[0]):
        kicks = [0.3 * k for k in (1, 2, 3) if 0.3 * k <= t + 1e-12]
        assert abs(v - (-G * t + len(kicks))) < 1e-8, t
        assert abs(h - (1 - G * t**2 / 2 + sum(t - k for k in kicks))) < 1e-8, t


def test_accumulating_events_end_the_trajectory_naming_them(tmp_path):
    # x falls to 0 and is put back 1e-9 above it: an event every 1e-9 s
    chatter = modelica.parse("model Chatter\n  Real x(start = 1.0);\nequation\n  der(x) = -1;\n"
                             "  when x < 0 then\n    reinit(x, 1e-9);\n  end when;\nend Chatter;\n", "Chatter.mo")
    fmu = export.export(chatter, tmp_path / "Chatter.fmu")
    with Simulator(ClosedLoop(fmu, 2.0, 2), 4) as sim:
        run = sim.run(np.array([[0.5], [1.5]]))
    for error in run.errors:
        assert error is not None and f"more than {MAX_EVENTS} events in the period from t = 0" in error
        assert "Zeno" in error
    assert np.isnan(run.x[:, 1]).all()
