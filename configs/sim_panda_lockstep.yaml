# Lock-step sample (deterministic; what the tests use). See docs/sim.md.
#   build/bin/jolt-sim --config configs/sim_panda_lockstep.yaml [--lockstep|--realtime|--fast] [--duration S]
lcm:
  url: ""            # empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0
channels: {}         # logical -> actual channel names; missing entries keep the logical name
robot: panda         # configs/robots/panda.yaml: the drive bounds

sim:
  scene: panda_scene.xml          # relative: in $JOLT_ASSETS_DIR, else build/assets
  mode: lockstep                  # realtime | lockstep | fast
  timestep: 0.001                 # [s]
  duration: 0                     # [s] of sim time; 0: until SHUTDOWN / SIGINT
  initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]   # Panda "ready" pose [rad]
  # Hardware bounds flagged on SIM_TRUTH: qd_max, tau_max, tau_rate_max from the robot profile
  # (robot: above) unless given here; position bounds from the scene's joint range unless given
  # here as q_min / q_max.
  brake_damping: 1000             # [Nm s/rad] joint damping while no valid command
  command_timeout_ms: 5           # real time / fast: a command older than this is late
  lockstep_timeout_ms: 1000       # lock-step: wall time to wait for the answer, then brake
  lockstep_republish_ms: 100      # lock-step: re-publish the waiting state this often
  publish_truth: true
  heartbeat_period_ms: 1000
  impact: {min_normal_velocity: 0.01, velocity_tolerance: 0.001, max_duration: 0.1}
  cameras:
    - {name: cam_front, width: 640, height: 480, rate_hz: 10}
    - {name: cam_top, width: 640, height: 480, rate_hz: 10}
