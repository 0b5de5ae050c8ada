"""Ladders and rungs: the methods, one rung's scene changes, the seeds and windows of a ladder.

Stage 1 of the accuracy study (see :mod:`analysis.studies.accuracy`).  A :class:`Setting` is one rung;
:func:`ladder` gives a method's rungs for a scene, coarse to fine.  ``cfg`` is an
:class:`analysis.studies.accuracy.config.AccuracyConfig` (only its ``spec`` is read).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

from analysis.scene import Scene, canon

METHODS = ("tc", "cluster", "stepped", "lammps_hooke", "lammps_hertz")
REFERENCE_LADDERS = ("tc", "cluster")
#: where the best measurement's seeds start (disjoint from the ladders' 1..R)
BEST_SEED0 = 1000
#: where the window ladder's seeds start
WINDOW_SEED0 = 2000


def sci(x: float) -> str:
    """Short scientific text: 1e-4, 3e-5, 1e6, 0.5 -> '5e-1'."""
    x = float(x)
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)) + 1e-12)
    m = x / 10**e
    mt = format(round(m, 3), "g")
    if mt == "10":
        mt, e = "1", e + 1
    return f"{mt}e{e}"


@dataclass
class Setting:
    """One rung: how the scene is changed, which seeds, which window."""

    method: str
    label: str
    changes: dict
    order: tuple  # refinement key: larger = finer
    seeds: tuple
    transient: float
    window: float
    value: float | None = None
    value2: float | None = None

    def scene(self, base: Scene, seed: int) -> Scene:
        sc = base.replace(**self.changes)
        return sc.replace(seed=int(seed), transient=self.transient, measure=self.window)

    def fingerprint(self, base: Scene) -> dict:
        """What determines this rung's runs: the scene it runs (minus the settings of the solver it
        does not use, so that a changed default there does not re-run it), the seeds and the window."""
        sc = self.scene(base, self.seeds[0] if self.seeds else 1).to_dict()
        sc.pop("lammps" if sc["solver"] == "reference" else "reference")
        sc.pop("seed")
        return {"label": self.label, "scene": sc, "seeds": list(self.seeds)}

    def as_dict(self) -> dict:
        return {"method": self.method, "label": self.label, "changes": self.changes,
                "order": list(self.order), "seeds": list(self.seeds), "transient": self.transient,
                "window": self.window, "value": self.value, "value2": self.value2}

    @classmethod
    def from_dict(cls, d: Mapping) -> "Setting":
        return cls(method=d["method"], label=d["label"], changes=dict(d["changes"]),
                   order=tuple(d["order"]), seeds=tuple(d["seeds"]), transient=float(d["transient"]),
                   window=float(d["window"]), value=d.get("value"), value2=d.get("value2"))


def reference_changes(method: str, value: float, max_events: int) -> dict:
    """Scene changes of a reference-solver rung."""
    if method == "tc":
        return {"solver": "reference", "reference": {"method": "exact", "regularization": "tc",
                                                     "tc": float(value), "max_events_per_period": max_events}}
    if method == "cluster":
        return {"solver": "reference", "reference": {"method": "exact", "regularization": "cluster",
                                                     "v_stick": float(value),
                                                     "max_events_per_period": max_events}}
    if method == "stepped":
        return {"solver": "reference", "reference": {"method": "stepped", "regularization": "none",
                                                     "dt": float(value), "max_events_per_period": max_events}}
    raise ValueError(method)


_PARAM = {"tc": "tc", "cluster": "v_stick", "stepped": "dt"}


def ladder(cfg, scene_name: str, method: str) -> list[Setting]:
    """The rungs of ``method`` for a scene, coarse to fine."""
    spec = cfg.spec
    ls = spec["ladders"][method]
    seeds = tuple(range(1, int(ls.get("seeds", spec["seeds"])) + 1))
    tr = float(ls.get("transient", spec["transient"]))
    win = float(ls.get("window", spec["window"]))
    out = []
    if method.startswith("lammps"):
        normal = method.split("_", 1)[1]
        pairs = [(kn, df) for kn in ls["kn"] for df in ls["dt_fraction"]] + [tuple(p) for p in ls["extra"]]
        seen = []
        for kn, df in pairs:
            if (kn, df) in seen:
                continue
            seen.append((kn, df))
            out.append(Setting(method, f"kn={sci(kn)} df={canon(float(df))}",
                               {"solver": "lammps", "lammps": {"normal": normal, "kn": float(kn),
                                                                "dt_fraction": float(df)}},
                               (float(kn), float(df)), seeds, tr, win, float(kn), float(df)))
        out.sort(key=lambda s: s.order)
        return out
    for v in ls["values"]:
        out.append(Setting(method, f"{_PARAM[method]}={sci(v)}",
                           reference_changes(method, v, spec["max_events_per_period"]),
                           (1.0 / float(v),), seeds, tr, win, float(v)))
    out.sort(key=lambda s: s.order)
    return out


def window_ladder(cfg, ref: Setting) -> list[Setting]:
    """The reference setting with each window of ``windows`` (seeds disjoint from the others)."""
    spec = cfg.spec
    seeds = tuple(WINDOW_SEED0 + i for i in range(1, spec["seeds"] + 1))
    return [Setting("window", f"W={canon(float(w))}T", ref.changes, (float(w),), seeds,
                    spec["transient"], float(w), float(w), ref.value)
            for w in spec["windows"]]


def best_setting(cfg, ref: Setting) -> Setting:
    """The reference rung re-run long with many seeds (disjoint from every other rung's): the best answer."""
    b = cfg.spec["best"]
    seeds = tuple(BEST_SEED0 + i for i in range(1, b["seeds"] + 1))
    return Setting(ref.method, f"{ref.label} [best: W={canon(float(b['window']))}T, R={b['seeds']}]",
                   ref.changes, ref.order, seeds, cfg.spec["transient"], float(b["window"]),
                   ref.value, ref.value2)

