# The other mass set of the confirmatory study (docs/study/protocol.md): 1 kg at every link end,
# ten times the default assumption (the paper's Table 1 is lost).
# Point masses at the link ends (kg), link lengths (m), gravity (m/s^2) along -y.
arm:
  masses: [1.0, 1.0, 1.0]
  lengths: [0.8, 0.4, 0.2]
  gravity: 9.81
