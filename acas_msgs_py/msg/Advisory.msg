# A collision-avoidance advisory. Codes follow the paper's action order; positive bank is
# a left turn. An advisory with valid == false must not be followed: reason says why.
# Validity depends on the ownship alone (its state missing, stale or refused, or an internal
# error): an intruder track that cannot be used is listed in tracks, never makes it invalid.
uint8 RIGHT_20 = 0
uint8 RIGHT_10 = 1
uint8 STRAIGHT = 2
uint8 LEFT_10 = 3
uint8 LEFT_20 = 4
uint8 COC = 5                     # clear of conflict: no manoeuvre required
uint8 NUM_ADVISORIES = 6
uint8 INVALID = 255               # code of an advisory with valid == false

std_msgs/Header header
uint8 code                        # one of the constants above
float64 commanded_bank_deg        # advised bank in degrees; NaN under COC or when invalid
float32[6] q_values               # fused Q-value of every advisory, by code; highest is best
string[] intruder_ids             # the tracks the decision used (TrackStatus USED and COASTING)
float32[] tau_s                   # per intruder_ids: time until vertically close (s), 0 when close now,
                                  # inf when never; NaN for a policy without altitude (2-D)
string[] co_altitude_assumed      # intruders treated as co-altitude because an altitude is unknown
                                  # (a non-cooperative track, or the ownship's own altitude unknown)
bool valid
string reason                     # why the advisory is not valid; empty when valid
string policy                     # the weights or table that produced it
string fusion                     # multi-intruder fusion: max_sum or max_min

# Every track the node holds, by aircraft_id: used, coasting (dead-reckoned through missed
# updates) or not used with its reason.
TrackStatus[] tracks
# A valid advisory that does not account for every track that could be a threat: a track
# inside the proximity volume (threat_possible) is NOT_USED. A flight stack keeps following
# a valid advisory (it is the best answer to the tracks it used) but treats the airspace as
# not fully assessed: alert the operator, hold or expand its own margins (docs/ros-interface.md).
bool degraded

# Coherent advisories: the mode in force after this advisory (the advisory itself and the
# encounter's last turn sense, which STRAIGHT and COC keep). A node restarted mid-encounter
# starts from its initial_mode parameter; the mode resets to COC/none when no intruder is
# within the policy's range.
int8 SENSE_NONE = 0
int8 SENSE_LEFT = 1
int8 SENSE_RIGHT = -1
int8 last_sense                   # SENSE_LEFT, SENSE_RIGHT or SENSE_NONE
uint8 mode                        # mode code (acas_dqn_ros core.advisor.MODES)
string mode_name                  # e.g. LEFT_10, STRAIGHT/left, COC/none
