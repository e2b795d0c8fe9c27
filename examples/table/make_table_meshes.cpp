// Writes the part meshes of the table example as binary STL files:
//   make_table_meshes OUTPUT_DIR   ->  OUTPUT_DIR/top.stl, OUTPUT_DIR/leg.stl
//
// top.stl: a 0.36 x 0.36 x 0.03 m table top, corners rounded in plan (radius
// 0.02 m), every edge rounded (a half-round of radius 0.015 m), four blind leg
// holes (radius 0.0155 m, depth 0.015 m) at (+-0.12, +-0.12) in the bottom
// face. Frame: bottom face on z = 0, centred. Over 10,000 triangles.
// leg.stl: a turned leg, radius 0.02 m, 0.25 m long below its shoulder, with a
// pin (radius 0.015 m, 0.012 m long) above the shoulder; frame at the
// shoulder's centre, z up. A few hundred triangles.
//
// Both meshes are closed, consistently outward-oriented and free of
// degenerate triangles; the program checks this before writing.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace {

struct V {
  double x, y, z;
};
V operator+(V a, V b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator-(V a, V b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator*(double s, V a) { return {s * a.x, s * a.y, s * a.z}; }
double dot(V a, V b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V cross(V a, V b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// A triangle mesh whose vertices are welded at 0.1 um, so that patches built
// separately share their boundary vertices.
struct Mesh {
  std::vector<V> v;
  std::vector<std::array<std::uint32_t, 3>> t;
  std::map<std::array<long long, 3>, std::uint32_t> weld;

  std::uint32_t add(V p) {
    const std::array<long long, 3> k{std::llround(p.x * 1e7), std::llround(p.y * 1e7), std::llround(p.z * 1e7)};
    const auto [it, fresh] = weld.emplace(k, static_cast<std::uint32_t>(v.size()));
    if (fresh) v.push_back(p);
    return it->second;
  }
  // A triangle, oriented so that its normal agrees with `out`; degenerate ones dropped.
  void tri(V a, V b, V c, V out) {
    std::uint32_t i = add(a), j = add(b), k = add(c);
    if (i == j || j == k || i == k) return;
    const V n = cross(v[j] - v[i], v[k] - v[i]);
    if (dot(n, n) < 1e-24) return;
    if (dot(n, out) < 0) std::swap(j, k);
    t.push_back({i, j, k});
  }
  void quad(V a, V b, V c, V d, V out) {  // a-b-c-d around the quad
    tri(a, b, c, out);
    tri(a, c, d, out);
  }
};

// A grid patch P(i, j), i in [0, ni], j in [0, nj] (j wraps when `closed`),
// with the outward direction out(i, j) of the cell (i, j).
void patch(Mesh& m, int ni, int nj, bool closed, const std::function<V(int, int)>& P,
           const std::function<V(int, int)>& out) {
  for (int i = 0; i < ni; ++i)
    for (int j = 0; j < (closed ? nj : nj - 1); ++j) {
      const int j1 = closed ? (j + 1) % nj : j + 1;
      m.quad(P(i, j), P(i + 1, j), P(i + 1, j1), P(i, j1), out(i, j));
    }
}

bool closed_and_oriented(const Mesh& m, const std::string& name) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> e;
  for (const auto& t : m.t)
    for (int k = 0; k < 3; ++k) ++e[{t[k], t[(k + 1) % 3]}];
  for (const auto& [ab, n] : e) {
    const auto it = e.find({ab.second, ab.first});
    if (n != 1 || it == e.end() || it->second != 1) {
      std::cerr << "make_table_meshes: " << name << " is not closed at edge " << ab.first << "-" << ab.second << "\n";
      return false;
    }
  }
  double vol = 0;
  for (const auto& t : m.t) vol += dot(m.v[t[0]], cross(m.v[t[1]], m.v[t[2]])) / 6;
  if (vol <= 0) {
    std::cerr << "make_table_meshes: " << name << " is inside out\n";
    return false;
  }
  return true;
}

bool write_stl(const Mesh& m, const std::string& path) {
  std::ofstream f(path, std::ios::binary);
  char header[80] = "teamgrasp examples/table (make_table_meshes)";
  f.write(header, 80);
  const auto n = static_cast<std::uint32_t>(m.t.size());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : m.t) {
    V nn = cross(m.v[t[1]] - m.v[t[0]], m.v[t[2]] - m.v[t[0]]);
    nn = (1 / std::sqrt(dot(nn, nn))) * nn;
    float rec[12] = {float(nn.x), float(nn.y), float(nn.z)};
    for (int k = 0; k < 3; ++k) {
      rec[3 + 3 * k] = float(m.v[t[k]].x);
      rec[4 + 3 * k] = float(m.v[t[k]].y);
      rec[5 + 3 * k] = float(m.v[t[k]].z);
    }
    f.write(reinterpret_cast<const char*>(rec), sizeof rec);
    const std::uint16_t attr = 0;
    f.write(reinterpret_cast<const char*>(&attr), 2);
  }
  return static_cast<bool>(f);
}

// ---- The top ----
constexpr double kHalf = 0.18, kCorner = 0.02, kThick = 0.03, kEdge = kThick / 2;
constexpr double kHole = 0.12, kHoleR = 0.0155, kHoleDepth = 0.015;
constexpr double kInner = 0.155;  // half-size of the square holding the four hole cells
constexpr int kN = 20;            // samples per cell side

// Signed distance to the plan outline inset by the edge radius (a rounded square).
double outline_sdf(double x, double y) {
  const double a = kHalf - kEdge, r = kCorner > kEdge ? kCorner - kEdge : 0.0;
  const double qx = std::abs(x) - (a - r), qy = std::abs(y) - (a - r);
  const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0);
  return std::sqrt(ox * ox + oy * oy) + std::min(std::max(qx, qy), 0.0) - r;
}
// The outline point on the ray from the centre through (x, y), and its outward normal.
void outline_on_ray(double x, double y, V& p, V& n) {
  double lo = 0, hi = 1;
  while (outline_sdf(hi * x, hi * y) < 0) hi *= 2;
  for (int k = 0; k < 80; ++k) {
    const double mid = 0.5 * (lo + hi);
    (outline_sdf(mid * x, mid * y) < 0 ? lo : hi) = mid;
  }
  p = {lo * x, lo * y, 0};
  const double h = 1e-7;
  V g{outline_sdf(p.x + h, p.y) - outline_sdf(p.x - h, p.y), outline_sdf(p.x, p.y + h) - outline_sdf(p.x, p.y - h), 0};
  n = (1 / std::sqrt(dot(g, g))) * g;
}
// Point k of a square's boundary (counter-clockwise from its (-h, -h) corner), n samples per side.
V square_point(double cx, double cy, double h, int n, int k) {
  const int side = (k / n) % 4;
  const double s = -h + 2 * h * (k % n) / n;
  switch (side) {
    case 0: return {cx + s, cy - h, 0};
    case 1: return {cx + h, cy + s, 0};
    case 2: return {cx - s, cy + h, 0};
    default: return {cx - h, cy - s, 0};
  }
}

Mesh make_top() {
  Mesh m;
  const V up{0, 0, 1}, down{0, 0, -1};
  const int M = 8 * kN;  // samples around the inner square and the outline
  std::vector<V> q(M), c(M), cn(M);
  for (int k = 0; k < M; ++k) {
    q[k] = square_point(0, 0, kInner, 2 * kN, k);
    outline_on_ray(q[k].x, q[k].y, c[k], cn[k]);
  }
  // Bottom, outside the inner square: rings from the square to the outline.
  const int Ko = 3;
  patch(m, Ko, M, true, [&](int i, int j) { return q[j] + (double(i) / Ko) * (c[j] - q[j]); },
        [&](int, int) { return down; });
  // Bottom, inside the inner square: four cells, each with its hole; rings
  // from the hole's circle to the cell's boundary along rays from the hole's centre.
  const int Kc = 6, Kw = 3, Kcap = 4;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const double cx = sx * kInner / 2, cy = sy * kInner / 2;
      const V hc{sx * kHole, sy * kHole, 0};
      const int Mc = 4 * kN;
      std::vector<V> b(Mc), r(Mc), rad(Mc);
      for (int k = 0; k < Mc; ++k) {
        b[k] = square_point(cx, cy, kInner / 2, kN, k);
        const V d = b[k] - hc;
        rad[k] = (1 / std::sqrt(dot(d, d))) * d;
        r[k] = hc + kHoleR * rad[k];
      }
      patch(m, Kc, Mc, true, [&](int i, int j) { return r[j] + (double(i) / Kc) * (b[j] - r[j]); },
            [&](int, int) { return down; });
      // The hole's wall (facing the hole's axis) and its ceiling (facing down).
      patch(m, Kw, Mc, true, [&](int i, int j) { return r[j] + V{0, 0, kHoleDepth * i / Kw}; },
            [&](int, int j) { return -1.0 * rad[j]; });
      patch(m, Kcap, Mc, true,
            [&](int i, int j) { return hc + V{0, 0, kHoleDepth} + (1.0 - double(i) / Kcap) * (r[j] - hc); },
            [&](int, int) { return down; });
    }
  // The rounded edge: a half-round swept along the outline, bottom to top.
  const int Ke = 12;
  auto edge = [&](int i, int j) {
    const double psi = -M_PI / 2 + M_PI * i / Ke;
    return c[j] + (kEdge * std::cos(psi)) * cn[j] + V{0, 0, kEdge + kEdge * std::sin(psi)};
  };
  patch(m, Ke, M, true, edge, [&](int i, int j) {
    const double psi = -M_PI / 2 + M_PI * (i + 0.5) / Ke;
    return std::cos(psi) * cn[j] + V{0, 0, std::sin(psi)};
  });
  // The top face: rings from the outline to the centre.
  const int Kt = 10;
  patch(m, Kt, M, true, [&](int i, int j) { return (1.0 - double(i) / Kt) * c[j] + V{0, 0, kThick}; },
        [&](int, int) { return up; });
  return m;
}

