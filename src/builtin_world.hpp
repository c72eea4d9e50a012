// Private to the library: the built-in scenarios with obstacles (src/builtin_world.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace ftnav {

/// The document of family "rvo2-blocks", "rvo2-roadmap", "doorway", "corridor", "pillars" or
/// "boxes" with n agents and the seed (where the family takes them); a null document if the
/// random placement found no room; nullopt for another family.
std::optional<nlohmann::json> world_document(const std::string& family, long n, long seed);

}  // namespace ftnav
