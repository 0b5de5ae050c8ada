# A tiny quasi-2D cell: a layer 16 d wide and 8 beads deep on the vibrating plate, on LAMMPS
# (soft spheres), 5 + 10 periods.  Seconds of CPU; far too short and too narrow for a ripple
# (the studies use cells 100-600 d wide over hundreds of periods), it shows what a cell returns.
#   .venv/bin/python -m analysis lammps --scene examples/quasi2d/cell.yaml
geometry: quasi2d
width: 16
N: 8
omega: 1.0
a: 1.5
e: 0.95
e_wall: 0.95
transient: 5
measure: 10
samples_per_period: 10
seed: 1
lammps: {kn: 1.0e+5}
