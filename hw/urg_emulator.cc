#include "hw/urg_emulator.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omnimerge::hw {
namespace {

using Clock = std::chrono::steady_clock;

std::string KeyValue(const std::string& payload) {
  return payload + ";" + scip::Checksum(payload) + "\n";
}

std::string WithSum(const std::string& payload) { return payload + scip::Checksum(payload) + "\n"; }

}  // namespace

Result<std::unique_ptr<UrgEmulator>> UrgEmulator::Start(UrgEmulatorOptions options, ScanSource source) {
  OM_RETURN_IF_ERROR(options.params.Validate());
  if (!(options.scan_period_s > 0)) return InvalidArgument("URG emulator: scan_period must be positive");
  if (!source) return InvalidArgument("URG emulator: no scan source");
  OM_ASSIGN_OR_RETURN(std::unique_ptr<PtyDevice> pty, PtyDevice::Create(options.link, options.seed));
  std::unique_ptr<UrgEmulator> e(new UrgEmulator(std::move(options), std::move(source), std::move(pty)));
  e->thread_ = std::thread([p = e.get()] { p->Run(); });
  return e;
}

UrgEmulator::UrgEmulator(UrgEmulatorOptions options, ScanSource source, std::unique_ptr<PtyDevice> pty)
    : EmulatedDevice(std::move(pty), options.seed), options_(std::move(options)), source_(std::move(source)),
      start_(Clock::now()), scip2_(options_.start_in_scip2) {}

UrgEmulator::~UrgEmulator() { Shutdown(); }

std::vector<SentScan> UrgEmulator::sent() const {
  std::lock_guard<std::mutex> l(mu_);
  return sent_;
}

double UrgEmulator::Elapsed() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

uint32_t UrgEmulator::SensorMs() const {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - start_).count();
  return static_cast<uint32_t>((options_.clock_start_ms + static_cast<uint64_t>(ms)) & 0xFFFFFF);
}

void UrgEmulator::Reply(const std::string& echo, const std::string& status, const std::string& body) {
  std::string out = echo + "\n";
  out += status.size() == 1 ? status + "\n" : WithSum(status);
  out += body + "\n";
  pty_->Write(out);
}

void UrgEmulator::Handle(const std::string& line) {
  ++commands_;
  if (line == "SCIP2.0") {
    Reply(line, scip2_ ? "0E" : "0");
    scip2_ = true;
    return;
  }
  if (!scip2_) {  // SCIP 1.1 understands none of the 2.0 commands
    Reply(line, "E");
    return;
  }
  const scip::SensorParams& p = options_.params;
  if (line == "VV") {
    Reply(line, "00", KeyValue("VEND:Hokuyo Automatic Co.,Ltd.") + KeyValue("PROD:SOKUIKI Sensor URG-04LX") +
                          KeyValue("FIRM:3.3.00,omnimerge emulator") + KeyValue("PROT:SCIP 2.0") +
                          KeyValue("SERI:" + options_.serial));
  } else if (line == "PP") {
    Reply(line, "00", p.ToPp());
  } else if (line == "II") {
    Reply(line, "00", KeyValue("MODL:URG-04LX(Hokuyo Automatic Co.,Ltd.)") +
                          KeyValue(std::string("LASR:") + (laser_on_ ? "ON" : "OFF")) +
                          KeyValue("SCSP:Initial(" + std::to_string(p.scan_rpm) + "[rpm])") +
                          KeyValue(std::string("MESM:") + (streaming_ ? "Measuring" : "Idle")) +
                          KeyValue("SBPS:USB only") + KeyValue("TIME:" + scip::Encode(SensorMs(), 4)) +
                          KeyValue("STAT:Sensor works well."));
  } else if (line == "BM") {
    Reply(line, laser_on_ ? "02" : "00");
    laser_on_ = true;
  } else if (line == "QT") {
    streaming_ = false;
    laser_on_ = false;
    Reply(line, "00");
  } else if (line == "RS") {
    streaming_ = laser_on_ = time_mode_ = false;
    Reply(line, "00");
  } else if (line == "TM0") {
    Reply(line, time_mode_ ? "02" : "00");
    time_mode_ = true;
    streaming_ = laser_on_ = false;
  } else if (line == "TM1") {
    if (!time_mode_) {
      Reply(line, "01");
    } else {
      Reply(line, "00", WithSum(scip::Encode(SensorMs(), 4)));
    }
  } else if (line == "TM2") {
    Reply(line, time_mode_ ? "00" : "03");
    time_mode_ = false;
  } else if (line.size() >= 2 && line[0] == 'M' && line[1] == 'D') {
    Result<scip::ScanRequest> r = scip::ParseScanCommand(line);
    if (!r.ok() || r->start_step < p.amin || r->end_step > p.amax || r->cluster > 99) {
      Reply(line, "04");  // invalid step range
      return;
    }
    if (time_mode_) {
      Reply(line, "0L");  // in time adjustment mode
      return;
    }
    request_ = *r;
    md_echo_ = line;
    remaining_ = r->count;
    laser_on_ = streaming_ = true;
    Reply(line, "00");
    next_scan_ = Clock::now() + std::chrono::nanoseconds(static_cast<int64_t>(options_.scan_period_s * 1e9));
  } else {
    Reply(line, "0E");
  }
}

