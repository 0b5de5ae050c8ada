"""Simulate only the effects a scene calls for (issue 7), on the LAMMPS side.

For each effect: present in the scene means its commands are in the composed
input and in LAMMPS's own view after setup (fix list with styles from ``info
fixes``, pair style, neighbor-history fix); absent means none of them.
Unknown effects and out-of-range parameters are refused before anything runs,
and an effect at vanishing strength gives the same beta as leaving it off.
"""

import re

import pytest

from analysis.errors import SceneError, UnsupportedEffect
from analysis.lammps_driver import SUPPORTED_EFFECTS, compose_input, setup, simulate
from analysis.scene import Scene

MINIMAL = ["gravity", "plate", "normal"]

#: what each effect puts into the input (regexes on command text, comments stripped)
COMMANDS = {
    "gravity": [r"^fix\s+gravity\s+all\s+gravity\s"],
    "plate": [r"^fix\s+plate\s+all\s+wall/gran\s", r"wiggle z"],
    "normal": [r"^pair_style\s+granular", r"^pair_coeff\s.*damping \$\{contact_damping\}",
               r"^variable\s+contact_damping\s+index\s+coeff_restitution"],
    "friction": [r"^variable\s+contact_tangential\s+string\s", r"^variable\s+friction_mu\s+index\s"],
    "rolling": [r"^variable\s+contact_rolling\s+string\s+\"rolling sds "],
    "rotation": [r"^variable\s+integrator\s+index\s+nve/sphere"],
    "drag": [r"^fix\s+drag\s+all\s+viscous\s"],
}
#: and what LAMMPS shows after setup: fix ID -> style
FIXES = {
    "gravity": ("gravity", "gravity"),
    "plate": ("plate", "wall/gran"),
    "friction": ("NEIGH_HISTORY_GRANULAR", "NEIGH_HISTORY"),
    "rotation": ("integrate", "nve/sphere"),
    "drag": ("drag", "viscous"),
}
#: effects (with their requirements) to add to the minimal set
WITH = {
    "friction": ["rotation", "friction"],
    "rolling": ["rotation", "friction", "rolling"],
    "rotation": ["rotation"],
    "drag": [{"name": "drag", "gamma": 0.1}],
}


def commands(text):
    lines = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            lines.append(line)
    return lines


def has_command(text, pattern):
    return any(re.search(pattern, line) for line in commands(text))


def scene_with(effects, **kw):
    return Scene.from_dict({"solver": "lammps", "transient": 1, "measure": 1, "effects": effects, **kw})


def pair_coeff_as_run(log_path):
    """The pair_coeff command as LAMMPS executed it (last substituted echo in the log)."""
    lines = [l for l in log_path.read_text().splitlines() if l.startswith("pair_coeff")]
    return lines[-1]


def fix_styles(lmp, tmp_path):
    path = tmp_path / "fixes.txt"
    lmp.command(f"info fixes out overwrite {path}")
    out = {}
    for m in re.finditer(r"Fix\[\s*\d+\]:\s+(\S+),\s+style = (\S+),", path.read_text()):
        out[m.group(1)] = m.group(2)
    return out


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_effect_commands_present_iff_listed(name):
    if name in MINIMAL:
        present = scene_with(MINIMAL)
        absent = None  # mandatory effects (plate, normal) cannot be left out; gravity can
        if name == "gravity":
            absent = scene_with(["plate", "normal"])
    else:
        present = scene_with(MINIMAL + WITH[name])
        absent = scene_with(MINIMAL + [e for e in WITH[name]
                                       if (e if isinstance(e, str) else e["name"]) != name
                                       and not (name == "friction" and e == "rolling")])
    text = compose_input(present)
    for pat in COMMANDS[name]:
        assert has_command(text, pat), (name, pat)
    if absent is not None:
        text = compose_input(absent)
        for pat in COMMANDS[name]:
            assert not has_command(text, pat), (name, pat)


def test_minimal_input_has_nothing_else():
    text = compose_input(scene_with(MINIMAL))
    for name in ("friction", "rolling", "rotation", "drag"):
        for pat in COMMANDS[name]:
            assert not has_command(text, pat), (name, pat)
    # frictionless, no history
    assert has_command(text, r'^variable\s+contact_tangential\s+index\s+"linear_nohistory 0\.0 0\.0"')
    assert has_command(text, r"^fix\s+integrate\s+all\s+\$\{integrator\}")
    assert not has_command(text, r"nve/sphere")
    # the dump carries what the analysis reads, nothing more
    dump = [l for l in commands(text) if l.startswith("dump ")]
    assert len(dump) == 1 and dump[0].split()[-4:] == ["id", "x", "y", "z"]


