// python/src/reading.cpp — horizon.open() / horizon.read(): any recording as NumPy batches.
//
// A Reader wraps one io::EventReader. Each reader batch (decoded by next() into a
// fresh vector) becomes a shared chunk; an output batch that lies inside one chunk
// is a view of it (the array keeps the chunk alive: zero-copy), one that spans
// chunks is gathered into a new array (one copy). Batching follows Metavision's
// EventsIterator: by count, by time window (aligned to multiples of delta_t_us,
// empty windows yielded as empty arrays) or both (a batch ends at whichever comes
// first). The GIL is released while the reader decodes; a mutex makes a Reader
// safe to share between threads (calls are serialised).
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>

#include "common.hpp"

namespace horizon::python {

using namespace pybind11::literals;  // "name"_a
namespace {

using events::Event;

std::int64_t floor_div(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

io::ReaderOptions reader_options(const std::optional<std::string>& format, bool keep_going, std::size_t batch_events) {
  io::ReaderOptions o;
  o.keep_going = keep_going;
  o.batch_events = batch_events;
  if (format && !format->empty()) {
    const auto f = io::parse_format(*format);
    if (!f)
      throw py::value_error(
          "--format " + *format +
          ": expected one of aedat2, aedat3, aedat4, text, rosbag1, rosbag2, mcap, evt2, evt3, dat, hdf5, capture");
    o.format = *f;
  }
  return o;
}

/// Opens `path`; a missing file raises FileNotFoundError, an unreadable one PermissionError,
/// a malformed one ValueError, each with the reader's message.
std::unique_ptr<io::EventReader> open_or_raise(const std::string& path, const io::ReaderOptions& o) {
  try {
    py::gil_scoped_release nogil;
    return io::open_reader(path, o);
  } catch (const std::runtime_error& e) {
    std::error_code ec;
    const bool exists = std::filesystem::exists(path, ec);
    PyObject* type = PyExc_ValueError;
    if (!exists)
      type = PyExc_FileNotFoundError;
    else if (::access(path.c_str(), R_OK) != 0)
      type = PyExc_PermissionError;
    PyErr_SetString(type, e.what());
    throw py::error_already_set();
  } catch (...) {
    rethrow_as_python(PyExc_ValueError);
  }
}

}  // namespace

class Reader {
 public:
  Reader(const std::string& path, const std::optional<std::string>& format, std::optional<std::int64_t> n_events,
         std::optional<std::int64_t> delta_t_us, bool keep_going, std::int64_t batch_events) {
    if (n_events && *n_events < 0) throw py::value_error("n_events: expected a count ≥ 1 (0 or None: no limit)");
    if (delta_t_us && *delta_t_us < 0) throw py::value_error("delta_t_us: expected a duration ≥ 1 µs (0 or None: off)");
    if (batch_events < 1) throw py::value_error("batch_events: expected ≥ 1");
    n_events_ = n_events ? static_cast<std::size_t>(*n_events) : 0;
    delta_t_ = delta_t_us ? *delta_t_us : (n_events ? 0 : 10000);
    reader_ = open_or_raise(path, reader_options(format, keep_going, static_cast<std::size_t>(batch_events)));
  }

  /// The next batch, or None at the end; raises ValueError at a fault of the file
  /// (after every event before it has been returned).
  py::object next() {
    Out out;
    try {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      if (!reader_) throw py::value_error("the reader is closed");
      produce(out);
    } catch (...) {
      rethrow_as_python(PyExc_ValueError);
    }
    if (out.kind == Out::kEnd) {
      if (out.error) throw py::value_error(error_message());
      throw py::stop_iteration();
    }
    if (out.kind == Out::kView) return shared_slice(out.chunk, out.first, out.n, event_dtype());
    return owning_array(std::move(out.events), event_dtype());
  }

