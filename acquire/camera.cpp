#include "acquire/camera.hpp"

#include "acquire/known_cameras.hpp"

#include <arv.h>
#include <spdlog/spdlog.h>

#include <cstring>

#include "acquire/clock.hpp"
#include "acquire/errors.hpp"

namespace spancal::acquire {
namespace {

// Throws DeviceError when err is set; frees it.
void check(GError* err, const std::string& who, const char* what) {
  if (err == nullptr) return;
  std::string msg = who + ": " + what + ": " + err->message;
  g_clear_error(&err);
  throw DeviceError(msg);
}

ArvPixelFormat to_arv(PixelFormat f) {
  switch (f) {
    case PixelFormat::Mono8:
      return ARV_PIXEL_FORMAT_MONO_8;
    case PixelFormat::Mono10:
      return ARV_PIXEL_FORMAT_MONO_10;
    case PixelFormat::Mono12:
      return ARV_PIXEL_FORMAT_MONO_12;
    case PixelFormat::Mono16:
      return ARV_PIXEL_FORMAT_MONO_16;
  }
  return ARV_PIXEL_FORMAT_MONO_8;
}

FrameStatus from_arv(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return FrameStatus::Ok;
    case ARV_BUFFER_STATUS_TIMEOUT:
      return FrameStatus::Timeout;
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return FrameStatus::MissingPackets;
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return FrameStatus::WrongPacketId;
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return FrameStatus::SizeMismatch;
    case ARV_BUFFER_STATUS_ABORTED:
      return FrameStatus::Aborted;
    default:
      return FrameStatus::Other;
  }
}

bool has_feature(ArvCamera* cam, const char* name) {
  GError* err = nullptr;
  const gboolean yes = arv_camera_is_feature_available(cam, name, &err);
  g_clear_error(&err);
  return yes;
}

}  // namespace

// Owns the ArvStream (and a camera reference so the device outlives it); receives buffers on
// the stream thread and gives them back when frames are released.
class StreamOwner : public FrameOwner, public std::enable_shared_from_this<StreamOwner> {
 public:
  StreamOwner(ArvCamera* cam, int index, PixelFormat format, Roi roi,
              std::shared_ptr<BoundedQueue<Frame>> queue, std::shared_ptr<std::atomic<bool>> lost,
              std::function<void()> notify)
      : camera_(ARV_CAMERA(g_object_ref(cam))),
        index_(index),
        format_(format),
        roi_(roi),
        queue_(std::move(queue)),
        lost_(std::move(lost)),
        notify_(std::move(notify)) {}

  ~StreamOwner() override {
    if (stream_) g_object_unref(stream_);  // joins the stream thread
    g_object_unref(camera_);
  }

  void create(const std::string& who, bool socket_buffer_auto,
              CameraConfig::ThreadPriority priority) {
    GError* err = nullptr;
    priority_ = priority;
    stream_ = arv_camera_create_stream(camera_, &on_stream_event, this, &err);
    check(err, who, "create stream");
    if (ARV_IS_GV_STREAM(stream_)) {
      // AUTO sizes the socket buffer to the payload. Aravis applies it when the first packet
      // of a frame arrives, so a first frame larger than net.core.rmem_default that arrives
      // as one burst (loopback) can still lose packets: raise rmem_default on the appliance.
      g_object_set(
          stream_, "socket-buffer",
          socket_buffer_auto ? ARV_GV_STREAM_SOCKET_BUFFER_AUTO : ARV_GV_STREAM_SOCKET_BUFFER_FIXED,
          "packet-resend", ARV_GV_STREAM_PACKET_RESEND_ALWAYS, nullptr);
    }
    buffer_signal_ = g_signal_connect(stream_, "new-buffer", G_CALLBACK(&on_new_buffer), this);
    lost_signal_ = g_signal_connect(arv_camera_get_device(camera_), "control-lost",
                                    G_CALLBACK(&on_control_lost), this);
    active_ = true;
    arv_stream_set_emit_signals(stream_, TRUE);
  }

  void allocate(std::size_t payload, int count) {
    payload_ = payload;
    for (int i = 0; i < count; ++i)
      arv_stream_push_buffer(stream_, arv_buffer_new_allocate(payload));
  }

