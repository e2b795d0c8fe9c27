#include "render/raytrace.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

#include "formats/error.hpp"

namespace teamgrasp::render {

namespace {

RTCDevice device() {
  static RTCDevice d = [] {
    RTCDevice dev = rtcNewDevice("set_affinity=0");
    if (!dev) throw std::runtime_error("Embree: cannot create a device");
    return dev;
  }();
  return d;
}

const Eigen::Vector3f kSun = Eigen::Vector3f(0.45f, -0.75f, 1.0f).normalized();

}  // namespace

void parse_size(const std::string& text, const std::string& option, int& w, int& h) {
  const auto x = text.find('x');
  try {
    std::size_t a = 0, b = 0;
    if (x == std::string::npos) throw std::invalid_argument("");
    w = std::stoi(text.substr(0, x), &a);
    h = std::stoi(text.substr(x + 1), &b);
    if (a != x || b != text.size() - x - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw formats::InputError(option, "", "\"" + text + "\" is not a size WxH (e.g. 1280x960)");
  }
  if (w < 16 || h < 16 || w > 16384 || h > 16384)
    throw formats::InputError(option, "", "\"" + text + "\": each side must be 16..16384 pixels");
}

Camera parse_camera(const std::string& text, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double x = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(x)) throw std::invalid_argument("");
      v.push_back(x);
    } catch (const std::exception&) {
      throw formats::InputError(option, "", "\"" + item + "\" is not a number (expected ex,ey,ez,tx,ty,tz[,fov])");
    }
  }
  if (v.size() != 6 && v.size() != 7)
    throw formats::InputError(option, "", "expected 6 or 7 numbers ex,ey,ez,tx,ty,tz[,fov], got " + std::to_string(v.size()));
  Camera c;
  c.eye = Eigen::Vector3d(v[0], v[1], v[2]);
  c.target = Eigen::Vector3d(v[3], v[4], v[5]);
  if (v.size() == 7) c.fov_deg = v[6];
  if (!(c.fov_deg > 1 && c.fov_deg < 170))
    throw formats::InputError(option, "", "field of view " + std::to_string(c.fov_deg) + " deg outside (1, 170)");
  if ((c.eye - c.target).norm() < 1e-9) throw formats::InputError(option, "", "the eye and the target coincide");
  if ((c.eye - c.target).normalized().cross(c.up).norm() < 1e-6) c.up = Eigen::Vector3d::UnitY();
  return c;
}

Camera frame_points(const std::vector<Eigen::Vector3d>& pts_in, double aspect) {
  std::vector<Eigen::Vector3d> pts = pts_in;
  if (pts.empty()) pts = {Eigen::Vector3d(-1, -1, 0), Eigen::Vector3d(1, 1, 1)};
  Camera c;
  Eigen::AlignedBox3d box;
  for (const auto& p : pts) box.extend(p);
  const Eigen::Vector3d dir = Eigen::Vector3d(0.85, -1.25, 0.95).normalized();  // from the target to the eye
  const Eigen::Vector3d fwd = -dir, right = fwd.cross(c.up).normalized(), up = right.cross(fwd);
  const double tan_v = std::tan(0.5 * c.fov_deg * M_PI / 180), tan_h = tan_v * aspect;
  Eigen::Vector3d target = box.center();
  double d = 0.1;
  for (int pass = 0; pass < 3; ++pass) {
    // The nearest eye on target + d * dir that sees every point: a point at
    // offset o is inside when |o.right| <= tan_h (d - o.dir) and |o.up| <= tan_v (d - o.dir).
    d = 0.1;
    for (const auto& p : pts) {
      const Eigen::Vector3d o = p - target;
      d = std::max(d, std::max(std::abs(o.dot(right)) / tan_h, std::abs(o.dot(up)) / tan_v) + o.dot(dir));
    }
    // Centre the points' projection: move the target by the middle of their extent.
    double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
    for (const auto& p : pts) {
      const Eigen::Vector3d o = p - target;
      const double z = d - o.dot(dir);
      lo_x = std::min(lo_x, o.dot(right) / z);
      hi_x = std::max(hi_x, o.dot(right) / z);
      lo_y = std::min(lo_y, o.dot(up) / z);
      hi_y = std::max(hi_y, o.dot(up) / z);
    }
    target += d * (0.5 * (lo_x + hi_x) * right + 0.5 * (lo_y + hi_y) * up);
  }
  c.target = target;
  c.eye = target + 1.08 * d * dir;
  return c;
}

