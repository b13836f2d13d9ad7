// Reading and writing world files (format: docs/worlds.md) and resolving the
// built-in worlds shipped in worlds/data/.
//
// Every defect comes back as one Status whose message starts with
// "file:line:col: " (or "file: " when no line applies): malformed YAML,
// unknown key, wrong type, NaN/inf, wrong version, degenerate or
// self-intersecting wall, door not on a wall, unknown material, missing or
// unreadable mesh or texture image, duplicate names.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "robot/status.h"
#include "worlds/world.h"

namespace omnimerge::worlds {

// Parses world YAML text; `source` names it in messages and is the folder
// relative paths resolve against (its directory). Loads meshes. The Status
// carries the first defect ("(and N more)"); `defects`, when given, receives
// every one, each "file:line:col: message".
Result<World> ParseWorld(const std::string& yaml_text, const std::string& source,
                         std::vector<std::string>* defects = nullptr);
// Reads a world file.
Result<World> LoadWorldFile(const std::string& path, std::vector<std::string>* defects = nullptr);
// A built-in name ("floor", "corridor", "box", see BuiltinWorldNames()), a
// procedurally generated floor "generated:<seed>" (worlds/generator.h with
// default options), or a path to a world file (anything containing '/' or
// ending in .yaml/.yml).
inline constexpr std::string_view kGeneratedPrefix = "generated:";
Result<World> LoadWorld(const std::string& name_or_path, std::vector<std::string>* defects = nullptr);

// Names of the built-in worlds, sorted.
std::vector<std::string> BuiltinWorldNames();
// Folder holding the built-in world files: $OMNIMERGE_WORLDS_DIR when set,
// else worlds/data next to the executable's ../share/omnimerge/worlds, else
// the source tree's worlds/data (compiled in).
std::string BuiltinWorldDir();

// The world as YAML in the file format (meshes referenced by path, as given).
// ParseWorld(WorldToYaml(w)) gives back w.
std::string WorldToYaml(const World& world);

// FNV-1a 64-bit hash of WorldToYaml(world): equal worlds, equal hashes.
uint64_t WorldHash(const World& world);

}  // namespace omnimerge::worlds
