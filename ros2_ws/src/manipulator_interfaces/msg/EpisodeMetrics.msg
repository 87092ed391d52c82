# Metrics of one closed-loop episode (one candidate parameter vector on one scenario).
uint32 candidate            # row of the request's parameter matrix
string scenario
bool diverged               # state left the documented bounds or became non-finite
uint32 steps                # steps simulated (fewer than the scenario's when diverged)
float64 cost                # itse + rho * sign_changes (eq. 133); +inf when diverged
float64 itse                # sum_k t_k * sum_j e_j(k)^2 * h
uint32 sign_changes         # C0: slope sign changes of the three torque signals
float64[3] itse_per_joint
float64[3] max_abs_error    # rad
float64[3] rise_time        # s, 10-90 % of the reference's net move; NaN where undefined
float64[3] overshoot        # percent of the net move
float64[3] settling_time    # s, 2 % band; NaN where never settled
