# One tightening (drcd's POST /v1/tighten) with a linear or expression
# constraint, published on /drc_tighten_request; drcd answers on
# /drc_tighten_reply with the same client_id and request_id.
string client_id
uint64 request_id
string constraint_kind            # linear | expression
string expression                 # expression over x1..xn, xi1..xim
float64[<=4096] linear_a          # linear: a, length n
float64[<=4096] linear_g          # linear: the xi coefficients, length m; empty: a
float64 linear_b                  # linear: C = a'x + g'xi - b
uint32 state_dimension            # n, the columns of points
uint32 uncertainty_dimension      # m, the columns of scenarios
float64[<=524288] scenarios       # N x m, row-major
string method                     # scenario | gradient | kernel | rkhs_norm
float64 epsilon                   # the radius; ignored by scenario
float64 kernel_bandwidth          # kernel: <= 0 means the median heuristic
uint32 grid_points_per_dim        # kernel: 0 means the default, 7
float64 grid_margin               # kernel: < 0 means the default, 1.0
float64[<=65536] points           # P x n, row-major: where to evaluate
