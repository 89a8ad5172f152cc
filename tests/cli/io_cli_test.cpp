// `horizon info|convert|replay` end to end (runs the built executable).
//
// The replay acceptance test derives a reference rotation from the events
// alone — the strongest straight line (fine Hough peak) of the events in 2 ms
// windows, unwrapped mod 180° — and checks that the estimator (a) has a valid
// measurement on most ticks while the wheel spins and (b) turns by the same
// angle over that interval (estimated roll α = −image angle,
// docs/conventions.md), in both estimator modes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_util.hpp"
#include "horizon/io/event_reader.hpp"

namespace {

namespace fs = std::filesystem;

using horizon::test::cli::slurp;
fs::path tmp(const std::string& name) { return horizon::test::cli::scratch_dir("io_cli") / name; }
int run(const std::string& args, const fs::path& out = {}) { return horizon::test::cli::horizon_to(args, out); }
nlohmann::json info_json(const fs::path& file) { return horizon::test::cli::info_json(file, tmp("info.json")); }

const fs::path kData(HORIZON_SHARED_DATA_DIR);

TEST(IoCli, info_reports_readme_counts) {
  const auto p = kData / "davis240c/IMU_translBoxes.aedat";
  if (!fs::exists(p)) GTEST_SKIP();
  const auto j = info_json(p);
  EXPECT_EQ(j["format"], "aedat2");
  EXPECT_EQ(j["camera"], "DAVIS240C");
  EXPECT_EQ(j["width"], 240);
  EXPECT_EQ(j["on_events"], 82944);
  EXPECT_EQ(j["off_events"], 79827);
  EXPECT_EQ(j["imu_samples"], 4833);
  EXPECT_EQ(j["first_t_us"], 294976755);
  EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 2.072651);
  EXPECT_GT(j["peak_events_per_ms"].get<int>(), 0);
}

TEST(IoCli, info_fault_exit_code_and_format_override) {
  const auto p = kData / "davis240c/header_only_240.aedat";
  if (!fs::exists(p)) GTEST_SKIP();
  EXPECT_EQ(run("info '" + p.string() + "'", tmp("o.txt")), 2);  // trailing partial record
  EXPECT_EQ(run("info --format nonsense '" + p.string() + "'", tmp("o.txt")), 1);
  // An AEDAT 2.0 file forced as AEDAT 4.0: its own header says otherwise, an input error.
  EXPECT_EQ(run("info --format aedat4 '" + p.string() + "'", tmp("o.txt")), 2);
}

TEST(IoCli, convert_to_aedat4_capture_and_text_preserve_counts) {
  const auto p = kData / "prophesee/evt3_sample.raw";
  if (!fs::exists(p)) GTEST_SKIP();
  for (const char* to : {"aedat4", "capture", "text"}) {
    const auto out = tmp(std::string("conv.") + to);
    ASSERT_EQ(run("convert '" + p.string() + "' '" + out.string() + "' --to " + to), 0) << to;
    if (std::string(to) == "capture") continue;  // checked below
    const auto j = info_json(out);
    EXPECT_EQ(j["on_events"], 115532) << to;
    EXPECT_EQ(j["off_events"], 104064) << to;
    EXPECT_DOUBLE_EQ(j["duration_s"].get<double>(), 0.008801) << to;
  }
  const auto j = info_json(tmp("conv.capture"));
  EXPECT_EQ(j["format"], "capture");
  EXPECT_EQ(j["on_events"], 115532);
  EXPECT_EQ(j["off_events"], 104064);
}

