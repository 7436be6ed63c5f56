# configs/governor.yaml broken on purpose (tests/scenarios test_scenario_verdicts): the obstacle
# sphere moved onto the goal (planner.goal.position). Controller and planner keep the arm out of
# it, so the goal is never reached: the final panda_contact position FAILs with its measured
# distance and tools/launch must exit 3.
include: ../../../configs/governor.yaml
scene:
  objects:
    obstacle: {position: [0.62, -0.10, 0.40]}
