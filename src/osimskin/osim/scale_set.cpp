#include "osimskin/osim/scale_set.hpp"

#include "osimskin/core/error.hpp"
#include "osimskin/io/xml.hpp"

namespace osimskin::osim {

ScaleSet read_scale_set(const std::filesystem::path& file) {
  const auto doc = xml::load(file);
  ScaleSet out;
  const pugi::xml_node set = xml::root_data_element(*doc, "ScaleSet", out.warnings);
  for (auto s : set.child("objects").children("Scale")) {
    const auto segment = xml::child_text(s, "segment").value_or("");
    if (segment.empty()) xml::fail(*doc, s, "a Scale needs a <segment> (the body name)");
    const auto scales = xml::child_doubles(*doc, s, "scales");
    if (scales.size() != 3) xml::fail(*doc, s, "a Scale needs <scales> with three numbers");
    if (!xml::child_bool(*doc, s, "apply", true)) continue;
    out.factors[segment] = Eigen::Vector3d(scales[0], scales[1], scales[2]);
  }
  return out;
}

namespace {
bool is_identity_linear(const Function& f) {
  return f.type_name() == "LinearFunction" && f.value(0.0) == 0.0 && f.value(1.0) == 1.0;
}
}  // namespace

void apply_scale_set(Model& model, const ScaleSet& scales, const std::filesystem::path& scale_file) {
  std::vector<Eigen::Vector3d> s(model.bodies.size(), Eigen::Vector3d::Ones());
  std::vector<bool> has(model.bodies.size(), false);
  for (const auto& [name, f] : scales.factors) {
    int b = model.body_index(name);
    if (b < 0 && (name == "ground" || name == "Ground")) b = 0;
    if (b < 0)
      throw_input(scale_file, "", "scale set names body \"{}\", which model \"{}\" does not have", name, model.name);
    s[b] = f;
    has[b] = true;
  }
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    if (!has[b]) continue;
    auto& body = model.bodies[b];
    body.mass_center = body.mass_center.cwiseProduct(s[b]);
    for (auto& g : body.geometry) {
      g.scale_factors = g.scale_factors.cwiseProduct(s[b]);
      g.offset.translation = g.offset.translation.cwiseProduct(s[b]);
    }
  }
  for (auto& j : model.joints) {
    if (has[j.parent_body]) {
      const Eigen::Vector3d& sp = s[j.parent_body];
      j.parent_offset.translation = j.parent_offset.translation.cwiseProduct(sp);
      for (auto& a : j.translations) {
        const double factor = a.axis.cwiseAbs().dot(sp);
        if (a.coordinate < 0) {
          a.constant *= factor;
        } else if (a.function && !is_identity_linear(*a.function)) {
          a.function = scaled(a.function->clone(), factor);
        }
      }
    }
    if (has[j.child_body]) j.child_offset.translation = j.child_offset.translation.cwiseProduct(s[j.child_body]);
  }
  for (auto& m : model.markers) {
    if (has[m.body]) m.location = m.location.cwiseProduct(s[m.body]);
  }
  for (auto& muscle : model.muscles) {
    for (auto& p : muscle.points) {
      if (!has[p.body]) continue;
      const Eigen::Vector3d& f = s[p.body];
      p.frame.translation = p.frame.translation.cwiseProduct(f);
      p.location = p.location.cwiseProduct(f);
      for (int i = 0; i < 3; ++i) {
        if (p.moving[i]) p.moving[i] = scaled(p.moving[i]->clone(), f[i]);
      }
    }
  }
  // Wrap objects as OpenSim's WrapX::extendScale: the translation component-wise; sizes by the
  // body's factors along the object's own axes (|R e_i . s|): a cylinder's radius by the mean of
  // x and y and its length by z, an ellipsoid's radii each by its axis, a torus's radii by the
  // mean of x and y, a sphere's radius by the mean of the three factors.
  for (auto& w : model.wrap_objects) {
    if (!has[w.body]) continue;
    const Eigen::Vector3d& f = s[w.body];
    w.frame.translation = w.frame.translation.cwiseProduct(f);
    Eigen::Vector3d along;
    for (int i = 0; i < 3; ++i) along[i] = w.frame.rotation.col(i).cwiseProduct(f).norm();
    switch (w.type) {
      case WrapType::cylinder:
        w.radius *= 0.5 * (along[0] + along[1]);
        w.length *= along[2];
        break;
      case WrapType::sphere: w.radius *= f.sum() / 3.0; break;
      case WrapType::ellipsoid: w.dimensions = w.dimensions.cwiseProduct(along); break;
      case WrapType::torus:
        w.inner_radius *= 0.5 * (along[0] + along[1]);
        w.outer_radius *= 0.5 * (along[0] + along[1]);
        break;
    }
  }
  for (auto& c : model.couplers) {
    const auto& dep = model.coordinates[c.dependent];
    if (dep.angular) continue;  // a length-like dependent coordinate scales with its parent
    const int parent = model.joints[dep.joint].parent_body;
    if (has[parent]) c.scale_factor *= s[parent][0];
  }
}

}  // namespace osimskin::osim