Camera frame_box(const Eigen::AlignedBox3d& box, double aspect) {
  std::vector<Eigen::Vector3d> corners;
  if (!box.isEmpty())
    for (int k = 0; k < 8; ++k) corners.push_back(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  return frame_points(corners, aspect);
}

struct Tracer::Impl {
  const PlanScene* scene = nullptr;
  const View* view = nullptr;
  std::vector<PlacedMesh> placed;
  std::vector<Eigen::Vector3f> normals;      // world, per vertex
  std::vector<std::uint32_t> tri_owner;      // placed index per triangle
  std::vector<std::array<std::uint32_t, 3>> tris;
  std::vector<Eigen::Vector3d> focus;        // the view's vertices (a sample), for framing
  RTCScene rtc = nullptr;

  struct Frame {
    Eigen::Vector3d eye, fwd, right, up;
    double tan_half = 0, aspect = 1;
    int w = 0, h = 0;
  };

  Frame frame(const Camera& c, int w, int h) const {
    Frame f;
    f.eye = c.eye;
    f.fwd = (c.target - c.eye).normalized();
    f.right = f.fwd.cross(c.up).normalized();
    f.up = f.right.cross(f.fwd);
    f.tan_half = std::tan(0.5 * c.fov_deg * M_PI / 180);
    f.w = w;
    f.h = h;
    f.aspect = double(w) / h;
    return f;
  }

  Eigen::Vector3f ray_dir(const Frame& f, double px, double py) const {
    const double sx = (2 * px / f.w - 1) * f.tan_half * f.aspect;
    const double sy = (1 - 2 * py / f.h) * f.tan_half;
    return (f.fwd + sx * f.right + sy * f.up).normalized().cast<float>();
  }

  bool intersect(const Eigen::Vector3f& o, const Eigen::Vector3f& d, RTCRayHit& rh) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rh.ray.org_x = o.x();
    rh.ray.org_y = o.y();
    rh.ray.org_z = o.z();
    rh.ray.dir_x = d.x();
    rh.ray.dir_y = d.y();
    rh.ray.dir_z = d.z();
    rh.ray.tnear = 0;
    rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.ray.time = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc, &ctx, &rh);
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }

  bool occluded(const Eigen::Vector3f& o, const Eigen::Vector3f& d) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = o.x();
    r.org_y = o.y();
    r.org_z = o.z();
    r.dir_x = d.x();
    r.dir_y = d.y();
    r.dir_z = d.z();
    r.tnear = 0;
    r.tfar = std::numeric_limits<float>::infinity();
    r.mask = 0xFFFFFFFFu;
    r.flags = 0;
    r.time = 0;
    rtcOccluded1(rtc, &ctx, &r);
    return r.tfar < 0;
  }

  /// Shaded colour of the ray, 0..1.
  Eigen::Vector3f shade(const Eigen::Vector3f& o, const Eigen::Vector3f& d) const {
    RTCRayHit rh;
    if (!intersect(o, d, rh)) {
      const float t = std::clamp(d.z(), 0.0f, 1.0f);
      return Eigen::Vector3f(0.96f, 0.97f, 0.98f) * (1 - t) + Eigen::Vector3f(0.70f, 0.80f, 0.92f) * t;
    }
    const std::uint32_t tri = rh.hit.primID;
    const PlacedMesh& pm = placed[tri_owner[tri]];
    const auto& ix = tris[tri];
    const float u = rh.hit.u, v = rh.hit.v;
    Eigen::Vector3f n = ((1 - u - v) * normals[ix[0]] + u * normals[ix[1]] + v * normals[ix[2]]);
    Eigen::Vector3f ng(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    if (n.squaredNorm() < 1e-12f) n = ng;
    n.normalize();
    if (ng.dot(d) > 0) ng = -ng;
    if (n.dot(d) > 0) n = -n;
    const Eigen::Vector3f p = o + rh.ray.tfar * d;
    const Colour c = pm.node->material >= 0 ? scene->materials[pm.node->material].colour : Colour{};
    Eigen::Vector3f albedo(c.r, c.g, c.b);
    if (pm.node->role == Role::Floor) {
      // A grid every 0.5 m, a thicker line every 2 m.
      auto line = [](float x, float step, float width) {
        const float f = x / step - std::floor(x / step);
        return std::min(f, 1 - f) * step < width;
      };
      if (line(p.x(), 2.0f, 0.012f) || line(p.y(), 2.0f, 0.012f)) albedo *= 0.72f;
      else if (line(p.x(), 0.5f, 0.006f) || line(p.y(), 0.5f, 0.006f)) albedo *= 0.85f;
    }
    const float lit = std::max(0.0f, n.dot(kSun));
    const Eigen::Vector3f so = p + ng.normalized() * 2e-4f;
    const float sun = lit > 0 && !occluded(so, kSun) ? lit : 0.0f;
    const float sky = 0.42f + 0.18f * n.z();
    return albedo * (sky + 0.62f * sun);
  }
};

