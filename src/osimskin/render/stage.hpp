// What a picture shows, laid out: the views of each layout (`--layout`), their cameras, and the
// captions drawn over the image. A Stage turns one frames::Frame into a finished RGBA image.
//
//   skin          the skin alone
//   side-by-side  the skin beside the OpenSim-style skeleton with muscle lines, same camera
//                 (the paper's Figures 1 and 5)
//   overlay       a translucent skin over the skeleton (Figures 7c, 8c)
//   trail         earlier frames superimposed as fading ghosts (Figure 5c)
//   stages        generic template, fitted, posed with LBS, SCAPE, in a row (Figure 1)
//   front+side    the skin from the front and from the side (Figures 5a, 5b)
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/frames/subject_bounds.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/render/camera.hpp"
#include "osimskin/render/image_writer.hpp"
#include "osimskin/render/renderer.hpp"

namespace osimskin::render {

enum class Layout { skin, side_by_side, overlay, trail, stages, front_side };

// InputError (where "layout") listing the layouts.
Layout parse_layout(std::string_view name);
const char* layout_name(Layout layout);
std::vector<std::string> layout_names();

struct StageOptions {
  Layout layout = Layout::skin;
  CameraSpec camera;     // follow by default
  bool markers = false;  // the model's markers (pink, as OpenSim draws them)
  bool joint_centres = false;
  float line_radius = 0.004f;                 // muscle lines, m
  bool legend = true;                         // when the frames have activations
  bool caption = true;                        // time in the bottom-left corner
  int trail_ghosts = 6;                       // trail: earlier frames shown
  double trail_interval = 0.2;                // trail: seconds between ghosts
  std::optional<muscle::Legend> legend_spec;  // what the legend says (from muscle::legend)
};

using frames::SubjectBounds;

class Stage {
 public:
  // generic_template: the unfitted template's rest vertices (stages layout; may be null). The
  // stages layout draws the frames' LBS and SCAPE skins (frames::FrameParts::stage_skins).
  Stage(Renderer& renderer, const osim::Model& model, const fit::FittedBody& body, const osim::BoneMeshes& bones,
        const SubjectBounds& bounds, StageOptions options, const MatrixX3dR* generic_template = nullptr);
  ~Stage();
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;

  // Renders `frame` (whose time must not decrease between calls) into `out` (sized to the
  // renderer). For trail, the frame also becomes a ghost when trail_interval has passed.
  void draw(const frames::Frame& frame, Image& out);
  // Trail: records a frame as a ghost without drawing (to lead up to a single picture).
  void add_ghost(const frames::Frame& frame);
  const StageOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::render
