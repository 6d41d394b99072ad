"""The containment alarm against real flowpipes (``reach_ode``) and deliberately unsound test doubles."""

import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmireach.errors import SoundnessAlarm
from fmireach.fmu.simulate import Trajectories
from fmireach.ode.problem import reach_ode
from fmireach.reach.containment import check_containment

STATES = ("x", "y")
EQUATIONS = {"x": "y", "y": "(1 - x**2)*y - x"}  # Van der Pol, mu = 1
BOX = {"x": (1.1, 1.4), "y": (2.35, 2.45)}
PERIOD, STEPS, POINTS = 0.2, 10, 10


def _rhs(_t, z):
    x, y = z.reshape(2, -1)
    return np.concatenate([y, (1 - x ** 2) * y - x])


def _simulate(lo, hi, random=12, seed=1) -> Trajectories:
    """Return scipy trajectories (DOP853 at 1e-12) from the corners and random points of a box, per period."""
    lo, hi = np.asarray(lo), np.asarray(hi)
    corners = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]])
    x0 = np.vstack([corners, np.random.default_rng(seed).uniform(lo, hi, (random, 2))])
    t = np.array([[PERIOD * k + PERIOD * p / POINTS for p in range(POINTS + 1)] for k in range(STEPS)])
    t[:, -1] = PERIOD * np.arange(1, STEPS + 1)
    grid = np.unique(t)
    sol = solve_ivp(_rhs, (0.0, grid[-1]), x0.T.reshape(-1), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=grid)
    assert sol.success
    traj = sol.y.reshape(2, len(x0), grid.size).transpose(1, 2, 0)  # (m, S, n)
    pos = np.searchsorted(grid, t)
    return Trajectories(STATES, (), t, traj[:, pos], np.zeros((len(x0), STEPS, 0)), (None,) * len(x0))


def _segments(lo, hi, cell=0, t_end=PERIOD * STEPS):
    pipe = reach_ode(EQUATIONS, {"x": (lo[0], hi[0]), "y": (lo[1], hi[1])}, t_end)
    assert pipe.status == "ok"
    return [{"cell": cell, "t": list(s.t), "lo": s.lo.tolist(), "hi": s.hi.tolist()} for s in pipe.segments]


@pytest.fixture(scope="module")
def real():
    lo, hi = [BOX[s][0] for s in STATES], [BOX[s][1] for s in STATES]
    return _segments(lo, hi), _simulate(lo, hi)


def test_real_flowpipe_contains_every_simulation(real):
    segments, trajectories = real
    checked = check_containment(segments, trajectories, STATES)
    assert checked == trajectories.count * trajectories.times().size


def test_report_dict_and_state_order(real):
    segments, trajectories = real
    swapped = [dict(s, lo=s["lo"][::-1], hi=s["hi"][::-1]) for s in segments]
    assert check_containment({"segments": swapped}, trajectories, STATES[::-1]) > 0


def test_shrunk_flowpipe_triggers_the_alarm(real):
    segments, trajectories = real
    shrunk = []
    for s in segments:
        lo, hi = np.array(s["lo"]), np.array(s["hi"])
        pad = 0.1 * (hi - lo)
        shrunk.append(dict(s, lo=(lo + pad).tolist(), hi=(hi - pad).tolist()))
    with pytest.raises(SoundnessAlarm) as alarm:
        check_containment(shrunk, trajectories, STATES)
    assert alarm.value.exit_code == 4
    assert re.search(r"at t = 0\.0: [xy] = [-0-9.e]+ lies outside", str(alarm.value))


def test_one_shrunk_segment_is_named(real):
    """Only one segment is made unsound: the alarm names its state, its time interval and its bounds."""
    segments, trajectories = real
    times = trajectories.times()
    g = next(i for i, s in enumerate(segments)
             if np.any((times > s["t"][0]) & (times < s["t"][1])) and s["t"][0] > 0.5)
    hi = list(segments[g]["hi"])
    hi[1] = segments[g]["lo"][1]
    doubled = [dict(s) for s in segments]
    doubled[g] = dict(segments[g], hi=hi)
    with pytest.raises(SoundnessAlarm) as alarm:
        check_containment(doubled, trajectories, STATES)
    text = str(alarm.value)
    t0, t1 = segments[g]["t"]
    assert f"t = [{t0!r}, {t1!r}]" in text
    assert ": y = " in text and f"y in [{segments[g]['lo'][1]!r}, {hi[1]!r}]" in text
    when = float(re.search(r"at t = ([0-9.e-]+):", text).group(1))
    assert t0 < when < t1


