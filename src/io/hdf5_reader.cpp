// src/io/hdf5_reader.cpp — HDF5 recordings through libhdf5: the reader.
//
// Read layouts (docs/recordings.md): one group (/events, or the root) holding four 1-D
// datasets x, y, t, p of equal length (also named xs, ys, ts, ps) — t integer [µs] or
// floating [s], p > 0 meaning ON, an optional /t_offset [µs] added to t (DSEC); and
// Prophesee's /CD/events compound {x, y, p, t}, refused with a clear message when it is
// ECF-compressed and the ECF filter is not available. Optional /imu {t, accel, gyro,
// temperature} and /triggers {t, channel, edge} groups, as horizon writes them. Reading is
// chunked (batch_events rows per dataset per call): constant memory. It runs in a helper
// process (make_hdf5_reader, at the end), which names its steps for the parent's errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string_view>

#include "hdf5_id.hpp"
#include "reader_process.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

constexpr H5Z_filter_t kEcfFilter = 36559;  // Prophesee's ECF codec

bool has_link(hid_t loc, const char* name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

/// The dataset `name` under loc (in group `where`, for the helper's step), none if absent.
Id open_dataset(hid_t loc, const char* name, const char* where) {
  char step[160];
  std::snprintf(step, sizeof step, "%s%s%s", where, *where ? "/" : "", name);
  helper_step("opening dataset", step);
  if (!has_link(loc, name)) return {};
  H5O_info_t oi{};
  if (H5Oget_info_by_name(loc, name, &oi, H5P_DEFAULT) < 0 || oi.type != H5O_TYPE_DATASET) return {};
  return Id(H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose);
}

// Bytes in one chunk of a chunked dataset (0 if it is not chunked).
std::uint64_t chunk_bytes(hid_t ds) {
  Id pl(H5Dget_create_plist(ds), H5Pclose);
  if (!pl || H5Pget_layout(pl) != H5D_CHUNKED) return 0;
  hsize_t dims[H5S_MAX_RANK] = {};
  const int rank = H5Pget_chunk(pl, H5S_MAX_RANK, dims);
  Id type(H5Dget_type(ds), H5Tclose);
  long double bytes = type ? static_cast<long double>(H5Tget_size(type)) : 0.0L;
  for (int i = 0; i < rank; ++i) bytes *= static_cast<long double>(dims[i]);
  return bytes > 1e18L ? UINT64_MAX : static_cast<std::uint64_t>(bytes);
}

// The largest chunk horizon reads. libhdf5 holds a whole chunk in memory to read any row of it,
// and fills one that was never written; tools write chunks of a few kB to a few MB.
constexpr std::uint64_t kMaxChunkBytes = 256ULL << 20;

// 1-D length (or rows of a 2-D dataset); -1 if not a simple 1-D/2-D dataspace.
std::int64_t rows(hid_t ds, int want_rank = 1, hsize_t want_cols = 0) {
  Id sp(H5Dget_space(ds), H5Sclose);
  if (!sp) return -1;
  const int rank = H5Sget_simple_extent_ndims(sp);
  if (rank != want_rank) return -1;
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  if (want_rank == 2 && dims[1] != want_cols) return -1;
  return static_cast<std::int64_t>(dims[0]);
}

bool uses_filter(hid_t ds, H5Z_filter_t f) {
  Id pl(H5Dget_create_plist(ds), H5Pclose);
  if (!pl) return false;
  const int n = H5Pget_nfilters(pl);
  for (int i = 0; i < n; ++i) {
    unsigned flags = 0;
    size_t nelem = 0;
    unsigned cd[8];
    char name[64];
    unsigned config = 0;
    if (H5Pget_filter2(pl, static_cast<unsigned>(i), &flags, &nelem, cd, sizeof name, name, &config) == f) return true;
  }
  return false;
}

// Reads rows [at, at + n) of a 1-D (or n×cols) dataset converted to `mem_type`.
bool read_rows(hid_t ds, hid_t mem_type, std::uint64_t at, std::size_t n, void* out, hsize_t cols = 0) {
  Id fs(H5Dget_space(ds), H5Sclose);
  if (!fs) return false;
  const hsize_t start[2] = {at, 0}, count[2] = {n, cols};
  if (H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr) < 0) return false;
  const hsize_t mdims[2] = {n, cols};
  Id ms(H5Screate_simple(cols ? 2 : 1, mdims, nullptr), H5Sclose);
  return ms && H5Dread(ds, mem_type, ms, fs, H5P_DEFAULT, out) >= 0;
}

