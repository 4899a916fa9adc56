# GNSS outages of 30, 60 and 120 s injected into the n380 car drive (issue 21 item 6,
# docs/real-data.md): each Monte Carlo run draws its outage's start uniformly in 20-380 s
# (monte_carlo_draws: outage_start), so the outage falls on driving and on standstill alike.
extends: n380_car.yaml
name: n380-car-outages
monte_carlo: 20
monte_carlo_draws: [initial_errors, outage_start]
bdfix:
  drawn_outage: {duration_s: 30.0, start_from_s: 20.0, start_to_s: 380.0}
sweep:
  grid:
    bdfix.drawn_outage.duration_s: [30.0, 60.0, 120.0]
