# The paper's reference values (section 6, Tables 3-8), transcribed as printed.
#
# Paper: "Coot optimization algorithm-tuned neural network-enhanced PID controllers for robust
# trajectory tracking of three-link rigid robot manipulator" (shared/paper.md). `values: null` =
# the table's values are lost from our copy; `ranking` then comes from the paper's text (quoted in
# `ranking_source`). ITSE in rad^2 s^2; `printed` keeps the paper's own characters where our reading
# of them is an interpretation (`reading`).
#
# Loaded and validated by cooa_study.paper.load_paper_reference(); a bad entry is refused with a
# message naming it.

source: "shared/paper.md, section 6 (Tables 3-8, Figs. 7-11)"

# The paper's controllers, in its order; `pid` is this project's baseline (not in the paper).
controllers: [nn_pipd, nn_pid, elnn_pid]
display:
  nn_pipd: NN-PIPD
  nn_pid: NN+PID
  elnn_pid: ELNN-PID
  pid: PID (baseline)

# The paper's COOA settings.
cooa: {population: 100, iterations: 500}

tables:
  "3":
    scenario: training          # the sum of train_ic1 and train_ic2
    title: "training, nominal plant, both training starts (-0.15, -0.85, -1.15) and (0.15, -0.55, -0.85) rad"
    figure: null
    values:
      nn_pipd: {itse: 2.09072e-5, sign_changes: 187, printed: "2.09072x10^{-5}"}
      nn_pid: {itse: 4.69431e-5, sign_changes: 57, printed: "4.69431x10.5", reading: "x10.5 read as x10^-5"}
      elnn_pid: {itse: 8.23779e-5, sign_changes: 71, printed: "8.23779x10.5", reading: "x10.5 read as x10^-5"}
  "4":
    scenario: train_ic2
    title: "time response of the nominal system from the start (0.15, -0.55, -0.85) rad"
    figure: "7"
    values: null
    ranking: {nn_pipd: 1, nn_pid: 2, elnn_pid: 3}
    ranking_source: >-
      section 6 on Tables 3-4: "With the lowest ITSE value and the smallest settling time, the NN + PIPD
      controller superior to other suggested controllers; in contrast, the ELNN-PID controller performs
      the worst" (so NN+PID second)
  "5":
    scenario: initial_condition
    title: "initial condition (0.2, -0.5, -0.8) rad"
    figure: "8"
    values:
      nn_pipd: {itse: 2.3113e-5, printed: "2.3113x10.5", reading: "x10.5 read as x10^-5"}
      nn_pid: {itse: 7.66074e-4, printed: "76.6074 x 10-5", reading: "76.6074e-5"}
      elnn_pid: {itse: 8.38089e-5, printed: "8.38089 x 10 - 5 (row labelled FLNN-PID)", reading: "8.38089e-5"}
  "6":
    scenario: disturbance
    title: "disturbance sin(100 t) N m on all joints for 2 <= t <= 6 s, start (0, -0.7, -1) rad"
    figure: "9"
    values:
      nn_pipd: {itse: 0.086695}
      nn_pid: {itse: 0.059097}
      elnn_pid: {itse: 0.464902}
    note: >-
      6.1.2: NN+PID best, NN-PIPD second "and there is no significant difference between it and
      NN + PID", ELNN-PID worst
  "7":
    scenario: mass_change
    title: "link-3 mass +10 % (plant only), start (0, -0.7, -1) rad"
    figure: "10"
    values: null
    ranking: {nn_pipd: 1, elnn_pid: 2, nn_pid: 3}
    ranking_source: >-
      6.1.3: "the NN-PIPD controller performs the best due to its lowest ITSE value ... NN + PID is the
      worst controller because its ITSE is the highest" (so ELNN-PID second)
  "8":
    scenario: all
    title: "start (0.2, -0.5, -0.8) rad + the disturbance + link-3 mass +10 %"
    figure: "11"
    values:
      nn_pipd: {itse: 0.001777}
      nn_pid: {itse: 0.057480}
      elnn_pid: {itse: 0.034756}
