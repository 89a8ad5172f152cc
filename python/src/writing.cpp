// python/src/writing.cpp — horizon.write(): arrays to any format horizon writes.
//
// The format comes from the name's extension or `format` (io::output_format_for_extension /
// io::parse_output_format, the same rules and messages as `horizon convert`), the file
// is written through io::open_writer into an io::OutputFile temporary and renamed over
// the target at the end, so a failed write never leaves a partial file and an existing
// file is replaced only with overwrite=True. Events go in slices of 65536; the IMU
// samples and triggers up to each slice's last time go with it, so the writer sees
// one time-ordered stream as it does in `horizon convert`. The GIL is released.
#include <algorithm>
#include <filesystem>
#include <optional>

#include "common.hpp"
#include "horizon/io/safe_output.hpp"
#include "horizon/io/writer.hpp"

namespace horizon::python {
namespace {

io::OutputFormat output_format(const std::string& path, const std::optional<std::string>& to) {
  const auto by_name = io::output_format_for_extension(path);
  std::optional<io::OutputFormat> fmt = by_name;
  if (to && !to->empty()) {
    const auto t = io::parse_output_format(*to);
    if (!t) throw py::value_error("--to " + *to + ": expected aedat2, aedat4, text, capture, db3, mcap or hdf5");
    if (by_name && *by_name != *t)
      throw py::value_error(path + ": the extension names " + std::string(io::to_string(*by_name)) + " but --to is " +
                            *to + "; rename the output or drop --to");
    fmt = t;
  }
  if (!fmt) {
    const auto ext = std::filesystem::path(path).extension().string();
    if (ext == ".bag")
      throw py::value_error(path + ": horizon does not write ROS 1 bags; write a ROS 2 bag (.db3 or .mcap)");
    throw py::value_error(path +
                          ": cannot tell the output format from the name; use a known extension (.aedat "
                          ".aedat4 .txt .hcap .db3 .mcap .h5) or --to");
  }
  return *fmt;
}

py::dict write(const std::string& path, const py::array& events, const py::object& imu, const py::object& triggers,
               const std::optional<std::string>& format, int width, int height, const std::string& camera,
               const std::string& serial, const std::string& codec, const std::string& layout,
               const std::optional<std::string>& topic, bool overwrite) {
  const auto ev = event_span(events, "events");
  const auto im = imu_span(imu, "imu");
  const auto tr = trigger_span(triggers, "triggers");
  if (width < 1 || width > 32767 || height < 1 || height > 32767)
    throw py::value_error("width, height: expected 1 … 32767 pixels, got " + std::to_string(width) + " x " +
                          std::to_string(height));
  const io::OutputFormat fmt = output_format(path, format);
  io::WriterOptions w;
  w.geometry = {static_cast<std::uint16_t>(width), static_cast<std::uint16_t>(height)};
  w.camera = camera;
  w.serial = serial;
  w.codec = codec;
  w.layout = layout;
  if (topic && !topic->empty()) w.topic = *topic;
  std::map<std::string, std::uint64_t> dropped;
  std::map<std::string, std::string> notes;
  try {
    py::gil_scoped_release nogil;
    for (std::size_t i = 1; i < ev.size(); ++i)
      if (ev[i].t_us < ev[i - 1].t_us)
        throw std::invalid_argument("events: timestamps must not decrease (t[" + std::to_string(i) +
                                    "] = " + std::to_string(ev[i].t_us) + " < t[" + std::to_string(i - 1) +
                                    "] = " + std::to_string(ev[i - 1].t_us) + ")");
    for (const auto& e : ev)
      if (e.x < 0 || e.y < 0 || e.x >= width || e.y >= height)
        throw std::invalid_argument("events: x, y must lie on the " + std::to_string(width) + " x " +
                                    std::to_string(height) + " sensor, got (" + std::to_string(e.x) + ", " +
                                    std::to_string(e.y) + ") at t = " + std::to_string(e.t_us));
    io::OutputFile out(path, {}, overwrite);
    auto writer = io::open_writer(fmt, out.temp_path(), w);
    constexpr std::size_t kSlice = 1 << 16;
    std::size_t ie = 0, ii = 0, it = 0;
    while (ie < ev.size() || ii < im.size() || it < tr.size()) {
      const std::size_t ne = std::min(kSlice, ev.size() - ie);
      std::size_t ni = im.size() - ii, nt = tr.size() - it;
      if (ie + ne < ev.size()) {  // not the last slice: side data up to this slice's last event
        const std::int64_t t_last = ev[ie + ne - 1].t_us;
        ni = static_cast<std::size_t>(
            std::upper_bound(im.begin() + static_cast<std::ptrdiff_t>(ii), im.end(), t_last,
                             [](std::int64_t t, const io::ImuSample& s) { return t < s.t_us; }) -
            (im.begin() + static_cast<std::ptrdiff_t>(ii)));
        nt = static_cast<std::size_t>(
            std::upper_bound(tr.begin() + static_cast<std::ptrdiff_t>(it), tr.end(), t_last,
                             [](std::int64_t t, const io::TriggerEvent& s) { return t < s.t_us; }) -
            (tr.begin() + static_cast<std::ptrdiff_t>(it)));
      }
      writer->write(ev.subspan(ie, ne), im.subspan(ii, ni), tr.subspan(it, nt), events::kUnknownHostTime);
      ie += ne;
      ii += ni;
      it += nt;
    }
    writer->close();
    out.commit();
    dropped = writer->dropped();
    notes = writer->notes();
  } catch (...) {
    rethrow_as_python(PyExc_OSError);
  }
  py::dict r;
  r["format"] = std::string(io::to_string(fmt));
  r["events"] = ev.size();
  r["imu"] = im.size();
  r["triggers"] = tr.size();
  r["dropped"] = dropped;
  r["notes"] = notes;
  return r;
}

}  // namespace

void bind_writing(py::module_& m) {
  m.def("_write", &write, py::arg("path"), py::arg("events"), py::arg("imu") = py::none(),
        py::arg("triggers") = py::none(), py::arg("format") = py::none(), py::arg("width") = 240,
        py::arg("height") = 180, py::arg("camera") = "", py::arg("serial") = "", py::arg("codec") = "",
        py::arg("layout") = "", py::arg("topic") = py::none(), py::arg("overwrite") = false);
}

}  // namespace horizon::python