std::optional<std::int64_t> int_attr(hid_t loc, const char* name) {
  if (H5Aexists(loc, name) <= 0) return std::nullopt;
  Id a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  if (!a) return std::nullopt;
  Id sp(H5Aget_space(a), H5Sclose);
  if (H5Sget_simple_extent_npoints(sp) != 1) return std::nullopt;
  Id t(H5Aget_type(a), H5Tclose);
  const auto cls = H5Tget_class(t);
  if (cls == H5T_INTEGER) {
    std::int64_t v = 0;
    if (H5Aread(a, H5T_NATIVE_INT64, &v) < 0) return std::nullopt;
    return v;
  }
  if (cls == H5T_FLOAT) {
    double v = 0;
    if (H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0 || !std::isfinite(v)) return std::nullopt;
    return static_cast<std::int64_t>(v);
  }
  return std::nullopt;
}

std::string string_attr(hid_t loc, const char* name) {
  if (H5Aexists(loc, name) <= 0) return {};
  Id a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  Id t(H5Aget_type(a), H5Tclose);
  if (!a || H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) > 0) return {};
  const auto n = H5Tget_size(t);
  if (n == 0 || n > 4096) return {};
  std::string s(n, '\0');
  Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt, n);
  if (H5Aread(a, mt, s.data()) < 0) return {};
  s.resize(std::strlen(s.c_str()));
  return s;
}

struct CdEvent {  // memory layout for Prophesee's compound
  std::uint16_t x, y;
  std::int16_t p;
  std::int64_t t;
};

