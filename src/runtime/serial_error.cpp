// "serial" error category; see serial_error.hpp.
#include "horizon/runtime/serial_error.hpp"

#include <string>

namespace horizon::runtime {

namespace {
class SerialCategory final : public std::error_category {
 public:
  const char* name() const noexcept override { return "serial"; }
  std::string message(int ev) const override {
    switch (static_cast<SerialError>(ev)) {
      case SerialError::kNotOpen: return "serial port is not open";
      case SerialError::kFrameTooLarge: return "frame larger than the serial output buffer";
      case SerialError::kConfigureFailed: return "serial port refused 8N1 raw configuration";
    }
    return "unknown serial error";
  }
};
}  // namespace

const std::error_category& serial_category() noexcept {
  static const SerialCategory category;
  return category;
}

}  // namespace horizon::runtime