  /// Everything left, as (events, imu, triggers) arrays; raises ValueError at a fault.
  py::tuple read_all() {
    std::vector<Event> all;
    bool error = false;
    try {
      py::gil_scoped_release nogil;
      std::lock_guard<std::mutex> lock(mu_);
      if (!reader_) throw py::value_error("the reader is closed");
      if (pos_ < chunk_->size())
        all.insert(all.end(), chunk_->begin() + static_cast<std::ptrdiff_t>(pos_), chunk_->end());
      pos_ = chunk_->size();
      io::Batch b;
      while (!done_) {
        fetch(b);
        if (b.events.empty()) continue;
        if (all.empty())
          all.swap(b.events);  // the first batch's storage becomes the result's
        else
          all.insert(all.end(), b.events.begin(), b.events.end());
      }
      error = error_;
    } catch (...) {
      rethrow_as_python(PyExc_ValueError);
    }
    if (error) throw py::value_error(error_message());
    return py::make_tuple(owning_array(std::move(all), event_dtype()), imu(), triggers());
  }

  void close() {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(mu_);
    reader_.reset();
  }

  /// Every batch left, each handed to `fn` (call without the GIL). "" at the end, else the fault's message.
  std::string drain(const std::function<void(std::span<const Event>)>& fn) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!reader_) return "the reader is closed";
    for (;;) {
      Out out;
      produce(out);
      if (out.kind == Out::kEnd) return out.error ? error_message() : std::string();
      if (out.kind == Out::kView)
        fn(std::span<const Event>(out.chunk->data() + out.first, out.n));
      else
        fn(out.events);
    }
  }

  [[nodiscard]] const io::EventReader& reader() const {
    if (!reader_) throw py::value_error("the reader is closed");
    return *reader_;
  }
  py::array imu() {
    std::lock_guard<std::mutex> lock(mu_);
    return owning_array(std::vector<io::ImuSample>(imu_), imu_dtype());
  }
  py::array triggers() {
    std::lock_guard<std::mutex> lock(mu_);
    return owning_array(std::vector<io::TriggerEvent>(triggers_), trigger_dtype());
  }
  [[nodiscard]] py::object window() const {
    if (!have_window_) return py::none();
    return py::make_tuple(last_window_end_ - delta_t_, last_window_end_);
  }
  [[nodiscard]] std::uint64_t events_read() const { return events_read_; }
  [[nodiscard]] std::size_t n_events() const { return n_events_; }
  [[nodiscard]] std::int64_t delta_t_us() const { return delta_t_; }

 private:
  struct Out {
    enum Kind { kEnd, kView, kOwned } kind = kEnd;
    bool error = false;
    std::shared_ptr<std::vector<Event>> chunk;
    std::size_t first = 0, n = 0;
    std::vector<Event> events;
  };

  std::string error_message() const {
    if (reader_ && !reader_->errors().empty()) return reader_->errors().back().message();
    return "the reader stopped at a fault";
  }

  /// One reader batch into `b`: IMU samples and triggers kept aside; sets done_ at the end or a fault.
  void fetch(io::Batch& b) {
    b = io::Batch{};
    const io::ReadStatus st = reader_->next(b);
    if (st != io::ReadStatus::kOk) {
      done_ = true;
      error_ = st == io::ReadStatus::kError;
      b.events.clear();
      return;
    }
    imu_.insert(imu_.end(), b.imu.begin(), b.imu.end());
    triggers_.insert(triggers_.end(), b.triggers.begin(), b.triggers.end());
    events_read_ += b.events.size();
  }

