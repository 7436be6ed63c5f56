// DriveFrictionObserver (jolt/control/drive_friction_observer.h): the correction follows what
// the drives lose beyond the feed-forward, integrates the untransmitted torque of a sticking
// joint, stays 0 on masked joints and when off, is clamped, and ignores non-finite samples.
#include "jolt/control/drive_friction_observer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace jolt::control {
namespace {

constexpr double kDt = 1e-3;          // [s]
constexpr double kBandwidth = 200.0;  // [1/s]

DriveFrictionObserverConfig config(double bandwidth = kBandwidth, double max_correction = 1.0) {
  DriveFrictionObserverConfig c;
  c.bandwidth = bandwidth;
  c.max_correction = max_correction;
  return c;
}

TEST(DriveFrictionObserver, ASlidingJointsCorrectionConvergesToTheLossTheModelMissed) {
  DriveFrictionObserver observer(config(), {true, false}, kDt);
  const Eigen::Vector2d applied(2.0, 3.0), measured(1.7, 2.0), feedforward(0.1, 0.0);
  const double alpha = 1.0 - std::exp(-kBandwidth * kDt);
  ASSERT_TRUE(observer.update(applied, measured, feedforward));
  EXPECT_NEAR(observer.correction()[0], alpha * 0.2, 1e-12);  // first step of the low-pass
  for (int k = 0; k < 200; ++k) observer.update(applied, measured, feedforward);
  EXPECT_NEAR(observer.correction()[0], 0.2, 1e-9);  // loss 0.3, the model had 0.1
  EXPECT_EQ(observer.correction()[1], 0.0);          // a velocity-servoed joint: masked
}

// A sticking joint transmits nothing of what it is commanded (friction takes all of it): the
// correction integrates the torque the drive failed to transmit, each step alpha (tau_d - 0).
TEST(DriveFrictionObserver, AStickingJointsCorrectionIntegratesTheUntransmittedTorque) {
  DriveFrictionObserver observer(config(), {true}, kDt);
  const double alpha = 1.0 - std::exp(-kBandwidth * kDt);
  const double desired = 0.05;  // [Nm] what the law asks
  double previous = 0.0;
  for (int k = 0; k < 5; ++k) {
    const double applied = desired + observer.correction()[0];
    observer.update(Eigen::VectorXd::Constant(1, applied), Eigen::VectorXd::Zero(1),
                    Eigen::VectorXd::Zero(1));
    EXPECT_NEAR(observer.correction()[0] - previous, alpha * desired, 1e-12) << "step " << k;
    previous = observer.correction()[0];
  }
}

TEST(DriveFrictionObserver, TheCorrectionIsClampedToMaxCorrection) {
  DriveFrictionObserver observer(config(1e4, 0.3), {true}, kDt);
  for (int k = 0; k < 10; ++k) {
    observer.update(Eigen::VectorXd::Constant(1, 5.0), Eigen::VectorXd::Zero(1),
                    Eigen::VectorXd::Zero(1));
  }
  EXPECT_DOUBLE_EQ(observer.correction()[0], 0.3);
  observer.update(Eigen::VectorXd::Constant(1, -5.0), Eigen::VectorXd::Zero(1),
                  Eigen::VectorXd::Zero(1));
  EXPECT_GE(observer.correction()[0], -0.3);
}

TEST(DriveFrictionObserver, OffItCorrectsNothing) {
  DriveFrictionObserver observer(config(0.0), {true}, kDt);
  observer.update(Eigen::VectorXd::Constant(1, 5.0), Eigen::VectorXd::Zero(1),
                  Eigen::VectorXd::Zero(1));
  EXPECT_EQ(observer.correction()[0], 0.0);
}

TEST(DriveFrictionObserver, ANonFiniteSampleIsRefusedAndChangesNothing) {
  DriveFrictionObserver observer(config(), {true}, kDt);
  observer.update(Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Zero(1),
                  Eigen::VectorXd::Zero(1));
  const double before = observer.correction()[0];
  EXPECT_FALSE(
      observer.update(Eigen::VectorXd::Constant(1, std::numeric_limits<double>::quiet_NaN()),
                      Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)));
  EXPECT_EQ(observer.correction()[0], before);
  observer.reset();
  EXPECT_EQ(observer.correction()[0], 0.0);
}

TEST(DriveFrictionObserver, BadConfigAndSizesAreErrorsNamingTheValue) {
  EXPECT_THROW(DriveFrictionObserver(config(-1.0), {true}, kDt), std::invalid_argument);
  EXPECT_THROW(DriveFrictionObserver(config(kBandwidth, -1.0), {true}, kDt), std::invalid_argument);
  EXPECT_THROW(DriveFrictionObserver(config(), {true}, 0.0), std::invalid_argument);
  DriveFrictionObserver observer(config(), {true, true}, kDt);
  try {
    observer.update(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2));
    FAIL() << "a size mismatch was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("expected 2"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace jolt::control
