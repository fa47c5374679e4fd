# One UAV's SINR to its serving GBS: measured by its modem (the cellular node in simulation, the
# vehicle's modem on a real one) or predicted by its policy's SINR network. docs/interfaces.md.

uint8 LEVEL_OK = 0            # sinr_db >= the marginal level: connected with a margin
uint8 LEVEL_MARGINAL = 1      # threshold_db <= sinr_db < the marginal level
uint8 LEVEL_DISCONNECTED = 2  # sinr_db < threshold_db: the link is lost

uint8 SOURCE_MEASURED = 0
uint8 SOURCE_PREDICTED = 1

std_msgs/Header header   # stamp: when it was measured (the odometry stamp); frame_id: <ns>/base_link
float64 sinr_db          # dB: the mean over the faded draws
float64 threshold_db     # dB: the outage threshold T_s
float64 serving_gbs_x    # m, map: the serving GBS
float64 serving_gbs_y
int32 serving_gbs        # index of the serving GBS in /gbs
uint32 draws             # faded draws averaged (N_m)
uint32 step              # the simulator's step, or a count of measurements
uint8 level              # LEVEL_*
uint8 source             # SOURCE_*