  // Runs without the GIL, under mu_.
  void produce(Out& out) {
    std::vector<Event>& gathered = out.events;
    bool window_had_events = false;
    for (;;) {
      if (pos_ == chunk_->size()) {
        if (done_) break;
        io::Batch b;
        fetch(b);
        chunk_ = std::make_shared<std::vector<Event>>(std::move(b.events));
        pos_ = 0;
        continue;
      }
      const std::vector<Event>& c = *chunk_;
      if (delta_t_ > 0 && !have_window_) {
        window_end_ = (floor_div(c[pos_].t_us, delta_t_) + 1) * delta_t_;
        have_window_ = true;
      }
      std::size_t limit = c.size();
      if (n_events_ > 0) limit = std::min(limit, pos_ + (n_events_ - gathered.size()));
      std::size_t e = pos_;
      bool time_cut = false;
      if (delta_t_ > 0) {
        while (e < limit && c[e].t_us < window_end_) ++e;
        time_cut = e < limit;
      } else {
        e = limit;
      }
      const std::size_t n = e - pos_;
      const bool count_cut = n_events_ > 0 && gathered.size() + n == n_events_;
      if (n > 0) window_had_events = true;
      if (!time_cut && !count_cut && n_events_ == 0 && delta_t_ == 0) {
        // Neither count nor time: the reader's own batches, always views.
        if (n == 0) continue;
        set_view(out, pos_, n);
        pos_ = e;
        return;
      }
      if (!time_cut && !count_cut) {  // the chunk ends inside the batch: gather and go on
        gathered.insert(gathered.end(), c.begin() + static_cast<std::ptrdiff_t>(pos_), c.end());
        pos_ = e;
        continue;
      }
      if (time_cut && n == 0 && gathered.empty() && last_cut_was_count_ && !window_had_events) {
        // The previous batch ended this window exactly by count: no empty remainder.
        last_cut_was_count_ = false;
        window_end_ += delta_t_;
        continue;
      }
      if (gathered.empty()) {
        set_view(out, pos_, n);
      } else {
        gathered.insert(gathered.end(), c.begin() + static_cast<std::ptrdiff_t>(pos_),
                        c.begin() + static_cast<std::ptrdiff_t>(e));
        out.kind = Out::kOwned;
      }
      pos_ = e;
      last_window_end_ = window_end_;
      if (count_cut) {
        last_cut_was_count_ = true;
      } else {
        last_cut_was_count_ = false;
        window_end_ += delta_t_;
      }
      return;
    }
    // The end (or a fault): what was gathered is the last batch.
    if (!gathered.empty()) {
      out.kind = Out::kOwned;
      last_window_end_ = window_end_;
      return;
    }
    out.kind = Out::kEnd;
    out.error = error_;
  }

  void set_view(Out& out, std::size_t first, std::size_t n) const {
    out.kind = Out::kView;
    out.chunk = chunk_;
    out.first = first;
    out.n = n;
  }

  std::mutex mu_;
  std::unique_ptr<io::EventReader> reader_;
  std::size_t n_events_ = 0;
  std::int64_t delta_t_ = 0;
  std::shared_ptr<std::vector<Event>> chunk_ = std::make_shared<std::vector<Event>>();
  std::size_t pos_ = 0;
  bool done_ = false, error_ = false;
  bool have_window_ = false, last_cut_was_count_ = false;
  std::int64_t window_end_ = 0, last_window_end_ = 0;
  std::vector<io::ImuSample> imu_;
  std::vector<io::TriggerEvent> triggers_;
  std::uint64_t events_read_ = 0;
};

Reader* as_reader(const py::handle& o) {
  if (!py::isinstance<Reader>(o)) return nullptr;
  return &o.cast<Reader&>();
}

std::string drain_reader(Reader& r, const std::function<void(std::span<const events::Event>)>& fn) {
  return r.drain(fn);
}

namespace {

py::list streams_of(const io::EventReader& r) {
  py::list out;
  for (const auto& s : r.streams()) {
    py::dict d("name"_a = s.name, "type"_a = s.type, "encoding"_a = s.encoding, "messages"_a = s.messages,
               "items"_a = s.items, "first_t_us"_a = s.first_t_us, "last_t_us"_a = s.last_t_us,
               "decoded"_a = s.decoded);
    out.append(d);
  }
  return out;
}

py::array ground_truth_of(const io::EventReader& r) {
  const auto& g = r.ground_truth();
  py::array_t<double> a({static_cast<py::ssize_t>(g.size()), py::ssize_t{8}});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < g.size(); ++i) {
    const auto k = static_cast<py::ssize_t>(i);
    m(k, 0) = static_cast<double>(g[i].t_us);
    for (py::ssize_t j = 0; j < 3; ++j) m(k, 1 + j) = g[i].position_m[static_cast<std::size_t>(j)];
    for (py::ssize_t j = 0; j < 4; ++j) m(k, 4 + j) = g[i].quat_xyzw[static_cast<std::size_t>(j)];
  }
  return a;
}

