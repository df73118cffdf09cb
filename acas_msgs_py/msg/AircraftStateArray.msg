# All traffic in one message, as trackers and ADS-B receivers publish it. Each state keeps
# its own header; a state whose stamp is zero takes this message's stamp and frame_id.
std_msgs/Header header
AircraftState[] states
