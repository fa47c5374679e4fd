# Parameters of every node of the stack, with their defaults (a ROS 2 parameters file).
#   ros2 run uav_nav_policy policy_node --ros-args -r __ns:=/uav0 --params-file stack.params.yaml
#   ros2 launch uav_bringup sim.launch.py params_file:=<this file>
#   scripts/launch_sim.sh --uavs 3 --params-file src/uav_bringup/config/stack.params.yaml
# Copy it, change what you need. With uav-launch or sim.launch.py what the launcher sets (the
# run's identity: uavs, scenario, policy, seed, case, step mode, and any flag given) comes after
# the file and wins; the file sets everything else. Every parameter: docs/interfaces.md.
/**:
  ros__parameters:
    scenario: paper            # shipped scenario name or YAML path
    executor: events           # events (rclpy EventsExecutor) | single (SingleThreadedExecutor)

/sim_world_node:
  ros__parameters:
    uavs: 2
    seed: 2000000              # case seed, as uav-eval --seed (test range starts at 2,000,000)
    case: random               # random | swap | circle
    step_mode: realtime        # realtime | lockstep
    rate_hz: 10.0              # realtime steps per wall second
    cmd_timeout: 0.5           # s (sim clock): an older command is dropped and the UAV holds
    lockstep_timeout: 5.0      # wall s a lockstep step waits for commands
    resend_period: 0.2         # wall s between odometry re-sends while a lockstep step waits
    startup_timeout: 60.0      # wall s to wait for the policy nodes before step 0
    startup_settle: 1.0        # wall s from the fleet being ready to step 0 (latched goals arrive)
    expect_subscribers: -1     # subscribers per odometry topic to wait for (-1: uavs)
    disconnection_ends_flight: true
    odom_frame: map            # map | odom (each UAV's <ns>/odom, starting where it starts)
    child_frame: ''            # '' = <ns>/base_link; base_link as MAVROS sends it
    record: ''                 # write the run record (JSON) here
    exit_when_done: true
    cmd_vel_commander: policy_node  # the node each UAV's cmd_vel is taken from, in its namespace; '' = any

/cellular_node:
  ros__parameters:
    seed: 2000000              # episode seed (the simulator's case seed)
    coverage_resolution_m: 2.0
    max_future: 1.0            # s: odometry stamped further ahead of the node clock is refused
    max_age: 2.0               # s: older odometry is refused
    discovery_period: 0.5      # wall s between ROS graph scans for UAVs
    discovery_period_max: 4.0  # wall s the scans slow down to while they find no new UAV
    batch_timeout: 0.02        # wall s a stamp's first odometry waits for the other UAVs' (measured together)

/**/policy_node:
  ros__parameters:
    variant: rltcw-sp          # rltcw-sp | rltcw-aw | rltcw | cadrl | orca | straight | slv-*
    model: ''                  # model file ('' = the shipped weights for fleet_size)
    fleet_size: 2              # picks the shipped weights (as uav-eval --agents)
    inference: numpy           # numpy | onnx (onnxruntime) | torch: what runs the networks
    online_sinr_learning: false
    wait_for_sinr: false       # a decision waits for the SINR of its stamp (default: online_sinr_learning)
    neighbour_timeout: 0.25    # s: peer odometry older than this is not observed
    peer_timeout: 1.0          # s: a peer silent this long is not waited for
    sinr_timeout: 1.0          # s: an older SINR counts as missing
    sync_timeout: 0.05         # wall s a decision waits for peers and SINR
    max_future: 1.0            # s: stamps further ahead of the node clock are refused
    max_age: 2.0               # s: older stamps are refused
    discovery_period: 0.5      # wall s between ROS graph scans for peers
    discovery_period_max: 4.0  # wall s the scans slow down to while they find no new peer
    diagnostics_period: 1.0    # wall s between /diagnostics reports
    torch_threads: 1
    # sensing_range_m defaults to the scenario's sensing range
