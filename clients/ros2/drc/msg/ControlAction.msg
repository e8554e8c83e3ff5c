# drcd's answer on /drc_control to the StateMeasurement with the same
# controller_id and seq. Every controller's answers share the topic: a plant
# keeps those of its controller_id.
string controller_id
uint64 seq                       # echoes StateMeasurement.seq
float64[<=64] u                  # the input to apply, length m; empty unless a solve ran
# optimal | infeasible | iteration_limit | time_limit | numerical_error (a
# solve ran; u is the fallback when not optimal), stale (not solved),
# unknown_controller | invalid_argument | resource_exhausted |
# deadline_exceeded | unavailable | cancelled | aborted | internal (no u;
# error_message says why; the last five are temporary: publish the same
# seq again)
string status
float64 solve_time_ms            # wall time of the solve, milliseconds
string error_message             # empty when a solve ran
string error_field               # JSON pointer of a bad field, e.g. /x/1
uint64 step                      # k of this step
float64[<=64] v                  # v_0 of the nominal plan
bool fallback                    # u comes from the previous plan
uint32 iterations                # iterations of the backend that answered
string solver                    # sqp | ipopt; empty when no solve ran
float64 kkt_residual             # the KKT residual it reached (NaN when not finite)
string scenario_source           # model | mixed | residuals; empty without adaptation
float64[<=4096] adaptation_radius  # per state constraint
float64 adaptation_shift         # MMD estimate between model noise and residuals
uint32 adaptation_window         # residuals in the window
