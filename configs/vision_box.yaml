# jolt-vision: the tagged box of the Panda scene seen by cam_front (docs/vision.md).
#   build/bin/jolt-vision --config configs/vision_box.yaml
lcm:
  url: ""            # empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0
channels: {}         # logical -> actual (CAMERA_<name>, OBJECT_POSE, HEARTBEAT)

vision:
  cameras: [cam_front]            # subscribes CAMERA_cam_front
  heartbeat_period_ms: 1000
  detector:
    families: [tag36h11]
    decimate: 1.0                 # quad_decimate (2.0: ~2x faster, coarser corners)
    threads: 1
    sharpening: 0.25              # decode_sharpening
    blur: 0.0                     # quad_sigma [px]
    refine_edges: true
    max_hamming: 1
    min_decision_margin: 20
    corner_subpix_window: 0       # OpenCV cornerSubPix half window [px], 0: off
    edge_offset_px: 0.0           # move tag edges outward [px] (detector bias compensation), 0: off
    edge_refinement: true         # re-fit border lines through mid-intensity crossings
  estimator:
    refine: true                  # solvePnP over all corners of all visible tags
    max_reprojection_error_px: 2.0
    ambiguity_factor: 1.5         # ties: rms <= factor * best + margin
    ambiguity_margin_px: 0.5
    consistency_window_s: 1.0
    max_view_angle_deg: 60        # more oblique tags are left out when others are seen
  objects:
    # 0.12 m cube: tag36h11 ids 0..5, 0.09375 m between the outer border corners, centred on
    # each face. x_axis: the object axis along the tag frame's x (apriltag frame: x right, y down
    # as the tag is read, z into the face), measured on the MuJoCo rendering (test_vision
    # FaceLayout).
    - name: box
      family: tag36h11
      size: 0.09375
      face_distance: 0.06
      tags:
        - {id: 0, face: "+x", x_axis: "-z"}   # tag top edge towards +y
        - {id: 1, face: "-x", x_axis: "+z"}   # top towards +y
        - {id: 2, face: "+y", x_axis: "+x"}   # top towards -z (upside down on the table)
        - {id: 3, face: "-y", x_axis: "+x"}   # top towards +z
        - {id: 4, face: "+z", x_axis: "+x"}   # top towards +y
        - {id: 5, face: "-z", x_axis: "-x"}   # top towards +y
