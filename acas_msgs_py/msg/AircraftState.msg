# State of one aircraft in a local ENU frame (one altitude: position.z is carried, not used).
std_msgs/Header header            # stamp, and frame_id of the local ENU frame (e.g. "map")
string aircraft_id                # unique per aircraft in the graph
geometry_msgs/Point position      # ENU position, metres
float64 heading_rad               # course over ground, REP 103: counter-clockwise from east
float64 ground_speed_mps          # ground speed, m/s
float64 bank_deg                  # current bank; positive is a left turn
