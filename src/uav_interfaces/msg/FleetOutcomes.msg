# Every UAV's outcome in one flight: the simulator's (or the referee's) table, published latched
# on /world/outcomes whenever an outcome changes and once per case. docs/interfaces.md.

std_msgs/Header header     # stamp: sim time of the table; frame_id: map
UavOutcome[] uavs          # one entry per UAV of the flight, by namespace
