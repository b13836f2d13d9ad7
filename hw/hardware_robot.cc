#include "hw/hardware_robot.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <thread>

#include "config/yaml_loader.h"

namespace omnimerge::hw {
namespace fs = std::filesystem;

Status HwBaseConfig::Validate() const {
  OM_RETURN_IF_ERROR(spec.Validate());
  return p2os.Validate();
}
Status HwLaserConfig::Validate() const {
  if (id.empty()) return InvalidArgument("laser id is empty");
  if (!X_BL.IsFinite()) return InvalidArgument("laser '" + id + "': pose is not finite");
  return urg.Validate().WithContext("laser '" + id + "'");
}
Status HwCameraConfig::Validate() const {
  if (id.empty()) return InvalidArgument("camera id is empty");
  return camera.Validate().WithContext("camera '" + id + "'");
}

Status HardwareConfig::Validate() const {
  if (version != 1) return InvalidArgument("hardware file version " + std::to_string(version) + " is not supported (1)");
  if (!(latency_s >= 0 && latency_s < 10)) return InvalidArgument("latency must be in [0, 10) s");
  if (!(give_up_s >= 0)) return InvalidArgument("give_up must be >= 0 s");
  std::set<std::string> ids, ports;
  for (const auto& l : lasers) {
    if (!ids.insert(l.id).second) return InvalidArgument("sensor id '" + l.id + "' is used twice");
    if (!ports.insert(l.urg.port).second) return InvalidArgument("port '" + l.urg.port + "' is used twice");
  }
  for (const auto& c : cameras) {
    if (!ids.insert(c.id).second) return InvalidArgument("sensor id '" + c.id + "' is used twice");
  }
  if (ports.count(base.p2os.port)) return InvalidArgument("port '" + base.p2os.port + "' is used twice");
  return Status::Ok();
}

RobotDescription HardwareConfig::Description() const {
  RobotDescription d;
  d.name = name;
  d.base = base.spec;
  d.sensors.clear();
  for (const auto& l : lasers) d.sensors.push_back({l.id, "laser", l.X_BL, l.height_m});
  for (const auto& c : cameras) d.sensors.push_back({c.id, "camera", c.X_BC, c.height_m});
  return d;
}

Result<HardwareConfig> LoadHardwareConfig(const std::string& path) {
  OM_ASSIGN_OR_RETURN(HardwareConfig c, config::LoadYamlFile<HardwareConfig>(path));
  const fs::path dir = fs::path(path).parent_path();
  auto resolve = [&](std::string& p) {
    if (!p.empty() && fs::path(p).is_relative()) p = (dir / p).lexically_normal().string();
  };
  resolve(c.base.p2os.port);
  for (auto& l : c.lasers) resolve(l.urg.port);
  for (auto& cam : c.cameras) {
    resolve(cam.camera.calibration);
    resolve(cam.camera.source);
  }
  // Limits of the driver follow the base description.
  c.base.p2os.max_linear_mps = c.base.spec.max_linear_mps;
  c.base.p2os.max_angular_radps = c.base.spec.max_angular_radps;
  c.base.p2os.wheel_base_m = c.base.spec.wheel_base_m;
  return c;
}

Result<std::unique_ptr<HardwareRobot>> HardwareRobot::Start(const HardwareConfig& config,
                                                            std::function<Time()> clock) {
  OM_RETURN_IF_ERROR(config.Validate());
  std::unique_ptr<HardwareRobot> r(new HardwareRobot());
  r->config_ = config;
  r->description_ = config.Description();
  OM_RETURN_IF_ERROR(r->description_.Validate());
  r->clock_ = clock;
  HardwareRobot* self = r.get();
  // Cameras open first: a missing calibration or folder is a configuration error.
  std::vector<std::unique_ptr<CameraSource>> sources;
  for (const auto& c : config.cameras) {
    OM_ASSIGN_OR_RETURN(auto s, CameraSource::Open(c.camera, c.X_BC, c.height_m, clock));
    sources.push_back(std::move(s));
  }
  r->base_ = std::make_unique<P2osBase>(config.base.p2os, [self](const Odometry& o) { self->Push(o.stamp, "", o); }, clock);
  for (const auto& l : config.lasers) {
    UrgOptions o = l.urg;
    o.X_BL = l.X_BL;
    const std::string id = l.id;
    r->lasers_.push_back(std::make_unique<UrgDevice>(
        o, [self, id](const LaserScan& s) { self->Push(s.stamp, id, s); }, clock));
  }
  for (size_t i = 0; i < sources.size(); ++i) {
    const std::string id = config.cameras[i].id;
    r->cameras_.push_back(std::make_unique<CameraDevice>(
        std::move(sources[i]), [self, id](const OmniImage& im) { self->Push(im.stamp, id, im); }));
  }
  const size_t devices = 1 + r->lasers_.size();
  r->was_connected_.assign(devices, false);
  r->dead_since_.assign(devices, clock());
  r->delivered_ = clock() - Duration::FromSeconds(config.latency_s);
  r->base_->Start();
  for (auto& l : r->lasers_) l->Start();
  for (auto& c : r->cameras_) c->Start();
  return r;
}

HardwareRobot::~HardwareRobot() { Shutdown(); }

void HardwareRobot::Shutdown() {
  for (auto& c : cameras_) c->Shutdown();
  for (auto& l : lasers_) l->Shutdown();
  if (base_) base_->Shutdown();  // sends STOP and CLOSE
}

Time HardwareRobot::Now() const { return clock_() - Duration::FromSeconds(config_.latency_s); }

void HardwareRobot::Push(Time stamp, std::string id, Item item) {
  std::lock_guard<std::mutex> l(mu_);
  pending_.push_back({stamp, seq_++, std::move(id), std::move(item)});
}

std::vector<HardwareRobot::Health> HardwareRobot::health() const {
  std::vector<Health> out;
  out.push_back({"base", base_->health()});
  for (size_t i = 0; i < lasers_.size(); ++i) out.push_back({config_.lasers[i].id, lasers_[i]->health()});
  return out;
}

Status HardwareRobot::CheckHealth() {
  const std::vector<Health> h = health();
  const Time now = clock_();
  for (size_t i = 0; i < h.size(); ++i) {
    const bool up = h[i].health.connected;
    if (up != was_connected_[i] && listener_) {
      listener_(h[i].id + (up ? ": connected" : ": not connected (" + h[i].health.last_error + "); retrying"));
    }
    if (up) dead_since_[i] = now;
    was_connected_[i] = up;
    if (config_.give_up_s > 0 && now - dead_since_[i] > Duration::FromSeconds(config_.give_up_s)) {
      return Unavailable(h[i].id + ": dead for " + std::to_string(config_.give_up_s) + " s: " + h[i].health.last_error);
    }
  }
  return Status::Ok();
}

Status HardwareRobot::SpinUntil(Time until, SensorSink& sink) {
  const Duration latency = Duration::FromSeconds(config_.latency_s);
  while (true) {
    OM_RETURN_IF_ERROR(CheckHealth());
    const Duration left = (until + latency) - clock_();
    if (left <= Duration()) break;
    std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<int64_t>(left.nanoseconds(), 20000000)));
  }
  std::vector<Pending> ready;
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = std::stable_partition(pending_.begin(), pending_.end(), [&](const Pending& p) { return p.stamp <= until; });
    ready.assign(std::make_move_iterator(pending_.begin()), std::make_move_iterator(it));
    pending_.erase(pending_.begin(), it);
  }
  std::sort(ready.begin(), ready.end(), [](const Pending& a, const Pending& b) {
    return a.stamp != b.stamp ? a.stamp < b.stamp : a.seq < b.seq;
  });
  for (const Pending& p : ready) {
    if (p.stamp <= delivered_) ++late_;  // arrived after its time was delivered
    if (const auto* s = std::get_if<LaserScan>(&p.item)) sink.AddScan(p.id, *s);
    else if (const auto* im = std::get_if<OmniImage>(&p.item)) sink.AddImage(p.id, *im);
    else sink.AddOdometry(std::get<Odometry>(p.item));
  }
  delivered_ = std::max(delivered_, until);
  return Status::Ok();
}

Result<std::unique_ptr<Robot>> OpenHardwareRobot(const std::string& path,
                                                 std::function<void(const std::string&)> events) {
  OM_ASSIGN_OR_RETURN(const HardwareConfig config, LoadHardwareConfig(path));
  OM_ASSIGN_OR_RETURN(std::unique_ptr<HardwareRobot> robot, HardwareRobot::Start(config));
  robot->set_event_listener(std::move(events));
  return std::unique_ptr<Robot>(std::move(robot));
}

}  // namespace omnimerge::hw
