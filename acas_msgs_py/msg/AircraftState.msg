# State of one aircraft in a local ENU frame. The shipped default policy is altitude-aware: it
# reads position.z and vertical_speed_mps (tau, the time until the aircraft are vertically
# close), and treats an intruder with altitude_unknown as co-altitude (Advisory.co_altitude_assumed).
std_msgs/Header header            # stamp, and frame_id of the local ENU frame (e.g. "map")
string aircraft_id                # unique per aircraft in the graph
geometry_msgs/Point position      # ENU position, metres; z is the altitude above the frame's origin, up
float64 heading_rad               # course over ground, REP 103: counter-clockwise from east
float64 ground_speed_mps          # ground speed, m/s
float64 vertical_speed_mps        # vertical speed, m/s, up positive
float64 bank_deg                  # current bank; positive is a left turn
bool altitude_unknown             # true: position.z and vertical_speed_mps carry nothing (a non-cooperative track)