  // After this no callback touches the queue or notify; the stream lives on until the last
  // outstanding frame is released.
  void deactivate() {
    {
      std::lock_guard lock(mutex_);
      active_ = false;
    }
    if (stream_) {
      arv_stream_set_emit_signals(stream_, FALSE);
      g_signal_handler_disconnect(stream_, buffer_signal_);
    }
    g_signal_handler_disconnect(arv_camera_get_device(camera_), lost_signal_);
  }

  void give_back(void* token) override { arv_stream_push_buffer(stream_, ARV_BUFFER(token)); }

  StreamStats stats() const {
    StreamStats s;
    if (!stream_) return s;
    guint64 completed = 0, failed = 0, underruns = 0;
    arv_stream_get_statistics(stream_, &completed, &failed, &underruns);
    s.completed = completed;
    s.failed = failed;
    s.underruns = underruns;
    if (ARV_IS_GV_STREAM(stream_)) {
      s.missing_packets = arv_stream_get_info_uint64_by_name(stream_, "n_missing_packets");
      s.resent_packets = arv_stream_get_info_uint64_by_name(stream_, "n_resent_packets");
    }
    s.delivered = delivered_.load();
    return s;
  }

 private:
  static void on_new_buffer(ArvStream* stream, StreamOwner* self) {
    std::lock_guard lock(self->mutex_);
    if (!self->active_) return;
    ArvBuffer* b = arv_stream_try_pop_buffer(stream);
    if (b == nullptr) return;
    FrameInfo info;
    info.camera = self->index_;
    info.frame_id = arv_buffer_get_frame_id(b);
    info.device_time_ns = std::int64_t(arv_buffer_get_timestamp(b));
    info.host_time_ns = std::int64_t(arv_buffer_get_system_timestamp(b));
    if (info.host_time_ns == 0) info.host_time_ns = realtime_ns();
    info.status = from_arv(arv_buffer_get_status(b));
    info.format = self->format_;
    info.width = self->roi_.width;
    info.height = self->roi_.height;
    if (info.status == FrameStatus::Ok &&
        arv_buffer_get_payload_type(b) == ARV_BUFFER_PAYLOAD_TYPE_IMAGE) {
      const int w = arv_buffer_get_image_width(b), h = arv_buffer_get_image_height(b);
      if (w > 0 && h > 0) {
        info.width = w;
        info.height = h;
      }
    }
    const std::size_t expected =
        std::size_t(info.width) * std::size_t(info.height) * bytes_per_pixel(info.format);
    std::size_t size = 0;
    const void* data = arv_buffer_get_data(b, &size);
    // Aravis 0.8.26 leaves the size at 0 when a fake camera's user fill callback wrote the
    // image; the allocation is the payload, so the configured geometry is what was written.
    if (size == 0 && info.status == FrameStatus::Ok) size = std::min(expected, self->payload_);
    if (info.status == FrameStatus::Ok && size < expected) info.status = FrameStatus::SizeMismatch;
    Frame f(info, static_cast<const std::byte*>(data), std::min(size, expected),
            self->shared_from_this(), b);
    self->delivered_++;
    auto evicted = self->queue_->push(std::move(f));
    evicted.reset();  // returns the dropped buffer to the stream now
    if (self->notify_) self->notify_();
  }

  // Runs on the stream thread; INIT comes once, before any frame.
  static void on_stream_event(void* data, ArvStreamCallbackType type, ArvBuffer*) {
    auto* self = static_cast<StreamOwner*>(data);
    if (type != ARV_STREAM_CALLBACK_TYPE_INIT) return;
    bool ok = true;
    if (self->priority_ == CameraConfig::ThreadPriority::High)
      ok = arv_make_thread_high_priority(-10);
    if (self->priority_ == CameraConfig::ThreadPriority::Realtime)
      ok = arv_make_thread_realtime(10);
    if (!ok) {
      spdlog::warn("camera #{}: could not raise the stream thread's priority (no permission?)",
                   self->index_);
    }
  }

  static void on_control_lost(ArvDevice*, StreamOwner* self) {
    std::lock_guard lock(self->mutex_);
    if (!self->active_) return;
    self->lost_->store(true);
    spdlog::error("camera #{}: control lost (heartbeat failed)", self->index_);
    if (self->notify_) self->notify_();
  }