Tracer::Tracer(const PlanScene& scene, const View& view) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.scene = &scene;
  I.view = &view;
  I.placed = flatten(scene.environment);
  const std::size_t env_meshes = I.placed.size();
  for (auto& pm : flatten(view.root)) I.placed.push_back(pm);
  std::size_t view_vertices = 0;
  for (std::size_t k = env_meshes; k < I.placed.size(); ++k) view_vertices += scene.meshes[I.placed[k].node->mesh].vertices.size();
  const std::size_t stride = std::max<std::size_t>(1, view_vertices / 50000);
  std::vector<Eigen::Vector3f> verts;
  for (std::size_t k = 0; k < I.placed.size(); ++k) {
    const auto& pm = I.placed[k];
    const Mesh& m = scene.meshes[pm.node->mesh];
    const auto base = static_cast<std::uint32_t>(verts.size());
    const Eigen::Matrix3d nm = pm.transform.linear().inverse().transpose();
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
      verts.push_back((pm.transform * m.vertices[v].cast<double>()).cast<float>());
      if (k >= env_meshes && v % stride == 0) I.focus.push_back(verts.back().cast<double>());
      I.normals.push_back((nm * m.normals[v].cast<double>()).normalized().cast<float>());
    }
    for (const auto& t : m.triangles) {
      I.tris.push_back({base + t[0], base + t[1], base + t[2]});
      I.tri_owner.push_back(static_cast<std::uint32_t>(k));
    }
  }
  I.rtc = rtcNewScene(device());
  rtcSetSceneBuildQuality(I.rtc, RTC_BUILD_QUALITY_HIGH);
  if (!I.tris.empty()) {
    RTCGeometry g = rtcNewGeometry(device(), RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), verts.size()));
    for (std::size_t v = 0; v < verts.size(); ++v)
      for (int k = 0; k < 3; ++k) vb[3 * v + k] = verts[v][k];
    auto* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), I.tris.size()));
    for (std::size_t t = 0; t < I.tris.size(); ++t)
      for (int k = 0; k < 3; ++k) ib[3 * t + k] = I.tris[t][k];
    rtcCommitGeometry(g);
    rtcAttachGeometry(I.rtc, g);
    rtcReleaseGeometry(g);
  }
  rtcCommitScene(I.rtc);
}

Tracer::~Tracer() {
  if (impl_ && impl_->rtc) rtcReleaseScene(impl_->rtc);
}

std::size_t Tracer::triangles() const { return impl_->tris.size(); }

Camera Tracer::camera(const RenderOptions& o) const {
  return o.camera ? *o.camera : frame_points(impl_->focus, double(o.width) / o.height);
}

std::optional<Eigen::Vector2d> Tracer::project(const RenderOptions& o, const Eigen::Vector3d& p) const {
  const auto f = impl_->frame(camera(o), o.width, o.height);
  const Eigen::Vector3d d = p - f.eye;
  const double z = d.dot(f.fwd);
  if (z <= 1e-9) return std::nullopt;
  const double sx = d.dot(f.right) / z / (f.tan_half * f.aspect), sy = d.dot(f.up) / z / f.tan_half;
  return Eigen::Vector2d((sx + 1) * 0.5 * f.w, (1 - sy) * 0.5 * f.h);
}

Probe Tracer::probe(const RenderOptions& o, double px, double py) const {
  const auto f = impl_->frame(camera(o), o.width, o.height);
  RTCRayHit rh;
  Probe out;
  const Eigen::Vector3f org = f.eye.cast<float>();
  const Eigen::Vector3f d = impl_->ray_dir(f, px, py);
  if (!impl_->intersect(org, d, rh)) return out;
  const Node* n = impl_->placed[impl_->tri_owner[rh.hit.primID]].node;
  out.hit = true;
  out.node = n;
  out.role = n->role;
  out.robot = n->robot;
  out.input = n->input;
  out.point = (org + rh.ray.tfar * d).cast<double>();
  return out;
}

