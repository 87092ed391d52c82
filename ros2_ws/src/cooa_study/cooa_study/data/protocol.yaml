# The confirmatory study's protocol, machine-readable: what `ros2 run cooa_study confirm` runs and
# what its report tests. docs/study/protocol.md is the same protocol for people, with the reasons.
# Frozen with that file: nothing here changes after the first confirmatory run; a deviation is
# reported as a deviation (docs/study/protocol.md, "Deviations").

protocol: confirmatory-1
controllers: [nn_pipd, nn_pid, elnn_pid, pid]
seeds: [101, 102, 103, 104, 105, 106, 107, 108, 109, 110]

tuners:
  coot:                         # the paper's COOA, COOT.m's readings (cooa_tuner.cooa.CootOptions)
    args: {optimizer: coot, population: 100, iterations: 500}
  cmaes:                        # CMA-ES (cma 4.5.0), the same budget, IPOP restarts
    args: {optimizer: cmaes, max_evaluations: 50000, cma_popsize: 32, cma_sigma0: 0.3,
           cma_restarts: ipop}

budget_evaluations: 50000
objective: {scenarios: [train_ic1, train_ic2], rho: 1.0e-8, derivative_start: first_error,
            episode_end: divergence}

# The search boxes (nn_pid_controller.bounds; SearchSpace.digest() of each controller's box,
# first 16 hex digits) and the objective digests (cooa_tuner.objective.objective_digest of the
# tuning objective): `confirm` refuses to run when the code computes other values.
frozen:
  search_space_digest: {nn_pipd: 69f2e386da2a7ca9, nn_pid: 704b8f173a8f29ca,
                        elnn_pid: 275f3288042a0936, pid: d6d149b0b8b2892b}
  objective_digest: {nn_pipd: 45ce51384df3b051, nn_pid: 44bbb77201db5c25,
                     elnn_pid: 343c722107c29ad6, pid: 716554e5c047f7ee}

# Every run is evaluated on these scenarios (cooa_tuner evaluate, the batch engine).
evaluation_scenarios: [train_ic1, train_ic2, initial_condition, disturbance, mass_change, all,
                       loop_delay, loop_late, loop_jitter]

# The other mass set: 1 kg per link (manipulator_sim/config/arm_1kg.yaml), COOA only, 5 seeds.
mass_set:
  arm_params_file: ros2_ws/src/manipulator_sim/manipulator_sim/config/arm_1kg.yaml
  tuner: coot
  seeds: [201, 202, 203, 204, 205]

# The tests: two-sided exact Mann-Whitney (the exact permutation distribution of U, midranks for
# ties), Holm within each family, alpha 0.05; effect size: the Hodges-Lehmann shift of log10 of the
# endpoint with its exact 95 % confidence interval (a ratio 10^shift); equivalence band: |shift|
# below log10(1.10) over the whole interval.
alpha: 0.05
equivalence_ratio: 1.10

# The paper's orderings, each counted once (Tables 3 and 4 share one sentence and the same runs:
# one ordering, tested on the training cost). `better < worse` pairs; endpoint: training (the
# training cost J) or a scenario's ITSE.
orderings:
  "3-4": {endpoint: training, order: [nn_pipd, nn_pid, elnn_pid], source: "Table 3 values; Table 4 text"}
  "5": {endpoint: initial_condition, order: [nn_pipd, elnn_pid, nn_pid], source: "Table 5 values"}
  "6": {endpoint: disturbance, order: [nn_pid, nn_pipd, elnn_pid], source: "Table 6 values"}
  "7": {endpoint: mass_change, order: [nn_pipd, elnn_pid, nn_pid], source: "6.1.3 text (values lost)"}
  "8": {endpoint: all, order: [nn_pipd, elnn_pid, nn_pid], source: "Table 8 values (its text calls ELNN-PID the worst)"}

# The families (Holm within each): name -> the comparisons, per tuner where `tuner` is per_tuner.
families:
  orderings:        {what: "the paper's orderings: every pair of each table's order", per_tuner: true}
  vs_pid_training:  {what: "each NN controller against the PID, training cost", per_tuner: true}
  vs_pid_robustness: {what: "each NN controller against the PID, ITSE of each robustness scenario (Tables 5-8)", per_tuner: true}
  vs_pid_loop:      {what: "each NN controller against the PID, ITSE of each real-loop scenario", per_tuner: true}
  tuner:            {what: "COOA against CMA-ES per controller, training cost", per_tuner: false}
# The mass set (5 seeds) is not confirmatory: with Holm over its comparisons no p of 5 against 5
# seeds (at least 2/252) could pass; its comparisons are reported unadjusted, as which conclusions move.
