# One intruder track as an advisory cycle saw it (acas_dqn_ros core.cycle.TrackStatus).
uint8 USED = 0          # in the decision, on a state at most max_state_age_s old
uint8 COASTING = 1      # in the decision, dead-reckoned from its last accepted state (at most
                        # coast_limit_s old): it missed its updates or its latest report was refused
uint8 NOT_USED = 2      # not in the decision: reason says why

string aircraft_id
uint8 status            # USED, COASTING or NOT_USED
float32 age_s           # age at the cycle of its newest accepted state, s; NaN when none was accepted
float32 range_m         # horizontal range from the ownship at the cycle (used, coasting: dead-reckoned;
                        # not used: its last reported position), m; NaN when unknown
bool threat_possible    # inside the proximity volume (proximity_range_m, proximity_vertical_m), or
                        # its position is unknown
uint32 refused_reports  # its reports refused since the previous cycle
string reason           # NOT_USED: why (out of the envelope, stale, bad report); COASTING: what it
                        # coasts through; empty when USED
float32 straight_belief # the belief that it flies straight, filtered from its heading changes, for a
                        # policy over the intruder's kind (its values mixed per track by it); NaN
                        # for other policies
