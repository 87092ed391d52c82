# The paper's test scenarios (section 6). All follow the `default` reference trajectory, 10 s at 1 ms,
# torques saturated at +/-200 N m. `payload_scale` multiplies the PLANT's link-3 mass; the controller's
# nominal model is never changed.
scenarios:
  train_ic1:
    initial_position: [-0.15, -0.85, -1.15]
    paper_table: "3"
  train_ic2:
    initial_position: [0.15, -0.55, -0.85]
    paper_table: "3, 4"
  nominal:
    initial_position: [0.0, -0.7, -1.0]
  initial_condition:
    initial_position: [0.2, -0.5, -0.8]
    paper_table: "5"
  disturbance:
    initial_position: [0.0, -0.7, -1.0]
    disturbance: {amplitude: 1.0, omega: 100.0, start: 2.0, end: 6.0}
    paper_table: "6"
  mass_change:
    initial_position: [0.0, -0.7, -1.0]
    payload_scale: 1.1
    paper_table: "7"
  all:
    initial_position: [0.2, -0.5, -0.8]
    disturbance: {amplitude: 1.0, omega: 100.0, start: 2.0, end: 6.0}
    payload_scale: 1.1
    paper_table: "8"
  # The real loop (manipulator_sim.loop, docs/plant.md): what a realtime plant does to the commands
  # and stamps, played deterministically; from the nominal start, the nominal plant.
  loop_delay:                   # every answer one step late (a controller slower than the period)
    initial_position: [0.0, -0.7, -1.0]
    delay_steps: 1
  loop_late:                    # 30 % of the answers late: the plant holds the previous command
    initial_position: [0.0, -0.7, -1.0]
    miss_rate: 0.3
    loop_seed: 1
  loop_jitter:                  # states stamped late by |N(0, 0.3 ms)| (a plant that stamps its
    initial_position: [0.0, -0.7, -1.0]   # publication times, as this one did before)
    stamp_jitter_ms: 0.3
    loop_seed: 2
