// tests/runtime/firmware_in_loop_test.cpp — closed loop with firmware/core as the FC.
#include <gtest/gtest.h>

#include <cmath>

#include "horizon/runtime/sim_loop.hpp"
#include "horizon/runtime/sim_scenario.hpp"

using namespace horizon;
using namespace horizon::runtime;

namespace {

SimSummary step(bool firmware) {
  SimLoopConfig c;
  ScenarioOptions o;
  o.scenario = Scenario::kStep;
  apply_scenario(o, c);
  c.feedback = SimFeedback::kEncoder;
  c.firmware_in_loop = firmware;
  SimLoop loop(c);
  return loop.run();
}

}  // namespace

TEST(FirmwareInLoop, step_to_90_deg_with_firmware_core_tracks_as_well_as_the_delay_model) {
  const SimSummary model = step(false);
  const SimSummary fw = step(true);
  ASSERT_GE(fw.settling_time_s, 0.0);
  EXPECT_LT(fw.settling_time_s, 1.0);
  EXPECT_LT(std::abs(fw.final_error_deg), 2.0);
  // Same plant, same controller: the firmware path (frame codec, arming, rate
  // limit, DShot quantisation) changes settling by well under 0.1 s.
  EXPECT_NEAR(fw.settling_time_s, model.settling_time_s, 0.1);
}
