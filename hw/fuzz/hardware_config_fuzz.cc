// libFuzzer target: the hardware file and mirror calibration loaders
// (hw/hardware_robot.h, hw/camera.h) on arbitrary YAML. Neither opens a
// device. A configuration that validates must give a robot description that
// validates too (what nav/ is handed), and a calibration that loads must be
// finite. Build and run with `make fuzz`.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "hw/camera.h"
#include "hw/hardware_robot.h"
#include "robot/fuzz/fuzz_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace hw = omnimerge::hw;
  const omnimerge::fuzz::ScratchFile file({reinterpret_cast<const char*>(data), size});
  if (!file.ok()) return 0;
  const std::string& path = file.path();
  if (auto c = hw::LoadHardwareConfig(path); c.ok() && c->Validate().ok()) {
    if (!c->Description().Validate().ok()) __builtin_trap();
  }
  if (auto m = hw::LoadMirrorCalibration(path); m.ok()) {
    for (double v : {m->alpha, m->r0_m, m->focal_px, m->center_u_px, m->center_v_px, m->radius_min_px,
                     m->radius_max_px, m->heading_offset_rad}) {
      if (!std::isfinite(v)) __builtin_trap();
    }
  }
  return 0;
}
