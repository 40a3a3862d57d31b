#include "tools/dlppf/server_args.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "src/core/error.h"
#include "src/core/file_io.h"

namespace dlppf {

namespace fs = std::filesystem;

const std::set<std::string>& ServerArgNames() {
  static const std::set<std::string> names = {"port", "bind", "max-request-bytes", "threads", "max-conn-per-address",
                                              "header-timeout", "token-file"};
  return names;
}

const std::set<std::string>& SimRigArgNames() {
  static const std::set<std::string> names = {"seed", "hand-mode", "occluders", "placement-noise"};
  return names;
}

SimRigArgs SimRigArgsFromArgs(const Args& a) {
  SimRigArgs s;
  s.rig.seed = a.Seed();
  const std::string hand_mode = a.String("hand-mode", D435ModeName(s.rig.hand_mode));
  if (!D435ModeFromName(hand_mode, &s.rig.hand_mode))
    ThrowError("", "--hand-mode", "expected 320x240, 424x240, 640x480 or 848x480, got '" + hand_mode + "'");
  if (const std::string e = s.rig.Check(); !e.empty()) ThrowError("", "--seed/--hand-mode", e);
  const double occ = a.Double("occluders", 0);
  if (occ < 0 || occ > 4 || occ != std::floor(occ)) ThrowError("", "--occluders", "expected an integer in [0, 4]");
  s.occluders = static_cast<int>(occ);
  if (a.Has("placement-noise")) {
    const std::vector<double> v = a.DoubleList("placement-noise");
    if (v.size() != 2 || v[0] < 0 || v[0] > 20 || v[1] < 0 || v[1] > 30)
      ThrowError("", "--placement-noise", "expected MM,DEG (mm in [0, 20], degrees in [0, 30])");
    s.placement_sigma_mm = v[0];
    s.placement_sigma_deg = v[1];
  }
  return s;
}

std::string ReadTokenFile(const std::string& path, const std::string& option) {
  if (!FileExists(path)) ThrowError(path, option, "no such file");
  std::string text = ReadFileToString(path);
  const size_t nl = text.find('\n');
  if (nl != std::string::npos && text.find_first_not_of(" \t\r\n", nl) != std::string::npos)
    ThrowError(path, option, "expected one line (the token)");
  text = text.substr(0, nl);
  const size_t b = text.find_first_not_of(" \t\r"), e = text.find_last_not_of(" \t\r");
  text = b == std::string::npos ? "" : text.substr(b, e - b + 1);
  if (text.empty()) ThrowError(path, option, "the file holds no token");
  return text;
}

ServerOptions ServerOptionsFromArgs(const Args& a, const std::string& command, int default_port) {
  ServerOptions so;
  so.log_name = command;
  so.bind = a.String("bind", "127.0.0.1");
  const double port = a.Double("port", default_port);
  if (port < 0 || port > 65535 || port != std::floor(port)) ThrowError("", "--port", "expected an integer in [0, 65535]");
  so.port = static_cast<int>(port);
  const double max_bytes = a.Double("max-request-bytes", 1 << 20);
  if (max_bytes < 1024 || max_bytes > (1 << 30)) ThrowError("", "--max-request-bytes", "expected 1024 .. 2^30");
  so.max_request_bytes = static_cast<size_t>(max_bytes);
  const double threads = a.Double("threads", 32);
  if (threads < 1 || threads > 256 || threads != std::floor(threads)) ThrowError("", "--threads", "expected an integer in [1, 256]");
  so.threads = static_cast<int>(threads);
  const double per_address = a.Double("max-conn-per-address", std::min(16, so.threads));
  if (per_address < 1 || per_address > so.threads || per_address != std::floor(per_address))
    ThrowError("", "--max-conn-per-address", "expected an integer in [1, --threads]");
  so.max_conn_per_address = static_cast<int>(per_address);
  so.header_timeout_s = a.Double("header-timeout", 5.0);
  if (!(so.header_timeout_s >= 0.1 && so.header_timeout_s <= 600)) ThrowError("", "--header-timeout", "expected seconds in [0.1, 600]");
  if (a.Has("token-file")) so.token = ReadTokenFile(a.String("token-file", ""));
  if (const std::string e = so.Check(); !e.empty()) {
    if (a.Has("token-file") && e.find("token") != std::string::npos) ThrowError(a.String("token-file", ""), "--token-file", e);
    ThrowError("", "--bind", e);
  }
  if (a.Has("token-file")) {
    std::error_code ec;
    const fs::perms perms = fs::status(a.String("token-file", ""), ec).permissions();
    if (!ec && (perms & (fs::perms::group_read | fs::perms::others_read)) != fs::perms::none)
      std::fprintf(stderr, "%s: warning: %s is readable by other users (chmod 600 it)\n", command.c_str(),
                   a.String("token-file", "").c_str());
  }
  return so;
}

RecordingDatasetOptions RecordingOptionsFromArgs(const Args& a) {
  RecordingDatasetOptions o;
  o.recording_dir = a.RequiredString("recording");
  o.calibration_dir = a.RequiredString("calibration");
  o.models_dir = a.RequiredString("models");
  for (const auto& [dir, option] : {std::pair<std::string, const char*>{o.recording_dir, "--recording"},
                                    {o.calibration_dir, "--calibration"}, {o.models_dir, "--models"}})
    if (!DirectoryExists(dir)) ThrowError(dir, option, "not a directory");
  return o;
}

}  // namespace dlppf
