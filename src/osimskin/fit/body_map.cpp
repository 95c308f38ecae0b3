#include "osimskin/fit/body_map.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

const char* role_name(Role role) {
  switch (role) {
    case Role::none: return "none";
    case Role::pelvis: return "pelvis";
    case Role::trunk: return "trunk";
    case Role::head: return "head";
    case Role::femur: return "femur";
    case Role::patella: return "patella";
    case Role::tibia: return "tibia";
    case Role::talus: return "talus";
    case Role::calcn: return "calcn";
    case Role::toes: return "toes";
    case Role::clavicle: return "clavicle";
    case Role::scapula: return "scapula";
    case Role::humerus: return "humerus";
    case Role::ulna: return "ulna";
    case Role::radius: return "radius";
    case Role::hand: return "hand";
  }
  return "?";
}

namespace {

std::vector<std::string> tokens(const std::string& name) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : ascii_lower(name)) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      cur += c;
    } else if (!cur.empty()) {
      out.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// Role by the usual OpenSim (and MakeHuman) names; order matters (ulna_radius_hand is a forearm).
Role role_from_name(const std::string& name) {
  const std::string n = ascii_lower(name);
  auto has = [&](std::initializer_list<const char*> words) {
    for (const char* w : words) {
      if (n.find(w) != std::string::npos) return true;
    }
    return false;
  };
  if (n == "ground") return Role::none;
  if (has({"patella"})) return Role::patella;
  if (has({"toe"})) return Role::toes;
  if (has({"calcn", "calcaneus", "foot", "heel"})) return Role::calcn;
  if (has({"talus", "ankle"})) return Role::talus;
  if (has({"tibia", "shank", "fibula", "lowerleg", "shin"})) return Role::tibia;
  if (has({"femur", "thigh", "upperleg"})) return Role::femur;
  if (has({"pelvis", "sacrum", "hip"})) return Role::pelvis;
  if (has({"ulna", "lowerarm01", "forearm"})) return Role::ulna;
  if (has({"radius", "lowerarm02"})) return Role::radius;
  if (has({"hand", "lunate", "capitate", "carpal", "scaphoid", "hamate", "trapez", "pisiform", "triquetr", "metacarp",
           "phalan", "finger", "thumb", "wrist"})) {
    return Role::hand;
  }
  if (has({"humerus", "upperarm"})) return Role::humerus;
  if (has({"scapula", "shoulder"})) return Role::scapula;
  if (has({"clavic"})) return Role::clavicle;
  if (has({"head", "skull", "neck", "cerv", "jaw"})) return Role::head;
  if (has({"torso", "thorax", "lumbar", "trunk", "abdomen", "spine", "back", "chest", "thoracic", "sternum",
           "breast"})) {
    return Role::trunk;
  }
  if (has({"arm"})) return Role::humerus;
  if (has({"leg"})) return Role::tibia;
  return Role::none;
}

Side side_from_name(const std::string& name) {
  const auto t = tokens(name);
  for (const auto& w : t) {
    if (w == "r" || w == "right" || w == "rt") return Side::right;
    if (w == "l" || w == "left" || w == "lt") return Side::left;
  }
  // MakeHuman: "upperleg01.R"; others: "femurR", "femur_r2".
  const std::string n = ascii_lower(name);
  const auto dot = n.rfind('.');
  if (dot != std::string::npos && dot + 2 == n.size()) {
    if (n.back() == 'r') return Side::right;
    if (n.back() == 'l') return Side::left;
  }
  return Side::middle;
}

bool is_sided(Role r) {
  switch (r) {
    case Role::femur:
    case Role::patella:
    case Role::tibia:
    case Role::talus:
    case Role::calcn:
    case Role::toes:
    case Role::clavicle:
    case Role::scapula:
    case Role::humerus:
    case Role::ulna:
    case Role::radius:
    case Role::hand: return true;
    default: return false;
  }
}

// Where a bone of a role goes when the model has no body of that role.
Role fallback(Role r) {
  switch (r) {
    case Role::toes: return Role::calcn;
    case Role::calcn: return Role::talus;
    case Role::talus: return Role::tibia;
    case Role::tibia: return Role::femur;
    case Role::femur: return Role::pelvis;
    case Role::hand: return Role::radius;
    case Role::radius: return Role::ulna;
    case Role::ulna: return Role::humerus;
    case Role::humerus: return Role::scapula;
    case Role::scapula: return Role::clavicle;
    case Role::clavicle: return Role::trunk;
    case Role::head: return Role::trunk;
    case Role::trunk: return Role::pelvis;
    default: return Role::none;
  }
}

// A body role's next role down a limb chain, for bodies named nothing recognisable.
Role next_in_chain(Role r) {
  switch (r) {
    case Role::femur: return Role::tibia;
    case Role::tibia: return Role::talus;
    case Role::talus: return Role::calcn;
    case Role::calcn: return Role::toes;
    case Role::humerus: return Role::ulna;
    case Role::ulna: return Role::radius;
    case Role::radius: return Role::hand;
    default: return Role::none;
  }
}

}  // namespace

