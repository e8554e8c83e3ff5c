# One measured state x(k) of the drcd controller controller_id (created over
# HTTP), published on /drc_state. drcd answers on /drc_control with the
# ControlAction of the same controller_id and seq. A seq below the last one
# answered for the controller is answered "stale"; the same seq again gets
# the same answer again (republish when no answer comes).
string controller_id   # at most 128 characters
uint64 seq             # the plant's counter, increasing
float64[<=64] x        # the state, length n
