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
  # a busy 2-core machine (measured with tools/loop_trace beside a paper-scale tune: about half of
  # the commands a step or more late, a tail of 10-40 steps): one step late, and with probability
  # 0.7 each further step late again (runs of up to 64)
  train_ic1_busy:
    initial_position: [-0.15, -0.85, -1.15]
    delay_steps: 1
    miss_rate: 0.7
    loop_seed: 21
  train_ic2_busy:
    initial_position: [0.15, -0.55, -0.85]
    delay_steps: 1
    miss_rate: 0.7
    loop_seed: 22
