#include "src/server/service.h"

#include <xmlrpc-c/base.h>
#include <xmlrpc-c/base.hpp>
#include <xmlrpc-c/registry.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>

#include "datasets/bop_images.h"
#include "src/core/error.h"
#include "src/core/pose_json.h"
#include "src/core/file_io.h"
#include "src/server/xmlrpc_values.h"

namespace dlppf {

namespace {

namespace fs = std::filesystem;
using xmlrpc::Array;
using xmlrpc::Fault;
using xmlrpc::Has;
using xmlrpc::Integer;
using xmlrpc::Method;
using xmlrpc::Number;
using xmlrpc::Params;
using xmlrpc::Pose16;
using xmlrpc::PoseMember;
using xmlrpc::String;
using xmlrpc::Struct;
using xmlrpc::Vec3;
using xmlrpc_c::value;

void RequireMsgId(const Struct& s, int expected, const char* method) {
  const int id = Integer(s, "msg_id", method);
  if (id != expected)
    Fault(std::string(method) + ": msg_id " + std::to_string(id) + ", this method takes Msg " + std::to_string(expected),
          xmlrpc_c::fault::CODE_REQUEST_REFUSED);
}

// The session state machine of Steps 1-7.
enum class State { kNeedCapture, kReady, kLocated, kArrived };
const char* Expected(State s) {
  switch (s) {
    case State::kNeedCapture: return "Msg 1 (capture)";
    case State::kReady: return "Msg 3 (locate) or Msg 1 (capture)";
    case State::kLocated: return "move_robot, then Msg 5 (estimate)";
    case State::kArrived: return "Msg 5 (estimate)";
  }
  return "";
}

struct Session {
  State state = State::kNeedCapture;
  RgbdFrame top;
  int capture = -1;
  TargetLocation location;
  MovePlan plan;
  uint64_t last_used = 0;
  int queries = 0;
  uint64_t lease = 0;  // the generation of the rig lease its capture took (0: none)
};

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

std::string ServiceOptions::Check() const {
  if (out_dir.empty()) return "out_dir is required (top-view images are written there)";
  if (max_sessions < 1 || max_sessions > 100000) return "max_sessions must be in [1, 100000]";
  if (!(lease_timeout_s >= 0.1 && lease_timeout_s <= 3600)) return "lease_timeout_s must be in [0.1, 3600]";
  if (!(lease_wait_s >= 0 && lease_wait_s <= 3600)) return "lease_wait_s must be in [0, 3600]";
  if (keep_top_images < 0) return "keep_top_images must be >= 0";
  return "";
}

struct PipelineService::Impl {
  HybridPipeline* pipeline;
  ServerRig* rig;
  ServiceOptions options;
  xmlrpc_c::registry registry;
  std::mutex rig_mutex;       // the rig is one physical thing: one call at a time uses it
  std::mutex session_mutex;   // guards `sessions` and the counters
  std::map<std::string, std::shared_ptr<std::pair<std::mutex, Session>>> sessions;
  uint64_t clock = 0;
  int next_session = 1;
  int captures = 0;
  int estimates = 0;
  std::atomic<bool> shutdown{false};
  std::function<void()> on_shutdown;
  std::unique_ptr<AppendFile> truth_journal;  // ground_truth.jsonl: one line per capture, appended

  // The rig lease (one cycle, one rig). A capture queues for it in arrival order; the holder keeps it
  // until Msg 6 (without keep_lease), `release`, or lease_timeout_s without a call while none of its
  // calls runs. Each taking starts a new generation; a session's mid-cycle calls need the generation
  // its capture took, so a session whose lease lapsed and was taken cannot act on another's scene.
  struct Lease {
    std::string holder;        // session id; empty: free
    uint64_t generation = 0;
    int capture = -1;          // the capture that took it
    int busy = 0;              // the holder's calls running now
    Clock::time_point last;    // the holder's last call began or ended
  };
  std::mutex lease_mutex;
  std::condition_variable lease_cv;
  Lease lease;
  std::deque<uint64_t> lease_queue;  // tickets of waiting captures, oldest first
  uint64_t next_ticket = 0;
  bool stopped = false;  // under lease_mutex: Stop() ends every wait

  bool LeaseLapsed(Clock::time_point now) const {
    return !lease.holder.empty() && lease.busy == 0 && Seconds(now - lease.last) > options.lease_timeout_s;
  }

