// bench_acquire: sustained frame sets per second and trigger-to-set latency with N in-process
// Aravis fake cameras (default 4 at 1282x1026 Mono8), software-triggered through CameraRig.
//
//   bench_acquire [--cameras N] [--seconds S] [--fps F] [--width W] [--height H]
//                 [--high-priority]   (stream threads at nice -10, as on the appliance)
//
// Two runs: "max" triggers the next set as soon as the previous one is out (sustained rate);
// "paced" triggers at F Hz (default 60) and counts dropped and incomplete sets. CPU per frame
// is the process's user+system time over the frames delivered, with the fake cameras' own
// fill cost (memset of the frame, measured in the callback) reported apart: the fakes run in
// this process, real cameras would not.
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include "acquire/clock.hpp"
#include "acquire/fake_camera.hpp"
#include "acquire/rig.hpp"

using namespace spancal::acquire;
using namespace std::chrono_literals;

namespace {

struct Args {
  int cameras = 4, width = 1282, height = 1026;
  double seconds = 5, fps = 60;
  bool high_priority = false;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--high-priority") {
      a.high_priority = true;
      --i;
      continue;
    }
    const double v = std::stod(argv[i + 1]);
    if (k == "--cameras")
      a.cameras = int(v);
    else if (k == "--seconds")
      a.seconds = v;
    else if (k == "--fps")
      a.fps = v;
    else if (k == "--width")
      a.width = int(v);
    else if (k == "--height")
      a.height = int(v);
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      std::exit(2);
    }
  }
  return a;
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::atomic<std::int64_t> g_fill_ns{0};

std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

struct Result {
  double seconds = 0;
  std::uint64_t triggers = 0, complete = 0, incomplete = 0, dropped = 0, frames = 0;
  std::vector<double> latency_ms;  // trigger -> set in the consumer's hands
  std::vector<double> close_ms;    // trigger -> set closed by the assembler
  std::vector<double> frame_ms;    // trigger -> last frame of the set received
  std::vector<double> trigger_ms;  // duration of CameraRig::trigger()
  double cpu_s = 0, fill_cpu_s = 0;
  std::string per_camera;
  std::uint64_t unmatched = 0;
  double max_poll_gap_ms = 0;
  std::uint64_t delivered = 0;     // frames the cameras handed to acquisition
  std::uint64_t not_produced = 0;  // triggers a fake camera produced no frame for
};

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(p * double(v.size())))];
}

