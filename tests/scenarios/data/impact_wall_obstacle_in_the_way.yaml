# configs/impact_wall.yaml broken on purpose (tests/scenarios test_scenario_verdicts): the
# obstacle sphere moved onto the approach line in front of the wall. Declared once in the scene,
# it moves for the simulator and the controller alike: the collision CBF stops the pad before
# the wall, no impact comes, approach times out and the sequence fails. The run must print FAIL
# with the measured values and tools/launch must exit 3.
include: ../../../configs/impact_wall.yaml
scene:
  objects:
    obstacle: {position: [0.60, 0.30, 0.40]}
