# Separation from one intruder, as seen by the encounter monitor.
string intruder_id
float64 range_m                   # current horizontal separation, m
float64 min_range_m               # smallest separation so far in the encounter, m
float64 time_to_cpa_s             # straight-line time to closest approach (<= 0: diverging)
float64 cpa_distance_m            # straight-line distance at closest approach, m
float64 vertical_m                # intruder altitude minus the ownship's, m, up (NaN: an altitude unknown,
                                  # the pair then counts as co-altitude)
float64 min_nmac_range_m          # smallest horizontal separation so far while within the NMAC's vertical
                                  # limit (30.48 m), m; inf: never that close vertically
bool loss_of_separation           # range_m below 500 m (the paper's r_min) and |vertical_m| below 76.2 m
bool nmac                         # range_m below 152.4 m (500 ft) and |vertical_m| below 30.48 m (100 ft)
