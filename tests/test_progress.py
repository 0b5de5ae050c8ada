"""--progress reports every few seconds on large scenes, and where a run is cut changes nothing.

No timed assertions: the chunking is driven by an injected clock.  A fake clock that charges a
fixed cost per event (reference) or per step (LAMMPS) models a scene that is slow (a period of
minutes); the progress calls must then come every ~CHUNK_SECONDS of modelled time, including the
transient, which has no samples.  Runs cut into many small chunks are compared bit for bit
(samples, counts, every statistic) with runs in one call.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from analysis import lammps_driver as drv
from analysis.errors import SimulationError
from analysis.reference import column_of, initial_state, sample_times
from analysis.reference import _kernels as kern
from analysis.reference import engine
from analysis.scene import Scene


def _raw(scene, **kw):
    col = column_of(scene)
    z0, v0 = initial_state(scene)
    return engine.integrate_exact(col, z0, v0, sample_times(scene), **kw)


def _one_call(advance, where, uncount, prm, budget, K, **kw):
    """The kernel in a single call, as before chunking existed: the reference of every comparison."""
    return advance(prm, budget, K)


def _raw_whole(scene, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(engine, "drive_exact", _one_call)
        return _raw(scene)


def _slow_clock():
    """Every chunk 'takes' 100 s: the driver shrinks its chunks to the minimum."""
    tick = itertools.count()
    return lambda: next(tick) * 100.0


SCENES = [("cluster", 0.95), ("cluster", 0.7), ("tc", 0.8), ("none", 0.95)]


@pytest.mark.parametrize("reg, e", SCENES, ids=[f"{r}-e{e}" for r, e in SCENES])
def test_reference_in_small_chunks_is_bit_identical(reg, e, monkeypatch):
    scene = Scene.from_dict(dict(N=10, e=e, e_wall=e, transient=20, measure=20, initial="random",
                                 seed=3, reference={"regularization": reg}))
    whole = _raw_whole(scene, monkeypatch)
    assert engine.drive_exact is not _one_call
    calls = []
    cut = _raw(scene, progress=calls.append, clock=_slow_clock())
    assert np.array_equal(whole.z, cut.z) and np.array_equal(whole.energy, cut.energy)
    assert whole.counts == cut.counts
    assert (whole.min_gap, whole.t_min_gap, whole.max_energy, whole.t_end) == \
        (cut.min_gap, cut.t_min_gap, cut.max_energy, cut.t_end)
    # it was cut: at least once per sample, and once per MIN_EVENTS events
    assert len(calls) >= max(cut.z.shape[0], cut.counts["iterations"] // engine.MIN_EVENTS)
    assert calls == sorted(calls) and calls[-1] == pytest.approx(cut.t_end / scene.period)
    default = _raw(scene)  # without progress: chunked by the real clock, the same run
    assert np.array_equal(whole.z, default.z) and whole.counts == default.counts


def test_reference_budget_failure_is_the_same_when_cut(monkeypatch):
    """The hang guard fires at the same event, with the same message, in chunks or not."""
    scene = Scene.from_dict(dict(N=10, e=0.7, e_wall=0.7, transient=20, measure=20,
                                 reference={"regularization": "tc", "tc": 1e-5,
                                            "max_events_per_period": 30000}))
    msgs = []
    for whole in (True, False):
        with pytest.raises(SimulationError) as exc:
            if whole:
                _raw_whole(scene, monkeypatch)
            else:
                _raw(scene, progress=lambda t: None, clock=_slow_clock())
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1] and "event budget exhausted" in msgs[0]


def test_reference_progress_during_a_transient_without_samples():
    """Dense TC column, 20 periods of transient: progress comes before the first sample."""
    scene = Scene.from_dict(dict(N=10, e=0.8, e_wall=0.8, transient=20, measure=1,
                                 reference={"regularization": "tc", "tc": 1e-4}))
    calls = []
    _raw(scene, progress=calls.append, clock=_slow_clock())
    inside = [c for c in calls if c < 20.0]
    assert len(inside) >= 100 and inside == sorted(inside)


class ToyKernel:
    """A model of a slow column for drive_exact: R events per period at a fixed cost each.

    Honours the kernel's contract: the hang guard counts an event, then stops before doing it
    if count > budget_rate * (t / params[PER] + 1); samples are taken at the times ts.
    """

    def __init__(self, rate, period, ts, cost_per_event, cost_per_sample):
        self.rate, self.period, self.ts = rate, period, ts
        self.it, self.t, self.k, self.done = 0, 0.0, 0, 0
        self.cost_event, self.cost_sample = cost_per_event, cost_per_sample

    def clock(self):
        return self.done * self.cost_event + self.k * self.cost_sample

    def advance(self, params, budget_rate, k_stop):
        inv = 1.0 / params[kern.PER]
        while self.k < k_stop:
            te = (self.done + 1) * self.period / self.rate
            if self.ts[self.k] <= te:
                self.t = self.ts[self.k]
                self.k += 1
                continue
            self.t = te
            self.it += 1
            if self.it > budget_rate * (te * inv + 1.0):
                return kern.ST_BUDGET
            self.done += 1
        return kern.ST_OK

    def where(self):
        return self.it, self.t, self.k

    def uncount(self):
        self.it -= 1


@pytest.mark.parametrize("rate, cost", [(2e5, 1e-4), (1e6, 5e-5), (3e4, 2e-3)])
def test_reference_progress_every_few_modelled_seconds(rate, cost):
    """A period of 20 s to 60 s of modelled work (N ~ 1e5): a progress call at least every
    4 * CHUNK_SECONDS of modelled time, from the first second on, transient included."""
    period, spp, transient, measure = 2 * math.pi / 0.9, 5, 2, 1
    ts = transient * period + np.arange(measure * spp) * period / spp
    toy = ToyKernel(rate, period, ts, cost, 1e-3)
    stamps = []
    prm = np.zeros(kern.PER + 1)
    prm[kern.PER] = period
    status = engine.drive_exact(toy.advance, toy.where, toy.uncount, prm, 1e7, len(ts),
                                progress=lambda t: stamps.append(toy.clock()), clock=toy.clock)
    assert status == kern.ST_OK and toy.k == len(ts)
    assert toy.it == toy.done  # every stop of the cap was taken back
    gaps = np.diff([0.0] + stamps)
    assert gaps.max() <= 4 * engine.CHUNK_SECONDS, gaps.max()
    assert toy.clock() > 20 * engine.CHUNK_SECONDS  # the model is slow enough to need it


# --------------------------------------------------------------------------- LAMMPS


def _lammps_scene(**kw):
    return Scene.from_dict({"solver": "lammps", "N": 10, "omega": 0.9, "a": 2.0,
                            "transient": 0.5, "measure": 1, "lammps": {"kn": 1e4}, **kw})


def _run_with_clock(scene, wd, clock_of_runner):
    tm = drv.timing(scene)
    lmp = drv.setup(scene, wd, tm)
    stamps = []
    try:
        runner = drv.ChunkedRunner(lmp, scene.label, scene.N, tm.steps_per_period,
                                   step0=tm.plate_step0, dt=tm.dt,
                                   chunk_seconds=drv.CHUNK_SECONDS)
        runner.clock = clock_of_runner(runner, tm)
        runner.progress = lambda done: stamps.append((runner.clock(), done))
        runner.run_to(tm.last_sample)
    finally:
        lmp.close()
    from analysis.dumps import read_column

    prof = read_column(wd / "samples.dump.part", tm.dt, scene.samples_per_period,
                       z_offset=math.ceil(scene.a) + 1.0)
    return prof.results.z, stamps, runner


def test_lammps_progress_every_second_of_a_17_s_period(tmp_path):
    """Modelled cost: 17 s per period (N = 1000).  Progress at least every 2 chunk targets of
    modelled time, and the samples equal those of the run cut the default way."""
    scene = _lammps_scene()

    def model(runner, tm):
        per_step = 17.0 / tm.steps_per_period
        return lambda: (runner.step() - tm.plate_step0) * per_step

    z, stamps, runner = _run_with_clock(scene, tmp_path / "slow", model)
    times = [s[0] for s in stamps]
    gaps = np.diff([0.0] + times)
    assert gaps.max() <= 2 * drv.CHUNK_SECONDS, gaps.max()
    assert len(stamps) >= 17 * 1.5 / (2 * drv.CHUNK_SECONDS)  # 1.5 periods of 17 s
    tm = drv.timing(scene)
    assert stamps[-1][1] == (tm.last_sample - tm.plate_step0) / tm.steps_per_period
    ref = drv.simulate(scene, workdir=tmp_path / "default")
    assert np.array_equal(z, ref.z)


def test_lammps_cut_at_erratic_steps_is_bit_identical(tmp_path):
    """Chunk lengths from a random clock (1 step to 4x the last one): the same samples."""
    scene = _lammps_scene(initial="random", seed=2, measure=0.5)
    rng = np.random.default_rng(7)

    def erratic(runner, tm):
        acc = [0.0]

        def clock():  # each chunk 'takes' 0.1x to 10x the target, log-uniformly
            acc[0] += drv.CHUNK_SECONDS * float(10.0 ** rng.uniform(-1.0, 1.0))
            return acc[0]

        return clock

    z, stamps, runner = _run_with_clock(scene, tmp_path / "erratic", erratic)
    assert runner.chunks >= 20
    ref = drv.simulate(scene, workdir=tmp_path / "default")
    assert np.array_equal(z, ref.z)
