# Test scenario for tools/launch and jolt-procman (tests/procman): a stand-in simulator that
# heartbeats and ends the run after 0.8 s, a worker that depends on it, and the logger.
scenario:
  name: test_launch
  description: launch path test with stand-in processes
channels:
  HEARTBEAT: HEARTBEAT
processes:
  - name: logger
    command: ${JOLT_BUILD_DIR}/bin/jolt-logger
    args: [--config, '${CONFIG}', --output, '${RUN_DIR}/lcmlog']
    ready: {heartbeat: logger}
    ready_timeout_s: 5
    stop_signal: SIGINT
    stop_timeout_s: 3
    start_order: 0
  - name: sim
    command: ${JOLT_BUILD_DIR}/bin/jolt-procman-test-child
    args: [--heartbeat, sim, --print-lines, '2', --exit-after-ms, '800']
    ready: {heartbeat: sim}
    ready_timeout_s: 5
    start_order: 1
    ends_run: true
  - name: worker
    command: ${JOLT_BUILD_DIR}/bin/jolt-procman-test-child
    args: [--heartbeat, worker]
    depends: [sim]
    ready: {channel: HEARTBEAT}
    restart: {max: 2, backoff_initial_s: 0.2, backoff_max_s: 1}
    stop_timeout_s: 1
logger:
  max_file_mb: 64
sim:
  qd_max: [2.175, 2.175]
  tau_max: [87, 87]
