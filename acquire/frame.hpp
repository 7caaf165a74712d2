#pragma once
// A frame handed to the consumer without copying: the handle points into the camera's
// pre-allocated stream buffer and gives the buffer back to its stream when released (or
// destroyed). Move-only. The owner may outlive its camera object: it keeps the stream alive.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

namespace spancal::acquire {

// Mono10/Mono12 are the unpacked GenICam formats: one pixel per 16-bit little-endian word.
enum class PixelFormat { Mono8, Mono10, Mono12, Mono16 };

std::size_t bytes_per_pixel(PixelFormat f);
std::string_view to_string(PixelFormat f);
PixelFormat pixel_format_from_string(std::string_view s);  // throws ConfigError

enum class FrameStatus { Ok, Timeout, MissingPackets, WrongPacketId, SizeMismatch, Aborted, Other };
std::string_view to_string(FrameStatus s);

struct FrameInfo {
  int camera = -1;                  // index of the camera in its rig
  std::uint64_t frame_id = 0;       // as the camera numbers them (16-bit on GEV 1.x: wraps)
  std::int64_t device_time_ns = 0;  // camera timestamp (device clock; not comparable across
                                    // cameras without PTP)
  std::int64_t host_time_ns = 0;    // host wall-clock ns when the frame was received
  FrameStatus status = FrameStatus::Other;
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::Mono8;
};

// Whoever owns the memory a Frame points into. give_back() is called exactly once per frame.
class FrameOwner {
 public:
  virtual ~FrameOwner() = default;
  virtual void give_back(void* token) = 0;
};

class Frame {
 public:
  Frame() = default;
  Frame(const FrameInfo& info, const std::byte* data, std::size_t size,
        std::shared_ptr<FrameOwner> owner, void* token)
      : info_(info), data_(data), size_(size), owner_(std::move(owner)), token_(token) {}
  Frame(Frame&& o) noexcept { *this = std::move(o); }
  Frame& operator=(Frame&& o) noexcept {
    if (this != &o) {
      release();
      info_ = o.info_;
      data_ = o.data_;
      size_ = o.size_;
      owner_ = std::move(o.owner_);
      token_ = o.token_;
      o.data_ = nullptr;
      o.size_ = 0;
      o.token_ = nullptr;
    }
    return *this;
  }
  Frame(const Frame&) = delete;
  Frame& operator=(const Frame&) = delete;
  ~Frame() { release(); }

  bool valid() const { return owner_ != nullptr; }
  explicit operator bool() const { return valid(); }
  const FrameInfo& info() const { return info_; }
  bool ok() const { return valid() && info_.status == FrameStatus::Ok; }
  // Row-major pixels, width*height*bytes_per_pixel bytes, no padding.
  std::span<const std::byte> bytes() const { return {data_, size_}; }
  std::size_t stride_bytes() const {
    return std::size_t(info_.width) * bytes_per_pixel(info_.format);
  }

  // Gives the buffer back now; the handle becomes empty.
  void release() {
    if (owner_) {
      auto owner = std::move(owner_);
      owner->give_back(token_);
    }
    data_ = nullptr;
    size_ = 0;
    token_ = nullptr;
  }

 private:
  FrameInfo info_;
  const std::byte* data_ = nullptr;
  std::size_t size_ = 0;
  std::shared_ptr<FrameOwner> owner_;
  void* token_ = nullptr;
};

}  // namespace spancal::acquire
