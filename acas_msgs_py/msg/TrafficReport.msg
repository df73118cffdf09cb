# One traffic report as ADS-B receivers and transponders give it (PX4 TransponderReport,
# MAVROS mavros_msgs/ADSBVehicle), in WGS84. Angles follow the aviation convention: track
# over ground clockwise from true north. Each *_valid flag says whether its fields carry data
# (MAVLink ADSB_FLAGS: VALID_COORDS, VALID_ALTITUDE, VALID_HEADING, VALID_VELOCITY,
# VERTICAL_VELOCITY_VALID).
std_msgs/Header header              # stamp: when the report was received; frame_id unused
uint32 icao_address                 # 24-bit ICAO address (the traffic's identity)
string callsign                     # flight identification, up to 8 characters
uint8 emitter_type                  # ADS-B emitter category (MAVLink ADSB_EMITTER_TYPE)
uint16 squawk                       # transponder code

float64 latitude_deg                # WGS84 latitude, degrees, -90..90
float64 longitude_deg               # WGS84 longitude, degrees, -180..180
bool position_valid

uint8 ALTITUDE_PRESSURE_QNH = 0     # barometric altitude (QNH)
uint8 ALTITUDE_GEOMETRIC = 1        # GNSS altitude above the WGS84 ellipsoid
float64 altitude_m                  # altitude, metres, of the kind in altitude_type
uint8 altitude_type
bool altitude_valid

float64 track_rad                   # course over ground, radians clockwise from true north, 0..2pi
bool track_valid
float64 horizontal_speed_mps        # ground speed, m/s
bool horizontal_velocity_valid
float64 vertical_speed_mps          # m/s, up positive
bool vertical_velocity_valid

float64 time_since_last_contact_s   # age of the data when the report was made, s