@pytest.mark.parametrize("name", sorted(FIXES))
def test_lammps_own_view(name, tmp_path):
    fid, style = FIXES[name]
    on = scene_with(MINIMAL + WITH.get(name, []))
    off = scene_with([e for e in MINIMAL if e != name] if name == "gravity" else MINIMAL)
    lmp = setup(on, tmp_path / "on")
    try:
        assert fix_styles(lmp, tmp_path).get(fid) == style
        assert lmp.has_style("pair", "granular")
    finally:
        lmp.close()
    if name == "plate":
        return  # mandatory: there is no scene without it
    lmp = setup(off, tmp_path / "off")
    try:
        styles = fix_styles(lmp, tmp_path)
        assert styles.get(fid) != style
        assert "NEIGH_HISTORY" not in styles.values()  # frictionless: no per-contact storage
        assert styles.get("integrate") == "nve"  # no rotation: plain nve
    finally:
        lmp.close()


def test_contact_law_as_lammps_ran_it(tmp_path):
    lmp = setup(scene_with(MINIMAL), tmp_path / "min")
    lmp.close()
    pc = pair_coeff_as_run(tmp_path / "min" / "log.lammps")
    assert "tangential linear_nohistory 0.0 0.0" in pc and "rolling" not in pc
    full = scene_with(MINIMAL + ["rotation", {"name": "friction", "mu": 0.3}, "rolling"])
    lmp = setup(full, tmp_path / "full")
    lmp.close()
    pc = pair_coeff_as_run(tmp_path / "full" / "log.lammps")
    assert re.search(r"tangential linear_history 28571\.4\d* 1\.0 0\.3 rolling sds 10000 0\.0 0\.05 "
                     r"damping coeff_restitution", pc), pc


@pytest.mark.parametrize("effects,field", [
    (MINIMAL + ["magnetism"], "effects[3].name"),
    (MINIMAL + ["rotation", {"name": "friction", "mu": -0.1}], "effects[4].mu"),
    (MINIMAL + [{"name": "drag", "gamma": 1e9}], "effects[3].gamma"),
    (MINIMAL + [{"name": "drag", "gammma": 0.1}], "effects[3].gammma"),
    (MINIMAL + ["friction"], "effects"),  # friction needs rotation
    (MINIMAL + ["side_walls"], "effects[3].name"),  # quasi2d only
])
def test_bad_effects_rejected_before_running(effects, field):
    with pytest.raises(SceneError) as err:
        scene_with(effects)
    assert err.value.field == field


def test_unsupported_effect_refused_before_anything_is_written(tmp_path):
    scene = scene_with(MINIMAL + ["cohesion"])
    with pytest.raises(UnsupportedEffect, match="cohesion"):
        simulate(scene, workdir=tmp_path / "wd")
    assert not (tmp_path / "wd").exists()
    with pytest.raises(UnsupportedEffect):
        compose_input(scene)
    assert "cohesion" not in SUPPORTED_EFFECTS


def _beta(scene, tmp_path, name):
    res = simulate(scene, workdir=tmp_path / name).result(scene)
    return res


@pytest.mark.parametrize("extra", [
    ["rotation", {"name": "friction", "mu": 0.0}],
    [{"name": "drag", "gamma": 0.0}],
])
def test_vanishing_effect_gives_the_same_beta(extra, tmp_path):
    base = dict(N=10, omega=0.9, a=2.0, transient=10, measure=60, lammps={"kn": 1e4})
    off = scene_with(MINIMAL, **base)
    on = scene_with(MINIMAL + extra, **base)
    r_off, r_on = _beta(off, tmp_path, "off"), _beta(on, tmp_path, "on")
    err = (r_off["beta_total_err"] ** 2 + r_on["beta_total_err"] ** 2) ** 0.5
    assert abs(r_off["beta"] - r_on["beta"]) <= 2 * err
    # in a 1D head-on column a vanishing friction or drag changes nothing at all
    assert r_off["zbar"] == r_on["zbar"] and r_off["sigma"] == r_on["sigma"]
