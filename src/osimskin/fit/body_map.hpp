// Which template bones each OpenSim body moves, found automatically for any model.
//
// Each model body gets an anatomical role (pelvis, trunk, head, femur, tibia, ..., hand) from
// its name (the usual OpenSim names: pelvis, sacrum, lumbar*, torso, thorax, head, neck, femur,
// patella, tibia, talus, calcn, toes, clavicle, scapula, humerus, ulna, radius, hand, ...) and,
// where names fail, from the kinematic tree (a chain hanging below the pelvis is a leg, its
// bodies femur, tibia, talus, calcn, toes in order) and the joint positions (side from the
// joint centre's z: OpenSim's +Z is the subject's right). Each template bone has a role too;
// a bone whose role no body has goes to the body of the nearest role up the chain (toes to the
// foot, a missing hand to the forearm, arms to the trunk in models without arms). Bodies with no
// skin of their own (patella, talus, scapula when a clavicle exists) get no bones.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "osimskin/body/template.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

enum class Role {
  none,
  pelvis,
  trunk,  // lumbar, torso, thorax, abdomen, spine
  head,   // neck, head, skull
  femur,
  patella,
  tibia,
  talus,
  calcn,
  toes,
  clavicle,
  scapula,
  humerus,
  ulna,
  radius,
  hand,
};
const char* role_name(Role role);

enum class Side { middle, right, left };

struct BodyRole {
  Role role = Role::none;
  Side side = Side::middle;
  std::string reason;  // "name", "tree", "override", "unmapped"
};

struct BodyMap {
  std::vector<BodyRole> roles;                  // per model body
  std::vector<int> body_of_bone;                // per template bone: a model body index (never ground)
  std::vector<std::vector<int>> bones_of_body;  // per model body: template bone indices
  std::vector<std::string> notes;               // how unusual cases were resolved
};

// The automatic mapping. InputError if no body maps to a pelvis or a trunk (the skin needs a
// root to hang on).
BodyMap map_bodies(const osim::Model& model, const body::BodyTemplate& tmpl);

// Reads overrides from JSON: {"bodies": {"<opensim body>": ["<template bone>", ...], ...}}:
// the listed bones go to the named bodies; the rest keep the automatic mapping.
void apply_body_map_overrides(BodyMap& map, const osim::Model& model, const body::BodyTemplate& tmpl,
                              const std::filesystem::path& json_file);

// The role of a template bone (MakeHuman or BASH naming), and its side.
BodyRole template_bone_role(const std::string& bone_name);

}  // namespace osimskin::fit
