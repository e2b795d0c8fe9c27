#pragma once
/// \file Pictures of a plan, ray-traced with Embree: one view (an operation or
/// a regrasp set-down) with the environment, simple shading (sun with shadows
/// plus sky light), a floor grid, labels, a title and a legend of the robots.
///
/// A Tracer is immutable after construction; render() and probe() may be
/// called from several threads. Each pixel is one primary ray through its
/// centre and one shadow ray, computed independently of every other, so the
/// picture is the same bytes at any thread count.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/scene.hpp"

namespace teamgrasp::render {

/// 8-bit RGB, row-major from the top-left.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * h * 3, 255) {}
  std::uint8_t* at(int x, int y) { return rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x); }
  const std::uint8_t* at(int x, int y) const { return rgb.data() + 3 * (static_cast<std::size_t>(y) * width + x); }
};

/// A pinhole camera.
struct Camera {
  Eigen::Vector3d eye = Eigen::Vector3d(3, -3, 2), target = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double fov_deg = 40;  ///< vertical field of view
};

/// Parses "ex,ey,ez,tx,ty,tz[,fov]" (metres, degrees); throws formats::InputError naming `option`.
Camera parse_camera(const std::string& text, const std::string& option = "--camera");

/// Parses a picture size "WxH" (16..16384 pixels a side) into w and h; throws
/// formats::InputError naming `option`.
void parse_size(const std::string& text, const std::string& option, int& w, int& h);

/// A camera that sees every point, looking from the front-right and above,
/// at aspect w/h, their projection centred and filling the picture.
Camera frame_points(const std::vector<Eigen::Vector3d>& points, double aspect);
/// frame_points of the box's corners.
Camera frame_box(const Eigen::AlignedBox3d& box, double aspect);

struct RenderOptions {
  int width = 1280, height = 960;
  std::optional<Camera> camera;  ///< none: frame the view's focus
  int threads = 0;               ///< 0: every core
  bool labels = true;            ///< input and robot labels, title, legend
};

/// What the primary ray through a pixel hits.
struct Probe {
  bool hit = false;
  Role role = Role::Group;
  int robot = -1, input = -1;
  const Node* node = nullptr;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

class Tracer {
 public:
  /// The environment of `scene` and the view's nodes. Both must outlive the tracer.
  Tracer(const PlanScene& scene, const View& view);
  ~Tracer();
  Tracer(const Tracer&) = delete;
  Tracer& operator=(const Tracer&) = delete;

  /// The camera render() uses for these options.
  Camera camera(const RenderOptions& o) const;
  Image render(const RenderOptions& o) const;
  /// The hit of the primary ray through pixel (px, py) (pixel units, centre at +0.5).
  Probe probe(const RenderOptions& o, double px, double py) const;
  /// Pixel position of a world point (x right, y down); nullopt behind the camera.
  std::optional<Eigen::Vector2d> project(const RenderOptions& o, const Eigen::Vector3d& p) const;
  std::size_t triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The operations' pictures side by side in execution order with a caption
/// each, under a title: `tiles` must be of one size.
Image overview(const std::vector<Image>& tiles, const std::vector<std::string>& captions, const std::string& title);

/// Draws text with its top-left corner at (x, y), `px` pixels high, on a light
/// box when `boxed`; returns the box's width. Text needs a TrueType font
/// (DejaVu Sans, Debian's fonts-dejavu-core); without one it draws nothing and returns 0.
int draw_text(Image& img, int x, int y, const std::string& text, int px, const Colour& colour, bool boxed);
/// Width in pixels that draw_text would take.
int text_width(const std::string& text, int px);
/// Whether a font for labels was found (the path, or "").
std::string label_font();

/// PNG bytes of an image (deterministic: no time stamp, fixed compression).
std::vector<std::uint8_t> encode_png(const Image& img);
/// Decodes an 8-bit RGB or RGBA PNG (alpha dropped); throws std::runtime_error.
Image decode_png(const std::vector<std::uint8_t>& bytes);

}  // namespace teamgrasp::render

#include <functional>

namespace teamgrasp::render {

/// One picture of a plan and the file name it gets in the output folder.
struct Picture {
  std::string file;  ///< "1_back_to_left_side.png", "overview.png", "regrasp_A1_1.png"
  std::string what;  ///< the view's title
  Image image;
};

struct PlanPictures {
  RenderOptions options;                   ///< operation pictures and regrasp frames
  int tile_width = 0, tile_height = 0;     ///< overview tiles; 0: half the picture size
  std::vector<std::string> operations;     ///< only these operations' pictures (all when empty)
  bool overview = true, regrasps = true;
};

/// Every picture of a plan: one per operation (in execution order), the
/// overview, one per regrasp set-down. `progress` (may be empty) is told each
/// picture before it is traced. Throws formats::InputError for an operation
/// name the plan does not have.
std::vector<Picture> render_plan(const PlanScene& scene, const PlanPictures& what,
                                 const std::function<void(const std::string&)>& progress = {});

/// A file-name-safe form of a name: letters, digits, '-', '_' and '.' kept, others '_'.
std::string file_safe(const std::string& name);

}  // namespace teamgrasp::render
