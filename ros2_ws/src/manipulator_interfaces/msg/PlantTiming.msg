# Timing statistics of the plant node's step loop over the last reporting window.
builtin_interfaces/Time stamp
string mode                 # realtime | lockstep
uint64 steps                # steps taken since start
float64 window_s            # length of the window the statistics below cover
float64 achieved_rate_hz    # steps per second in the window
float64 mean_period_ms
float64 p99_period_ms
float64 max_period_ms
uint64 overruns             # periods longer than 1.5 x the nominal period, since start
uint64 rejected_commands    # torque messages refused (NaN/Inf, wrong size), since start