def test_truncated_cell_promises_nothing_after_its_end():
    """Two cells; one flowpipe stops early (an unknown cell): later samples are not held to it."""
    lo, hi = [BOX[s][0] for s in STATES], [BOX[s][1] for s in STATES]
    mid = 0.5 * (lo[0] + hi[0])
    a = _segments(lo, [mid, hi[1]], cell=0)
    b = _segments([mid, lo[1]], hi, cell=1, t_end=1.0)
    ta, tb = _simulate(lo, [mid, hi[1]], random=4), _simulate([mid, lo[1]], hi, random=4, seed=2)
    both = ta.join(tb)
    boxes = [{"cell": 0, "lo": lo, "hi": [mid, hi[1]]}, {"cell": 1, "lo": [mid, lo[1]], "hi": hi}]
    with_boxes = check_containment({"segments": a + b, "cell_boxes": boxes}, both, STATES)
    without = check_containment(a + b, both, STATES)
    samples = both.times()
    assert without == both.count * np.count_nonzero(samples <= b[-1]["t"][1])
    assert without < with_boxes < both.count * samples.size


def test_a_cell_without_segments_promises_nothing():
    """A cell stopped before its first segment (a timeout, Ctrl-C): its trajectories are held to no other cell."""
    lo, hi = [BOX[s][0] for s in STATES], [BOX[s][1] for s in STATES]
    mid = 0.5 * (lo[0] + hi[0])
    a = _segments(lo, [mid, hi[1]], cell=0)
    ta, tb = _simulate(lo, [mid, hi[1]], random=4), _simulate([mid, lo[1]], hi, random=4, seed=2)
    boxes = [{"cell": 0, "lo": lo, "hi": [mid, hi[1]]}, {"cell": 1, "lo": [mid, lo[1]], "hi": hi}]
    checked = check_containment({"segments": a, "cell_boxes": boxes}, ta.join(tb), STATES)
    # cell 1's trajectories are checked only from its two corners on the cut, which lie in cell 0 too
    assert checked == (ta.count + 2) * ta.times().size


@pytest.mark.slow
def test_engine_report_contains_fmu_simulations():
    """The engine's ACC report (one cell) against 200 closed-loop simulations of the FMU binary."""
    from pathlib import Path

    from fmireach.reach import report
    from fmireach.reach.falsify import FalsificationOptions, falsify
    from fmireach.reach.solution import ReachOptions, load_problem, reach

    problem = load_problem(Path(__file__).parents[2] / "examples" / "acc" / "problem.toml")
    solution = reach(problem, ReachOptions(jobs=1, falsify=False))
    assert solution.verdict == "holds"
    doc = report.to_json(solution)
    run = falsify(problem, FalsificationOptions(samples=200, seed=1, budget=0))
    checked = check_containment(doc, run.trajectories, doc["states"])
    assert checked == run.trajectories.count * run.trajectories.times().size


class _Samples:
    """A test double of ``Trajectories``: given sample times and states (m, S, n)."""

    def __init__(self, times, x):
        self.states, self._times, self._x = STATES, np.asarray(times), np.asarray(x)

    def times(self):
        return self._times

    def samples(self):
        return self._x


def _one_at_a_time(segments, samples):
    """Return (samples checked, first (time index, simulation) outside) by the definition, one sample at a time."""
    checked = 0
    for s, t in enumerate(samples.times()):
        for j in range(samples.samples().shape[0]):
            p = samples.samples()[j, s]
            if not np.all(np.isfinite(p)):
                continue
            checked += 1
            slack = 1e-9 + 1e-6 * np.abs(p)
            if not any(g["t"][0] <= t <= g["t"][1] and np.all(p >= np.array(g["lo"]) - slack)
                       and np.all(p <= np.array(g["hi"]) + slack) for g in segments):
                return checked, (s, j)
    return checked, None


@pytest.mark.parametrize("seed", range(12))
def test_the_check_in_blocks_finds_what_one_sample_at_a_time_finds(seed, monkeypatch):
    import fmireach.reach.containment as containment

    rng = np.random.default_rng(seed)
    edges = np.sort(rng.uniform(0, 1, 6))
    segments = [{"cell": 0, "t": [0.0 if i == 0 else float(edges[i - 1]), float(edges[i]) if i < 5 else 1.0],
                 "lo": rng.uniform(-1.0, -0.5, 2).tolist(), "hi": rng.uniform(0.5, 1.0, 2).tolist()} for i in range(6)]
    times = np.linspace(0.0, 1.0, 41)
    x = rng.uniform(-0.5, 0.5, (5, times.size, 2))
    x[rng.random(x.shape[:2]) < 0.05] = np.nan  # stopped simulations are skipped
    if seed % 2:  # one sample outside, somewhere after the start
        x[rng.integers(0, 5), rng.integers(10, times.size), rng.integers(0, 2)] = 1.5
    samples = _Samples(times, x)
    monkeypatch.setattr(containment, "_PAIRS", 2 * 2 * (1 + seed % 4))  # blocks of a few sample times
    checked, outside = _one_at_a_time(segments, samples)
    if outside is None:
        assert check_containment(segments, samples, STATES) == checked
    else:
        with pytest.raises(SoundnessAlarm, match=re.escape(f"simulation {outside[1]} at t = {float(times[outside[0]])!r}:")):
            check_containment(segments, samples, STATES)