Result run(const Args& a, bool paced) {
  std::vector<std::unique_ptr<fake::FakeCameraControl>> ctl;
  RigConfig cfg;
  std::vector<CameraOpener> openers;
  for (int i = 0; i < a.cameras; ++i) {
    ctl.push_back(std::make_unique<fake::FakeCameraControl>());
    ctl.back()->camera = i;
    ctl.back()->width = a.width;
    ctl.back()->height = a.height;
    ctl.back()->fill = [](std::uint8_t* data, int w, int h, std::uint64_t n) {
      const std::int64_t t0 = thread_cpu_ns();  // CPU, not wall: preemption is not fill cost
      std::memset(data, int(n & 0xff), std::size_t(w) * std::size_t(h));
      std::memcpy(data, &n, sizeof n);
      g_fill_ns += thread_cpu_ns() - t0;
    };
    CameraConfig cc;
    cc.label = "bench" + std::to_string(i);
    cc.roi = Roi{0, 0, a.width, a.height};
    cc.buffer_count = 8;
    cc.stream_priority =
        a.high_priority ? CameraConfig::ThreadPriority::High : CameraConfig::ThreadPriority::Normal;
    cc.queue_depth = 4;
    cfg.cameras.push_back(cc);
    openers.push_back(fake::fake_opener("BENCH" + std::to_string(i), ctl.back().get()));
  }
  cfg.sets.window_ns = 100'000'000;
  cfg.sets.timeout_ns = 500'000'000;
  cfg.set_queue_depth = 4;
  CameraRig rig(cfg, openers);
  rig.start();

  Result r;
  std::atomic<bool> done{false};
  std::thread consumer([&] {
    while (!done || rig.stats().sets_complete + rig.stats().sets_incomplete < r.triggers) {
      auto s = rig.next_set(200ms);
      if (!s) {
        if (done) break;
        continue;
      }
      r.latency_ms.push_back(double(realtime_ns() - s->trigger_time_ns) * 1e-6);
      r.close_ms.push_back(double(s->completed_time_ns - s->trigger_time_ns) * 1e-6);
      std::int64_t last = 0;
      for (const auto& f : s->frames) {
        if (f.valid()) last = std::max(last, f.info().host_time_ns);
      }
      if (last) r.frame_ms.push_back(double(last - s->trigger_time_ns) * 1e-6);
      for (const auto& f : s->frames) r.frames += f.valid();
    }
  });
  g_fill_ns = 0;
  const double cpu0 = cpu_seconds();
  const std::int64_t t0 = monotonic_ns();
  const std::int64_t period = std::int64_t(1e9 / a.fps);
  std::uint64_t seen = 0;
  while (monotonic_ns() - t0 < std::int64_t(a.seconds * 1e9)) {
    if (paced) {
      const std::int64_t due = t0 + std::int64_t(r.triggers) * period;
      timespec ts{time_t(due / 1'000'000'000), long(due % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    } else {
      // Back to back: wait until the previous set is out before the next trigger.
      while (true) {
        const auto st = rig.stats();
        if (st.sets_complete + st.sets_incomplete >= seen) break;
        std::this_thread::sleep_for(50us);
      }
    }
    const std::int64_t tt = monotonic_ns();
    rig.trigger();
    r.trigger_ms.push_back(double(monotonic_ns() - tt) * 1e-6);
    ++r.triggers;
    ++seen;
  }
  done = true;
  consumer.join();
  r.seconds = double(monotonic_ns() - t0) * 1e-9;
  r.cpu_s = cpu_seconds() - cpu0;
  r.fill_cpu_s = double(g_fill_ns.load()) * 1e-9;
  const auto st = rig.stats();
  r.complete = st.sets_complete;
  r.incomplete = st.sets_incomplete;
  r.dropped = st.sets_dropped;
  for (const auto& c : st.cameras) {
    r.dropped += c.queue_drops;
    r.delivered += c.delivered;
    r.not_produced += r.triggers > c.completed ? r.triggers - c.completed : 0;
    r.per_camera += "    camera: completed " + std::to_string(c.completed) + " failed " +
                    std::to_string(c.failed) + " underruns " + std::to_string(c.underruns) +
                    " delivered " + std::to_string(c.delivered) + " queue drops " +
                    std::to_string(c.queue_drops) + "\n";
  }
  r.unmatched = st.unmatched_frames;
  for (const auto& c : ctl)
    r.max_poll_gap_ms = std::max(r.max_poll_gap_ms, 1e-3 * double(c->max_poll_gap_us));
  rig.stop();
  return r;
}

void report(const char* name, const Args& a, const Result& r) {
  std::printf("%s: %d cameras %dx%d Mono8, %.1f s, %llu triggers\n", name, a.cameras, a.width,
              a.height, r.seconds, static_cast<unsigned long long>(r.triggers));
  std::printf("  sets/s %.1f  complete %llu  incomplete %llu  dropped %llu\n",
              double(r.complete) / r.seconds, static_cast<unsigned long long>(r.complete),
              static_cast<unsigned long long>(r.incomplete),
              static_cast<unsigned long long>(r.dropped));
  std::printf("  trigger-to-set latency ms: p50 %.2f  p95 %.2f  p99 %.2f  max %.2f\n",
              pct(r.latency_ms, 0.50), pct(r.latency_ms, 0.95), pct(r.latency_ms, 0.99),
              pct(r.latency_ms, 1.0));
  std::printf("  of which: last frame received p50 %.2f ms, set closed p50 %.2f ms\n",
              pct(r.frame_ms, 0.5), pct(r.close_ms, 0.5));
  std::printf("  trigger() call p50 %.3f ms max %.3f ms\n", pct(r.trigger_ms, 0.5),
              pct(r.trigger_ms, 1.0));
  std::printf(
      "  frames: %llu triggered, %llu never produced by the fake cameras (merged "
      "triggers), %llu delivered, %llu of them in sets handed out, %llu lost inside "
      "acquisition\n",
      static_cast<unsigned long long>(r.triggers * std::uint64_t(a.cameras)),
      static_cast<unsigned long long>(r.not_produced), static_cast<unsigned long long>(r.delivered),
      static_cast<unsigned long long>(r.frames),
      static_cast<unsigned long long>(r.delivered - std::min(r.delivered, r.frames)));
  std::printf("  fake cameras' longest gap between trigger polls %.1f ms\n", r.max_poll_gap_ms);
  std::printf("  unmatched frames %llu\n%s", static_cast<unsigned long long>(r.unmatched),
              r.per_camera.c_str());
  const double n = double(std::max<std::uint64_t>(1, r.frames));
  std::printf("  CPU per frame: %.3f ms total, of which fake-camera fill %.3f ms (%llu frames)\n",
              1e3 * r.cpu_s / n, 1e3 * r.fill_cpu_s / n, static_cast<unsigned long long>(r.frames));
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  const Args a = parse(argc, argv);
  const Result max = run(a, false);
  report("max", a, max);
  const Result paced = run(a, true);
  char name[64];
  std::snprintf(name, sizeof name, "paced %.0f Hz", a.fps);
  report(name, a, paced);
  const bool clean =
      paced.incomplete == 0 && paced.dropped == 0 && paced.complete == paced.triggers;
  std::printf("zero dropped/incomplete sets at %.0f Hz: %s\n", a.fps, clean ? "yes" : "NO");
  return clean ? 0 : 1;
}
