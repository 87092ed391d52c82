# One message per COOA iteration of a tuning run.
builtin_interfaces/Time stamp
string controller
uint32 iteration
uint32 iterations
float64 best_cost
uint64 evaluations
float64 evaluations_per_second
string[] parameter_names
float64[] best_parameters
