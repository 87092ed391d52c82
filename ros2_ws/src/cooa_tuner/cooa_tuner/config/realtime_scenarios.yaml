# Training scenarios of the realtime defaults (config/realtime/*.yaml; README "The realtime loop").
# The paper's two training starts, each once with every answer in time (as in lockstep) and once
# through the loop model of a busy realtime loop (manipulator_sim.loop, docs/plant.md): every
# answer one step late, and 30 % of them later still (the plant holds the previous command).
# The cost is the sum over the four (eq. 133 on each). The paper-objective gains (config/tuned)
# are tuned on train_ic1 and train_ic2 alone and stay the study's.
scenarios:
  train_ic1:
    initial_position: [-0.15, -0.85, -1.15]
  train_ic2:
    initial_position: [0.15, -0.55, -0.85]
  train_ic1_loop:
    initial_position: [-0.15, -0.85, -1.15]
    delay_steps: 1
    miss_rate: 0.3
    loop_seed: 11
  train_ic2_loop:
    initial_position: [0.15, -0.55, -0.85]
    delay_steps: 1
    miss_rate: 0.3
    loop_seed: 12
