#include "formats/input_hash.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "formats/cache.hpp"

namespace teamgrasp::formats {

std::string read_input_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::set<std::string> input_files(const Problem& pb) {
  std::set<std::string> files;
  for (const auto& t : pb.types) {
    files.insert(t.model.urdf_path);
    for (const auto& l : t.model.links)
      for (const auto& s : l.collisions)
        if (s.mesh) files.insert(s.mesh->source);
  }
  for (const auto& p : pb.parts)
    for (const auto& s : p.shapes)
      if (s.mesh) files.insert(s.mesh->source);
  if (!pb.environment.octomap_path.empty()) files.insert(pb.environment.octomap_path);
  return files;
}

std::uint64_t input_hash(const formats::Problem& pb, const std::string& parameters) {
  std::string blob = "teamgrasp-inputs-v1\n";
  // Canonical JSON: parsed and dumped with sorted keys, no whitespace;
  // without the robots' homes, which only the motion stage reads (a new home
  // leaves every cached value, and so the plan, as it was).
  nlohmann::json doc = nlohmann::json::parse(read_input_bytes(pb.path));
  if (doc.contains("robots")) {
    auto& robots = doc["robots"];
    if (robots.is_object()) robots.erase("home");
    if (robots.is_array())
      for (auto& t : robots)
        if (t.is_object()) t.erase("home");
  }
  blob += doc.dump();
  blob += "\n";
  for (const auto& f : input_files(pb)) {
    const std::string bytes = read_input_bytes(f);
    blob += std::to_string(bytes.size()) + ":" + bytes + "\n";
  }
  blob += parameters;
  return formats::cache::checksum(blob.data(), blob.size());
}

}  // namespace teamgrasp::formats
