#include "acquire/frame.hpp"

#include <string>

#include "acquire/errors.hpp"

namespace spancal::acquire {

std::size_t bytes_per_pixel(PixelFormat f) { return f == PixelFormat::Mono8 ? 1 : 2; }

std::string_view to_string(PixelFormat f) {
  switch (f) {
    case PixelFormat::Mono8:
      return "Mono8";
    case PixelFormat::Mono10:
      return "Mono10";
    case PixelFormat::Mono12:
      return "Mono12";
    case PixelFormat::Mono16:
      return "Mono16";
  }
  return "?";
}

PixelFormat pixel_format_from_string(std::string_view s) {
  for (auto f :
       {PixelFormat::Mono8, PixelFormat::Mono10, PixelFormat::Mono12, PixelFormat::Mono16}) {
    if (s == to_string(f)) return f;
  }
  throw ConfigError("unknown pixel format '" + std::string(s) +
                    "': use Mono8, Mono10, Mono12 (unpacked, 16-bit) or Mono16");
}

std::string_view to_string(FrameStatus s) {
  switch (s) {
    case FrameStatus::Ok:
      return "ok";
    case FrameStatus::Timeout:
      return "timeout before all packets arrived";
    case FrameStatus::MissingPackets:
      return "missing packets";
    case FrameStatus::WrongPacketId:
      return "wrong packet id";
    case FrameStatus::SizeMismatch:
      return "image larger than the buffer";
    case FrameStatus::Aborted:
      return "acquisition aborted";
    case FrameStatus::Other:
      return "failed";
  }
  return "?";
}

}  // namespace spancal::acquire
