# Every traffic report of a moment in one message (an ADS-B receiver's scan).
std_msgs/Header header
TrafficReport[] reports