BodyRole template_bone_role(const std::string& bone_name) {
  BodyRole out;
  out.role = role_from_name(bone_name);
  const std::string n = ascii_lower(bone_name);
  // MakeHuman specifics: root and spine05 are the pelvis, shoulder01 the shoulder girdle.
  if (n == "root" || n == "spine05") out.role = Role::pelvis;
  if (n.rfind("spine0", 0) == 0 && n != "spine05") out.role = Role::trunk;
  if (n.rfind("neck", 0) == 0 || n == "head") out.role = Role::head;
  out.side = side_from_name(bone_name);
  out.reason = "name";
  return out;
}

BodyMap map_bodies(const osim::Model& model, const body::BodyTemplate& tmpl) {
  BodyMap map;
  const std::size_t nb = model.bodies.size();
  map.roles.resize(nb);
  const auto x = osim::body_transforms(model, osim::default_coordinates(model));

  // 1. Roles of the model's bodies: names first.
  for (std::size_t b = 1; b < nb; ++b) {
    auto& r = map.roles[b];
    r.role = role_from_name(model.bodies[b].name);
    r.side = side_from_name(model.bodies[b].name);
    r.reason = r.role == Role::none ? "unmapped" : "name";
  }
  // 2. Where names fail: the tree (a chain continues femur -> tibia -> ... ; arms likewise).
  for (const auto& j : model.joints) {  // parents first
    auto& r = map.roles[j.child_body];
    if (r.role != Role::none) continue;
    const BodyRole& parent = map.roles[j.parent_body];
    Role next = next_in_chain(parent.role);
    if (parent.role == Role::pelvis) {
      // A body hanging from the pelvis below it and to one side is a thigh.
      const Eigen::Vector3d c = x[j.child_body].translation, p = x[j.parent_body].translation;
      if (c.y() < p.y() - 0.02 && std::abs(c.z() - p.z()) > 0.03) next = Role::femur;
    }
    if (next != Role::none) {
      r.role = next;
      r.side = parent.side;
      r.reason = "tree";
    }
  }
  // 3. Sides from the joint centres where the name does not say (+Z is the subject's right).
  for (std::size_t b = 1; b < nb; ++b) {
    auto& r = map.roles[b];
    if (!is_sided(r.role) || r.side != Side::middle) continue;
    const double z = x[b].translation.z() - x[model.joints.empty() ? 0 : model.joints[0].child_body].translation.z();
    if (std::abs(z) > 0.01) {
      r.side = z > 0 ? Side::right : Side::left;
      map.notes.push_back("side of body " + model.bodies[b].name + " from its position");
    }
  }
  bool has_root = false;
  for (const auto& r : map.roles) has_root |= r.role == Role::pelvis || r.role == Role::trunk;
  if (!has_root) {
    throw InputError(model.file.string(), "",
                     "no body maps to a pelvis or a trunk (bodies are named " +
                         (nb > 1 ? model.bodies[1].name : std::string("nothing")) +
                         ", ...): pass --body-map FILE.json to say which body is which");
  }

  // Candidate bodies per (role, side).
  auto key = [](Role r, Side s) { return static_cast<int>(r) * 3 + static_cast<int>(s); };
  std::map<int, std::vector<int>> candidates;
  for (std::size_t b = 1; b < nb; ++b) {
    const auto& r = map.roles[b];
    if (r.role == Role::none || r.role == Role::patella) continue;
    candidates[key(r.role, is_sided(r.role) ? r.side : Side::middle)].push_back(static_cast<int>(b));
  }
  // Where several bodies share a role (e.g. lumbar vertebrae and a thorax), a bone goes to the
  // body whose origin is highest below the bone's head, in heights normalised to each figure.
  double model_lo = 1e300, model_hi = -1e300;
  for (std::size_t b = 1; b < nb; ++b) {
    model_lo = std::min(model_lo, x[b].translation.y());
    model_hi = std::max(model_hi, x[b].translation.y());
  }
  double tmpl_lo = 1e300, tmpl_hi = -1e300;
  for (const auto& bone : tmpl.bones) {
    tmpl_lo = std::min(tmpl_lo, bone.head.y());
    tmpl_hi = std::max(tmpl_hi, bone.head.y());
  }
  const double model_span = std::max(model_hi - model_lo, 1e-9), tmpl_span = std::max(tmpl_hi - tmpl_lo, 1e-9);

  // Bone roles inherit from their parents when the name says nothing (face bones -> head).
  std::vector<BodyRole> bone_roles(tmpl.bones.size());
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) {
    BodyRole r = template_bone_role(tmpl.bones[i].name);
    for (int p = tmpl.bones[i].parent; r.role == Role::none && p >= 0; p = tmpl.bones[p].parent) {
      const BodyRole pr = template_bone_role(tmpl.bones[p].name);
      if (pr.role != Role::none) {
        r.role = pr.role;
        if (r.side == Side::middle) r.side = pr.side;
      }
    }
    if (r.role == Role::none) r.role = Role::trunk;
    bone_roles[i] = r;
  }
  map.body_of_bone.assign(tmpl.bones.size(), -1);
  std::map<std::string, int> fallbacks_used;
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i) {
    const BodyRole& br = bone_roles[i];
    Role role = br.role;
    int chosen = -1;
    while (role != Role::none && chosen < 0) {
      const Side side = is_sided(role) ? br.side : Side::middle;
      const auto it = candidates.find(key(role, side));
      if (it != candidates.end() && !it->second.empty()) {
        if (it->second.size() == 1) {
          chosen = it->second[0];
        } else {
          const double h = (tmpl.bones[i].head.y() - tmpl_lo) / tmpl_span;
          double best = -1e300;
          for (int b : it->second) {
            const double hb = (x[b].translation.y() - model_lo) / model_span;
            const double score = hb <= h + 0.02 ? hb : -1e6 - hb;  // highest origin below the head
            if (score > best) {
              best = score;
              chosen = b;
            }
          }
        }
      } else {
        role = fallback(role);
      }
    }
    if (chosen >= 0 && role != br.role) ++fallbacks_used[std::string(role_name(br.role)) + " -> " + role_name(role)];
    if (chosen < 0) {
      // Nothing on this side: the root body.
      for (std::size_t b = 1; b < nb && chosen < 0; ++b) {
        if (map.roles[b].role == Role::pelvis) chosen = static_cast<int>(b);
      }
      for (std::size_t b = 1; b < nb && chosen < 0; ++b) {
        if (map.roles[b].role == Role::trunk) chosen = static_cast<int>(b);
      }
    }
    map.body_of_bone[i] = chosen;
  }
  for (const auto& [what, n] : fallbacks_used) {
    map.notes.push_back(std::to_string(n) + " bone(s) of role " + what + " (the model has no such body)");
  }
  map.bones_of_body.assign(nb, {});
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i)
    map.bones_of_body[map.body_of_bone[i]].push_back(static_cast<int>(i));
  return map;
}

