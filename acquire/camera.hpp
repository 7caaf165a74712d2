#pragma once
// One GigE (or fake) camera through Aravis: open by serial, user name, IP or device id;
// configure and read back what the camera accepted; a fixed pool of stream buffers; frames
// delivered zero-copy into a bounded queue (oldest dropped and counted when full); stream
// statistics; control-lost detection. Thread use: configure/start/stop/trigger from one
// controlling thread; frames arrive on Aravis's stream thread; pop() from any one consumer.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "acquire/bounded_queue.hpp"
#include "acquire/frame.hpp"

struct _ArvCamera;
using ArvCamera = _ArvCamera;

namespace spancal::acquire {

struct CameraSelector {
  enum class Kind { Serial, UserName, Address, DeviceId };
  Kind kind = Kind::DeviceId;
  std::string value;
  // "serial:ABC123", "name:left-rod", "ip:192.168.10.21", "id:Basler-..." (no prefix = id).
  static CameraSelector parse(const std::string& text);
  std::string describe() const;
};

struct Roi {
  int x = 0, y = 0, width = 0, height = 0;
};

enum class TriggerMode { Software, Hardware, Action, FreeRunning };
TriggerMode trigger_mode_from_string(const std::string& s);  // throws ConfigError
std::string_view to_string(TriggerMode m);

struct TriggerConfig {
  TriggerMode mode = TriggerMode::Software;
  // hardware: TriggerSource; empty: the camera's known default (Basler ace GigE: Line1,
  // acquire/known_cameras.hpp), else Line0.
  std::string line;
  std::string activation = "RisingEdge";  // hardware: TriggerActivation
  std::uint32_t action_device_key = 0;    // action: ActionDeviceKey on each camera
  std::uint32_t action_group_key = 1;
  std::uint32_t action_group_mask = 1;
  double free_run_fps = 10.0;  // free-running
};

struct CameraConfig {
  std::string label;        // how logs and reports name this camera
  CameraSelector selector;  // how to find it
  PixelFormat pixel_format = PixelFormat::Mono8;
  std::optional<Roi> roi;  // unset: full sensor
  // The image size the camera's intrinsics were calibrated at: open() refuses a camera whose
  // region differs (intrinsics of another size would be silently wrong). `expected_source`
  // names where the size comes from (the intrinsics file) for the message.
  struct Size {
    int width = 0, height = 0;
  };
  std::optional<Size> expected_size;
  std::string expected_source;
  std::optional<double> exposure_us;
  std::optional<double> gain;
  std::optional<int> packet_size;               // GigE: bytes; unset = keep camera's
  std::optional<std::int64_t> packet_delay_ns;  // GigE inter-packet delay (several cameras)
  bool socket_buffer_auto = true;               // GigE: socket buffer sized to the payload
  bool packet_socket = true;  // GigE: packet socket (needs CAP_NET_RAW; off for loopback)
  // Stream (receive) thread priority: under load a starved stream thread loses packets (GigE)
  // or merges triggers (fakes). High = nice -10, Realtime = SCHED_RR (needs the rights).
  enum class ThreadPriority { Normal, High, Realtime };
  ThreadPriority stream_priority = ThreadPriority::Normal;
  int buffer_count = 8;  // fixed stream buffer pool
  int queue_depth = 4;   // bounded delivery queue (< buffer_count)
};

// What the camera reports back after configuration.
struct AcceptedSettings {
  std::string vendor, model, serial, device_id;
  std::string known_family;  // known-camera defaults applied (known_cameras.hpp), or empty
  std::string pixel_format;
  Roi roi;
  double exposure_us = 0, gain = 0;
  int packet_size = 0;  // 0 for non-GigE
  std::int64_t packet_delay_ns = 0;
  std::string trigger;  // "Software", "Line0/RisingEdge", "Action1", "free-running"
  std::size_t payload_bytes = 0;
  std::string summary() const;
};

struct StreamStats {
  std::uint64_t completed = 0, failed = 0, underruns = 0;
  std::uint64_t missing_packets = 0, resent_packets = 0;
  std::uint64_t delivered = 0;    // frames put into the queue
  std::uint64_t queue_drops = 0;  // frames evicted from a full queue
  int reconnects = 0;
};

// Returns a new ArvCamera reference or throws DeviceError. The default opener resolves the
// selector; tests pass one that builds fake devices.
using CameraOpener = std::function<ArvCamera*()>;

class StreamOwner;

class Camera {
 public:
  Camera(int index, CameraConfig config, CameraOpener opener = {});
  ~Camera();
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  // Opens and configures (pixel format, ROI, exposure, gain, packets, trigger); logs what was
  // accepted. Throws DeviceError / ConfigError naming the camera.
  void open(const TriggerConfig& trigger);
  void start();  // allocates the buffer pool once per open, starts acquisition
  void stop();
  // Stop, drop the stream; frames still held stay valid until released. `gone`: the camera
  // stopped answering (its control-lost may still be on the way), see retired_.
  void close(bool gone = false);
  bool is_open() const { return camera_ != nullptr; }

  void software_trigger();  // throws DeviceError

  std::optional<Frame> pop(std::chrono::nanoseconds timeout) { return queue_->pop(timeout); }
  std::optional<Frame> try_pop() { return queue_->try_pop(); }
  // Called on the stream thread after each delivered frame (and on control loss).
  void set_notify(std::function<void()> fn) { notify_ = std::move(fn); }

  bool control_lost() const { return lost_->load(); }
  StreamStats stats() const;
  const AcceptedSettings& accepted() const { return accepted_; }
  const CameraConfig& config() const { return config_; }
  int index() const { return index_; }
  const std::string& label() const { return config_.label; }
  ArvCamera* arv() const { return camera_; }  // for tests and diagnostics
  void note_reconnect() { ++reconnects_; }

 private:
  void configure(const TriggerConfig& trigger);
  void read_back(const TriggerConfig& trigger);
  std::string who() const;

  int index_;
  CameraConfig config_;
  CameraOpener opener_;
  ArvCamera* camera_ = nullptr;
  // A camera closed after losing contact is kept one reconnect longer: Aravis emits
  // control-lost from the device's heartbeat thread while holding a reference, and if our
  // unref were the second-to-last the emission's would finalize the device on that very
  // thread (pthread_join on itself; GLib aborts).
  ArvCamera* retired_ = nullptr;
  std::shared_ptr<StreamOwner> stream_;
  std::shared_ptr<BoundedQueue<Frame>> queue_;
  std::shared_ptr<std::atomic<bool>> lost_;
  std::function<void()> notify_;
  AcceptedSettings accepted_;
  StreamStats base_;  // accumulated over previous streams (reconnects)
  int reconnects_ = 0;
};

}  // namespace spancal::acquire