  ArvCamera* camera_;
  ArvStream* stream_ = nullptr;
  int index_;
  PixelFormat format_;
  Roi roi_;
  std::size_t payload_ = 0;
  CameraConfig::ThreadPriority priority_ = CameraConfig::ThreadPriority::Normal;
  std::shared_ptr<BoundedQueue<Frame>> queue_;
  std::shared_ptr<std::atomic<bool>> lost_;
  std::function<void()> notify_;
  std::mutex mutex_;
  bool active_ = false;
  gulong buffer_signal_ = 0, lost_signal_ = 0;
  std::atomic<std::uint64_t> delivered_{0};
};

CameraSelector CameraSelector::parse(const std::string& text) {
  const auto colon = text.find(':');
  const std::string key = colon == std::string::npos ? "" : text.substr(0, colon);
  CameraSelector s;
  if (key == "serial")
    s.kind = Kind::Serial;
  else if (key == "name")
    s.kind = Kind::UserName;
  else if (key == "ip")
    s.kind = Kind::Address;
  else if (key == "id")
    s.kind = Kind::DeviceId;
  else {
    s.kind = Kind::DeviceId;
    s.value = text;
    return s;
  }
  s.value = text.substr(colon + 1);
  if (s.value.empty()) throw ConfigError("camera selector '" + text + "' has no value");
  return s;
}

std::string CameraSelector::describe() const {
  switch (kind) {
    case Kind::Serial:
      return "serial:" + value;
    case Kind::UserName:
      return "name:" + value;
    case Kind::Address:
      return "ip:" + value;
    case Kind::DeviceId:
      return "id:" + value;
  }
  return value;
}

TriggerMode trigger_mode_from_string(const std::string& s) {
  if (s == "software") return TriggerMode::Software;
  if (s == "hardware") return TriggerMode::Hardware;
  if (s == "action") return TriggerMode::Action;
  if (s == "free-running" || s == "free_running") return TriggerMode::FreeRunning;
  throw ConfigError("unknown trigger mode '" + s +
                    "': use software, hardware, action or free-running");
}

std::string_view to_string(TriggerMode m) {
  switch (m) {
    case TriggerMode::Software:
      return "software";
    case TriggerMode::Hardware:
      return "hardware";
    case TriggerMode::Action:
      return "action";
    case TriggerMode::FreeRunning:
      return "free-running";
  }
  return "?";
}

std::string AcceptedSettings::summary() const {
  return fmt::format(
      "{} {} serial {} ({}): {} roi {}x{}+{}+{} exposure {:.1f} us gain {:.2f} packet {} B "
      "delay {} ns trigger {} payload {} B",
      vendor, model, serial, device_id, pixel_format, roi.width, roi.height, roi.x, roi.y,
      exposure_us, gain, packet_size, packet_delay_ns, trigger, payload_bytes);
}

namespace {

ArvCamera* open_by_selector(const CameraSelector& sel, const std::string& who) {
  GError* err = nullptr;
  std::string id = sel.value;
  if (sel.kind == CameraSelector::Kind::Serial) {
    arv_update_device_list();
    id.clear();
    std::string seen;
    for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
      const char* serial = arv_get_device_serial_nbr(i);
      seen += std::string(seen.empty() ? "" : ", ") + (serial ? serial : "?");
      if (serial != nullptr && sel.value == serial) id = arv_get_device_id(i);
    }
    if (id.empty()) {
      throw DeviceError(who + ": no camera with serial " + sel.value + " among those found [" +
                        seen + "]; check cabling, power and the subnet");
    }
  }
  // Aravis resolves device ids, IP addresses and GigE user-defined names itself.
  ArvCamera* cam = arv_camera_new(id.c_str(), &err);
  check(err, who, "open");
  if (sel.kind == CameraSelector::Kind::UserName) {
    const char* user = arv_camera_get_string(cam, "DeviceUserID", &err);
    const std::string got = user ? user : "";
    g_clear_error(&err);
    if (got != sel.value) {
      g_object_unref(cam);
      throw DeviceError(who + ": opened a camera whose DeviceUserID is '" + got + "'");
    }
  }
  return cam;
}

}  // namespace

