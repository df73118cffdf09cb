# Encounter monitor output: separation of the ownship from every intruder.
std_msgs/Header header
string ownship_id
IntruderSeparation[] intruders
float64 min_separation_m          # smallest separation from any intruder so far, m
bool loss_of_separation           # any intruder ever closer than 500 m
bool nmac                         # any intruder ever closer than 152.4 m
uint32 advisories_received       # advisories heard since the encounter's start (a clock waits for the first)
