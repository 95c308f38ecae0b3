#include "osimskin/deform/body_roles.hpp"

#include "osimskin/core/parse.hpp"

namespace osimskin::deform {

bool is_foot_body(std::string_view name) {
  const std::string lower = ascii_lower(name);
  for (const char* key : {"calcn", "talus", "toe", "foot"})
    if (lower.find(key) != std::string::npos) return true;
  return false;
}

bool is_hand_body(std::string_view name) {
  const std::string lower = ascii_lower(name);
  return lower.find("hand") != std::string::npos;
}

std::vector<double> foot_emphasis_weights(const std::vector<std::string>& body_names, double foot_weight) {
  std::vector<double> out(body_names.size(), 1.0);
  for (std::size_t b = 0; b < body_names.size(); ++b)
    if (is_foot_body(body_names[b])) out[b] = foot_weight;
  return out;
}

}  // namespace osimskin::deform
