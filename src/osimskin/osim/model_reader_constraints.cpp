// The .osim reader's constraints (CoordinateCouplerConstraints, in dependency order; the others
// noted as not enforced) and markers.
#include "osimskin/osim/model_reader.hpp"

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/function_xml.hpp"

namespace osimskin::osim::model_reader {

void Reader::read_constraints() {
  std::vector<std::string> not_enforced;  // constraints OpenSim enforces and osimskin does not
  for (auto c : objects(model_node_.child("ConstraintSet")).children()) {
    if (c.type() != pugi::node_element) continue;
    if (std::string_view(c.name()) != "CoordinateCouplerConstraint") {
      if (xml::child_bool(doc_, c, "isEnforced", !xml::child_bool(doc_, c, "isDisabled", false))) {
        not_enforced.push_back(fmt::format("{} \"{}\" ({})", c.name(), xml::name_of(c), xml::where(doc_, c)));
      }
      continue;
    }
    CouplerConstraint cc;
    cc.name = xml::name_of(c);
    cc.enforced = xml::child_bool(doc_, c, "isEnforced", !xml::child_bool(doc_, c, "isDisabled", false));
    const auto dep = xml::child_text(c, "dependent_coordinate_name").value_or("");
    if (dep.empty()) fail(c, "missing <dependent_coordinate_name>");
    cc.dependent = coordinate_from_socket(c.child("dependent_coordinate_name"), dep);
    for (const auto& n : xml::child_words(c, "independent_coordinate_names")) {
      cc.independents.push_back(coordinate_from_socket(c.child("independent_coordinate_names"), n));
    }
    if (cc.independents.size() != 1) {
      fail(c, "CoordinateCouplerConstraint with " + std::to_string(cc.independents.size()) +
                  " independent coordinates: only one is supported");
    }
    auto f = read_function_property(doc_, c, "coupled_coordinates_function");
    if (!f) fail(c, "missing <coupled_coordinates_function>");
    cc.function = std::move(f);
    cc.scale_factor = xml::child_double(doc_, c, "scale_factor", 1.0);
    if (!cc.enforced) {
      m_.warnings.push_back("CoordinateCouplerConstraint \"" + cc.name +
                            "\" is disabled: its dependent coordinate is taken from the motion");
      continue;
    }
    if (m_.coordinates[cc.dependent].coupler >= 0)
      fail(c, "coordinate \"" + dep + "\" is the dependent of two couplers");
    m_.coordinates[cc.dependent].coupler = static_cast<int>(m_.couplers.size());
    m_.couplers.push_back(std::move(cc));
  }
  for (const auto& c : not_enforced) {
    m_.warnings.push_back(
        fmt::format("ConstraintSet: {} is not enforced: osimskin places the bodies from the coordinates "
                    "alone, where OpenSim's assembly would move them to satisfy it",
                    c));
  }
  // Dependency order: a coupler whose independent is itself dependent goes after that one.
  std::vector<CouplerConstraint> ordered;
  std::vector<bool> done(m_.couplers.size(), false);
  for (std::size_t pass = 0; pass <= m_.couplers.size() && ordered.size() < m_.couplers.size(); ++pass) {
    for (std::size_t k = 0; k < m_.couplers.size(); ++k) {
      if (done[k]) continue;
      bool ready = true;
      for (int ind : m_.couplers[k].independents) {
        const int dep_of = m_.coordinates[ind].coupler;
        if (dep_of >= 0 && !done[dep_of]) ready = false;
      }
      if (ready) {
        done[k] = true;
        ordered.push_back(m_.couplers[k]);
      }
    }
  }
  if (ordered.size() != m_.couplers.size())
    throw_input(doc_.file, "", "CoordinateCouplerConstraints depend on each other in a cycle");
  m_.couplers = std::move(ordered);
  for (auto& c : m_.coordinates) c.coupler = -1;
  for (std::size_t k = 0; k < m_.couplers.size(); ++k)
    m_.coordinates[m_.couplers[k].dependent].coupler = static_cast<int>(k);
}

void Reader::read_markers() {
  for (auto mk : objects(model_node_.child("MarkerSet")).children()) {
    if (std::string_view(mk.name()) != "Marker") {
      m_.warnings.push_back(std::string("MarkerSet: <") + mk.name() + "> ignored");
      continue;
    }
    Marker marker;
    marker.name = xml::name_of(mk);
    const ResolvedFrame f = attachment(mk, "/markerset/" + marker.name);
    marker.body = f.body;
    marker.location = f.in_body.apply(xml::child_vec3(doc_, mk, "location", Eigen::Vector3d::Zero()));
    marker.fixed = xml::child_bool(doc_, mk, "fixed", false);
    m_.markers.push_back(std::move(marker));
  }
}

}  // namespace osimskin::osim::model_reader
