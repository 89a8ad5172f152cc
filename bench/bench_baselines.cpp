// bench/bench_baselines.cpp — horizon's tick against what a user would reach for.
//
// Both sides see the same synthetic rotating horizon (tests/support/
// synthetic_horizon.hpp, ~1 event per pixel crossing, 240 × 180), the same
// window (N = 80 newest, ≤ 3 ms) and the same bins (5 px × 5°, ≥ 40 votes):
//  * BM_HorizonTickSameStream — horizon's incremental estimator (paper mode);
//  * BM_OpenCvHoughLinesTick — the window drawn into a 240 × 180 8-bit image
//    and cv::HoughLines on it every tick (OpenCV from Debian; built only when
//    found). Image clearing + drawing + HoughLines are all timed, as a user's
//    loop would pay them, written as a careful user would: a fixed ring for
//    the window, the image and output reused, only the previously drawn
//    pixels cleared. Arg bin_px_deg 5 is the like-for-like comparison
//    (5 px × 5°, threshold 40: OpenCV's accumulator is then 38 × 170 bins, so
//    most of its time is the per-call set-up and the 43 200-pixel image scan);
//    bin 1 (1 px × 1°, OpenCV's usual setting, 182 × 843 bins) shows what a
//    user's default costs. The points per tick are counted (points_per_tick).
//  * BM_OpenCvHoughLinesPointSetTick — the other OpenCV route: the points
//    straight into cv::HoughLinesPointSet (no image), same bins and threshold.
// Each reports the mean |angle error| (mod 180°) of its raw line measurement
// so the comparison is at equal accuracy, and the fraction of ticks with a line.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "horizon/estimate/horizon_estimator.hpp"
#include "spin_stream.hpp"

#ifdef HORIZON_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include "horizon/units.hpp"
#endif

namespace {

using namespace horizon;
using bench::SpinStream;

/// The stream every side of the comparison sees (scene seed 7).
const SpinStream& stream(int rate_dps) { return bench::spin_stream(rate_dps, 7); }

/// |a − b| for line angles modulo 180° [deg].
double line_err_deg(double a_rad, double b_rad) {
  double d = std::fmod(a_rad - b_rad, 3.14159265358979323846);
  if (d > 3.14159265358979323846 / 2) d -= 3.14159265358979323846;
  if (d < -3.14159265358979323846 / 2) d += 3.14159265358979323846;
  return std::abs(d) / horizon::units::kRadPerDeg;
}

/// How a method's raw line measurements score against the stream's truth, tick by tick.
struct LineScore {
  double err_sum = 0.0;
  std::int64_t lines = 0, ticks = 0;
  /// One tick: a line at β = beta_rad (measured) or none.
  void tick(bool measured, double beta_rad, double true_beta_rad) {
    if (measured) {
      err_sum += line_err_deg(beta_rad, true_beta_rad);
      ++lines;
    }
    ++ticks;
  }
  void report(benchmark::State& state) const {
    state.counters["mean_abs_err_deg"] = lines ? err_sum / static_cast<double>(lines) : -1.0;
    state.counters["line_fraction"] = static_cast<double>(lines) / static_cast<double>(ticks);
  }
};

void BM_HorizonTickSameStream(benchmark::State& state) {
  const SpinStream& s = stream(static_cast<int>(state.range(0)));
  estimate::EstimatorConfig cfg;  // paper mode: N 80, 3 ms, 5 px × 5°, 40 votes
  estimate::HorizonEstimator est(cfg);
  std::size_t k = 1;
  LineScore score;
  for (auto _ : state) {
    bench::wrap_tick(state, s, k, [&] { est.reset(); });
    events::EventPacket p;
    p.events = std::span<const events::Event>(s.events.data() + s.tick_end[k - 1], s.tick_end[k] - s.tick_end[k - 1]);
    est.on_packet(p);
    const estimate::Estimate e = est.on_tick(static_cast<std::int64_t>(k) * 1000);
    benchmark::DoNotOptimize(e);
    score.tick(e.meas_valid, -e.meas_angle_rad, s.beta_at(k));  // roll = −β
    ++k;
  }
  score.report(state);
}
BENCHMARK(BM_HorizonTickSameStream)->Arg(360)->Arg(1600)->ArgName("rate_dps");

#ifdef HORIZON_HAVE_OPENCV
/// The N = 80 newest events within 3 ms, as a careful user keeps them: a
/// fixed ring (no allocation), fed per tick, aged at the tick.
class RingWindow {
 public:
  void push(const events::Event& e) noexcept {
    if (size_ == kN) {
      head_ = (head_ + 1) % kN;
      --size_;
    }
    ev_[(head_ + size_) % kN] = e;
    ++size_;
  }
  void evict_older_than(std::int64_t t_us) noexcept {
    while (size_ > 0 && ev_[head_].t_us < t_us) {
      head_ = (head_ + 1) % kN;
      --size_;
    }
  }
  void clear() noexcept { head_ = size_ = 0; }
  template <class F>
  void for_each(F&& f) const noexcept {
    for (std::size_t i = 0; i < size_; ++i) f(ev_[(head_ + i) % kN]);
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }

