"""Hybrid extraction: the automaton of a source-code FMU with events, checked in closed form and against its binary.

Two bouncing balls: the corpus's FMU SDK one (``FMUSDK_bouncingBall.fmu``, hand-written
C: ``getEventIndicator``/``eventUpdate`` under ``fmuTemplate.c``; used in place, skipped
without the corpus) and one written here in the Reference FMUs' layout
(``models/bouncing``: ``getEventIndicators``/``eventUpdate`` under its ``fmi2Functions.c``).
Each must give the automaton its C code states (indicator, resets, modes, guards) and pass
the gate; the refusals name the construct and its file:line.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from fmireach.errors import FMUError
from fmireach.expr import const, var
from fmireach.fmu.extract import extract
from fmireach.fmu.extract.crosscheck import TOLERANCE
from fmireach.fmu.extract.hybrid import FALLING, MAX_EVENT_ITERATIONS, RISING, crossing, describe, extract_hybrid
from fmireach.fmu.extract.hybrid_crosscheck import cross_check_hybrid
from models.bouncing import GROUND_INPUT, bouncing_ball

REPO = Path(__file__).resolve().parents[2]
CORPUS = Path(os.environ.get("FMIREACH_FMUS_REAL", REPO.parent / "shared" / "fmus-real"))
corpus = pytest.mark.skipif(not (CORPUS / "FMUSDK_bouncingBall.fmu").is_file(),
                            reason=f"the corpus of real FMUs is not at {CORPUS}")

h, v, e, g = var("h"), var("v"), var("e"), var("g")


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("FMIREACH_CACHE_DIR", str(tmp_path / "cache"))


def _transitions(automaton, source, direction):
    return [t for t in automaton.transitions if t.source == source and t.direction == direction]


def _guard(transition):
    return [(op, expr.to_string()) for op, expr in transition.guard]


# -- the decision rule -------------------------------------------------------------------------

@pytest.mark.parametrize("op, g_expr, direction, expected", [
    ("<=", h, FALLING, True),        # h <= 0 on h = 0 and just below it
    (">", h, FALLING, False),
    (">=", h, FALLING, "true on the surface h = 0, false just past it"),
    ("<", -h, FALLING, False),       # -h < 0 is h > 0
    (">", h, RISING, "false on the surface h = 0, true just past it"),
    (">", v, FALLING, "split"),      # reads none of the indicator's variables
    (">", h - v, FALLING, "on the crossing's surface it still depends on other values"),
    (">", h * h, FALLING, "the condition or the indicator is not affine in the indicator's variables"),
])
def test_crossing_decides_on_the_surface_and_just_past_it(op, g_expr, direction, expected):
    assert crossing(op, g_expr, h, direction, {"h", "v", "time"}, {}) == expected


def test_crossing_with_a_hysteresis_offset():
    # the FMU SDK's indicator h + 1e-14 crossed downwards: h > 0 is decided false (h = -1e-14 on the surface)
    z = h + const(Fraction(1e-14))
    assert crossing(">", h, z, FALLING, {"h", "v"}, {}) is False
    assert crossing(">", h, h - const(Fraction(1e-14)), RISING, {"h", "v"}, {}) is True
    # crossed upwards, h = -1e-14 on the surface but h > 0 from 1e-14 past it: not decided
    assert crossing(">", h, z, RISING, {"h", "v"}, {}) == "false on the surface h + 1e-14 = 0, true from 1e-14 past it"


# -- the corpus's FMU SDK ball ---------------------------------------------------------------------

@corpus
def test_fmusdk_ball_automaton():
    ball = extract_hybrid(CORPUS / "FMUSDK_bouncingBall.fmu")
    assert ball.layout == "fmi2" and ball.states == ("h", "v") and ball.inputs == ()
    assert ball.parameters == {"g": 9.81, "e": 0.7}
    # pos(0) and der(v) (r[3], set to -g at initialisation and to 0 when the ball rests) are the discrete variables
    assert ball.discrete == ("comp->isPositive[0]", "comp->r[3]")
    # initialisation decides pos(0) = h > 0 at the start values, where the indicator is positive too
    assert ball.initial_conditions == ((">", h), (">", h + const(Fraction(1e-14))))
    assert ball.initial_origins == ("bouncingBall.c:65", "event indicator 0 at the start values")
    start = ball.modes[ball.initial]
    assert start.values == {"comp->isPositive[0]": const(1), "comp->r[3]": -g} and start.invariant == (">",)
    assert start.derivatives == {"h": v, "v": -g}
    assert start.indicators == (h + const(Fraction(1e-14)),)
    # the bounce: at h + 1e-14 = 0 falling, pos(0) := h > 0 is false, v := -e * prevV with prevV the pre-event v;
    # the update then branches on v != tempV and on tempV < 1e-3, which the crossing does not read
    bounce = [t for t in _transitions(ball, 0, FALLING) if t.resets == {"v": -e * v}]
    assert len(bounce) == 1
    bounce = bounce[0]
    assert _guard(bounce) == [("!=", "v - -e * v"), (">=", "-e * v - 0.001")]
    assert bounce.origins == ("bouncingBall.c:105", "bouncingBall.c:110")
    assert bounce.discrete == {"comp->isPositive[0]": const(0)} and bounce.iterations == 1
    after = ball.modes[bounce.target]
    assert after.derivatives == {"h": v, "v": -g} and after.indicators == (h + const(-Fraction(1e-14)),)
    # after the bounce h = -1e-14, so the new indicator h - 1e-14 is negative: only its rising crossing is explored
    assert after.invariant == ("<=",)
    # a bounce too small to be seen: v := 0 and gravity off (der(v) := 0)
    rest = [t for t in _transitions(ball, 0, FALLING) if _guard(t)[0][0] == "!=" and t.resets == {"v": const(0)}]
    assert len(rest) == 1 and _guard(rest[0])[1] == (">", "0.001 - -e * v")
    assert rest[0].discrete == {"comp->isPositive[0]": const(0), "comp->r[3]": const(0)}
    assert ball.modes[rest[0].target].derivatives == {"h": v, "v": const(0)}
    # rising again through h - 1e-14 = 0: pos(0) := 1, states unchanged, back to the initial mode
    up = _transitions(ball, bounce.target, RISING)
    assert [(t.guard, t.resets, t.target) for t in up] == [((), {}, ball.initial)]
    # every mode is entered on one side of its indicator, so every crossing out of it is extracted
    assert len(ball.modes) == 4 and ball.refusals == ()
    assert sorted(m.invariant for m in ball.modes) == [("<=",), ("<=",), (">",), (">",)]


@corpus
def test_fmusdk_ball_through_the_gate():
    path = CORPUS / "FMUSDK_bouncingBall.fmu"
    ball = extract_hybrid(path)
    result = cross_check_hybrid(path, ball)
    assert result.max_rel_err == 0.0 and not result.compiled
    assert result.modes == 4 and result.unreached == ()
    # every transition is checked but the two whose guard v = -e v (so v = 0) and v >= 1e-3 nothing meets
    assert (len(ball.transitions), result.transitions) == (10, 8)
    assert len(result.unsampled) == 2 and all("== 0 and v - 0.001 >= 0" in u for u in result.unsampled)


@corpus
def test_gate_catches_a_wrong_reset():
    path = CORPUS / "FMUSDK_bouncingBall.fmu"
    ball = extract_hybrid(path)
    wrong = tuple(dataclasses.replace(t, resets={"v": -v}) if t.resets == {"v": -e * v} else t
                  for t in ball.transitions)
    with pytest.raises(FMUError, match=r"hybrid cross-check failed: v after the falling crossing of event "
                                       r"indicator 0 in mode 0 extracted .* but the binary gives"):
        cross_check_hybrid(path, dataclasses.replace(ball, transitions=wrong))


@corpus
def test_continuous_extraction_still_refuses_the_ball():
    with pytest.raises(FMUError, match=r"hybrid model: 1 event indicator"):
        extract(CORPUS / "FMUSDK_bouncingBall.fmu")


@corpus
@pytest.mark.parametrize("name, reason", [
    ("OpenModelica1.13.0-dev.867_Mass.fmu",
     r"OpenModelica layout: the event update is the simulation runtime's \(fmi2NewDiscreteStates in "
     r"fmu2_model_interface.c .*\), which is not interpreted, so its 1 event indicator\(s\) and when-clauses "
     r"cannot be extracted as an automaton; 1 of its 1 zero-crossing relation\(s\) compare time \(time events\)$"),
    ("OpenModelica1.26.0_Modelica.Blocks.Sources.Pulse.fmu",
     r"its 4 event indicator\(s\) .*; 2 of its 2 zero-crossing relation\(s\) compare time \(time events\); "
     r"the model has no continuous states either$"),
])
def test_openmodelica_when_clauses_refused_for_their_reason(name, reason):
    with pytest.raises(FMUError, match=reason):
        extract_hybrid(CORPUS / name)


# -- the Reference-layout ball ----------------------------------------------------------------------

def test_reference_ball_automaton(tmp_path):
    ball = extract_hybrid(bouncing_ball(tmp_path))
    assert ball.parameters == {"g": -9.81, "e": 0.7, "v_min": 0.1}
    # the parameter g is set to 0 when the ball rests: it is the discrete variable
    assert ball.discrete == ("comp->modelData->g",)
    # modes 0 and 1 are above the floor (z = h > 0), 2 and 3 below it; in 1 and 3 the ball rests (g = 0)
    assert [m.values for m in ball.modes] == [{"comp->modelData->g": g}, {"comp->modelData->g": const(0)}] * 2
    assert [m.derivatives for m in ball.modes] == [{"h": v, "v": g}, {"h": v, "v": const(0)}] * 2
    assert [m.invariant for m in ball.modes] == [(">",), (">",), ("<=",), ("<=",)]
    assert all(m.indicators == (h,) for m in ball.modes)
    assert ball.initial_conditions == ((">", h),)
    # falling: h <= 0 holds on h = 0 and below; v < 0 and -v e < v_min split the update
    tiny = const(Fraction(sys.float_info.min))
    by_reset = {t.resets.get("v"): t for t in _transitions(ball, 0, FALLING)}
    assert len(by_reset) == 3
    bounce, rest, still = by_reset[-v * e], by_reset[const(0)], by_reset[None]
    assert _guard(bounce) == [(">", "-v"), (">=", "-v * e - v_min")]
    assert bounce.resets == {"h": tiny, "v": -v * e} and bounce.discrete == {} and bounce.target == 0
    assert _guard(rest) == [(">", "-v"), (">", "v_min - -v * e")]
    assert rest.resets == {"h": tiny, "v": const(0)} and rest.discrete == {"comp->modelData->g": const(0)}
    assert rest.target == 1
    # the ball reaches the floor with v >= 0 (only v = 0 falls onto it): nothing is reset, and it goes on below
    assert _guard(still) == [(">=", "v")] and still.resets == {} and still.target == 2
    assert [t.origins for t in (bounce, rest, still)] == [("events.c:12", "events.c:15")] * 2 + [("events.c:12",)]
    # the bounce leaves the ball at DBL_MIN, above the floor: only falling crossings leave modes 0 and 1
    assert [(t.source, t.direction) for t in ball.transitions] == [(0, FALLING)] * 3 + [(1, FALLING)] * 3
    # below the floor, rising through h = 0 cannot be extracted (h <= 0 is true on the surface, false just
    # past it): the crossing is recorded with its reason, the rest of the model kept
    assert [(r.source, r.direction) for r in ball.refusals] == [(2, RISING), (3, RISING)]
    assert ball.refusals[0].reason == (
        "rising crossing of event indicator 0 (h = 0) in mode 2: the event update branches on h <= 0, which the "
        "crossing does not decide (true on the surface h = 0, false just past it) at events.c:12")


def test_reference_ball_through_the_gate(tmp_path):
    path = bouncing_ball(tmp_path)
    ball = extract_hybrid(path)
    result = cross_check_hybrid(path, ball)
    assert result.max_rel_err == 0.0 and not result.compiled
    assert (result.modes, result.transitions, result.unsampled, result.unreached) == (4, 6, (), ())


def test_reference_ball_described(tmp_path):
    lines = describe(extract_hybrid(bouncing_ball(tmp_path)))
    assert lines[:3] == ["hybrid automaton: 4 mode(s), 1 event indicator(s), 6 transition(s), 2 crossing(s) not "
                         "extracted", "discrete variables: comp->modelData->g", "initial mode: 0 (where h > 0)"]
    assert lines[3:7] == ["mode 0: comp->modelData->g = g; invariant z0 > 0", "  der(h) = v", "  der(v) = g",
                          "  z0 = h"]
    assert ("  z0 falls to 0 where -v > 0 and -v * e - v_min >= 0: h := 2.2250738585072014e-308; v := -v * e "
            "-> mode 0 (events.c:12, events.c:15)") in lines
    assert any(line.startswith("  z0 rises above 0: not extracted (rising crossing") for line in lines)


def test_ball_over_a_ground_given_as_input(tmp_path):
    path = bouncing_ball(tmp_path, "events_ground.c", replace=GROUND_INPUT)
    ball = extract_hybrid(path)
    ground = var("ground")
    assert ball.inputs == ("ground",) and ball.initial_conditions == ((">", h - ground),)
    start = ball.modes[0]
    assert start.indicators == (h - ground,) and start.invariant == (">",)
    # h <= ground is decided on the surface h - ground = 0; v < 0 splits; the bounce leaves the ball on the ground
    bounce, touch = sorted(_transitions(ball, 0, FALLING), key=lambda t: len(t.resets), reverse=True)
    assert _guard(bounce) == [(">", "-v")] and bounce.resets == {"h": ground, "v": -e * v}
    assert _guard(touch) == [(">=", "v")] and touch.resets == {}
    # on the ground z = 0, its domain z <= 0: rising from there is the crossing h <= ground does not decide
    assert ball.modes[bounce.target].invariant == ("<=",)
    assert [(r.source, r.direction) for r in ball.refusals] == [(bounce.target, RISING)]
    result = cross_check_hybrid(path, ball)
    assert result.max_rel_err == 0.0 and (result.modes, result.transitions, result.unsampled) == (2, 2, ())


def test_gate_catches_a_wrong_invariant(tmp_path):
    path = bouncing_ball(tmp_path)
    ball = extract_hybrid(path)
    modes = (dataclasses.replace(ball.modes[0], invariant=("<=",)),) + ball.modes[1:]
    with pytest.raises(FMUError, match=r"hybrid cross-check failed: event indicator 0 is 2\.2250738585072014e-308 "
                                       r"in the binary, outside the domain z <= 0 of mode 0"):
        cross_check_hybrid(path, dataclasses.replace(ball, modes=modes))


def test_reference_ball_compiled_from_its_sources(tmp_path):
    path = bouncing_ball(tmp_path, binary=False)
    result = cross_check_hybrid(path, extract_hybrid(path))
    assert result.compiled and result.max_rel_err <= TOLERANCE and result.transitions == 6


# -- refusals -------------------------------------------------------------------------------------------

def test_update_branch_the_crossing_does_not_decide(tmp_path):
    ball = extract_hybrid(bouncing_ball(tmp_path, "events_strict.c"))
    assert [(r.source, r.direction) for r in ball.refusals] == [(0, FALLING)]
    assert ball.refusals[0].reason == (
        "falling crossing of event indicator 0 (h = 0) in mode 0: the event update branches on h < 0, which the "
        "crossing does not decide (false on the surface h = 0, true just past it) at events_strict.c:10")


def test_update_that_loops(tmp_path):
    ball = extract_hybrid(bouncing_ball(tmp_path, "events_loop.c"))
    falling = [r for r in ball.refusals if r.direction == FALLING]
    assert len(falling) == 1 and falling[0].reason == (
        "falling crossing of event indicator 0 (h = 0) in mode 0: the event iteration does not end: "
        f"fmi2NewDiscreteStates still asks for newDiscreteStatesNeeded after {MAX_EVENT_ITERATIONS} calls "
        "(at fmi2Functions.c:114)")
    assert not _transitions(ball, 0, FALLING)
