# configs/hitting.yaml broken on purpose (tests/hitting test_hitting_experiment): the hitting
# DS's impact model believes the box weighs 2 kg (the scene's box is 0.5 kg). The DS asks for a
# faster hit (v_h grows with lambda_h + m: 1.075 instead of 0.884 m/s at 0.4 m) that the pad
# does not reach in its approach (0.696 m/s, 65%), and the momentum transfer with 2 kg predicts
# a slower box (0.573 m/s) than MuJoCo launches (0.677 m/s, 18% off). The experiment's verdicts
# must FAIL on the contact speed and the prediction with the measured values.
include: ../../../configs/hitting.yaml
controller:
  qp:
    tasks:
      hit: {object_mass: 2.0}