/// The C++ reader alone on `path` (next_view over the whole file, no Python in the loop):
/// what bench/e2e/python_throughput.py compares the Python iteration with.
py::dict cpp_read_throughput(const std::string& path, std::int64_t batch_events) {
  std::uint64_t n = 0;
  double wall = 0, cpu = 0;
  bool complete = true;
  try {
    py::gil_scoped_release nogil;
    io::ReaderOptions o;
    o.batch_events = static_cast<std::size_t>(std::max<std::int64_t>(1, batch_events));
    const auto cpu_now = [] {
      timespec ts{};
      ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
      return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
    };
    const auto w0 = std::chrono::steady_clock::now();
    const double c0 = cpu_now();
    auto reader = io::open_reader(path, o);
    io::BatchView b;
    io::ReadStatus st{};
    while ((st = reader->next_view(b)) == io::ReadStatus::kOk) n += b.events.size();
    complete = st == io::ReadStatus::kEnd;
    cpu = cpu_now() - c0;
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  } catch (...) {
    rethrow_as_python(PyExc_ValueError);
  }
  py::dict d("events"_a = n, "wall_s"_a = wall, "cpu_s"_a = cpu, "complete"_a = complete);
  return d;
}

}  // namespace

void bind_reading(py::module_& m) {
  m.def("_cpp_read_throughput", &cpp_read_throughput, py::arg("path"), py::arg("batch_events") = 1 << 16);
  py::class_<Reader>(m, "Reader", "A recording opened by horizon.open(); iterate it for event batches.")
      .def(py::init<const std::string&, const std::optional<std::string>&, std::optional<std::int64_t>,
                    std::optional<std::int64_t>, bool, std::int64_t>(),
           py::arg("path"), py::arg("format") = py::none(), py::arg("n_events") = py::none(),
           py::arg("delta_t_us") = py::none(), py::arg("keep_going") = false, py::arg("batch_events") = 1 << 16)
      .def("__iter__", [](py::object self) { return self; })
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__",
           [](Reader& r, const py::args&) {
             r.close();
             return false;
           })
      .def("__next__", &Reader::next)
      .def("read_all", &Reader::read_all)
      .def("close", &Reader::close)
      .def_property_readonly("n_events", &Reader::n_events)
      .def_property_readonly("delta_t_us", &Reader::delta_t_us)
      .def_property_readonly("window", &Reader::window)
      .def_property_readonly("events_read", &Reader::events_read)
      .def_property_readonly("imu", &Reader::imu)
      .def_property_readonly("triggers", &Reader::triggers)
      .def_property_readonly("format",
                             [](const Reader& r) { return std::string(io::to_string(r.reader().info().format)); })
      .def_property_readonly("file", [](const Reader& r) { return r.reader().info().file; })
      .def_property_readonly("width",
                             [](const Reader& r) -> py::object {
                               const auto& i = r.reader().info();
                               if (!i.geometry_known) return py::none();
                               return py::int_(i.geometry.width);
                             })
      .def_property_readonly("height",
                             [](const Reader& r) -> py::object {
                               const auto& i = r.reader().info();
                               if (!i.geometry_known) return py::none();
                               return py::int_(i.geometry.height);
                             })
      .def_property_readonly("camera", [](const Reader& r) { return r.reader().info().camera; })
      .def_property_readonly("serial", [](const Reader& r) { return r.reader().info().serial; })
      .def_property_readonly("calibration",
                             [](const Reader& r) -> py::object {
                               const auto& c = r.reader().info().calibration;
                               if (!c) return py::none();
                               return py::array_t<double>(9, c->data());
                             })
      .def_property_readonly("attributes", [](const Reader& r) { return r.reader().info().attributes; })
      .def_property_readonly("streams", [](const Reader& r) { return streams_of(r.reader()); })
      .def_property_readonly("ground_truth", [](const Reader& r) { return ground_truth_of(r.reader()); })
      .def_property_readonly("errors",
                             [](const Reader& r) {
                               std::vector<std::string> v;
                               for (const auto& e : r.reader().errors()) v.push_back(e.message());
                               return v;
                             })
      .def_property_readonly("warnings", [](const Reader& r) { return r.reader().warnings(); })
      .def_property_readonly("skipped", [](const Reader& r) { return r.reader().skipped(); })
      .def_property_readonly("violations", [](const Reader& r) { return r.reader().violations(); })
      .def_property_readonly(
          "complete", [](const Reader& r) { return r.reader().errors().empty() && !r.reader().skipped_event_data(); });
  m.def(
      "detect_format",
      [](const std::string& path) {
        py::gil_scoped_release nogil;
        return std::string(io::to_string(io::detect_format(path)));
      },
      py::arg("path"));
}

}  // namespace horizon::python
