"""Dump reading and per-layer statistics on synthetic trajectories with known answers.

As in MDAnalysis's own tests, synthetic trajectories are built with
``Universe.empty`` and an in-memory reader; the LAMMPS text-dump path is tested
on small dumps written here, including the reader's traps (box-origin shift,
float32, dt).
"""

import numpy as np
import pytest
import MDAnalysis as mda
from MDAnalysis.coordinates.memory import MemoryReader

from analysis.dumps import LayerProfile, dump_header, open_dump, read_column
from analysis.stats import summarize

SPP = 20


def synthetic_universe(zbar, amp, periods=6, spp=SPP, phase=None):
    """N atoms on the z axis, z_i(t_k) = zbar_i + amp_i*sin(2 pi k/spp + phase_i).

    Over whole periods (spp >= 3) the sample mean is zbar_i and the sample
    variance amp_i^2/2 exactly (sums of sin over equally spaced phases vanish).
    """
    zbar, amp = np.asarray(zbar, float), np.asarray(amp, float)
    n = zbar.size
    phase = np.zeros(n) if phase is None else np.asarray(phase, float)
    k = np.arange(periods * spp)
    z = zbar[None, :] + amp[None, :] * np.sin(2 * np.pi * k[:, None] / spp + phase[None, :])
    coords = np.zeros((k.size, n, 3), dtype=np.float32)
    coords[:, :, 2] = z
    u = mda.Universe.empty(n, trajectory=True)
    u.load_new(coords, format=MemoryReader, dt=0.5)
    return u, z


def test_mean_and_variance_are_the_analytic_ones():
    zbar = np.arange(8) + 0.5
    amp = 0.1 * np.exp(0.3 * np.arange(8))
    u, _ = synthetic_universe(zbar, amp, phase=np.linspace(0, 1, 8))
    prof = LayerProfile(u.atoms, SPP).run()
    tol = 4 * np.finfo(np.float32).eps * (zbar.max() + amp.max())  # float32 storage of z
    np.testing.assert_allclose(prof.results.zbar, zbar, atol=tol)
    np.testing.assert_allclose(prof.results.variance, amp**2 / 2, atol=4 * tol * amp.max())
    np.testing.assert_allclose(prof.results.sigma, amp / np.sqrt(2), rtol=1e-5)
    assert prof.results.z.dtype == np.float64
    assert prof.results.order_violations == 0
    # beta of an exact exponential profile sigma ~ exp(0.3 z): the common fit finds 0.3
    assert prof.results.summary["beta"] == pytest.approx(0.3, abs=1e-4)


def test_results_feed_the_one_statistics_path():
    u, z = synthetic_universe(np.arange(6) + 0.5, 0.05 * (1 + np.arange(6)))
    prof = LayerProfile(u.atoms, SPP).run()
    ref = summarize(prof.results.z, SPP)
    assert prof.results.summary == ref
    # the frames are the input, to float32 rounding
    np.testing.assert_allclose(prof.results.z, z, atol=1e-6)


def test_float32_large_heights_keep_the_variance():
    """Heights near 1000 with a spread of 1e-2: float32 resolution 6e-5, variance still right.

    The naive float32 one-pass formula E[z^2] - E[z]^2 loses it completely (the
    trap this guards against); the profile subtracts the mean in float64.
    """
    zbar = 1000.0 + np.arange(6)
    amp = np.full(6, 1e-2)
    u, _ = synthetic_universe(zbar, amp, periods=10)
    prof = LayerProfile(u.atoms, SPP).run()
    ulp = np.spacing(np.float32(1006.0))
    np.testing.assert_allclose(prof.results.sigma, amp / np.sqrt(2), atol=2 * ulp)
    zs = prof.results.z.astype(np.float32)
    naive = np.sqrt(np.abs((zs * zs).mean(axis=0, dtype=np.float32) - zs.mean(axis=0, dtype=np.float32) ** 2))
    assert np.max(np.abs(naive - amp / np.sqrt(2))) > 10 * ulp