  // Takes the lease for session `id` (renews it if `id` holds it), waiting in order behind earlier
  // captures up to lease_wait_s. Counts the capture as a running call of the holder (EndCall).
  uint64_t AcquireLease(const std::string& id) {
    std::unique_lock<std::mutex> l(lease_mutex);
    Clock::time_point now = Clock::now();
    if (lease.holder == id) {
      ++lease.busy;
      lease.last = now;
      return lease.generation;
    }
    const uint64_t ticket = next_ticket++;
    lease_queue.push_back(ticket);
    const Clock::time_point give_up = now + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.lease_wait_s));
    while (true) {
      now = Clock::now();
      const bool free = lease.holder.empty() || LeaseLapsed(now);
      if (!stopped && lease_queue.front() == ticket && free) break;
      if (stopped || now >= give_up) {
        lease_queue.erase(std::find(lease_queue.begin(), lease_queue.end(), ticket));
        lease_cv.notify_all();
        if (stopped) Fault("capture: the server is stopping", xmlrpc_c::fault::CODE_REQUEST_REFUSED);
        std::ostringstream m;
        m << std::fixed << std::setprecision(1) << "capture: the rig is leased to session '" << lease.holder
          << "' (its cycle of capture " << lease.capture << ", last call " << Seconds(now - lease.last)
          << " s ago); waited " << options.lease_wait_s << " s in line, try again";
        Fault(m.str(), xmlrpc_c::fault::CODE_REQUEST_REFUSED);
      }
      Clock::time_point until = give_up;
      if (!lease.holder.empty() && lease.busy == 0)
        until = std::min(until, lease.last + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(options.lease_timeout_s + 0.01)));
      lease_cv.wait_until(l, until);
    }
    lease_queue.pop_front();
    lease.holder = id;
    ++lease.generation;
    lease.capture = -1;
    lease.busy = 1;
    lease.last = now;
    lease_cv.notify_all();
    return lease.generation;
  }

  // A mid-cycle call of `session` (id): its capture's lease must still be its own.
  void BeginCall(const std::string& id, Session* session, const char* method) {
    std::lock_guard<std::mutex> l(lease_mutex);
    if (session->lease == 0 || lease.holder != id || lease.generation != session->lease) {
      session->state = State::kNeedCapture;
      session->lease = 0;
      session->top = RgbdFrame();  // its frame is of no use without the rig
      std::ostringstream m;
      m << method << ": this session's rig lease has ended (Msg 6, release, or " << options.lease_timeout_s
        << " s without a call, after which another session took the rig): start a new cycle with Msg 1 (capture)";
      Fault(m.str(), xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    }
    ++lease.busy;
    lease.last = Clock::now();
  }
  void EndCall(const std::string& id, bool release) {
    {
      std::lock_guard<std::mutex> l(lease_mutex);
      if (lease.holder != id) return;
      --lease.busy;
      lease.last = Clock::now();
      if (release && lease.busy == 0) lease.holder.clear();
    }
    lease_cv.notify_all();
  }
  // Ends the call counted by AcquireLease or BeginCall when the scope ends (normally or by a fault).
  struct CallScope {
    Impl* impl;
    std::string id;
    bool release = false;
    ~CallScope() { impl->EndCall(id, release); }
  };
  void ReleaseLease(const std::string& id) {
    {
      std::lock_guard<std::mutex> l(lease_mutex);
      if (lease.holder != id) return;
      if (lease.busy == 0) lease.holder.clear();
    }
    lease_cv.notify_all();
  }
  const std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  std::shared_ptr<std::pair<std::mutex, Session>> GetSession(const std::string& id, bool create, std::string* new_id) {
    std::lock_guard<std::mutex> lock(session_mutex);
    if (!id.empty()) {
      const auto it = sessions.find(id);
      if (it == sessions.end()) Fault("unknown session '" + id + "' (Msg 1 without a session opens one)", xmlrpc_c::fault::CODE_REQUEST_REFUSED);
      it->second->second.last_used = ++clock;
      return it->second;
    }
    if (!create) Fault("missing member 'session' (Msg 1 returns one)", xmlrpc_c::fault::CODE_TYPE);
    if (sessions.size() >= options.max_sessions) {
      auto oldest = sessions.begin();
      for (auto it = sessions.begin(); it != sessions.end(); ++it)
        if (it->second->second.last_used < oldest->second->second.last_used) oldest = it;
      ReleaseLease(oldest->first);
      sessions.erase(oldest);
    }
    *new_id = "s" + std::to_string(next_session++);
    auto s = std::make_shared<std::pair<std::mutex, Session>>();
    s->second.last_used = ++clock;
    sessions[*new_id] = s;
    return s;
  }

  // An existing session for a mid-cycle message, locked for the call, in the state `expected` (else a
  // fault naming the message the session waits for).
  struct LockedSession {
    std::shared_ptr<std::pair<std::mutex, Session>> holder;
    std::unique_lock<std::mutex> lock;
    Session& operator*() const { return holder->second; }
  };
  LockedSession Continue(const std::string& id, const char* method, State expected) {
    std::string unused;
    auto s = GetSession(id, false, &unused);
    std::unique_lock<std::mutex> lock(s->first);
    if (s->second.state != expected)
      Fault(std::string(method) + ": out of order, expected " + Expected(s->second.state), xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    return {s, std::move(lock)};
  }

  value Capture(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "capture");
    RequireMsgId(p, 1, "capture");
    std::string id = String(p, "session", "capture");
    if (Has(p, "inline_image") && p.at("inline_image").type() != value::TYPE_BOOLEAN)
      Fault("capture: member 'inline_image' must be a boolean", xmlrpc_c::fault::CODE_TYPE);
    const bool inline_image = Has(p, "inline_image") && static_cast<bool>(xmlrpc_c::value_boolean(p.at("inline_image")));
    std::string new_id;
    auto s = GetSession(id, true, &new_id);
    if (id.empty()) id = new_id;
    std::lock_guard<std::mutex> slock(s->first);
    Session& session = s->second;
    if (session.state == State::kLocated || session.state == State::kArrived)
      Fault("capture: out of order, expected " + std::string(Expected(session.state)), xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    session.lease = AcquireLease(id);
    CallScope scope{this, id};
    StepTiming timing;
    int index;
    std::vector<CaptureTruth> truth;
    {
      std::lock_guard<std::mutex> lock(rig_mutex);
      {
        std::lock_guard<std::mutex> l(session_mutex);
        index = captures++;
      }
      rig->PrepareCapture(index);
      session.top = pipeline->CaptureTop(&timing);
      truth = rig->Truth();
    }
    {
      std::lock_guard<std::mutex> l(lease_mutex);
      lease.capture = index;
    }
    session.capture = index;
    session.state = State::kReady;
    const fs::path image = TopImage(index);
    const auto t0 = std::chrono::steady_clock::now();
    WriteRgb(image.string(), session.top.rgb);  // written to a temporary name and renamed
    const double write_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (options.keep_top_images > 0 && index >= options.keep_top_images) {
      std::error_code ec;
      fs::remove(TopImage(index - options.keep_top_images), ec);  // already gone is fine
    }
    RecordTruth(index, truth);
    Struct r{{"msg_id", xmlrpc_c::value_int(2)},
             {"session", xmlrpc_c::value_string(id)},
             {"capture", xmlrpc_c::value_int(index)},
             {"image_path", xmlrpc_c::value_string(image.string())},
             {"width", xmlrpc_c::value_int(session.top.rgb.width)},
             {"height", xmlrpc_c::value_int(session.top.rgb.height)},
             {"capture_ms", xmlrpc_c::value_double(timing.capture_top_ms)},
             {"write_ms", xmlrpc_c::value_double(write_ms)}};
    if (inline_image) {
      const std::string bytes = ReadFileToString(image.string());
      r["image_png"] = xmlrpc_c::value_bytestring(std::vector<unsigned char>(bytes.begin(), bytes.end()));
    }
    return xmlrpc_c::value_struct(r);
  }

  fs::path TopImage(int index) const {
    std::ostringstream name;
    name << std::setw(6) << std::setfill('0') << index << ".png";
    return fs::absolute(fs::path(options.out_dir) / "top" / name.str());
  }

  void RecordTruth(int index, const std::vector<CaptureTruth>& truth) {
    nlohmann::json objects = nlohmann::json::array();
    for (const CaptureTruth& t : truth)
      objects.push_back({{"obj_id", t.obj_id}, {"target", t.target}, {"T_base_obj", PoseToJson(t.T_base_obj)}});
    const std::string line = nlohmann::json({{"capture", index}, {"rig", rig->Name()}, {"objects", objects}}).dump();
    std::lock_guard<std::mutex> lock(session_mutex);
    truth_journal->Append(line);  // O(1) per capture: the server's life costs linear disk
  }

  value Locate(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "locate");
    RequireMsgId(p, 3, "locate");
    const std::string id = String(p, "session", "locate");
    const LockedSession locked = Continue(id, "locate", State::kReady);
    Session& session = *locked;
    BoxQuery q{Number(p, "u", "locate"), Number(p, "v", "locate"), Number(p, "diameter_px", "locate")};
    if (q.u < 0 || q.v < 0 || q.u >= session.top.rgb.width || q.v >= session.top.rgb.height)
      Fault("locate: the box centre (" + std::to_string(q.u) + ", " + std::to_string(q.v) + ") lies outside the " +
                std::to_string(session.top.rgb.width) + "x" + std::to_string(session.top.rgb.height) + " image",
            xmlrpc_c::fault::CODE_INDEX);
    // The class is optional unless the working distance depends on it (the server's --distance auto).
    const int class_id = Has(p, "class_id") ? Integer(p, "class_id", "locate") : 0;
    if (pipeline->options().active_distance && !pipeline->KnowsClass(class_id))
      Fault("locate: the working distance is chosen from the class's size (--distance auto): send a known class_id, got " +
                std::to_string(class_id),
            xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    // A malformed request is refused as such; the lease is checked once the request is sound.
    BeginCall(id, &session, "locate");
    CallScope scope{this, id};
    StepTiming timing;
    const TargetLocation loc = pipeline->LocateIn(session.top, q, &timing);
    if (!loc.ok) Fault("locate: " + loc.error, xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    const MovePlan plan = pipeline->PlanMove(loc, class_id);
    session.location = loc;
    session.plan = plan;
    if (plan.ok) session.state = State::kLocated;
    Struct r{{"msg_id", xmlrpc_c::value_int(4)},
             {"session", xmlrpc_c::value_string(id)},
             {"A_cam_top", Vec3(loc.A_cam)},
             {"z_min_mm", xmlrpc_c::value_double(loc.z_min_mm)},
             {"valid_pixels", xmlrpc_c::value_int(loc.valid_pixels)},
             {"A_base", Vec3(plan.A_base)},
             {"reachable", xmlrpc_c::value_boolean(plan.ok)},
             {"reason", xmlrpc_c::value_string(plan.error)},
             {"T_base_flange", Pose16(plan.T_base_flange)},
             {"T_base_cam_hand", Pose16(plan.T_base_cam_hand)},
             {"working_distance_mm", xmlrpc_c::value_double(plan.working_distance_mm)},
             {"mapping_ms", xmlrpc_c::value_double(timing.mapping_ms)}};
    return xmlrpc_c::value_struct(r);
  }

  value MoveRobot(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "move_robot");
    const std::string id = String(p, "session", "move_robot");
    const LockedSession locked = Continue(id, "move_robot", State::kLocated);
    Session& session = *locked;
    MovePlan plan = session.plan;
    plan.T_base_flange = PoseMember(p, "T_base_flange", "move_robot");
    if (!pipeline->options().move.workspace.Contains(plan.T_base_flange.translation()))
      Fault("move_robot: the flange pose lies outside the workspace box", xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    BeginCall(id, &session, "move_robot");
    CallScope scope{this, id};
    StepTiming timing;
    Pose reported;
    {
      std::lock_guard<std::mutex> lock(rig_mutex);
      pipeline->Move(plan, &timing);
      reported = pipeline->robot()->CurrentPose();
    }
    session.state = State::kArrived;
    Struct r{{"arrived", xmlrpc_c::value_boolean(true)},
             {"session", xmlrpc_c::value_string(id)},
             {"T_base_flange", Pose16(reported)},
             {"move_ms", xmlrpc_c::value_double(timing.move_ms)}};
    return xmlrpc_c::value_struct(r);
  }

  value Estimate(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "estimate");
    RequireMsgId(p, 5, "estimate");
    const std::string id = String(p, "session", "estimate");
    const LockedSession locked = Continue(id, "estimate", State::kArrived);
    Session& session = *locked;
    if (Has(p, "keep_lease") && p.at("keep_lease").type() != value::TYPE_BOOLEAN)
      Fault("estimate: member 'keep_lease' must be a boolean", xmlrpc_c::fault::CODE_TYPE);
    const bool keep_lease = Has(p, "keep_lease") && static_cast<bool>(xmlrpc_c::value_boolean(p.at("keep_lease")));
    const int class_id = Integer(p, "class_id", "estimate");
    if (!pipeline->KnowsClass(class_id))
      Fault("estimate: unknown class id " + std::to_string(class_id), xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    BeginCall(id, &session, "estimate");
    CallScope scope{this, id};
    QueryOutcome q;
    {
      std::lock_guard<std::mutex> lock(rig_mutex);
      q = pipeline->Estimate(class_id, session.plan.A_base);
    }
    session.state = State::kReady;
    ++session.queries;
    // Msg 6 ends the cycle: the lease goes to the next capture in line unless the client keeps it
    // for another query on the same capture.
    scope.release = !keep_lease;
    if (!keep_lease) {
      session.lease = 0;
      session.top = RgbdFrame();  // 9 MB at 1280x960: a session between cycles holds no frame
    }
    {
      std::lock_guard<std::mutex> l(session_mutex);
      ++estimates;
    }
    const Eigen::Vector3d euler = RotationToEulerZYX(q.T_cam_obj.linear()) * 180.0 / M_PI;
    const Eigen::Matrix3d R = q.T_cam_obj.linear();
    double Rm[9];
    for (int i = 0; i < 9; ++i) Rm[i] = R(i / 3, i % 3);
    Struct timings{{"capture_ms", xmlrpc_c::value_double(q.timing.capture_hand_ms)},
                   {"removal_ms", xmlrpc_c::value_double(q.timing.removal_ms)},
                   {"ppf_ms", xmlrpc_c::value_double(q.timing.ppf_ms)}};
    Struct r{{"msg_id", xmlrpc_c::value_int(6)},
             {"session", xmlrpc_c::value_string(id)},
             {"capture", xmlrpc_c::value_int(session.capture)},
             {"class_id", xmlrpc_c::value_int(class_id)},
             {"found", xmlrpc_c::value_boolean(q.estimated)},
             {"reason", xmlrpc_c::value_string(q.error)},
             {"t_mm", Vec3(q.T_cam_obj.translation())},
             {"R", Array(Rm, 9)},
             {"euler_zyx_deg", Vec3(euler)},
             {"T_cam_obj", Pose16(q.T_cam_obj)},
             {"T_base_cam", Pose16(q.T_base_cam_hand)},
             {"T_base_obj", Pose16(q.T_base_obj)},
             {"score", xmlrpc_c::value_double(q.score)},
             {"cloud_points", xmlrpc_c::value_int(static_cast<int>(q.cloud_points))},
             {"kept_points", xmlrpc_c::value_int(static_cast<int>(q.kept_points))},
             {"timings", xmlrpc_c::value_struct(timings)}};
    return xmlrpc_c::value_struct(r);
  }

  value Release(const xmlrpc_c::paramList& params) {
    const Struct p = Params(params, "release");
    const std::string id = String(p, "session", "release");
    if (id.empty()) Fault("release: missing member 'session'", xmlrpc_c::fault::CODE_TYPE);
    std::string unused;
    auto s = GetSession(id, false, &unused);
    std::lock_guard<std::mutex> slock(s->first);
    bool released = false;
    {
      std::lock_guard<std::mutex> l(lease_mutex);
      if (lease.holder == id && lease.generation == s->second.lease) {
        if (lease.busy > 0) Fault("release: a call of this session is still running", xmlrpc_c::fault::CODE_REQUEST_REFUSED);
        lease.holder.clear();
        released = true;
      }
    }
    lease_cv.notify_all();
    s->second.lease = 0;
    s->second.state = State::kNeedCapture;
    s->second.top = RgbdFrame();
    Struct r{{"released", xmlrpc_c::value_boolean(released)}, {"session", xmlrpc_c::value_string(id)}};
    return xmlrpc_c::value_struct(r);
  }

  value Status(const xmlrpc_c::paramList& params) {
    Params(params, "status");
    std::string holder;
    int waiting;
    {
      std::lock_guard<std::mutex> l(lease_mutex);
      holder = LeaseLapsed(Clock::now()) ? "" : lease.holder;
      waiting = static_cast<int>(lease_queue.size());
    }
    std::lock_guard<std::mutex> l(session_mutex);
    const double up = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    Struct r{{"rig", xmlrpc_c::value_string(rig->Name())},
             {"sessions", xmlrpc_c::value_int(static_cast<int>(sessions.size()))},
             {"captures", xmlrpc_c::value_int(captures)},
             {"estimates", xmlrpc_c::value_int(estimates)},
             {"lease_holder", xmlrpc_c::value_string(holder)},
             {"lease_waiting", xmlrpc_c::value_int(waiting)},
             {"uptime_s", xmlrpc_c::value_double(up)},
             {"working_distance_mm", xmlrpc_c::value_double(pipeline->options().move.working_distance_mm)},
             {"active_distance", xmlrpc_c::value_boolean(pipeline->options().active_distance.has_value())}};
    return xmlrpc_c::value_struct(r);
  }

  value Shutdown(const xmlrpc_c::paramList& params) {
    Params(params, "shutdown");
    if (!options.allow_remote_shutdown)
      Fault("shutdown: remote shutdown is disabled on this server (--no-remote-shutdown); stop it with SIGTERM",
            xmlrpc_c::fault::CODE_REQUEST_REFUSED);
    ShutdownNow();
    return xmlrpc_c::value_boolean(true);
  }

  void ShutdownNow() {
    shutdown = true;
    {
      std::lock_guard<std::mutex> l(lease_mutex);
      stopped = true;
    }
    lease_cv.notify_all();
    if (on_shutdown) on_shutdown();
  }

  void Add(const std::string& name, value (Impl::*fn)(const xmlrpc_c::paramList&), const char* sig, const char* help) {
    registry.addMethod(name, xmlrpc_c::methodPtr(new Method([this, fn](const xmlrpc_c::paramList& p) { return (this->*fn)(p); }, sig, help)));
  }
};

PipelineService::PipelineService(HybridPipeline* pipeline, ServerRig* rig, ServiceOptions options) : impl_(std::make_unique<Impl>()) {
  if (const std::string e = options.Check(); !e.empty()) ThrowError("", "server options", e);
  Require(pipeline && rig, "", "server", "pipeline and rig are required");
  impl_->pipeline = pipeline;
  impl_->rig = rig;
  impl_->options = std::move(options);
  MakeDirectories((fs::path(impl_->options.out_dir) / "top").string());
  impl_->truth_journal = std::make_unique<AppendFile>((fs::path(impl_->options.out_dir) / "ground_truth.jsonl").string(), true);
  // xmlrpc-c's own bound on value nesting (its parser recurses per level), behind the pre-scan.
  xmlrpc_limit_set(XMLRPC_NESTING_LIMIT_ID, xmlrpc::kMaxValueNesting);
  impl_->Add("capture", &Impl::Capture, "S:S", "Msg 1 -> Msg 2: a top-view capture; returns the image path (and PNG bytes with inline_image)");
  impl_->Add("locate", &Impl::Locate, "S:S", "Msg 3 -> Msg 4: box centre (u, v) and diameter_px -> A(X, Y, Zmin) and the planned move");
  impl_->Add("move_robot", &Impl::MoveRobot, "S:S", "moves the rig's robot to T_base_flange (16 numbers, row-major, mm)");
  impl_->Add("estimate", &Impl::Estimate, "S:S", "Msg 5 -> Msg 6: robot arrived + class_id -> the PPF pose");
  impl_->Add("release", &Impl::Release, "S:S", "ends the session's rig lease (after its last pose query of a capture)");
  impl_->Add("status", &Impl::Status, "S:,S:S", "server and rig state");
  impl_->Add("shutdown", &Impl::Shutdown, "b:,b:S", "stops the server after this call");
}

PipelineService::~PipelineService() = default;

std::string PipelineService::HandleXml(const std::string& request_xml) {
  return xmlrpc::HandleGuardedCall(impl_->registry, request_xml);
}

const void* PipelineService::registry() const { return &impl_->registry; }
bool PipelineService::shutdown_requested() const { return impl_->shutdown; }
void PipelineService::RequestShutdown() { impl_->ShutdownNow(); }

void PipelineService::Stop() {
  {
    std::lock_guard<std::mutex> l(impl_->lease_mutex);
    impl_->stopped = true;
  }
  impl_->lease_cv.notify_all();
}
void PipelineService::set_shutdown_callback(std::function<void()> callback) { impl_->on_shutdown = std::move(callback); }

}  // namespace dlppf
