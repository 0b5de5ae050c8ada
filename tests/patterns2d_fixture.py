"""Synthetic surfaces with known answers for the 3D detector's tests (tests/test_patterns2d.py,
tests/test_bizon3d_rules.py): patterns on the box's lattice vectors at random orientations,
their temporal periods, defects, saltation, and noises white, red and correlated in time."""

from __future__ import annotations

import math

import numpy as np

L, N, K = 64.0, 32, 32  # a 64 d box on a 32 x 32 grid (2 d columns), 32 periods
XC = (np.arange(N) + 0.5) * L / N
X, Y = np.meshgrid(XC, XC)


def vectors(kind: str, n: float, rng) -> list[np.ndarray]:
    """Lattice vectors (integers: k = m / L) of a pattern of |m| ~ n at a random orientation."""
    th = rng.uniform(0, 2 * np.pi)
    m1 = np.rint([n * np.cos(th), n * np.sin(th)]).astype(int)
    if kind == "stripes":
        return [m1]
    if kind == "squares":
        return [m1, np.array([-m1[1], m1[0]])]
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    m2 = np.rint([c * m1[0] - s * m1[1], s * m1[0] + c * m1[1]]).astype(int)
    return [m1, m2, -(m1 + m2)]  # a closed triad: the third-order correlation survives


def pattern(ms, rng, triad_phase: float = 0.0, box: float = L, x=X, y=Y) -> np.ndarray:
    """sum cos(2 pi m.x / L + phi_i); for a triad phi_1 + phi_2 + phi_3 = triad_phase
    (0: peaks on a triangular lattice, pi: holes, pi/2: 'triangles')."""
    ph = rng.uniform(0, 2 * np.pi, len(ms))
    if len(ms) == 3:
        ph[2] = triad_phase - ph[0] - ph[1]
    return sum(np.cos(2 * np.pi * (m[0] * x + m[1] * y) / box + p) for m, p in zip(ms, ph))


def time_factor(period: str, n_periods: int = K, phase: float = 0.3) -> np.ndarray:
    k = np.arange(n_periods)[:, None, None]
    return {"f/2": (-1.0) ** k, "f/4": np.cos(np.pi * k / 2 + phase),
            "f": np.ones_like(k, dtype=float)}[period]


def red_noise(rng, shape, slope=2.5, box: float = L) -> np.ndarray:
    """Fields with an isotropic power ~ |k|^-slope (rising toward the box scale), unit rms."""
    ny, nx = shape[-2:]
    kx = np.fft.fftfreq(nx, box / nx)
    ky = np.fft.fftfreq(ny, box / ny)
    kk = np.hypot(*np.meshgrid(kx, ky)) * box
    env = np.where(kk > 0, np.maximum(kk, 1.0) ** (-slope / 2), 0.0)
    c = rng.normal(size=shape) + 1j * rng.normal(size=shape)
    a = np.real(np.fft.ifft2(c * env, axes=(-2, -1)))
    return a / a.std()


def ar1(rng, shape, rho: float) -> np.ndarray:
    """White in space, AR(1) in time (frame to frame) with coefficient rho, unit variance."""
    g = np.empty(shape)
    g[0] = rng.normal(size=shape[1:])
    s = math.sqrt(1 - rho * rho)
    for k in range(1, shape[0]):
        g[k] = rho * g[k - 1] + s * rng.normal(size=shape[1:])
    return g


def noise(kind: str, rng, n_periods: int = K) -> np.ndarray:
    shape = (n_periods, N, N)
    if kind == "white":
        return rng.normal(size=shape)
    if kind == "red":
        return red_noise(rng, shape)
    return ar1(rng, shape, {"ar05": 0.5, "ar08": 0.8}[kind])


def saltate(h, rng, frac=0.005) -> np.ndarray:
    """Saltating beads caught by the surface: a few columns per frame 5-30 d up."""
    h = h.copy()
    m = rng.random(h.shape) < frac
    h[m] += rng.uniform(5.0, 30.0, int(m.sum()))
    return h


def broad_ring(rng, n0, s, M, window, period="f/2", amp=1.0, noise_sd=0.5, n: int = N
               ) -> np.ndarray:
    """Domains that change from window to window: independent random amplitudes on every
    lattice vector with power ~ exp(-(|m| - n0)^2 / (2 s^2)) (n0 non-integer), at f/2."""
    kx = np.fft.fftfreq(n, 1.0 / n)
    kk = np.hypot(*np.meshgrid(kx, kx))
    env = amp * np.exp(-0.25 * ((kk - n0) / s) ** 2)
    frames = []
    for _ in range(M):
        c = (rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n))) * env
        a = np.real(np.fft.ifft2(c)) * n
        t = time_factor(period, window)
        frames.append(a[None] * t + rng.normal(0, noise_sd, (window, n, n)))
    return np.concatenate(frames)