def test_z_offset_is_subtracted():
    u, _ = synthetic_universe(np.arange(6) + 3.5, np.full(6, 0.2))
    prof = LayerProfile(u.atoms, SPP, z_offset=3.0).run()
    np.testing.assert_allclose(prof.results.zbar, np.arange(6) + 0.5, atol=1e-6)


def test_beads_passing_each_other_are_counted():
    u, _ = synthetic_universe(np.array([0.5, 0.6, 2.5, 3.5, 4.5, 5.5]), np.full(6, 0.3),
                              phase=[0, np.pi, 0, 0, 0, 0])
    prof = LayerProfile(u.atoms, SPP).run()
    assert prof.results.order_violations > 0


def test_subclass_redefines_layers():
    """The quasi-2D pattern: layers are not atoms; only n_layers and layer_heights change."""

    class SortedPairs(LayerProfile):
        @property
        def n_layers(self):
            return self.atomgroup.n_atoms // 2

        def layer_heights(self):
            z = np.sort(self.atomgroup.positions[:, 2].astype(np.float64))
            return z.reshape(-1, 2).mean(axis=1)

    u, z = synthetic_universe(np.arange(8) + 0.5, np.full(8, 0.1))
    prof = SortedPairs(u.atoms, SPP).run()
    assert prof.results.z.shape == (z.shape[0], 4)
    np.testing.assert_allclose(prof.results.zbar, [1.0, 3.0, 5.0, 7.0], atol=1e-5)


# ------------------------------------------------------------------ LAMMPS text dumps


def write_dump(path, steps, z, zlo=0.0, columns="id x y z", shuffle=False):
    rng = np.random.default_rng(0)
    with open(path, "w") as fh:
        for step, frame in zip(steps, z):
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(frame)}\n")
            fh.write(f"ITEM: BOX BOUNDS ff ff fm\n-0.5 0.5\n-0.5 0.5\n{zlo!r} 50.0\n")
            fh.write(f"ITEM: ATOMS {columns}\n")
            order = rng.permutation(len(frame)) if shuffle else range(len(frame))
            for i in order:
                vals = {"id": str(i + 1), "x": "0", "y": "0", "z": f"{frame[i]:.9g}"}
                fh.write(" ".join(vals[c] for c in columns.split()) + "\n")


def test_lammps_dump_heights_steps_and_time(tmp_path):
    steps = 1000 + 7 * np.arange(40)
    z = 3.0 + np.arange(6)[None, :] + 0.5 + 0.3 * np.sin(np.arange(40))[:, None]
    path = tmp_path / "d.dump"
    write_dump(path, steps, z, shuffle=True)  # lines out of order: the reader sorts by id
    head = dump_header(path)
    assert head.step == 1000 and head.n_atoms == 6 and head.bounds[2][0] == 0.0
    prof = read_column(path, dt=0.25, samples_per_period=8, z_offset=3.0)
    np.testing.assert_array_equal(prof.results.steps, steps)
    np.testing.assert_allclose(prof.results.times, steps * 0.25)  # dt passed explicitly
    np.testing.assert_allclose(prof.results.z, z - 3.0, atol=2e-6)


def test_box_origin_shift_is_refused(tmp_path):
    path = tmp_path / "d.dump"
    write_dump(path, [0, 1], np.ones((2, 6)) * np.arange(6), zlo=-2.0)
    with pytest.raises(ValueError, match="lower z bound"):
        open_dump(path, dt=1.0)
    # what the trap would have done: MDAnalysis shifts by the lower corner
    u = open_dump(path, dt=1.0, require_zlo_zero=False)
    assert u.atoms.positions[1, 2] == pytest.approx(1.0 + 2.0)


def test_scaled_or_incomplete_dumps_are_refused(tmp_path):
    path = tmp_path / "d.dump"
    write_dump(path, [0], np.ones((1, 6)), columns="id z")
    with pytest.raises(ValueError, match="need id and unscaled x y z"):
        open_dump(path, dt=1.0)