 private:
  static constexpr std::size_t kN = 80;
  events::Event ev_[kN];
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

/// Feeds tick k's events into the window and ages it to 3 ms before the tick;
/// past the stream's end the window restarts at tick 1, outside the timing.
void feed_tick(benchmark::State& state, const SpinStream& s, RingWindow& window, std::size_t& k) {
  bench::wrap_tick(state, s, k, [&] { window.clear(); });
  const std::int64_t t_us = static_cast<std::int64_t>(k) * 1000;
  for (std::size_t i = s.tick_end[k - 1]; i < s.tick_end[k]; ++i) window.push(s.events[i]);
  window.evict_older_than(t_us - 3000);
}

void BM_OpenCvHoughLinesTick(benchmark::State& state) {
  const SpinStream& s = stream(static_cast<int>(state.range(0)));
  const double bin = static_cast<double>(state.range(1));
  const int w = 240, h = 180;
  // Reused across ticks: the image, the output vector, the drawn pixels (only
  // those are cleared before the next tick, not all 43 200).
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(0));
  std::vector<cv::Vec2f> lines_out;
  lines_out.reserve(64);
  RingWindow window;
  std::vector<std::pair<int, int>> drawn;
  drawn.reserve(80);
  std::size_t k = 1;
  LineScore score;
  double points = 0;
  for (auto _ : state) {
    feed_tick(state, s, window, k);
    for (const auto& [y, x] : drawn) img.at<std::uint8_t>(y, x) = 0;
    drawn.clear();
    window.for_each([&](const events::Event& e) {
      img.at<std::uint8_t>(e.y, e.x) = 255;
      drawn.emplace_back(e.y, e.x);
    });
    points += static_cast<double>(window.size());
    cv::HoughLines(img, lines_out, bin, bin * horizon::units::kRadPerDeg, 40);
    benchmark::DoNotOptimize(lines_out.data());
    // OpenCV's θ is the normal angle in image coordinates (y down); the line
    // direction in the (u right, v up) frame is β = 90° − θ.
    const bool found = !lines_out.empty();
    score.tick(found, found ? 90.0 * horizon::units::kRadPerDeg - static_cast<double>(lines_out[0][1]) : 0.0,
               s.beta_at(k));
    ++k;
  }
  score.report(state);
  state.counters["points_per_tick"] = points / static_cast<double>(score.ticks);
}
BENCHMARK(BM_OpenCvHoughLinesTick)
    ->ArgNames({"rate_dps", "bin_px_deg"})
    ->Args({360, 5})
    ->Args({1600, 5})
    ->Args({360, 1});

/// The other OpenCV route: the window's points straight into
/// cv::HoughLinesPointSet (no image, no 43 200-pixel scan), same bins
/// (ρ over ±300 px in steps of 5 px, θ over [0°, 180°) in 5° steps), same
/// threshold, only the strongest line. Informative; the baseline (2)
/// is the image + HoughLines above.
void BM_OpenCvHoughLinesPointSetTick(benchmark::State& state) {
  const SpinStream& s = stream(static_cast<int>(state.range(0)));
  RingWindow window;
  cv::Mat pts(80, 1, CV_32FC2);
  cv::Mat lines_out;
  std::size_t k = 1;
  LineScore score;
  for (auto _ : state) {
    feed_tick(state, s, window, k);
    int np = 0;
    window.for_each([&](const events::Event& e) {
      pts.at<cv::Vec2f>(np++) = cv::Vec2f(static_cast<float>(e.x), static_cast<float>(e.y));
    });
    if (np > 0) {
      cv::HoughLinesPointSet(pts.rowRange(0, np), lines_out, 1, 40, -300.0, 300.0, 5.0, 0.0,
                             180.0 * horizon::units::kRadPerDeg, 5.0 * horizon::units::kRadPerDeg);
    } else {
      lines_out.release();
    }
    benchmark::DoNotOptimize(lines_out.data);
    const bool found = !lines_out.empty();
    score.tick(found, found ? 90.0 * horizon::units::kRadPerDeg - lines_out.at<cv::Vec3d>(0)[2] : 0.0, s.beta_at(k));
    ++k;
  }
  score.report(state);
}
BENCHMARK(BM_OpenCvHoughLinesPointSetTick)->Arg(360)->Arg(1600)->ArgName("rate_dps");
#endif

}  // namespace

BENCHMARK_MAIN();