class Hdf5Reader final : public ReaderBase {
 public:
  Hdf5Reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o)
      : ReaderBase(o, Format::kHdf5, src->name()), src_(std::move(src)) {
    quiet();
    open_file();
    find_layout();
  }

  ReadStatus next(Batch& out) override {
    out.clear();
    if (failed_) return ReadStatus::kError;
    const std::size_t n = static_cast<std::size_t>(
        std::min<std::uint64_t>(std::max<std::size_t>(1, options_.batch_events), total_ - pos_));
    if (n > 0 && !read_events(n, out)) return ReadStatus::kError;
    // IMU samples and triggers up to the batch's last event time (all that remain at the end).
    const std::int64_t until = pos_ < total_ && !out.events.empty() ? out.events.back().t_us : INT64_MAX;
    side(imu_, until, out);
    side(trig_, until, out);
    if (out.empty()) return failed_ ? ReadStatus::kError : ReadStatus::kEnd;
    return ReadStatus::kOk;
  }

 private:
  [[noreturn]] void header_error(const std::string& what) const { ReaderBase::header_error(0, what); }

  /// The dataset `name` under loc (none if absent), refused when its chunks are too large to read.
  Id dataset(hid_t loc, const char* name, const char* where = "") const {
    Id ds = open_dataset(loc, name, where);
    if (ds) {
      if (const std::uint64_t b = chunk_bytes(ds); b > kMaxChunkBytes) {
        char path[256] = {};
        if (H5Iget_name(ds, path, sizeof path) <= 0) std::snprintf(path, sizeof path, "%s", name);
        header_error("datasets whose chunks hold at most 256 MiB: " + std::string(path) + " has chunks of " +
                     std::to_string(b) + " bytes");
      }
    }
    return ds;
  }

  void open_file() {
    helper_step("opening the file");
    const auto path = src_->path();
    if (!path.empty()) {
      file_ = Id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    } else {
      image_.resize(src_->size());
      src_->read_at(0, image_);
      Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
      H5Pset_fapl_core(fapl, 1 << 20, 0);
      H5Pset_file_image(fapl, image_.data(), image_.size());
      file_ = Id(H5Fopen("horizon-memory-image", H5F_ACC_RDONLY, fapl), H5Fclose);
    }
    if (!file_) header_error("an HDF5 file libhdf5 can open");
  }

  void find_layout() {
    names();
    if (has_link(file_, "CD") && has_link(file_, "CD/events")) {
      cd_ = dataset(file_, "CD/events");
      if (!cd_) header_error("a dataset /CD/events (Prophesee layout)");
      if (uses_filter(cd_, kEcfFilter) && H5Zfilter_avail(kEcfFilter) <= 0)
        header_error(
            "HDF5 data horizon can decode: /CD/events is compressed with Prophesee's ECF codec (HDF5 filter 36559), "
            "which is not available here; convert the recording to RAW or DAT with Metavision, or re-save the HDF5 "
            "without ECF");
      total_ = static_cast<std::uint64_t>(std::max<std::int64_t>(0, rows(cd_)));
      cd_type_ = Id(H5Tcreate(H5T_COMPOUND, sizeof(CdEvent)), H5Tclose);
      H5Tinsert(cd_type_, "x", HOFFSET(CdEvent, x), H5T_NATIVE_UINT16);
      H5Tinsert(cd_type_, "y", HOFFSET(CdEvent, y), H5T_NATIVE_UINT16);
      H5Tinsert(cd_type_, "p", HOFFSET(CdEvent, p), H5T_NATIVE_INT16);
      H5Tinsert(cd_type_, "t", HOFFSET(CdEvent, t), H5T_NATIVE_INT64);
      info_.attributes["layout"] = "CD/events (Prophesee)";
      geometry(file_);
      open_side();
      return;
    }
    for (const char* g : {"events", "/"}) {
      if (std::string(g) != "/" && !has_link(file_, g)) continue;
      helper_step("opening group", g);
      Id grp(H5Gopen2(file_, g, H5P_DEFAULT), H5Gclose);
      if (!grp) continue;
      const char* names[2][4] = {{"x", "y", "t", "p"}, {"xs", "ys", "ts", "ps"}};
      for (const auto& nm : names) {
        const char* in = std::string_view(g) == "/" ? "" : g;
        Id x = dataset(grp, nm[0], in), y = dataset(grp, nm[1], in), t = dataset(grp, nm[2], in),
           p = dataset(grp, nm[3], in);
        if (!x || !y || !t || !p) continue;
        const auto n = rows(x);
        if (n < 0 || rows(y) != n || rows(t) != n || rows(p) != n)
          header_error(std::string("datasets ") + g + "/{" + nm[0] + "," + nm[1] + "," + nm[2] + "," + nm[3] +
                       "} of one length, 1-D");
        Id tt(H5Dget_type(t), H5Tclose);
        t_seconds_ = H5Tget_class(tt) == H5T_FLOAT;
        total_ = static_cast<std::uint64_t>(n);
        x_ = std::move(x);
        y_ = std::move(y);
        t_ = std::move(t);
        p_ = std::move(p);
        info_.attributes["layout"] = std::string(g == std::string("/") ? "" : "events/") + "{" + nm[0] + "," + nm[1] +
                                     "," + nm[2] + "," + nm[3] + "}" + (t_seconds_ ? " (t in s)" : " (t in us)");
        if (auto off = dataset(file_, "t_offset")) {
          std::int64_t v = 0;
          Id sp(H5Dget_space(off), H5Sclose);
          if (sp && H5Sget_simple_extent_npoints(sp) == 1 &&
              H5Dread(off, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v) >= 0) {
            t_offset_ = v;
            info_.attributes["t_offset_us"] = std::to_string(v);
          }
        }
        geometry(grp);
        if (!info_.geometry_known) geometry(file_);
        if (!info_.geometry_known) scan_geometry();
        open_side();
        return;
      }
    }
    header_error(
        "an HDF5 layout horizon reads: events/{x,y,t,p} (or xs/ys/ts/ps, in a group or at the root) or "
        "Prophesee's CD/events");
  }

  void geometry(hid_t loc) {
    auto w = int_attr(loc, "width"), h = int_attr(loc, "height");
    if (!w || !h) w = int_attr(loc, "sensor_width"), h = int_attr(loc, "sensor_height");
    if (w && h && *w > 0 && *h > 0 && *w <= 32767 && *h <= 32767) {
      info_.geometry = {static_cast<std::uint16_t>(*w), static_cast<std::uint16_t>(*h)};
      info_.geometry_known = true;
    }
  }

  void names() {
    helper_step("reading the file's attributes");
    const auto cam = string_attr(file_, "camera");
    if (!cam.empty()) info_.camera = cam;
    const auto serial = string_attr(file_, "serial");
    if (!serial.empty()) info_.serial = serial;
  }

  // No size attribute: the smallest sensor holding every address (one pass over x and y).
  void scan_geometry() {
    std::vector<std::int32_t> b(1 << 16);
    std::int32_t mx = -1, my = -1;
    for (std::uint64_t at = 0; at < total_; at += b.size()) {
      const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(b.size(), total_ - at));
      if (!read_rows(x_, H5T_NATIVE_INT32, at, n, b.data())) return;
      mx = std::max(mx, *std::max_element(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n)));
      if (!read_rows(y_, H5T_NATIVE_INT32, at, n, b.data())) return;
      my = std::max(my, *std::max_element(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n)));
    }
    if (mx >= 0 && my >= 0 && mx < 32767 && my < 32767) {
      info_.geometry = {static_cast<std::uint16_t>(mx + 1), static_cast<std::uint16_t>(my + 1)};
      info_.attributes["geometry"] = "from the largest x and y";
    }
  }

  struct Side {
    Id t, a, b, c;  // imu: t, accel, gyro, temperature; triggers: t, channel, edge
    std::uint64_t total = 0, pos = 0;
    bool imu = false;
  };

  void open_side() {
    if (has_link(file_, "imu")) {
      imu_.t = dataset(file_, "imu/t");
      imu_.a = dataset(file_, "imu/accel");
      imu_.b = dataset(file_, "imu/gyro");
      imu_.c = dataset(file_, "imu/temperature");
      imu_.imu = true;
      const auto n = imu_.t ? rows(imu_.t) : -1;
      if (n < 0 || !imu_.a || rows(imu_.a, 2, 3) != n || !imu_.b || rows(imu_.b, 2, 3) != n ||
          (imu_.c && rows(imu_.c) != n))
        header_error("an /imu group of t (N), accel (N x 3), gyro (N x 3) and optional temperature (N)");
      imu_.total = static_cast<std::uint64_t>(n);
    }
    if (has_link(file_, "triggers")) {
      trig_.t = dataset(file_, "triggers/t");
      trig_.a = dataset(file_, "triggers/channel");
      trig_.b = dataset(file_, "triggers/edge");
      const auto n = trig_.t ? rows(trig_.t) : -1;
      if (n < 0 || !trig_.a || rows(trig_.a) != n || !trig_.b || rows(trig_.b) != n)
        header_error("a /triggers group of t, channel and edge, one length");
      trig_.total = static_cast<std::uint64_t>(n);
    }
  }

  bool read_events(std::size_t n, Batch& out) {
    char step[96];
    std::snprintf(step, sizeof step, "%llu", static_cast<unsigned long long>(pos_));
    helper_step("reading the events from row", step);
    if (cd_) {
      cd_buf_.resize(n);
      if (!read_rows(cd_, cd_type_, pos_, n, cd_buf_.data())) return bad("readable rows of /CD/events");
      for (const auto& e : cd_buf_) push(e.t, e.x, e.y, e.p > 0, out);
      pos_ += n;
      return true;
    }
    xb_.resize(n);
    yb_.resize(n);
    pb_.resize(n);
    tb_.resize(n);
    if (!read_rows(x_, H5T_NATIVE_INT32, pos_, n, xb_.data()) ||
        !read_rows(y_, H5T_NATIVE_INT32, pos_, n, yb_.data()) || !read_rows(p_, H5T_NATIVE_INT32, pos_, n, pb_.data()))
      return bad("readable rows of the x, y and p datasets");
    if (t_seconds_) {
      tf_.resize(n);
      if (!read_rows(t_, H5T_NATIVE_DOUBLE, pos_, n, tf_.data())) return bad("readable rows of the t dataset");
      for (std::size_t i = 0; i < n; ++i)
        tb_[i] = std::isfinite(tf_[i]) ? static_cast<std::int64_t>(std::llround(tf_[i] * 1e6)) : INT64_MIN;
    } else if (!read_rows(t_, H5T_NATIVE_INT64, pos_, n, tb_.data())) {
      return bad("readable rows of the t dataset");
    }
    out.events.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t t = 0;
      if (__builtin_add_overflow(tb_[i], t_offset_, &t)) {
        count("time_out_of_range");  // t + t_offset beyond the 64-bit µs range
        continue;
      }
      push(t, xb_[i], yb_[i], pb_[i] > 0, out);
    }
    pos_ += n;
    return true;
  }

  void push(std::int64_t t, std::int32_t x, std::int32_t y, bool on, Batch& out) {
    if (x < 0 || y < 0 || x > 32767 || y > 32767) {
      count("address_out_of_range");
      return;
    }
    emit_inside(out, t, x, y, on ? 1 : 0);
  }

  void side(Side& s, std::int64_t until, Batch& out) {
    while (s.pos < s.total) {
      // Read ahead in blocks of 4096 rows; deliver rows with t <= until.
      if (s_block_pos(s) >= s_block(s).size()) {
        const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(4096, s.total - s.pos));
        if (!load_side(s, n)) return;
      }
      if (!deliver_side(s, until, out)) return;
    }
  }

  std::vector<std::int64_t>& s_block(Side& s) { return s.imu ? imu_t_ : trig_t_; }
  std::size_t& s_block_pos(Side& s) { return s.imu ? imu_bp_ : trig_bp_; }

  bool load_side(Side& s, std::size_t n) {
    helper_step(s.imu ? "reading the /imu rows" : "reading the /triggers rows");
    auto& t = s_block(s);
    t.resize(n);
    s_block_pos(s) = 0;
    bool ok = read_rows(s.t, H5T_NATIVE_INT64, s.pos, n, t.data());
    if (s.imu) {
      imu_a_.resize(3 * n);
      imu_g_.resize(3 * n);
      imu_c_.assign(n, NAN);
      ok = ok && read_rows(s.a, H5T_NATIVE_FLOAT, s.pos, n, imu_a_.data(), 3) &&
           read_rows(s.b, H5T_NATIVE_FLOAT, s.pos, n, imu_g_.data(), 3) &&
           (!s.c || read_rows(s.c, H5T_NATIVE_FLOAT, s.pos, n, imu_c_.data()));
    } else {
      trig_c_.resize(n);
      trig_e_.resize(n);
      ok = ok && read_rows(s.a, H5T_NATIVE_UINT8, s.pos, n, trig_c_.data()) &&
           read_rows(s.b, H5T_NATIVE_UINT8, s.pos, n, trig_e_.data());
    }
    if (!ok) {
      bad(s.imu ? "readable rows of the /imu datasets" : "readable rows of the /triggers datasets");
      s.pos = s.total;
    }
    return ok;
  }

  bool deliver_side(Side& s, std::int64_t until, Batch& out) {
    auto& t = s_block(s);
    auto& bp = s_block_pos(s);
    while (bp < t.size()) {
      if (t[bp] > until) return false;
      if (s.imu) {
        ImuSample m;
        m.t_us = t[bp];
        for (std::size_t k = 0; k < 3; ++k) {
          m.accel_g[k] = imu_a_[3 * bp + k];
          m.gyro_dps[k] = imu_g_[3 * bp + k];
        }
        m.temperature_c = imu_c_[bp];
        out.imu.push_back(m);
      } else {
        out.triggers.push_back({t[bp], trig_c_[bp], static_cast<std::uint8_t>(trig_e_[bp] ? 1 : 0)});
      }
      ++bp;
      ++s.pos;
    }
    return true;
  }

  bool bad(const std::string& what) {
    if (!fault(0, what)) failed_ = true;
    pos_ = total_;
    return false;
  }

  std::unique_ptr<ByteSource> src_;
  std::vector<std::byte> image_;
  Id file_, x_, y_, t_, p_, cd_, cd_type_;
  Side imu_, trig_;
  bool t_seconds_ = false, failed_ = false;
  std::int64_t t_offset_ = 0;
  std::uint64_t total_ = 0, pos_ = 0;
  std::vector<std::int32_t> xb_, yb_, pb_;
  std::vector<std::int64_t> tb_, imu_t_, trig_t_;
  std::vector<double> tf_;
  std::vector<CdEvent> cd_buf_;
  std::vector<float> imu_a_, imu_g_, imu_c_;
  std::vector<std::uint8_t> trig_c_, trig_e_;
  std::size_t imu_bp_ = 0, trig_bp_ = 0;
};

}  // namespace

std::unique_ptr<EventReader> make_hdf5_reader_in_process(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  return std::make_unique<Hdf5Reader>(std::move(src), o);
}

// libhdf5 1.10 trusts what it reads from a file: damaged files found by fuzz_hdf5 make it divide by
// zero (H5Dopen2) or read through a null pointer (H5Gopen2). horizon cannot mend the library, so
// every HDF5 file is decoded in a helper process (reader_process.hpp): such a file is refused with
// an error naming the signal and the step, and the process that asked goes on.
std::unique_ptr<EventReader> make_hdf5_reader(std::unique_ptr<ByteSource> src, const ReaderOptions& o) {
  HelperProcessOptions h;
  h.library = "libhdf5";
  h.prepare = [] {  // initialise the library once, in the parent, so each child starts ready
    H5open();
    quiet();
  };
  return make_reader_in_helper(make_hdf5_reader_in_process, std::move(src), o, Format::kHdf5, h);
}

}  // namespace horizon::io::detail
