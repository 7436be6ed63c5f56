# Compliance of the whole-body law in MuJoCo (issue 16 "Compliance", seed 003 section 2.2.3): the
# mobile YuMi holds its start posture while jolt-sim pushes its right hand 20 N down for 0.5 s
# (sim.disturbances), then pushes its base 20 N forward for 1 s. The joint impedance is designed
# per upper-body joint with M_d = its own inertia m_ii at the start, K = max(m_ii w^2, 5 Nm/rad)
# with w = 20 rad/s (the wrists' m_ii ~1e-3 kg m^2 would otherwise get K < 1 Nm/rad: the 20 N
# push would fold them ~0.5 rad), D = 2 zeta sqrt(K m_ii), zeta = 0.7; tau_ext measured by the
# momentum observer, the drives' friction compensated (joint_friction, friction_observer); the base
# holds its reference here (tests/scenario_wholebody runs the variants: tau_ext ignored, and the
# base yielding as a pure admittance). Everything else: configs/mobile_yumi_reach.yaml.
#   tools/launch configs/mobile_yumi_push.yaml [--lockstep|--realtime] [--headless]
include: mobile_yumi_reach.yaml

scenario:
  name: mobile_yumi_push
  description: Mobile YuMi whole-body impedance under a 20 N hand push and a 20 N base push

processes:
  - name: logger
    command: ${JOLT_BUILD_DIR}/bin/jolt-logger
    args: [--config, '${CONFIG}', --output, '${RUN_DIR}/lcmlog']
    ready: {heartbeat: logger}
    start_order: 0
    stop_timeout_s: 3
  - name: controller
    command: ${JOLT_BUILD_DIR}/bin/jolt-controller
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}']
    ready: {heartbeat: controller}
    realtime: {priority: 81, cpus: [1]}
    start_order: 1
    restart: {max: 2, backoff_initial_s: 0.5, backoff_max_s: 2}
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-sim
    args: [--config, '${CONFIG}', '--${JOLT_MODE:-lockstep}', --duration, '${JOLT_DURATION:-6}']
    ready: {heartbeat: sim}
    realtime: {priority: 80, cpus: [1]}
    start_order: 2
    ends_run: true

expect:
  phases: [steady]
  max_phase_timeouts: 0
  # Back where they were once the pushes are over.
  final_positions:
    - {frame: yumi_contact_r, target: [0.4965, -0.2856, 0.9523], max: 0.01}
    - {frame: yumi_contact_l, target: [0.4974, 0.2146, 0.9557], max: 0.01}
  bounds: {requested: 0, carried: 0, motion: 0}
  max_fallbacks: 0

sim:
  disturbances:
    - {body: yumi_contact_r, force: [0, 0, -20], torque: [0, 0, 0], point: [0, 0, 0],
       start: 1.0, duration: 0.5}
    - {body: base_link, force: [20, 0, 0], torque: [0, 0, 0], point: [0, 0, 0],
       start: 3.0, duration: 1.0}

controller:
  qp:
    # jolt-sim's drives (sim/models generator defaults: damping 0.2, frictionloss 0.1 on every
    # joint). The viscous part is fed forward as the seed's F_q qd_q (identified friction on a
    # real arm); the dry part is not: from the measured velocity (tanh(qd / v)) it is
    # anti-damping near rest and nothing while a joint sticks (measured: wrist damping ratio
    # 0.05-0.11 instead of 0.7). The torque sensors' friction observer below takes it.
    joint_friction: {viscous: 0.2, coulomb: 0.0}
  whole_body:
    impedance:
      inertia: [2.302, 0.1106, 0.4051, 0.1778, 0.1519, 0.001883, 0.002147, 0.000298,
                0.1402, 0.4062, 0.1769, 0.1396, 0.001553, 0.002147, 0.000298]
      stiffness: [920.8, 44.24, 162, 71.12, 60.76, 5, 5, 5,
                  56.08, 162.5, 70.76, 55.84, 5, 5, 5]
      damping: [64.46, 3.097, 11.34, 4.978, 4.253, 0.1358, 0.1451, 0.05404,
                3.926, 11.37, 4.953, 3.909, 0.1234, 0.1451, 0.05404]
      external_torque: measured
    admittance:
      inertia: [40, 40, 8]
      damping: [80, 80, 10]
      stiffness: [1000, 1000, 200]
    observer_gain: 1000
    base_external_from_observer: false
    # What the drives lose beyond the feed-forward, from tau_commanded - tau_measured
    # (jolt/control/drive_friction_observer.h): ~one-step (alpha = 0.86 per 1 ms cycle).
    friction_observer: {bandwidth: 2000, max_correction: 1.0}
    # u_comp with the base's measured acceleration, not the admittance's: the 2 Hz base servo
    # lags its command, and on the torso (yaw, on the base) M_qb times the difference is felt
    # as a load (measured: torso 14.7 rad/s / 0.80 under a sideways hand push vs 20 / 0.7).
    base_acceleration: measured
  sequence:
    - name: steady   # ("hold" names the joint_hold law's status in the report)
      until: {elapsed_s: 5.5}
