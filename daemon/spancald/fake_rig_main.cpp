// spancal-fake-rig: a rendered rig on GigE Vision fake cameras, for trying the real spancald
// by hand (tools/try-live.sh). Each camera is an Aravis GV fake on its own 127.0.0.(2+i) (the
// caller gives it a network namespace with those addresses), delivering its rendered view of
// the target while the target is where that camera sees it, blank frames otherwise. It also
// plays the person who carries the target: it follows the service's status through the
// control socket and puts the target where the current prompt asks (a check session: its own
// check placements), so the operator at the client only confirms.
//
//   spancal-fake-rig --out DIR [--cameras 3] [--placements 3] [--seed 3]
// Writes DIR/rendered (the rig, with ground_truth.json) and DIR/spancald.toml (cameras by
// address, the pipe GPIO backend, socket and folders under DIR), then DIR/ready once the
// cameras answer; runs until SIGTERM or SIGINT.
#include <arv.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "daemon/spancald/demo_rig.hpp"

namespace {

using namespace spancal;
using namespace spancal::daemon;
namespace fs = std::filesystem;
using nlohmann::json;

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct Fake {
  ArvGvFakeCamera* gv = nullptr;
  const DemoRig* rig = nullptr;
  int camera = 0;
};

void fillFromRig(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat) {
  auto* f = static_cast<Fake*>(data);
  size_t size = 0;
  auto* p = static_cast<std::uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
  const auto& k = f->rig->session().cameras[static_cast<std::size_t>(f->camera)].intrinsics;
  // Aravis 0.8.26 reports 0 bytes inside a user fill; the payload is the ROI, which the
  // configuration sets to the intrinsics' size, in Mono8.
  if (p && (size == 0 || size >= static_cast<size_t>(k.width) * static_cast<size_t>(k.height)))
    f->rig->fill(f->camera, p, k.width, k.height);
}

// The rig's configuration with its cameras found by address over GigE Vision (as
// tests/process/test_spancald_process.cpp does): loopback needs no packet socket, and frames
// of fakes on a shared machine get more time than a real link needs.
std::string liveConfig(const DemoRig& rig, const fs::path& dir) {
  std::string t = rig.configText(dir, "[check]\nplacements = 1\n");
  for (std::size_t i = 0; i < rig.session().cameras.size(); ++i) {
    const auto& c = rig.session().cameras[i];
    const std::string serial = "serial = \"SN-" + c.name + "\"\n";
    const auto at = t.find(serial);
    if (at == std::string::npos) throw std::runtime_error("no " + serial + " in the rig's config");
    t.replace(at, serial.size(),
              "selector = \"ip:127.0.0." + std::to_string(2 + i) + "\"\nroi = [0, 0, " +
                  std::to_string(c.intrinsics.width) + ", " + std::to_string(c.intrinsics.height) +
                  "]\npacket_socket = false\npacket_size = 1400\n");
  }
  const std::string trigger = "[trigger]\nmode = \"software\"\n";
  t.insert(t.find(trigger) + trigger.size(), "set_window_ms = 1000\nset_timeout_ms = 2000\n");
  // The operator commits (`spancal commit`), as a site that reviews the report first does.
  const std::string holdoff = "confirm_holdoff_ms = 50\n";
  t.insert(t.find(holdoff) + holdoff.size(), "frame_timeout_ms = 4000\nauto_commit = false\n");
  return t;
}

json status(const std::string& socket) {
  // A blocking client of a few lines: connect, one request, one answer line.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket.c_str(), sizeof addr.sun_path - 1);
  json st;
  const timeval tv{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string req = R"({"cmd":"status"})"
                            "\n";
    std::string line;
    char c = 0;
    if (::write(fd, req.data(), req.size()) == static_cast<ssize_t>(req.size()))
      while (::read(fd, &c, 1) == 1 && c != '\n') line += c;
    const json a = json::parse(line, nullptr, false);
    if (a.is_object() && a.contains("status")) st = a["status"];
  }
  ::close(fd);
  return st;
}

int run(const fs::path& out, const DemoRigOptions& o) {
  fs::create_directories(out);
  const fs::path dir = fs::absolute(out);
  DemoRig rig(dir, o);
  std::vector<std::unique_ptr<Fake>> fakes;
  for (int i = 0; i < o.cameras; ++i) {
    auto f = std::make_unique<Fake>();
    const std::string ip = "127.0.0." + std::to_string(2 + i);
    f->gv = arv_gv_fake_camera_new(ip.c_str(), ("SN-cam" + std::to_string(i + 1)).c_str());
    if (!f->gv || !arv_gv_fake_camera_is_running(f->gv))
      throw std::runtime_error("the GigE Vision fake on " + ip +
                               " did not start: is this a network namespace with " + ip +
                               " on lo? (tools/try-live.sh makes one)");
    f->rig = &rig;
    f->camera = i;
    ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(f->gv);
    arv_fake_camera_set_fill_pattern(fake, &fillFromRig, f.get());
    arv_fake_camera_set_trigger_frequency(fake, 1000.0);
    fakes.push_back(std::move(f));
  }
  std::ofstream(dir / "spancald.toml") << liveConfig(rig, dir);
  std::ofstream(dir / "ready") << ::getpid() << "\n";
  std::cout << "spancal-fake-rig: " << o.cameras << " GigE Vision fakes on 127.0.0.2.."
            << 1 + o.cameras << ", configuration " << (dir / "spancald.toml").string() << std::endl;
  // The person with the target: wherever the prompt asks, while the service waits for it.
  const std::string socket = (dir / "control.sock").string();
  std::string shown;
  while (!g_stop) {
    const json st = status(socket);
    std::string now = "nothing";
    if (st.is_object() && (st["phase"] == "waiting-confirm" || st["phase"] == "capturing")) {
      const bool check = st.value("session_kind", "") == "check";
      const int placement = st.value("placement", 1) - 1;
      const std::string group = st.value("group", "");
      now = (check ? "check " : "") + std::to_string(placement + 1) + " " + group;
      if (now != shown) {
        if (check)
          rig.showCheck(placement, group);
        else
          rig.show(placement, group);
      }
    } else if (shown != "nothing") {
      rig.showNothing();
    }
    if (now != shown && now != "nothing")
      std::cout << "spancal-fake-rig: target placed for " << now << std::endl;
    shown = now;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (auto& f : fakes) g_object_unref(f->gv);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spancal-fake-rig: a rendered rig on GigE Vision fake cameras (tools/try-live.sh)"};
  std::string out;
  DemoRigOptions o;
  o.placements = 3;
  o.seed = 3;
  o.check_placements = 1;
  app.add_option("--out", out, "folder for the rendered rig and the configuration")->required();
  app.add_option("--cameras", o.cameras, "cameras (2..6)")->check(CLI::Range(2, 6));
  app.add_option("--placements", o.placements, "placements of the rod")->check(CLI::Range(1, 60));
  app.add_option("--seed", o.seed, "seed of the rig, the placements and the image noise");
  CLI11_PARSE(app, argc, argv);
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  try {
    return run(out, o);
  } catch (const std::exception& e) {
    std::cerr << "spancal-fake-rig: " << e.what() << "\n";
    return 1;
  }
}