void UrgEmulator::SendScan() {
  const scip::SensorParams& p = options_.params;
  std::vector<float> ranges = source_(index_, Elapsed());
  SentScan s;
  s.index = index_++;
  s.timestamp_ms = SensorMs();
  for (int step = request_.start_step; step <= request_.end_step; step += request_.cluster) {
    uint32_t best = 0;
    for (int k = step; k < step + request_.cluster && k <= request_.end_step; ++k) {
      const size_t i = static_cast<size_t>(k - p.amin);
      const float r = i < ranges.size() ? ranges[i] : std::numeric_limits<float>::infinity();
      const double mm = std::round(static_cast<double>(r) * 1000.0);
      if (!(std::isfinite(mm) && mm >= p.dmin_mm && mm <= p.dmax_mm)) continue;  // error code 0
      const uint32_t v = static_cast<uint32_t>(mm);
      if (best == 0 || v < best) best = v;  // a cluster reports its nearest reading
    }
    s.ranges_mm.push_back(best);
  }
  std::string data;
  for (uint32_t v : s.ranges_mm) data += scip::Encode(v, 3);
  std::string echo = md_echo_;
  if (request_.count > 0) {
    --remaining_;
    char buf[16];
    std::snprintf(buf, sizeof buf, "%02d", std::max(remaining_, 0));
    echo.replace(13, 2, buf);
    if (remaining_ <= 0) streaming_ = false;
  }
  std::vector<std::string> lines;
  lines.push_back(WithSum(scip::Encode(s.timestamp_ms, 4)));
  for (size_t i = 0; i < data.size(); i += scip::kMaxDataLine) lines.push_back(WithSum(data.substr(i, scip::kMaxDataLine)));
  ReplyFaults faults;
  {
    std::lock_guard<std::mutex> l(mu_);
    faults = TakeReplyFaultsLocked();
  }
  if (faults.corrupt) {  // a wrong checksum on one data block
    std::string& l = lines[1 + rng_() % (lines.size() - 1)];
    char& c = l[l.size() - 2];
    c = static_cast<char>(0x30 + ((c - 0x30 + 1 + rng_() % 62) % 64));
  }
  std::string out = echo + "\n" + WithSum("99");
  for (const std::string& l : lines) out += l;
  out += "\n";
  DropAndGarbage(faults, 5, 60, &out);
  s.faulty = faults.any();
  {
    std::lock_guard<std::mutex> l(mu_);
    sent_.push_back(std::move(s));
  }
  pty_->Write(out);
}

void UrgEmulator::Run() {
  while (!stop_) {
    bool replug = false;
    Duration replug_time;
    Clock::time_point stall;
    {
      std::lock_guard<std::mutex> l(mu_);
      replug = replug_pending_;
      replug_pending_ = false;
      replug_time = replug_;
      stall = stall_until_;
    }
    if (replug) {  // unplugged: a fresh device appears behind the link
      (void)pty_->Replug(replug_time);
      scip2_ = options_.start_in_scip2;
      laser_on_ = time_mode_ = streaming_ = false;
      inbox_.clear();
      continue;
    }
    if (Clock::now() < stall) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      if (streaming_) next_scan_ = Clock::now() + std::chrono::nanoseconds(static_cast<int64_t>(options_.scan_period_s * 1e9));
      continue;
    }
    Duration wait = Duration::FromMilliseconds(10);
    if (streaming_) {
      const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(next_scan_ - Clock::now()).count();
      wait = Duration::FromNanoseconds(std::clamp<int64_t>(left, 0, 10000000));
    }
    inbox_ += pty_->Read(wait);
    if (inbox_.size() > 4096) inbox_.clear();  // not a command stream
    size_t pos;
    while ((pos = inbox_.find_first_of("\r\n")) != std::string::npos) {
      const std::string line = inbox_.substr(0, pos);
      inbox_.erase(0, pos + 1);
      if (!line.empty()) Handle(line);
    }
    if (streaming_ && Clock::now() >= next_scan_) {
      SendScan();
      const auto period = std::chrono::nanoseconds(static_cast<int64_t>(options_.scan_period_s * 1e9));
      next_scan_ += period;
      if (next_scan_ < Clock::now()) next_scan_ = Clock::now() + period;
    }
  }
}

}  // namespace omnimerge::hw
