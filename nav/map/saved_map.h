// A map that lasts between runs: everything the online merging system needs
// to recognise and merge with it later. One file, format version 1
// (docs/map-format.md), written atomically and checked on load:
//
//   magic "OMNIMAP\n" | u32 version | u32 section_count |
//   section* := u32 tag | u64 length | bytes | u32 crc32(bytes)
//
// Sections: META (name), REFS (reference scans), EKFS (EKF state and
// covariance), TOPO (topological graph), PLAC (place-recognition database,
// opaque bytes in that database's own versioned format), GRID (occupancy
// picture), SHFT (optional shifted query signatures), TRUE (optional ground-truth reference poses of simulated runs,
// for evaluation only: never read by the navigation algorithms).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "robot/measurements.h"
#include "robot/status.h"

namespace omnimerge::nav {

inline constexpr uint32_t kMapFormatVersion = 1;

struct SavedReference {
  Time stamp;                          // when it was taken
  Pose2 X_MR;                          // reference R (base pose then) in map frame M
  std::vector<std::string> sensor_ids; // one per scan
  std::vector<LaserScan> scans;        // raw scans taken there, mounting poses included
  bool operator==(const SavedReference&) const = default;
};

struct MapPicture {
  int width = 0, height = 0;  // cells
  double resolution_m = 0;    // m per cell
  double min_x_m = 0, min_y_m = 0;  // m, map-frame corner of cell (0, 0) (bottom left)
  std::vector<uint8_t> cells; // width * height, row-major from the top row: 0 occupied, 255 free, 200 unknown
  bool operator==(const MapPicture&) const = default;
};

struct SavedMap {
  std::string name;                            // e.g. "lab G15, run 1"
  std::vector<SavedReference> references;
  Eigen::VectorXd state;                       // [theta_v, x_v, y_v, L_1 (x, y, phi), ...] in M
  Eigen::MatrixXd covariance;                  // matching, m^2 / rad^2
  std::vector<std::pair<int, int>> edges;      // topological graph over reference indices
  std::vector<uint8_t> place_database;         // opaque, its own versioned format
  // Optional (section SHFT): each reference's 36 shifted query signatures, as
  // a place database whose entry labels are 36 * reference + shift. With
  // them a map can be replayed through the online merging system offline
  // (omnimerge merge); empty when the map was saved without.
  std::vector<uint8_t> shifted_signatures;
  MapPicture picture;
  std::optional<std::vector<Pose2>> ground_truth_X_WR;  // per reference, world frame (evaluation only)

  // Checks sizes agree (state = 3 + 3 n, covariance square, edges in range,
  // picture size), values are finite and the covariance symmetric.
  Status Validate() const;
};

Status SaveMap(const SavedMap& map, const std::string& path);
Result<SavedMap> LoadMap(const std::string& path);

// In-memory codec used by SaveMap/LoadMap (exposed for tests and tools).
std::vector<uint8_t> EncodeMap(const SavedMap& map);
Result<SavedMap> DecodeMap(std::span<const uint8_t> bytes, const std::string& source);

}  // namespace omnimerge::nav
