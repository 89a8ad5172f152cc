// src/io/hdf5_writer.cpp — HDF5 recordings through libhdf5: the writer. Layout (docs/recordings.md):
// /events/{x,y,t,p} (u16, u16, i64 µs, u8) with width and height attributes on /events, optional
// /imu {t, accel (N x 3), gyro (N x 3), temperature} and /triggers {t, channel, edge}; chunked in
// blocks of 65,536 rows, uncompressed or gzip.
#include <initializer_list>
#include <string>

#include "hdf5_id.hpp"
#include "writers.hpp"

#include "horizon/error.hpp"

namespace horizon::io::detail {
namespace {

class Hdf5Out final : public RecordingWriter {
 public:
  Hdf5Out(const std::filesystem::path& path, const WriterOptions& o) : path_(path.string()) {
    quiet();
    if (!o.codec.empty() && o.codec != "none" && o.codec != "gzip")
      throw UsageError("--codec " + o.codec + ": HDF5 datasets are written uncompressed (none) or with gzip");
    gzip_ = o.codec == "gzip";
    file_ = Id(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file_) fail("cannot create the HDF5 file");
    Id g(H5Gcreate2(file_, "events", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    if (!g) fail("cannot create /events");
    attr_u32(g, "width", o.geometry.width);
    attr_u32(g, "height", o.geometry.height);
    attr_str(file_, "creator", "horizon");
    attr_str(file_, "layout", "events/{x,y,t,p}: x, y pixels (top-left origin), t microseconds, p 1 = ON");
    if (!o.camera.empty()) attr_str(file_, "camera", o.camera);
    if (!o.serial.empty()) attr_str(file_, "serial", o.serial);
    ev_[0] = dataset(g, "x", H5T_STD_U16LE, 1);
    ev_[1] = dataset(g, "y", H5T_STD_U16LE, 1);
    ev_[2] = dataset(g, "t", H5T_STD_I64LE, 1);
    ev_[3] = dataset(g, "p", H5T_STD_U8LE, 1);
  }

  void write(std::span<const events::Event> ev, std::span<const ImuSample> imu, std::span<const TriggerEvent> tr,
             events::HostTimeNs) override {
    for (const auto& e : ev) {
      if (e.x < 0 || e.y < 0) {
        drop("events_outside_sensor", 1, "negative coordinates cannot be stored as unsigned 16-bit");
        continue;
      }
      x_.push_back(static_cast<std::uint16_t>(e.x));
      y_.push_back(static_cast<std::uint16_t>(e.y));
      t_.push_back(e.t_us);
      p_.push_back(e.polarity ? 1 : 0);
      if (x_.size() >= kBlock) flush_events();
    }
    for (const auto& s : imu) {
      imu_t_.push_back(s.t_us);
      imu_a_.insert(imu_a_.end(), s.accel_g.begin(), s.accel_g.end());
      imu_g_.insert(imu_g_.end(), s.gyro_dps.begin(), s.gyro_dps.end());
      imu_c_.push_back(s.temperature_c);
    }
    if (imu_t_.size() >= kBlock) flush_imu();
    for (const auto& t : tr) {
      trig_t_.push_back(t.t_us);
      trig_c_.push_back(t.channel);
      trig_e_.push_back(t.edge);
    }
    if (trig_t_.size() >= kBlock) flush_triggers();
  }

  void close() override {
    if (!file_) return;
    flush_events();
    flush_imu();
    flush_triggers();
    for (auto& d : ev_) d.reset();
    for (auto& d : imu_) d.reset();
    for (auto& d : trig_) d.reset();
    if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0) fail("cannot flush the file");
    const herr_t rc = H5Fclose(file_.id);
    file_.id = H5I_INVALID_HID;
    if (rc < 0) fail("cannot close the file");
  }

 private:
  static constexpr std::size_t kBlock = 1 << 16;

  [[noreturn]] void fail(const std::string& what) { throw RuntimeFailure(path_ + ": " + what + " (libhdf5)"); }

  Id dataset(hid_t loc, const char* name, hid_t type, hsize_t cols) {
    const hsize_t dims[2] = {0, cols}, maxd[2] = {H5S_UNLIMITED, cols}, chunk[2] = {kBlock, cols};
    const int rank = cols > 1 ? 2 : 1;
    Id sp(H5Screate_simple(rank, dims, maxd), H5Sclose);
    Id pl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_chunk(pl, rank, chunk);
    if (gzip_) H5Pset_deflate(pl, 4);
    Id d(H5Dcreate2(loc, name, type, sp, H5P_DEFAULT, pl, H5P_DEFAULT), H5Dclose);
    if (!d) fail(std::string("cannot create dataset ") + name);
    return d;
  }

  /// One dataset of a group and the rows to append to it (n × cols values of mem_type).
  struct Column {
    hid_t ds;
    hid_t mem_type;
    const void* data;
    hsize_t cols = 1;
  };

  /// Appends n rows to every column of a group that holds `rows` rows, then counts them.
  void append_rows(std::initializer_list<Column> columns, std::size_t n, std::uint64_t& rows) {
    if (n == 0) return;
    for (const Column& c : columns) {
      const int rank = c.cols > 1 ? 2 : 1;
      const hsize_t size[2] = {rows + n, c.cols};
      if (H5Dset_extent(c.ds, size) < 0) fail("cannot extend a dataset");
      Id fs(H5Dget_space(c.ds), H5Sclose);
      const hsize_t start[2] = {rows, 0}, count[2] = {n, c.cols};
      H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
      Id ms(H5Screate_simple(rank, count, nullptr), H5Sclose);
      if (H5Dwrite(c.ds, c.mem_type, ms, fs, H5P_DEFAULT, c.data) < 0) fail("cannot write a dataset");
    }
    rows += n;
  }

  void flush_events() {
    append_rows({{ev_[0], H5T_NATIVE_UINT16, x_.data()},
                 {ev_[1], H5T_NATIVE_UINT16, y_.data()},
                 {ev_[2], H5T_NATIVE_INT64, t_.data()},
                 {ev_[3], H5T_NATIVE_UINT8, p_.data()}},
                x_.size(), rows_);
    x_.clear();
    y_.clear();
    t_.clear();
    p_.clear();
  }

  void flush_imu() {
    if (imu_t_.empty()) return;
    if (!imu_[0]) {
      Id g(H5Gcreate2(file_, "imu", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      attr_str(g, "units", "t microseconds, accel g, gyro degrees/s, temperature degrees C (NaN: absent)");
      imu_[0] = dataset(g, "t", H5T_STD_I64LE, 1);
      imu_[1] = dataset(g, "accel", H5T_IEEE_F32LE, 3);
      imu_[2] = dataset(g, "gyro", H5T_IEEE_F32LE, 3);
      imu_[3] = dataset(g, "temperature", H5T_IEEE_F32LE, 1);
    }
    append_rows({{imu_[0], H5T_NATIVE_INT64, imu_t_.data()},
                 {imu_[1], H5T_NATIVE_FLOAT, imu_a_.data(), 3},
                 {imu_[2], H5T_NATIVE_FLOAT, imu_g_.data(), 3},
                 {imu_[3], H5T_NATIVE_FLOAT, imu_c_.data()}},
                imu_t_.size(), imu_rows_);
    imu_t_.clear();
    imu_a_.clear();
    imu_g_.clear();
    imu_c_.clear();
  }

  void flush_triggers() {
    if (trig_t_.empty()) return;
    if (!trig_[0]) {
      Id g(H5Gcreate2(file_, "triggers", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      trig_[0] = dataset(g, "t", H5T_STD_I64LE, 1);
      trig_[1] = dataset(g, "channel", H5T_STD_U8LE, 1);
      trig_[2] = dataset(g, "edge", H5T_STD_U8LE, 1);
    }
    append_rows({{trig_[0], H5T_NATIVE_INT64, trig_t_.data()},
                 {trig_[1], H5T_NATIVE_UINT8, trig_c_.data()},
                 {trig_[2], H5T_NATIVE_UINT8, trig_e_.data()}},
                trig_t_.size(), trig_rows_);
    trig_t_.clear();
    trig_c_.clear();
    trig_e_.clear();
  }

  void attr_u32(hid_t loc, const char* name, std::uint32_t v) {
    Id sp(H5Screate(H5S_SCALAR), H5Sclose);
    Id a(H5Acreate2(loc, name, H5T_STD_U32LE, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a || H5Awrite(a, H5T_NATIVE_UINT32, &v) < 0) fail(std::string("cannot write attribute ") + name);
  }
  void attr_str(hid_t loc, const char* name, const std::string& v) {
    Id t(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(t, v.size() + 1);
    Id sp(H5Screate(H5S_SCALAR), H5Sclose);
    Id a(H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a || H5Awrite(a, t, v.c_str()) < 0) fail(std::string("cannot write attribute ") + name);
  }

  std::string path_;
  bool gzip_ = false;
  Id file_;
  Id ev_[4], imu_[4], trig_[3];
  std::uint64_t rows_ = 0, imu_rows_ = 0, trig_rows_ = 0;
  std::vector<std::uint16_t> x_, y_;
  std::vector<std::int64_t> t_, imu_t_, trig_t_;
  std::vector<std::uint8_t> p_, trig_c_, trig_e_;
  std::vector<float> imu_a_, imu_g_, imu_c_;
};

}  // namespace

std::unique_ptr<RecordingWriter> make_hdf5_writer(const std::filesystem::path& path, const WriterOptions& o) {
  return std::make_unique<Hdf5Out>(path, o);
}

}  // namespace horizon::io::detail
