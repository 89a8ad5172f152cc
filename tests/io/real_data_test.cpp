// Every recording in ../shared/data must decode to exactly the counts, time spans and address
// ranges its README lists.
#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <filesystem>
#include <string>

#include "horizon/io/event_reader.hpp"
#include "horizon/io/summary.hpp"

namespace {

namespace fs = std::filesystem;
using horizon::io::Format;

struct Expected {
  const char* path;
  Format format;
  std::uint64_t on, off;
  std::int64_t duration_us;  // -1: not checked (no events)
  std::uint64_t imu;
  int width, height;
};

// From ../shared/data/README.md ("Files" table); durations in µs.
const Expected kFiles[] = {
    {"davis240c/IMU_translBoxes.aedat", Format::kAedat2, 82944, 79827, 2072651, 4833, 240, 180},
    {"davis240c/header_only_240.aedat", Format::kAedat2, 0, 0, -1, 0, 240, 180},
    {"synthetic/RotatingBar.aedat", Format::kAedat2, 45000, 0, 89900000, 0, 240, 180},
    {"davis346-wheel/dvSave-2024_11_26_11_34_19.aedat4crop_100x100.aedat4", Format::kAedat4, 75545, 61632, 3445661, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_34_31.aedat4crop_100x100.aedat4", Format::kAedat4, 81928, 71608, 1859709, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_34_58.aedat4crop_100x100.aedat4", Format::kAedat4, 83405, 81913, 1828915, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_35_12.aedat4crop_100x100.aedat4", Format::kAedat4, 65225, 53427, 1825558, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_35_19.aedat4crop_100x100.aedat4", Format::kAedat4, 95957, 97515, 1719341, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_35_33.aedat4crop_100x100.aedat4", Format::kAedat4, 70807, 54701, 1638276, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_35_50.aedat4crop_100x100.aedat4", Format::kAedat4, 60023, 41097, 1747766, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_35_57.aedat4crop_100x100.aedat4", Format::kAedat4, 51995, 55232, 1588746, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_36_31.aedat4crop_100x100.aedat4", Format::kAedat4, 99937, 61051, 1635539, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_36_46.aedat4crop_100x100.aedat4", Format::kAedat4, 79130, 64279, 1559033, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_36_53.aedat4crop_100x100.aedat4", Format::kAedat4, 74397, 71813, 1458560, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_37_03.aedat4crop_100x100.aedat4", Format::kAedat4, 90630, 54528, 1718081, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_37_32.aedat4crop_100x100.aedat4", Format::kAedat4, 66266, 79462, 1762755, 0,
     346, 260},
    {"davis346-wheel/dvSave-2024_11_26_11_37_40.aedat4crop_100x100.aedat4", Format::kAedat4, 95840, 76803, 1569226, 0,
     346, 260},
    {"ecd-text/boxes_rotation/events.txt", Format::kEcdText, 12823, 17177, 5534, 0, 240, 180},
    {"ecd-text/boxes_translation/events.txt", Format::kEcdText, 13456, 16544, 11349, 0, 240, 180},
    {"ecd-text/dynamic_rotation/events.txt", Format::kEcdText, 12479, 17521, 19256, 0, 240, 180},
    {"ecd-text/dynamic_translation/events.txt", Format::kEcdText, 12206, 17794, 39338, 0, 240, 180},
    {"ecd-text/poster_rotation/events.txt", Format::kEcdText, 12537, 17463, 5322, 0, 240, 180},
    {"ecd-text/poster_translation/events.txt", Format::kEcdText, 13502, 16498, 10878, 0, 240, 180},
    {"ecd-text/shapes_rotation/events.txt", Format::kEcdText, 12603, 17397, 106004, 0, 240, 180},
    {"ecd-text/shapes_translation/events.txt", Format::kEcdText, 13107, 16893, 46054, 0, 240, 180},
    {"dvxplorer/sample.aedat4", Format::kAedat4, 55023, 56931, 589917, 475, 320, 240},
    {"dvs128/DVS128-2017-03-21-short.aedat", Format::kAedat2, 74991, 55123, 6181499, 0, 128, 128},
    {"dvs128/DVS128-2017-03-21T16-00-20-0700-0.aedat", Format::kAedat2, 196611, 173428, 23503035, 0, 128, 128},
    {"prophesee/evt2_sample.raw", Format::kEvt2, 367855, 171626, 50000, 0, 640, 480},
    {"prophesee/evt2_sample_old.raw", Format::kEvt2, 185861, 335391, 95871, 0, 640, 480},
    {"prophesee/evt3_sample.raw", Format::kEvt3, 115532, 104064, 8801, 0, 1280, 720},
    {"ros2-bag/libcaer_rollover_0.db3", Format::kRosBag2, 181908, 152423, 1999986, 0, 640, 480},
};

class RealData : public ::testing::TestWithParam<Expected> {};

TEST_P(RealData, decodes_exact_readme_counts) {
  const auto& e = GetParam();
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / e.path;
  if (!fs::exists(p)) GTEST_SKIP() << "absent: " << p;
  EXPECT_EQ(horizon::io::detect_format(p), e.format);
  auto reader = horizon::io::open_reader(p);
  const auto s = horizon::io::summarize(*reader);
  EXPECT_EQ(s.on_events, e.on) << p;
  EXPECT_EQ(s.off_events, e.off) << p;
  EXPECT_EQ(s.events, e.on + e.off);
  if (e.duration_us >= 0) {
    EXPECT_EQ(s.duration_us(), e.duration_us) << p;
  }
  EXPECT_EQ(s.imu_samples, e.imu) << p;
  EXPECT_EQ(reader->info().geometry.width, e.width);
  EXPECT_EQ(reader->info().geometry.height, e.height);
  EXPECT_EQ(reader->info().format, e.format);
  EXPECT_EQ(reader->violations().count("non_monotonic_time"), 0u) << p;
}

// A test name from a recording's path: its first 60 characters with every one that is not a
// letter or digit as '_', and the case's index.
template <class P>
std::string name_of(const ::testing::TestParamInfo<P>& i) {
  std::string n = i.param.path;
  for (auto& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return n.substr(0, 60) + "_" + std::to_string(i.index);
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealData, ::testing::ValuesIn(kFiles), name_of<Expected>);

// From ../shared/data/README.md ("Measured details"): first and last polarity-event time [µs]
// and the x and y ranges (ECD times rounded to the nearest µs, as the reader does).
struct Span {
  const char* path;
  std::int64_t first_us, last_us;
  int x_min, x_max, y_min, y_max;
};
const Span kSpans[] = {
    {"davis240c/IMU_translBoxes.aedat", 294976755, 297049406, 0, 239, 0, 179},
    // The README gives RotatingBar's address fields (X 70–170, Y 39–139); top-left origin: 239 − X, 179 − Y.
    {"synthetic/RotatingBar.aedat", 100000, 90000000, 239 - 170, 239 - 70, 179 - 139, 179 - 39},
    {"davis346-wheel/dvSave-2024_11_26_11_34_19.aedat4crop_100x100.aedat4", 1732617259261877, 1732617262707538, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_34_31.aedat4crop_100x100.aedat4", 1732617271600561, 1732617273460270, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_34_58.aedat4crop_100x100.aedat4", 1732617298091538, 1732617299920453, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_35_12.aedat4crop_100x100.aedat4", 1732617312441790, 1732617314267348, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_35_19.aedat4crop_100x100.aedat4", 1732617318910931, 1732617320630272, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_35_33.aedat4crop_100x100.aedat4", 1732617333410751, 1732617335049027, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_35_50.aedat4crop_100x100.aedat4", 1732617350010714, 1732617351758480, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_35_57.aedat4crop_100x100.aedat4", 1732617357371643, 1732617358960389, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_36_31.aedat4crop_100x100.aedat4", 1732617391580483, 1732617393216022, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_36_46.aedat4crop_100x100.aedat4", 1732617406591294, 1732617408150327, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_36_53.aedat4crop_100x100.aedat4", 1732617413181808, 1732617414640368, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_37_03.aedat4crop_100x100.aedat4", 1732617422980581, 1732617424698662, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_37_32.aedat4crop_100x100.aedat4", 1732617452657653, 1732617454420408, 123,
     222, 80, 179},
    {"davis346-wheel/dvSave-2024_11_26_11_37_40.aedat4crop_100x100.aedat4", 1732617459971151, 1732617461540377, 123,
     222, 80, 179},
    {"ecd-text/boxes_rotation/events.txt", 49006624, 49012158, 0, 239, 0, 179},
    {"ecd-text/boxes_translation/events.txt", 18579911, 18591260, 0, 239, 0, 179},
    {"ecd-text/dynamic_rotation/events.txt", 17276289, 17295545, 0, 239, 0, 179},
    {"ecd-text/dynamic_translation/events.txt", 32886658, 32925996, 0, 239, 0, 179},
    {"ecd-text/poster_rotation/events.txt", 51197687, 51203009, 0, 239, 0, 179},
    {"ecd-text/poster_translation/events.txt", 49303025, 49313903, 4, 239, 21, 179},
    {"ecd-text/shapes_rotation/events.txt", 43499029, 43605033, 0, 239, 0, 179},
    {"ecd-text/shapes_translation/events.txt", 51980787, 52026841, 0, 239, 0, 179},
    {"dvxplorer/sample.aedat4", 1605537493718345, 1605537494308262, 0, 319, 0, 239},
    {"dvs128/DVS128-2017-03-21-short.aedat", 113476330, 119657829, 0, 127, 0, 127},
    {"dvs128/DVS128-2017-03-21T16-00-20-0700-0.aedat", 85229871, 108732906, 0, 127, 0, 127},
    {"prophesee/evt2_sample.raw", 1317888, 1367888, 60, 599, 18, 475},
    {"prophesee/evt2_sample_old.raw", 913716224, 913812095, 0, 639, 0, 479},
    {"prophesee/evt3_sample.raw", 11718656, 11727457, 0, 1279, 0, 719},
    {"ros2-bag/libcaer_rollover_0.db3", 1702309120762236, 1702309122762222, 0, 639, 0, 479},
};

class RealDataSpan : public ::testing::TestWithParam<Span> {};

TEST_P(RealDataSpan, first_last_time_and_address_ranges_match_the_readme) {
  const auto& e = GetParam();
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / e.path;
  if (!fs::exists(p)) GTEST_SKIP() << "absent: " << p;
  auto r = horizon::io::open_reader(p);
  horizon::io::Batch b;
  std::int64_t first = 0, last = 0;
  int x0 = INT32_MAX, x1 = INT32_MIN, y0 = INT32_MAX, y1 = INT32_MIN;
  bool any = false;
  horizon::io::ReadStatus st;
  while ((st = r->next(b)) == horizon::io::ReadStatus::kOk)
    for (const auto& ev : b.events) {
      if (!any) first = ev.t_us;
      any = true;
      last = ev.t_us;
      x0 = std::min<int>(x0, ev.x), x1 = std::max<int>(x1, ev.x);
      y0 = std::min<int>(y0, ev.y), y1 = std::max<int>(y1, ev.y);
    }
  EXPECT_EQ(st, horizon::io::ReadStatus::kEnd) << p;
  ASSERT_TRUE(any) << p;
  EXPECT_EQ(first, e.first_us) << p;
  EXPECT_EQ(last, e.last_us) << p;
  EXPECT_EQ(x0, e.x_min) << p;
  EXPECT_EQ(x1, e.x_max) << p;
  EXPECT_EQ(y0, e.y_min) << p;
  EXPECT_EQ(y1, e.y_max) << p;
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealDataSpan, ::testing::ValuesIn(kSpans), name_of<Span>);

TEST(RealData, davis240_first_last_times_and_imu_tail) {
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / "davis240c/IMU_translBoxes.aedat";
  if (!fs::exists(p)) GTEST_SKIP();
  auto r = horizon::io::open_reader(p);
  const auto s = horizon::io::summarize(*r);
  EXPECT_EQ(s.first_t_us, 294976755);
  EXPECT_EQ(s.last_t_us, 297049406);
  EXPECT_EQ(r->violations().at("imu_incomplete"), 1u);  // the 6-word sample at the end
  EXPECT_EQ(r->info().camera, "DAVIS240C");
  EXPECT_EQ(r->info().attributes.at("header_bytes"), "175268");
}

TEST(RealData, header_only_file_reports_the_trailing_partial_record) {
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / "davis240c/header_only_240.aedat";
  if (!fs::exists(p)) GTEST_SKIP();
  auto r = horizon::io::open_reader(p);
  const auto s = horizon::io::summarize(*r);
  EXPECT_EQ(s.events, 0u);
  EXPECT_EQ(r->info().attributes.at("header_lines"), "3487");
  EXPECT_EQ(r->info().attributes.at("header_bytes"), "303869");
  ASSERT_EQ(r->errors().size(), 1u);
  EXPECT_EQ(r->errors()[0].offset, 303869u + 24u);
  EXPECT_NE(r->errors()[0].message().find("header_only_240.aedat"), std::string::npos);
}

TEST(RealData, ros2_bag_matches_upstream_checksums) {
  const fs::path p = fs::path(HORIZON_SHARED_DATA_DIR) / "ros2-bag/libcaer_rollover_0.db3";
  if (!fs::exists(p)) GTEST_SKIP();
  auto r = horizon::io::open_reader(p.parent_path());  // the bag folder works too
  horizon::io::Batch b;
  std::uint64_t sx = 0, sy = 0, sp = 0, st = 0;
  while (r->next(b) == horizon::io::ReadStatus::kOk)
    for (const auto& e : b.events) {
      sx += static_cast<std::uint64_t>(e.x);
      sy += static_cast<std::uint64_t>(e.y);
      sp += e.polarity;
      st += static_cast<std::uint64_t>(e.t_us) * 1000u;
    }
  EXPECT_EQ(sx, 111651612u);
  EXPECT_EQ(sy, 82801007u);
  EXPECT_EQ(sp, 181908u);
  // Events carry whole µs (floor of the ns time), time_base has sub-µs parts:
  // the upstream ns checksum is reproduced to within 1 µs per event.
  const std::uint64_t upstream = 15762826572202229126ull;
  EXPECT_LE(upstream - st, 1000u * 334331u);
  EXPECT_GT(upstream - st, 0u);
}

}  // namespace