Image Tracer::render(const RenderOptions& o) const {
  if (o.width < 16 || o.height < 16 || o.width > 16384 || o.height > 16384)
    throw formats::InputError("--size", "", "picture size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                                                " outside 16..16384 pixels a side");
  const auto f = impl_->frame(camera(o), o.width, o.height);
  Image img(o.width, o.height);
  const Eigen::Vector3f org = f.eye.cast<float>();
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y)
      for (int x = 0; x < o.width; ++x) {
        const Eigen::Vector3f c = impl_->shade(org, impl_->ray_dir(f, x + 0.5, y + 0.5));
        std::uint8_t* px = img.at(x, y);
        for (int k = 0; k < 3; ++k) px[k] = static_cast<std::uint8_t>(std::lround(std::clamp(c[k], 0.0f, 1.0f) * 255));
      }
  };
  if (o.threads > 0) {
    tbb::task_arena arena(o.threads);
    arena.execute([&] { tbb::parallel_for(tbb::blocked_range<int>(0, o.height, 8), rows); });
  } else {
    tbb::parallel_for(tbb::blocked_range<int>(0, o.height, 8), rows);
  }
  if (!o.labels) return img;

  // Labels at their anchors' projections, pushed up past the ones already drawn.
  const int px = std::max(10, o.height / 48);
  std::vector<Eigen::AlignedBox2i> taken;
  const int title_px = std::max(12, o.height / 32);
  taken.emplace_back(Eigen::Vector2i(0, 0), Eigen::Vector2i(text_width(impl_->view->title, title_px) + 16, title_px + 14));
  for (const auto& l : impl_->view->labels) {
    const auto at = project(o, l.anchor);
    if (!at) continue;
    const int w = text_width(l.text, px) + 8, h = px + 6;
    int x = static_cast<int>(std::lround(at->x())) - w / 2, y = static_cast<int>(std::lround(at->y())) - h;
    x = std::clamp(x, 2, std::max(2, o.width - w - 2));
    // Try the anchor's place, then one row up, one down, two up, ...
    const int y0 = y;
    bool placed = false;
    for (int tries = 0; tries < 41 && !placed; ++tries) {
      const int step = (tries + 1) / 2 * (tries % 2 ? -1 : 1);
      y = y0 + step * (h + 2);
      if (y < 0 || y + h > o.height) continue;
      const Eigen::AlignedBox2i box(Eigen::Vector2i(x, y), Eigen::Vector2i(x + w, y + h));
      placed = true;
      for (const auto& t : taken)
        if (t.intersects(box)) placed = false;
    }
    if (!placed) continue;
    taken.emplace_back(Eigen::Vector2i(x, y), Eigen::Vector2i(x + w, y + h));
    draw_text(img, x, y, l.text, px, l.colour, true);
  }
  draw_text(img, 8, 6, impl_->view->title, title_px, {0.1f, 0.1f, 0.1f}, true);
  // Legend: the robots of this view, in team order.
  std::vector<int> robots;
  for (const auto& pm : impl_->placed)
    if (pm.node->robot >= 0 && std::find(robots.begin(), robots.end(), pm.node->robot) == robots.end())
      robots.push_back(pm.node->robot);
  std::sort(robots.begin(), robots.end());
  int x = 8;
  const int y = o.height - px - 12;
  for (int r : robots) {
    const RobotInfo* info = nullptr;
    for (const auto& ri : impl_->scene->robots)
      if (ri.robot == r) info = &ri;
    const Colour c = robot_colour(r);
    for (int yy = y; yy < y + px + 4 && yy < o.height; ++yy)
      for (int xx = x; xx < x + px + 4 && xx < o.width; ++xx) {
        std::uint8_t* p = img.at(xx, yy);
        p[0] = static_cast<std::uint8_t>(c.r * 255);
        p[1] = static_cast<std::uint8_t>(c.g * 255);
        p[2] = static_cast<std::uint8_t>(c.b * 255);
      }
    x += px + 8;
    x += draw_text(img, x, y, info ? info->name + " (" + info->type + ")" : std::to_string(r), px, {0.1f, 0.1f, 0.1f}, true) + 14;
  }
  return img;
}

