# Arm parameters (the paper's Table 1 is lost: these values are this project's ASSUMPTIONS).
# Point masses at the link ends (kg), link lengths (m), gravity (m/s^2) along -y.
arm:
  masses: [0.1, 0.1, 0.1]
  lengths: [0.8, 0.4, 0.2]
  gravity: 9.81
