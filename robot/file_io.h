// Small, careful file helpers shared by every layer that persists data.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "robot/status.h"

namespace omnimerge {

// CRC-32 (IEEE 802.3, reflected, as zlib's crc32). `crc` chains calls.
uint32_t Crc32(std::span<const uint8_t> bytes, uint32_t crc = 0);

// Writes `bytes` to `path` atomically: a temporary file in the same folder,
// fsync, rename over `path`, fsync of the folder. Readers see the old file or
// the new one, never a mix.
Status WriteFileAtomically(const std::string& path, std::span<const uint8_t> bytes);
Status WriteFileAtomically(const std::string& path, const std::string& text);

// Whole-file read; a clear error naming the path when it fails.
Result<std::vector<uint8_t>> ReadFileBytes(const std::string& path);

}  // namespace omnimerge