Camera::Camera(int index, CameraConfig config, CameraOpener opener)
    : index_(index),
      config_(std::move(config)),
      opener_(std::move(opener)),
      queue_(std::make_shared<BoundedQueue<Frame>>(std::size_t(std::max(1, config_.queue_depth)))),
      lost_(std::make_shared<std::atomic<bool>>(false)) {
  if (config_.label.empty()) config_.label = config_.selector.describe();
  if (config_.buffer_count < config_.queue_depth + 2) {
    throw ConfigError(who() + ": buffer_count " + std::to_string(config_.buffer_count) +
                      " must exceed queue_depth " + std::to_string(config_.queue_depth) +
                      " by at least 2, or the stream runs out of buffers");
  }
  if (!opener_) {
    opener_ = [sel = config_.selector, w = who()] { return open_by_selector(sel, w); };
  }
}

Camera::~Camera() {
  close();
  if (retired_ != nullptr) g_object_unref(retired_);
}

std::string Camera::who() const {
  return "camera " + config_.label + " (" + config_.selector.describe() + ")";
}

void Camera::open(const TriggerConfig& trigger) {
  close();
  camera_ = opener_();
  lost_->store(false);
  try {
    configure(trigger);
  } catch (...) {
    close();
    throw;
  }
}

void Camera::configure(const TriggerConfig& trigger) {
  GError* err = nullptr;
  ArvCamera* c = camera_;
  arv_camera_set_pixel_format(c, to_arv(config_.pixel_format), &err);
  if (err != nullptr) {
    guint n = 0;
    GError* e2 = nullptr;
    const char** names = arv_camera_dup_available_pixel_formats_as_strings(c, &n, &e2);
    std::string avail;
    for (guint i = 0; names != nullptr && i < n; ++i)
      avail += std::string(i ? ", " : "") + names[i];
    g_free(static_cast<gpointer>(names));
    g_clear_error(&e2);
    std::string msg = who() + ": pixel format " + std::string(to_string(config_.pixel_format)) +
                      " refused (" + err->message + "); the camera offers: " + avail;
    g_clear_error(&err);
    throw ConfigError(msg);
  }
  int sw = 0, sh = 0;
  arv_camera_get_sensor_size(c, &sw, &sh, &err);
  check(err, who(), "read sensor size");
  if (config_.roi && (config_.roi->x < 0 || config_.roi->y < 0 || config_.roi->width <= 0 ||
                      config_.roi->height <= 0 || config_.roi->x + config_.roi->width > sw ||
                      config_.roi->y + config_.roi->height > sh)) {
    throw ConfigError(fmt::format("{}: roi {}x{}+{}+{} does not fit its {}x{} sensor", who(),
                                  config_.roi->width, config_.roi->height, config_.roi->x,
                                  config_.roi->y, sw, sh));
  }
  const Roi roi = config_.roi.value_or(Roi{0, 0, sw, sh});
  arv_camera_set_region(c, roi.x, roi.y, roi.width, roi.height, &err);
  check(err, who(), "set region");
  const auto text = [&](const char* s) {
    std::string v = s ? s : "";
    g_clear_error(&err);
    return v;
  };
  const KnownCameraDefaults known =
      known_camera_defaults(text(arv_camera_get_vendor_name(c, &err)),
                            text(arv_camera_get_model_name(c, &err)), arv_camera_is_gv_device(c));
  if (known.auto_exposure_off) {
    // Settings that drift between shots would make one session's images inconsistent.
    for (const char* f : {"ExposureAuto", "GainAuto"}) {
      if (!has_feature(c, f)) continue;
      arv_camera_set_string(c, f, "Off", &err);
      check(err, who(), (std::string("set ") + f + " Off").c_str());
    }
  }
  if (config_.exposure_us) {
    arv_camera_set_exposure_time(c, *config_.exposure_us, &err);
    check(err, who(), "set exposure");
  }
  if (config_.gain) {
    arv_camera_set_gain(c, *config_.gain, &err);
    check(err, who(), "set gain");
  }
  if (arv_camera_is_gv_device(c)) {
    if (config_.packet_size) {
      arv_camera_gv_set_packet_size(c, *config_.packet_size, &err);
      check(err, who(), "set packet size");
    } else if (known.negotiate_packet_size) {
      // The largest packet the link passes (Aravis sends test packets with "don't fragment").
      const guint size = arv_camera_gv_auto_packet_size(c, &err);
      if (err != nullptr) {
        spdlog::warn("{}: packet size negotiation failed ({}); keeping the camera's", who(),
                     err->message);
        g_clear_error(&err);
      } else {
        spdlog::info("{}: packet size negotiated: {} B", who(), size);
      }
    }
    if (config_.packet_delay_ns) {
      arv_camera_gv_set_packet_delay(c, *config_.packet_delay_ns, &err);
      check(err, who(), "set packet delay");
    }
    arv_camera_gv_set_stream_options(c, config_.packet_socket
                                            ? ARV_GV_STREAM_OPTION_NONE
                                            : ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
  }
  switch (trigger.mode) {
    case TriggerMode::FreeRunning:
      arv_camera_clear_triggers(c, &err);
      check(err, who(), "clear triggers");
      if (arv_camera_is_frame_rate_available(c, &err)) {
        arv_camera_set_frame_rate(c, trigger.free_run_fps, &err);  // also sets TriggerMode=Off
      }
      check(err, who(), "set frame rate");
      break;
    case TriggerMode::Software:
      arv_camera_set_trigger(c, "Software", &err);
      check(err, who(), "set software trigger");
      break;
    case TriggerMode::Hardware: {
      const std::string line = trigger.line.empty() ? default_trigger_line(known) : trigger.line;
      arv_camera_set_trigger(c, line.c_str(), &err);
      check(err, who(), ("set trigger source " + line).c_str());
      if (has_feature(c, "TriggerActivation")) {
        arv_camera_set_string(c, "TriggerActivation", trigger.activation.c_str(), &err);
        check(err, who(), ("set TriggerActivation " + trigger.activation).c_str());
      }
      break;
    }
    case TriggerMode::Action:
      for (const char* f : {"ActionDeviceKey", "ActionGroupKey", "ActionGroupMask"}) {
        if (!has_feature(c, f)) {
          throw ConfigError(who() + ": has no " + f +
                            " feature, so it cannot be triggered by action commands; use "
                            "hardware or software triggering for this rig");
        }
      }
      if (has_feature(c, "ActionSelector")) {
        arv_camera_set_integer(c, "ActionSelector", 1, &err);
        check(err, who(), "set ActionSelector");
      }
      arv_camera_set_integer(c, "ActionDeviceKey", trigger.action_device_key, &err);
      check(err, who(), "set ActionDeviceKey");
      arv_camera_set_integer(c, "ActionGroupKey", trigger.action_group_key, &err);
      check(err, who(), "set ActionGroupKey");
      arv_camera_set_integer(c, "ActionGroupMask", trigger.action_group_mask, &err);
      check(err, who(), "set ActionGroupMask");
      arv_camera_set_trigger(c, "Action1", &err);
      check(err, who(), "set trigger source Action1");
      break;
  }
  read_back(trigger);
  accepted_.known_family = known.family;
  if (!known.family.empty()) spdlog::info("{}: {} defaults applied", who(), known.family);
  if (config_.expected_size && (accepted_.roi.width != config_.expected_size->width ||
                                accepted_.roi.height != config_.expected_size->height)) {
    throw ConfigError(fmt::format(
        "{}: delivers {}x{} images ({}, sensor {}x{}) but its intrinsics{} are for {}x{}; set "
        "`roi` to the region they were calibrated on, or calibrate at this size",
        who(), accepted_.roi.width, accepted_.roi.height,
        config_.roi ? "roi as configured" : "no roi configured: full sensor", sw, sh,
        config_.expected_source.empty() ? "" : " (" + config_.expected_source + ")",
        config_.expected_size->width, config_.expected_size->height));
  }
  spdlog::info("{} accepted: {}", who(), accepted_.summary());  // only once it is
}

void Camera::read_back(const TriggerConfig& trigger) {
  GError* err = nullptr;
  ArvCamera* c = camera_;
  auto str = [&](const char* s) {
    std::string v = s ? s : "";
    g_clear_error(&err);
    return v;
  };
  AcceptedSettings& a = accepted_;
  a.vendor = str(arv_camera_get_vendor_name(c, &err));
  a.model = str(arv_camera_get_model_name(c, &err));
  a.serial = str(arv_camera_get_device_serial_number(c, &err));
  a.device_id = str(arv_camera_get_device_id(c, &err));
  a.pixel_format = str(arv_camera_get_pixel_format_as_string(c, &err));
  arv_camera_get_region(c, &a.roi.x, &a.roi.y, &a.roi.width, &a.roi.height, &err);
  check(err, who(), "read region");
  a.exposure_us = arv_camera_get_exposure_time(c, &err);
  g_clear_error(&err);
  a.gain = arv_camera_get_gain(c, &err);
  g_clear_error(&err);
  if (arv_camera_is_gv_device(c)) {
    a.packet_size = int(arv_camera_gv_get_packet_size(c, &err));
    g_clear_error(&err);
    a.packet_delay_ns = arv_camera_gv_get_packet_delay(c, &err);
    g_clear_error(&err);
  }
  a.payload_bytes = arv_camera_get_payload(c, &err);
  check(err, who(), "read payload size");
  switch (trigger.mode) {
    case TriggerMode::FreeRunning:
      a.trigger = "free-running";
      break;
    default: {
      a.trigger = str(arv_camera_get_trigger_source(c, &err));
      if (trigger.mode == TriggerMode::Hardware && has_feature(c, "TriggerActivation")) {
        a.trigger += "/" + str(arv_camera_get_string(c, "TriggerActivation", &err));
      }
    }
  }
  if (a.pixel_format != to_string(config_.pixel_format)) {
    throw ConfigError(who() + ": asked for " + std::string(to_string(config_.pixel_format)) +
                      " but the camera reports " + a.pixel_format);
  }
}

void Camera::start() {
  if (camera_ == nullptr) throw DeviceError(who() + ": start() before open()");
  if (stream_) return;
  stream_ = std::make_shared<StreamOwner>(camera_, index_, config_.pixel_format, accepted_.roi,
                                          queue_, lost_, notify_);
  stream_->create(who(), config_.socket_buffer_auto, config_.stream_priority);
  stream_->allocate(accepted_.payload_bytes, config_.buffer_count);
  GError* err = nullptr;
  arv_camera_start_acquisition(camera_, &err);
  if (err != nullptr) {
    stream_->deactivate();
    stream_.reset();
  }
  check(err, who(), "start acquisition");
}

void Camera::stop() {
  if (camera_ == nullptr || !stream_) return;
  GError* err = nullptr;
  if (!lost_->load()) arv_camera_stop_acquisition(camera_, &err);
  g_clear_error(&err);  // a lost camera cannot be told to stop; nothing more to do about it
  const StreamStats s = stream_->stats();
  base_.completed += s.completed;
  base_.failed += s.failed;
  base_.underruns += s.underruns;
  base_.missing_packets += s.missing_packets;
  base_.resent_packets += s.resent_packets;
  base_.delivered += s.delivered;
  stream_->deactivate();
  stream_.reset();
  while (queue_->try_pop()) {
  }  // queued frames go back to their (retired) stream
}

void Camera::close(bool gone) {
  const bool lost = gone || lost_->load();
  stop();
  if (camera_ == nullptr) return;
  if (retired_ != nullptr) {
    g_object_unref(retired_);  // its control-lost emission is long over
    retired_ = nullptr;
  }
  if (lost) {
    retired_ = camera_;
  } else {
    g_object_unref(camera_);
  }
  camera_ = nullptr;
}

void Camera::software_trigger() {
  if (camera_ == nullptr) throw DeviceError(who() + ": trigger while not open");
  GError* err = nullptr;
  arv_camera_software_trigger(camera_, &err);
  check(err, who(), "software trigger");
}

StreamStats Camera::stats() const {
  StreamStats s = base_;
  if (stream_) {
    const StreamStats now = stream_->stats();
    s.completed += now.completed;
    s.failed += now.failed;
    s.underruns += now.underruns;
    s.missing_packets += now.missing_packets;
    s.resent_packets += now.resent_packets;
    s.delivered += now.delivered;
  }
  s.queue_drops = queue_->drops();
  s.reconnects = reconnects_;
  return s;
}

}  // namespace spancal::acquire
