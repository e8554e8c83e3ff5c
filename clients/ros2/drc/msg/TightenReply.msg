# drcd's answer on /drc_tighten_reply to the TightenRequest with the same
# client_id and request_id.
string client_id
uint64 request_id
string status                     # ok | invalid_argument | deadline_exceeded | unavailable | internal
string error_message
string error_field                # JSON pointer into the request, e.g. /points
float64 epsilon
uint32 scenario_count
float64[<=65536] scenario_values  # length P: max_j C(x, xi_j)
float64[<=65536] regularizers     # length P
float64[<=65536] robust_values    # length P: g(x)
bool[<=65536] satisfied           # length P: g(x) <= 0
bool has_linear                   # linear constraints only:
float64 b_tightened               #   a'x <= b_tightened