void apply_body_map_overrides(BodyMap& map, const osim::Model& model, const body::BodyTemplate& tmpl,
                              const std::filesystem::path& json_file) {
  std::ifstream in(json_file);
  if (!in) throw InputError(json_file.string(), "", "cannot open the body map file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(json_file.string(), "byte " + std::to_string(e.byte), std::string("not valid JSON: ") + e.what());
  }
  if (!j.contains("bodies") || !j["bodies"].is_object()) {
    throw InputError(json_file.string(), "", "expected {\"bodies\": {\"<opensim body>\": [\"<template bone>\", ...]}}");
  }
  for (const auto& [body_name, bones] : j["bodies"].items()) {
    const int b = model.body_index(body_name);
    if (b <= 0)
      throw InputError(json_file.string(), "bodies." + body_name, "not a (non-ground) body of model " + model.name);
    if (!bones.is_array())
      throw InputError(json_file.string(), "bodies." + body_name, "expected an array of template bone names");
    for (const auto& bone : bones) {
      if (!bone.is_string())
        throw InputError(json_file.string(), "bodies." + body_name, "expected bone names (strings)");
      const int i = body::bone_index(tmpl, bone.get<std::string>());
      if (i < 0)
        throw InputError(json_file.string(), "bodies." + body_name,
                         "\"" + bone.get<std::string>() + "\" is not a bone of the template");
      map.body_of_bone[i] = b;
    }
    map.roles[b].reason = "override";
  }
  map.bones_of_body.assign(model.bodies.size(), {});
  for (std::size_t i = 0; i < tmpl.bones.size(); ++i)
    map.bones_of_body[map.body_of_bone[i]].push_back(static_cast<int>(i));
  map.notes.push_back("overrides from " + json_file.string());
}

}  // namespace osimskin::fit
