# configs/vision_strike.yaml broken on purpose (tests/scenarios test_scenario_verdicts): vision is
# told the box's tags are 0.08 m (they are 0.09375 m between the outer border corners), so every
# estimate lands too close to the camera by ~15 %. The vision error against SIM_TRUTH must FAIL
# with its measured value and tools/launch must exit 3.
include: ../../../configs/vision_strike.yaml
vision:
  objects:
    - name: box
      family: tag36h11
      size: 0.08
      face_distance: 0.06
      tags:
        - {id: 0, face: "+x", x_axis: "-z"}
        - {id: 1, face: "-x", x_axis: "+z"}
        - {id: 2, face: "+y", x_axis: "+x"}
        - {id: 3, face: "-y", x_axis: "+x"}
        - {id: 4, face: "+z", x_axis: "+x"}
        - {id: 5, face: "-z", x_axis: "-x"}