fs::path fresh_dir(const std::string& name) {
  const auto d = tmp(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Issue-14 row: `convert in.aedat in.aedat` destroyed the input. Every spelling of the input
// (itself, ./, a symlink, a hard link) is refused and the input stays byte-identical.
TEST(IoCli, convert_never_writes_over_its_input) {
  const auto src = kData / "dvs128/DVS128-2017-03-21-short.aedat";
  if (!fs::exists(src)) GTEST_SKIP();
  const auto d = fresh_dir("same_input");
  const auto in = d / "in.aedat";
  fs::copy_file(src, in);
  fs::create_symlink(in, d / "link.aedat");
  fs::create_hard_link(in, d / "hard.aedat");
  const std::string before = slurp(in);
  for (const std::string& out :
       {in.string(), (d / "." / "in.aedat").string(), (d / "link.aedat").string(), (d / "hard.aedat").string()}) {
    EXPECT_EQ(run("convert '" + in.string() + "' '" + out + "'"), 1) << out;
    EXPECT_EQ(run("convert --force '" + in.string() + "' '" + out + "'"), 1) << out;
  }
  EXPECT_TRUE(slurp(in) == before);
  for (const auto& e : fs::directory_iterator(d))  // no temporaries left behind
    EXPECT_EQ(e.path().filename().string().find(".horizon-tmp"), std::string::npos) << e.path();
}

// Issue-14 rows: convert dropped IMU samples silently and overwrote outputs silently.
TEST(IoCli, convert_keeps_imu_and_needs_force_to_replace) {
  const auto src = kData / "davis240c/IMU_translBoxes.aedat";
  if (!fs::exists(src)) GTEST_SKIP();
  const auto d = fresh_dir("keep_imu");
  const auto out = d / "y.aedat4";
  ASSERT_EQ(run("convert '" + src.string() + "' '" + out.string() + "'"), 0);
  auto j = info_json(out);
  EXPECT_EQ(j["format"], "aedat4");
  EXPECT_EQ(j["imu_samples"], 4833);
  EXPECT_EQ(j["on_events"], 82944);
  const std::string first = slurp(out);
  EXPECT_EQ(run("convert '" + src.string() + "' '" + out.string() + "'"), 1);  // exists: refused
  EXPECT_TRUE(slurp(out) == first);
  EXPECT_EQ(run("convert --force --codec zstd '" + src.string() + "' '" + out.string() + "'"), 0);
  EXPECT_FALSE(slurp(out) == first);
  EXPECT_EQ(info_json(out)["imu_samples"], 4833);
  // AEDAT 2.0 → AEDAT 2.0 keeps IMU samples too; text says what it dropped and keeps the events.
  const auto a2 = d / "y.aedat";
  ASSERT_EQ(run("convert '" + src.string() + "' '" + a2.string() + "'"), 0);
  j = info_json(a2);
  EXPECT_EQ(j["format"], "aedat2");
  EXPECT_EQ(j["imu_samples"], 4833);
  EXPECT_EQ(j["off_events"], 79827);
  const auto err = d / "err.txt";
  ASSERT_EQ(std::system(("'" + std::string(HORIZON_EXE) + "' convert '" + src.string() + "' '" +
                         (d / "y.txt").string() + "' 2> '" + err.string() + "'")
                            .c_str()),
            0);
  EXPECT_NE(slurp(err).find("dropped 4833 imu_samples"), std::string::npos) << slurp(err);
}

// Issue-14 row: X.aedat Y.aedat / Y.db3 / Y.h5 wrote AEDAT 4.0 under those names.
TEST(IoCli, convert_writes_the_format_the_extension_names_or_refuses) {
  const auto src = kData / "dvs128/DVS128-2017-03-21-short.aedat";
  if (!fs::exists(src)) GTEST_SKIP();
  const auto d = fresh_dir("by_extension");
  const std::pair<const char*, horizon::io::Format> cases[] = {
      {"y.aedat", horizon::io::Format::kAedat2}, {"y.aedat4", horizon::io::Format::kAedat4},
      {"y.txt", horizon::io::Format::kEcdText},  {"y.db3", horizon::io::Format::kRosBag2},
      {"y.mcap", horizon::io::Format::kMcap},    {"y.h5", horizon::io::Format::kHdf5}};
  for (const auto& [name, fmt] : cases) {
    const auto out = d / name;
    const int rc = run("convert '" + src.string() + "' '" + out.string() + "'");
    if (rc == 0) {
      EXPECT_EQ(horizon::io::detect_format(out), fmt) << name;
      const auto j = info_json(out);
      EXPECT_EQ(j["on_events"], 74991) << name;
      EXPECT_EQ(j["off_events"], 55123) << name;
    } else {
      EXPECT_EQ(rc, 1) << name;
      EXPECT_FALSE(fs::exists(out)) << name;
    }
  }
  EXPECT_EQ(run("convert '" + src.string() + "' '" + (d / "z.aedat").string() + "' --to aedat4"), 1);
  EXPECT_EQ(run("convert '" + src.string() + "' '" + (d / "z.bin").string() + "'"), 1);
  EXPECT_EQ(run("convert '" + src.string() + "' '" + (d / "z.bag").string() + "'"), 1);
  EXPECT_EQ(run("convert '" + src.string() + "' '" + (d / "z.bin").string() + "' --to aedat2"), 0);
  EXPECT_EQ(horizon::io::detect_format(d / "z.bin"), horizon::io::Format::kAedat2);
}

// Issue-14 rows: info on an AEDAT 2.0 file cut inside its header said 0 events, exit 0; a
// jAER file without "# AEChip:" (DVS128 addresses) was decoded as DAVIS.
TEST(IoCli, info_refuses_a_cut_header_and_infers_a_missing_chip_line) {
  const auto src = kData / "dvs128/DVS128-2017-03-21-short.aedat";
  if (!fs::exists(src)) GTEST_SKIP();
  const auto d = fresh_dir("aedat2_header");
  const std::string all = slurp(src);
  for (std::size_t cut : {std::size_t{40}, std::size_t{1000}, std::size_t{3000}}) {
    std::ofstream(d / "cut.aedat", std::ios::binary) << all.substr(0, cut);
    EXPECT_NE(run("info '" + (d / "cut.aedat").string() + "'"), 0) << cut;
  }
  // Drop the chip line: the layout is inferred and said so.
  std::string body;
  std::istringstream lines(all.substr(0, 3383));
  for (std::string l; std::getline(lines, l);)
    if (l.find("AEChip") == std::string::npos) body += l + "\n";
  body += all.substr(3383);
  std::ofstream(d / "nochip.aedat", std::ios::binary) << body;
  const auto j = info_json(d / "nochip.aedat");
  EXPECT_EQ(j["layout"], "dvs128");
  EXPECT_EQ(j["layout_inferred"], true);
  EXPECT_EQ(j["on_events"], 74991);
  EXPECT_EQ(j["off_events"], 55123);
  EXPECT_EQ(j["width"], 128);
  ASSERT_EQ(run("info '" + (d / "nochip.aedat").string() + "'", d / "o.txt"), 0);
  EXPECT_NE(slurp(d / "o.txt").find("dvs128 (inferred)"), std::string::npos);
}

// --start/--duration/--crop/--polarity against the same selection made from the reader directly.
TEST(IoCli, convert_cuts_time_crops_and_keeps_one_polarity) {
  const auto src = kData / "davis240c/IMU_translBoxes.aedat";
  if (!fs::exists(src)) GTEST_SKIP();
  const auto d = fresh_dir("cut");
  auto r = horizon::io::open_reader(src);
  horizon::io::Batch b;
  std::vector<horizon::events::Event> all;
  std::vector<std::int64_t> imu_t;
  while (r->next(b) == horizon::io::ReadStatus::kOk) {
    all.insert(all.end(), b.events.begin(), b.events.end());
    for (const auto& s : b.imu) imu_t.push_back(s.t_us);
  }
  const std::int64_t t0 = std::min(all.front().t_us, imu_t.front());
  const std::int64_t lo = t0 + 500'000, hi = lo + 700'000;
  std::uint64_t want = 0, want_imu = 0;
  for (const auto& e : all)
    if (e.t_us >= lo && e.t_us < hi && e.x >= 50 && e.x < 150 && e.y >= 20 && e.y < 100 && e.polarity == 1) ++want;
  for (auto t : imu_t) want_imu += (t >= lo && t < hi);
  const auto out = d / "cut.aedat4";
  ASSERT_EQ(run("convert '" + src.string() + "' '" + out.string() +
                "' --start 0.5 --duration 0.7 --crop 50,20,100,80 --polarity on"),
            0);
  const auto j = info_json(out);
  EXPECT_EQ(j["on_events"].get<std::uint64_t>(), want);
  EXPECT_EQ(j["off_events"], 0);
  EXPECT_EQ(j["imu_samples"].get<std::uint64_t>(), want_imu);
  EXPECT_GT(want, 1000u);
  for (const char* bad : {"--start nan", "--start -1", "--duration inf", "--crop 1,2,3", "--polarity up"})
    EXPECT_EQ(run("convert '" + src.string() + "' '" + (d / "bad.aedat4").string() + "' " + bad), 1) << bad;
}

// Several files and folders: one JSON line each, every stream with type, count and time span.
TEST(IoCli, info_lists_several_files_and_folders_as_json_lines) {
  const auto a = kData / "davis240c/IMU_translBoxes.aedat";
  const auto bag = kData / "ros2-bag";
  const auto dir = kData / "prophesee";
  if (!fs::exists(a) || !fs::exists(bag) || !fs::exists(dir)) GTEST_SKIP();
  const auto out = tmp("multi.jsonl");
  EXPECT_EQ(run("info --json - '" + a.string() + "' '" + bag.string() + "' '" + dir.string() + "'", out), 0);
  std::ifstream f(out);
  std::vector<nlohmann::json> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(nlohmann::json::parse(l));
  ASSERT_EQ(lines.size(), 5u);  // 1 + the bag + 3 RAW files
  EXPECT_EQ(lines[0]["imu_samples"], 4833);
  bool imu_stream = false;
  for (const auto& s : lines[0]["streams"])
    if (s["name"] == "imu") {
      imu_stream = true;
      EXPECT_EQ(s["count"], 4833);
    }
  EXPECT_TRUE(imu_stream);
  EXPECT_EQ(lines[1]["format"], "rosbag2");
  ASSERT_FALSE(lines[1]["streams"].empty());
  EXPECT_EQ(lines[1]["streams"][0]["encoding"], "libcaer");
  EXPECT_EQ(lines[1]["streams"][0]["count"], 334331);
  EXPECT_EQ(lines[2]["format"], "evt2");
  ASSERT_EQ(run("info '" + a.string() + "' '" + dir.string() + "'", tmp("multi.txt")), 0);
  const std::string table = slurp(tmp("multi.txt"));
  EXPECT_NE(table.find("span_s"), std::string::npos);
  EXPECT_NE(table.find("evt3_sample.raw"), std::string::npos);
}

struct RefPoint {
  double t_s, angle_deg, speed_dps;
};

// Bar angle from the events alone: for each 2 ms window (one every 5 ms), the peak of a fine
// Hough accumulator (1° × 2 px, every event of the window votes) gives the strongest straight
// line; its direction, in (u right, v up) about (cx, cy), is unwrapped modulo 180°. A Hough
// peak ignores the wheel rim arc and scattered events, which a principal axis does not (it
// gave a wrong reference on the "Tilt-Left" files, where the hub sits at the crop's edge and
// the rim crosses the view); the estimator under test uses 5° × 5 px bins over its N newest
// events, so this is an independent measurement, not the same computation.
std::vector<RefPoint> reference_rotation(const fs::path& p, double cx, double cy, std::int64_t& t0) {
  struct Ev {
    std::int64_t t;
    double u, v;
  };
  std::vector<Ev> ev;
  {
    auto r = horizon::io::open_reader(p);
    horizon::io::Batch b;
    while (r->next(b) == horizon::io::ReadStatus::kOk)
      for (const auto& e : b.events) ev.push_back({e.t_us, e.x - cx, cy - e.y});
  }
  std::vector<RefPoint> out;
  if (ev.empty()) return out;
  t0 = ev.front().t;
  constexpr int kTheta = 180, kRho = 120;  // ρ in 2 px bins over ±120 px
  constexpr std::int64_t kWin = 2000, kStep = 5000;
  std::vector<double> cs(kTheta), sn(kTheta);
  for (int k = 0; k < kTheta; ++k) {
    cs[k] = std::cos(k * M_PI / 180);
    sn[k] = std::sin(k * M_PI / 180);
  }
  std::vector<int> acc(kTheta * kRho);
  std::size_t lo = 0;
  double prev = 0, unw = 0;
  bool have = false;
  for (std::int64_t a = t0; a + kWin <= ev.back().t; a += kStep) {
    while (lo < ev.size() && ev[lo].t < a) ++lo;
    std::size_t hi = lo;
    while (hi < ev.size() && ev[hi].t < a + kWin) ++hi;
    if (hi - lo < 100) continue;  // wheel at rest: nothing to measure
    std::fill(acc.begin(), acc.end(), 0);
    for (std::size_t i = lo; i < hi; ++i)
      for (int k = 0; k < kTheta; ++k) {
        const int r = static_cast<int>(std::floor((ev[i].u * cs[k] + ev[i].v * sn[k]) / 2.0)) + kRho / 2;
        if (r >= 0 && r < kRho) ++acc[static_cast<std::size_t>(k * kRho + r)];
      }
    const auto best = std::max_element(acc.begin(), acc.end());
    if (*best < 20) continue;
    const double th = std::fmod(static_cast<double>((best - acc.begin()) / kRho) + 90.0, 180.0);  // line direction
    if (have) {
      double d = th - prev;
      while (d > 90) d -= 180;
      while (d < -90) d += 180;
      unw += d;
    } else {
      unw = th;
    }
    have = true;
    prev = th;
    out.push_back({static_cast<double>(a + kWin / 2 - t0) * 1e-6, unw, 0});
  }
  for (std::size_t i = 1; i + 1 < out.size(); ++i)
    out[i].speed_dps = (out[i + 1].angle_deg - out[i - 1].angle_deg) / (out[i + 1].t_s - out[i - 1].t_s);
  return out;
}

struct LogRow {
  double t_s, est_angle_deg, est_rate_dps;
  bool valid;
};

std::vector<LogRow> read_log(const fs::path& p, std::int64_t t0) {
  std::ifstream f(p);
  std::string line;
  std::getline(f, line);
  const std::string head = "t_us,est_angle_deg,est_rate_dps,meas_valid,votes,true_angle_deg,true_rate_dps";
  EXPECT_EQ(line.substr(0, head.size()), head);
  std::vector<LogRow> rows;
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string c[5];
    for (auto& x : c) std::getline(ss, x, ',');
    rows.push_back({static_cast<double>(std::stoll(c[0]) - t0) * 1e-6, std::stod(c[1]), std::stod(c[2]), c[3] == "1"});
  }
  return rows;
}

struct SpinResult {
  std::size_t ticks = 0;
  double valid_frac = 0, est_turn_deg = 0;
};

// Replays `p` in `mode` (checking the JSON summary) and returns its log rows.
std::vector<LogRow> replay_rows(const fs::path& p, const std::string& id, const std::string& mode, std::int64_t t0) {
  const auto log = tmp("wheel_" + id + "_" + mode + ".csv");
  const auto js = tmp("wheel_" + id + "_" + mode + ".json");
  EXPECT_EQ(
      run("replay '" + p.string() + "' --mode " + mode + " --log '" + log.string() + "' --json '" + js.string() + "'"),
      0);
  std::ifstream jf(js);
  const auto j = nlohmann::json::parse(jf);
  EXPECT_GT(j["events"].get<std::uint64_t>(), 100000u);
  EXPECT_GT(j["ticks"].get<std::uint64_t>(), 1000u);
  EXPECT_GT(j["events_per_s"].get<double>(), 0.0);
  // The loop's own throughput and the whole process's are reported apart; the loop is part of the process.
  EXPECT_EQ(j["loop_events_per_s"].get<double>(), j["events_per_s"].get<double>());
  EXPECT_LE(j["loop_wall_s"].get<double>(), j["process_wall_s"].get<double>());
  EXPECT_LE(j["loop_cpu_s"].get<double>(), j["process_cpu_s"].get<double>());
  EXPECT_GT(j["process_events_per_s"].get<double>(), 0.0);
  EXPECT_GT(j["peak_rss_kib"].get<std::int64_t>(), 0);
  return read_log(log, t0);
}

// Valid fraction and roll change of the estimate over [ta, tz] (seconds after t0).
SpinResult over(const std::vector<LogRow>& rows, double ta, double tz) {
  SpinResult s;
  std::size_t valid = 0;
  double est_a = NAN, est_z = NAN;
  for (const auto& r : rows) {
    if (r.t_s < ta || r.t_s > tz) continue;
    ++s.ticks;
    valid += r.valid;
    if (std::isnan(est_a)) est_a = r.est_angle_deg;
    est_z = r.est_angle_deg;
  }
  s.valid_frac = s.ticks ? static_cast<double>(valid) / static_cast<double>(s.ticks) : 0.0;
  s.est_turn_deg = est_z - est_a;
  return s;
}

class WheelReplay : public ::testing::TestWithParam<const char*> {};

TEST_P(WheelReplay, valid_while_spinning_and_rotation_matches_events) {
  const std::string id = GetParam();
  const auto p = kData / "davis346-wheel" / ("dvSave-2024_11_26_" + id + ".aedat4crop_100x100.aedat4");
  if (!fs::exists(p)) GTEST_SKIP();
  std::int64_t t0 = 0;
  const auto ref = reference_rotation(p, 172.5, 129.5, t0);
  ASSERT_GT(ref.size(), 20u);
  // Spinning interval: first to last reference window turning faster than 300 °/s.
  std::size_t a = ref.size(), z = 0;
  for (std::size_t i = 0; i < ref.size(); ++i)
    if (std::fabs(ref[i].speed_dps) > 300) {
      a = std::min(a, i);
      z = i;
    }
  ASSERT_LT(a, z);
  const double ta = ref[a].t_s, tz = ref[z].t_s;
  const double ref_turn = ref[z].angle_deg - ref[a].angle_deg;
  // The wheel turns 350–700° in every file; a reference that saw less is broken.
  EXPECT_GT(std::fabs(ref_turn), 300.0);

  const auto paper_rows = replay_rows(p, id, "paper", t0);
  const auto paper = over(paper_rows, ta, tz);
  const auto refined = over(replay_rows(p, id, "refined", t0), ta, tz);
  ASSERT_GT(paper.ticks, 50u);
  std::printf(
      "  %s: spin %.3f..%.3f s, reference turn %.1f deg; paper: valid %.1f %%, roll change %.1f deg; "
      "refined: valid %.1f %%, roll change %.1f deg\n",
      id.c_str(), ta, tz, ref_turn, 100 * paper.valid_frac, paper.est_turn_deg, 100 * refined.valid_frac,
      refined.est_turn_deg);
  // α = −β: the roll turns opposite to the image angle.
  // refined mode (gated, sub-bin) tracks every file: within 2 % + 5°, compared modulo 180°:
  // refined picks the 360° branch from which side of the line is dark (made for the horizon
  // disk); a bar through a hub looks alike on both sides, and the choice flips by 180° once in
  // several files (11_35_50 inside its spin interval), which is no tracking error.
  EXPECT_GT(refined.valid_frac, 0.95);
  const double refined_err = std::remainder(refined.est_turn_deg + ref_turn, 180.0);
  EXPECT_LT(std::fabs(refined_err), 0.02 * std::fabs(ref_turn) + 5.0) << "refined turn " << refined.est_turn_deg;
  // paper mode: within 10 % + 10°, except 11_35_19 (Close-Front, the fastest sustained spin,
  // ~2400–3300 °/s over 0.45–0.60 s): there the N = 80 / 40-vote rule accepts a line on only
  // 9 % of ticks and one gap lasts 58 ms (≈150° of bar motion), beyond the ±90° the line's
  // 180° ambiguity allows, so the Kalman prediction re-locks on the wrong branch and the paper
  // estimate turns the wrong way (docs/recordings.md, "DAVIS346 wheel"). What stays checkable
  // there: the paper estimate is measured before the fast part and agrees at the start.
  if (id != "11_35_19") {
    EXPECT_GT(paper.valid_frac, 0.5);
    EXPECT_NEAR(paper.est_turn_deg, -ref_turn, 0.10 * std::fabs(ref_turn) + 10.0);
  } else {
    std::size_t b = a;
    while (b + 1 < ref.size() && ref[b].t_s < 0.45) ++b;  // spin start .. 0.45 s, before the gap
    const auto early = over(paper_rows, ta, ref[b].t_s);
    const double ref_early = ref[b].angle_deg - ref[a].angle_deg;
    EXPECT_GT(early.valid_frac, 0.8);
    EXPECT_NEAR(early.est_turn_deg, -ref_early, 0.10 * std::fabs(ref_early) + 10.0);
    std::printf("  %s: paper before 0.45 s: valid %.1f %%, roll change %.1f deg vs reference %.1f deg\n", id.c_str(),
                100 * early.valid_frac, early.est_turn_deg, ref_early);
  }
}

INSTANTIATE_TEST_SUITE_P(Davis346, WheelReplay,
                         ::testing::Values("11_34_19", "11_34_31", "11_34_58", "11_35_12", "11_35_19", "11_35_33",
                                           "11_35_50", "11_35_57", "11_36_31", "11_36_46", "11_36_53", "11_37_03",
                                           "11_37_32", "11_37_40"));

}  // namespace