// ---- A leg: a turned profile ----
Mesh make_leg() {
  Mesh m;
  constexpr double L = 0.25, R = 0.02, chamfer = 0.003, pin_r = 0.015, pin_l = 0.012;
  const std::vector<std::array<double, 2>> prof{{0, -L},    {R - chamfer, -L}, {R, -L + chamfer}, {R, -0.1},
                                                {R, 0},     {pin_r, 0},        {pin_r, pin_l - 0.001},
                                                {pin_r - 0.001, pin_l}, {0, pin_l}};
  const int S = 32;
  for (std::size_t i = 0; i + 1 < prof.size(); ++i) {
    const double dr = prof[i + 1][0] - prof[i][0], dz = prof[i + 1][1] - prof[i][1];
    patch(m, 1, S, true,
          [&](int a, int j) {
            const double th = 2 * M_PI * j / S;
            const auto& p = prof[i + a];
            return V{p[0] * std::cos(th), p[0] * std::sin(th), p[1]};
          },
          [&](int, int j) {
            const double th = 2 * M_PI * (j + 0.5) / S;
            return V{dz * std::cos(th), dz * std::sin(th), -dr};
          });
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string usage =
      "usage: make_table_meshes OUTPUT_DIR\n"
      "Writes the side table's meshes (top.stl: a rounded top with four leg holes; leg.stl: a turned leg)\n"
      "into OUTPUT_DIR, made when missing.\n";
  if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  if (argc != 2 || argv[1][0] == '-') {
    std::cerr << usage;
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const Mesh top = make_top(), leg = make_leg();
  if (!closed_and_oriented(top, "top") || !closed_and_oriented(leg, "leg")) return 1;
  for (const auto& [mesh, name] : {std::pair{&top, "top.stl"}, std::pair{&leg, "leg.stl"}}) {
    const std::string path = (dir / name).string();
    if (!write_stl(*mesh, path)) {
      std::cerr << "make_table_meshes: cannot write " << path << "\n";
      return 1;
    }
    std::cout << path << ": " << mesh->t.size() << " triangles, " << mesh->v.size() << " vertices\n";
  }
  return 0;
}