Image overview(const std::vector<Image>& tiles, const std::vector<std::string>& captions, const std::string& title) {
  if (tiles.empty()) return Image(64, 64);
  const int tw = tiles[0].width, th = tiles[0].height, gap = 24;
  const int title_px = std::max(14, th / 20), cap_px = std::max(11, th / 28);
  const int top = title_px + 16 + cap_px + 12;
  Image img(static_cast<int>(tiles.size()) * tw + (static_cast<int>(tiles.size()) + 1) * gap, top + th + gap);
  for (std::size_t k = 0; k < tiles.size(); ++k) {
    const int x0 = gap + static_cast<int>(k) * (tw + gap);
    for (int y = 0; y < th; ++y)
      std::copy(tiles[k].at(0, y), tiles[k].at(0, y) + 3 * tw, img.at(x0, top + y));
    if (k < captions.size()) draw_text(img, x0, title_px + 20, captions[k], cap_px, {0.1f, 0.1f, 0.1f}, false);
    if (k + 1 < tiles.size()) {  // an arrow to the next operation
      const int ay = top + th / 2, ax = x0 + tw + 3;
      for (int i = 0; i < gap - 6; ++i)
        for (int w = -1; w <= 1; ++w) {
          std::uint8_t* p = img.at(ax + i, ay + w);
          p[0] = p[1] = p[2] = 60;
        }
      for (int i = 0; i < 7; ++i)
        for (int w = -(6 - i); w <= 6 - i; ++w) {
          std::uint8_t* p = img.at(ax + gap - 13 + i, ay + w);
          p[0] = p[1] = p[2] = 60;
        }
    }
  }
  draw_text(img, gap, 8, title, title_px, {0.1f, 0.1f, 0.1f}, false);
  return img;
}

}  // namespace teamgrasp::render

namespace teamgrasp::render {

std::string file_safe(const std::string& name) {
  std::string out;
  for (char c : name) out.push_back(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.' ? c : '_');
  if (out.empty() || out[0] == '.') out.insert(out.begin(), '_');
  return out;
}

std::vector<Picture> render_plan(const PlanScene& scene, const PlanPictures& what,
                                 const std::function<void(const std::string&)>& progress) {
  for (const auto& name : what.operations) {
    bool found = false;
    for (const auto& v : scene.operations) found = found || v.name == name;
    if (!found) throw formats::InputError("--operation", "", "\"" + name + "\" is not an operation of the plan");
  }
  std::vector<Picture> out;
  auto tell = [&](const std::string& s) {
    if (progress) progress(s);
  };
  for (std::size_t k = 0; k < scene.operations.size(); ++k) {
    const View& v = scene.operations[k];
    if (!what.operations.empty() && std::find(what.operations.begin(), what.operations.end(), v.name) == what.operations.end())
      continue;
    Picture p{std::to_string(k + 1) + "_" + file_safe(v.name) + ".png", v.title, {}};
    tell(p.file);
    p.image = Tracer(scene, v).render(what.options);
    out.push_back(std::move(p));
  }
  if (what.overview && !scene.operations.empty()) {
    tell("overview.png");
    RenderOptions tile = what.options;
    tile.width = what.tile_width > 0 ? what.tile_width : std::max(16, what.options.width / 2);
    tile.height = what.tile_height > 0 ? what.tile_height : std::max(16, what.options.height / 2);
    tile.labels = false;
    std::vector<Image> tiles;
    std::vector<std::string> captions;
    for (const auto& v : scene.operations) {
      tiles.push_back(Tracer(scene, v).render(tile));
      captions.push_back(v.title);
    }
    const std::size_t r = scene.regrasp_info.size();
    const std::string title = scene.title + ": " + std::to_string(scene.operations.size()) + " operations, " +
                              std::to_string(r) + (r == 1 ? " regrasp" : " regrasps");
    out.push_back({"overview.png", title, overview(tiles, captions, title)});
  }
  if (what.regrasps)
    for (const auto& info : scene.regrasp_info)
      for (std::size_t k = 0; k < info.views.size(); ++k) {
        const View& v = scene.regrasps[info.views[k]];
        Picture p{"regrasp_" + file_safe(info.assembly) + "_" + file_safe(info.to_operation) + "_" + std::to_string(k + 1) + ".png",
                  v.title, {}};
        tell(p.file);
        p.image = Tracer(scene, v).render(what.options);
        out.push_back(std::move(p));
      }
  return out;
}

}  // namespace teamgrasp::render
