# One UAV's state in a flight, in the stack's one outcome vocabulary
# (uav_msgs_py.outcomes.Outcome): still flying, or the terminal event that ended its flight.

uint8 FLYING = 0
uint8 SUCCESS = 1          # arrived at its destination
uint8 COLLISION = 2        # touched another UAV or an obstacle
uint8 DISCONNECTION = 3    # failed a connectivity check (SINR below T_s)
uint8 STUCK = 4            # the time limit ended its flight

string ns                  # the UAV's namespace: uav0, uav1, ...
uint8 outcome              # one of the constants above
float64 end_time_s         # s, sim time of the terminal event; NaN while flying
float64 straight_time_s    # s, the time to arrive flying straight at v_max (for extra time)
