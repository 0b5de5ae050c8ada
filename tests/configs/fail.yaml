# Three scenes; one is forced to fail (an impossible event budget).  Used by the
# --keep-going / restart tests.
campaign: fail
base:
  N: 8
  e: 0.95
  e_wall: 0.95
  transient: 5
  measure: 10
  samples_per_period: 10
grids:
  - name: fine
    omega: [0.9, 1.0]
    a: 2.0
  - name: doomed
    omega: 1.1
    a: 2.0
    reference_max_events_per_period: 1
