// tests/runtime/config_test.cpp — TOML config: defaults, errors name the key, round trip.
#include <gtest/gtest.h>

#include <filesystem>

#include "horizon/runtime/config.hpp"

namespace horizon::runtime {
namespace {

std::string error_of(std::string_view text) {
  try {
    (void)parse_config(text, "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, empty_text_gives_simulated_defaults) {
  const auto c = parse_config("", "empty.toml");
  EXPECT_EQ(c.camera, CameraKind::kSim);
  EXPECT_EQ(c.motors, SinkKind::kSim);
  EXPECT_EQ(c.daemon.trigger, Trigger::kPacket);  // preset best
  EXPECT_DOUBLE_EQ(c.control.kp, 0.353);
  EXPECT_EQ(c.estimator.window_events, 80U);
  EXPECT_EQ(c.uart.baud, 921600U);
}

TEST(Config, reads_values_of_every_type) {
  const auto c = parse_config(R"(
[daemon]
trigger = "packet"
duration_s = 2
[camera.davis]
transfers = 16
[estimator]
mode = "refined"
theta_bin_deg = 2.5
[thrust_map]
rotor1 = [3.0, 1, 0.0]
[trace]
enabled = false
file = "x.json"
)",
                              "t.toml");
  EXPECT_EQ(c.daemon.trigger, Trigger::kPacket);
  EXPECT_DOUBLE_EQ(c.daemon.duration_s, 2.0);
  EXPECT_EQ(c.davis.transfers, 16);
  EXPECT_EQ(c.estimator.mode, estimate::Mode::kRefined);
  EXPECT_DOUBLE_EQ(c.estimator.theta_bin_deg, 2.5);
  EXPECT_DOUBLE_EQ(c.thrust_map[1].a, 3.0);
  EXPECT_FALSE(c.trace.enabled);
  EXPECT_EQ(c.trace.file, "x.json");
}

TEST(Config, control_step_keys_reach_the_control_step) {
  const auto c =
      parse_config("[control]\nfeedback = \"encoder\"\nencoder_rate_cutoff_hz = 20\nkalman_input = false\n", "t.toml");
  EXPECT_DOUBLE_EQ(c.control.encoder_rate_cutoff_hz, 20.0);
  EXPECT_FALSE(c.control.kalman_input);
  EXPECT_DOUBLE_EQ(parse_config("", "").control.encoder_rate_cutoff_hz, 50.0);
  const auto e = error_of("[control]\nencoder_rate_cutoff_hz = 0\n");
  EXPECT_NE(e.find("control.encoder_rate_cutoff_hz"), std::string::npos) << e;
  const auto back = parse_config(to_toml(c), "printed.toml");
  EXPECT_DOUBLE_EQ(back.control.encoder_rate_cutoff_hz, 20.0);
  EXPECT_FALSE(back.control.kalman_input);
}

TEST(Config, unknown_key_is_named) {
  const auto e = error_of("[camera.davis]\ntransferz = 3\n");
  EXPECT_NE(e.find("camera.davis.transferz"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("test.toml"), std::string::npos) << e;
}

TEST(Config, unknown_section_is_named) {
  const auto e = error_of("[cameraa]\nkind = \"sim\"\n");
  EXPECT_NE(e.find("'cameraa'"), std::string::npos) << e;
}

TEST(Config, out_of_range_value_is_named_with_range) {
  const auto e = error_of("[camera.davis]\ntransfers = 200\n");
  EXPECT_NE(e.find("camera.davis.transfers"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a whole number in [2, 128], got 200"), std::string::npos) << e;
  EXPECT_NE(e.find("test.toml:2: key"), std::string::npos) << e;  // the file and the line
  const auto n = error_of("[daemon]\n\ntick_hz = nan\n");
  EXPECT_NE(n.find("test.toml:3: key 'daemon.tick_hz': expected a finite number in [10, 10000], got nan"),
            std::string::npos)
      << n;
  EXPECT_NE(error_of("[thrust_map]\nrotor0 = [4, inf, 0]\n").find("three finite numbers"), std::string::npos);
}

TEST(Config, duplicate_key_and_directory_are_named_with_file_and_line) {
  const auto e = error_of("[daemon]\ntick_hz = 1000\ntick_hz = 500\n");
  EXPECT_NE(e.find("test.toml:3"), std::string::npos) << e;
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  try {
    (void)load_config(dir);
    FAIL();
  } catch (const ConfigError& x) {
    EXPECT_NE(std::string(x.what()).find(dir.string() + ": is a directory"), std::string::npos) << x.what();
  }
}

// The defaults are horizon's best setup; the paper's is one preset away; a file's
// keys refine the preset; the printed config names it and reads back as the same.
TEST(Config, presets_set_estimator_trigger_and_driver) {
  const auto best = parse_config("", "");
  EXPECT_EQ(best.preset, Preset::kBest);
  EXPECT_EQ(best.estimator.mode, estimate::Mode::kRefined);
  EXPECT_EQ(best.daemon.trigger, Trigger::kPacket);
  EXPECT_EQ(best.davis.early_packet_slices, 1);
  EXPECT_FALSE(best.rt.enabled);  // a simulation takes no SCHED_FIFO, locks no memory
  const DaemonConfig plain;       // the struct's defaults are the best preset's too
  EXPECT_EQ(plain.estimator.mode, estimate::Mode::kRefined);
  EXPECT_EQ(plain.daemon.trigger, Trigger::kPacket);
  const auto paper = parse_config("", "", Preset::kPaper);
  EXPECT_EQ(paper.estimator.mode, estimate::Mode::kPaper);
  EXPECT_EQ(paper.daemon.trigger, Trigger::kTick);
  EXPECT_EQ(paper.davis.early_packet_slices, 8);
  EXPECT_EQ(paper.davis.transfer_bytes, 8192);
  EXPECT_EQ(describe_preset(paper), "preset paper: paper estimator, tick trigger");
  const auto file = parse_config("preset = \"paper\"\n[daemon]\ntrigger = \"packet\"\n", "p.toml");
  EXPECT_EQ(file.preset, Preset::kPaper);
  EXPECT_EQ(file.estimator.mode, estimate::Mode::kPaper);
  EXPECT_EQ(file.daemon.trigger, Trigger::kPacket);  // the file's key wins over its preset
  EXPECT_EQ(parse_config("preset = \"paper\"\n", "p.toml", Preset::kBest).preset, Preset::kBest);
  EXPECT_NE(error_of("preset = \"fast\"\n").find("'fast' is not one of: best, paper"), std::string::npos);
  const auto back = parse_config(to_toml(paper), "printed.toml");
  EXPECT_EQ(back.preset, Preset::kPaper);
  EXPECT_EQ(to_toml(back).substr(to_toml(back).find('\n')), to_toml(paper).substr(to_toml(paper).find('\n')));
}

TEST(Config, wrong_type_is_named) {
  const auto e = error_of("[uart]\nbaud = \"fast\"\n");
  EXPECT_NE(e.find("uart.baud"), std::string::npos) << e;
  EXPECT_NE(e.find("integer"), std::string::npos) << e;
}

TEST(Config, bad_enum_lists_choices) {
  const auto e = error_of("[daemon]\ntrigger = \"sometimes\"\n");
  EXPECT_NE(e.find("daemon.trigger"), std::string::npos) << e;
  EXPECT_NE(e.find("tick, packet"), std::string::npos) << e;
}

TEST(Config, missing_replay_file_is_named) {
  const auto e = error_of(
      "[camera]\nkind = \"replay\"\n[camera.replay]\nfile = \"/nonexistent/x.aedat\"\n[motors]\nsink = "
      "\"none\"\n[encoder]\nkind = \"none\"\n");
  EXPECT_NE(e.find("camera.replay.file"), std::string::npos) << e;
  EXPECT_NE(e.find("/nonexistent/x.aedat"), std::string::npos) << e;
}

TEST(Config, sim_plant_without_sim_camera_is_refused) {
  const auto e = error_of("[camera]\nkind = \"davis\"\n[encoder]\nkind = \"none\"\n");
  EXPECT_NE(e.find("motors.sink"), std::string::npos) << e;
}

TEST(Config, syntax_error_gives_line) {
  const auto e = error_of("[daemon\n");
  EXPECT_NE(e.find("test.toml:1"), std::string::npos) << e;
}

TEST(Config, printed_config_parses_back_identically) {
  auto c = parse_config("[daemon]\ntrigger = \"packet\"\n[uart]\ndevice = \"/dev/pts/9\"\n", "a.toml");
  const std::string text = to_toml(c);
  const auto back = parse_config(text, "printed.toml");
  const std::string again = to_toml(back);
  EXPECT_EQ(again.substr(again.find('\n')), text.substr(text.find('\n')));
  EXPECT_EQ(back.uart.device, "/dev/pts/9");
}

TEST(Config, missing_file_is_named) {
  try {
    (void)load_config("/nonexistent/horizon.toml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/horizon.toml"), std::string::npos);
  }
}

}  // namespace
}  // namespace horizon::runtime
