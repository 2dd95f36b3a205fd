// ParaView output: particle snapshots (.vtp), the collection index (.pvd) and wall surfaces, read
// back with a small XML parser written here and compared with the data that were written.

#include "catch_compat.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <locale>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <wetdem/particles.hpp>
#include <wetdem/vtk_output.hpp>

using namespace wetdem;
namespace fs = std::filesystem;

namespace {

/// A parsed XML element: name, attributes, character data and child elements.
struct Element {
  std::string name;
  std::map<std::string, std::string> attr;
  std::string text;
  std::vector<Element> children;

  std::vector<const Element*> all(const std::string& tag) const {
    std::vector<const Element*> out;
    for (const auto& c : children)
      if (c.name == tag)
        out.push_back(&c);
    return out;
  }
  /// The one child named `tag` (fails the test if there is not exactly one).
  const Element& one(const std::string& tag) const {
    const auto found = all(tag);
    REQUIRE(found.size() == 1);
    return *found[0];
  }
  std::string at(const std::string& key) const {
    auto it = attr.find(key);
    if (it == attr.end())
      throw std::runtime_error("<" + name + "> lacks attribute " + key);
    return it->second;
  }
};

/// A strict little XML parser: one root element after an optional declaration, balanced and
/// matching tags, quoted attributes, no stray '<' or '&' in text. Throws on anything else.
class Parser {
public:
  explicit Parser(std::string s) : s_(std::move(s)) {}

  Element document() {
    skip_space();
    if (s_.compare(pos_, 5, "<?xml") == 0) {
      const auto end = s_.find("?>", pos_);
      if (end == std::string::npos)
        fail("unterminated declaration");
      pos_ = end + 2;
    }
    skip_space();
    Element root = element();
    skip_space();
    if (pos_ != s_.size())
      fail("content after the root element");
    return root;
  }

private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("malformed XML at " + std::to_string(pos_) + ": " + what);
  }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_])))
      ++pos_;
  }
  void expect(char c) {
    if (pos_ >= s_.size() || s_[pos_] != c)
      fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) ||
                                s_[pos_] == '_' || s_[pos_] == ':' || s_[pos_] == '-'))
      ++pos_;
    if (pos_ == start || std::isdigit(static_cast<unsigned char>(s_[start])))
      fail("expected a name");
    return s_.substr(start, pos_ - start);
  }
  void check_text(const std::string& t) const {
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] == '&' && t.find(';', k) == std::string::npos)
        fail("bare '&'");
  }
  Element element() {
    Element e;
    expect('<');
    e.name = name();
    for (;;) {
      const std::size_t before = pos_;
      skip_space();
      if (s_.compare(pos_, 2, "/>") == 0) {
        pos_ += 2;
        return e;
      }
      if (pos_ < s_.size() && s_[pos_] == '>') {
        ++pos_;
        break;
      }
      if (pos_ == before)
        fail("expected whitespace before an attribute");
      const std::string key = name();
      expect('=');
      expect('"');
      const auto end = s_.find('"', pos_);
      if (end == std::string::npos)
        fail("unterminated attribute");
      const std::string value = s_.substr(pos_, end - pos_);
      if (value.find('<') != std::string::npos)
        fail("'<' in an attribute");
      check_text(value);
      if (!e.attr.emplace(key, value).second)
        fail("duplicate attribute " + key);
      pos_ = end + 1;
    }
    for (;;) {
      const auto lt = s_.find('<', pos_);
      if (lt == std::string::npos)
        fail("unclosed <" + e.name + ">");
      const std::string text = s_.substr(pos_, lt - pos_);
      check_text(text);
      e.text += text;
      pos_ = lt;
      if (s_.compare(pos_, 2, "</") == 0) {
        pos_ += 2;
        if (name() != e.name)
          fail("mismatched closing tag for <" + e.name + ">");
        skip_space();
        expect('>');
        return e;
      }
      e.children.push_back(element());
    }
  }

  std::string s_;
  std::size_t pos_ = 0;
};

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Element parse_file(const fs::path& path) {
  const std::string doc = slurp(path);
  CHECK(doc.rfind("<?xml version=\"1.0\"?>", 0) == 0);
  Element root;
  REQUIRE_NOTHROW(root = Parser(doc).document());
  return root;
}

/// The numbers of a DataArray, read in the C locale; fails on anything that is not a number.
std::vector<double> numbers(const Element& array) {
  std::istringstream in(array.text);
  in.imbue(std::locale::classic());
  std::vector<double> out;
  double x;
  while (in >> x)
    out.push_back(x);
  REQUIRE(in.eof());
  return out;
}

int components(const Element& array) {
  auto it = array.attr.find("NumberOfComponents");
  return it == array.attr.end() ? 1 : std::stoi(it->second);
}

std::size_t count(const Element& e, const char* key) {
  return std::stoul(e.at(key));
}

bool close(double got, double want) {
  return std::abs(got - want) <= 1e-8 * std::abs(want);
}

/// A directory of its own under the system's temporary directory, removed afterwards.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    path =
        fs::temp_directory_path() / ("wetdem_vtk_" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

/// Cell connectivity and offsets of a Verts or Polys block, checked for consistency.
struct Cells {
  std::vector<double> connectivity, offsets;
};
Cells cells(const Element& block, std::size_t n_cells, std::size_t n_points) {
  Cells c;
  for (const Element* a : block.all("DataArray")) {
    REQUIRE(a->at("format") == "ascii");
    (a->at("Name") == "connectivity" ? c.connectivity : c.offsets) = numbers(*a);
  }
  REQUIRE(c.offsets.size() == n_cells);
  REQUIRE(!c.offsets.empty());
  CHECK(c.offsets.back() == double(c.connectivity.size()));
  for (double k : c.connectivity)
    CHECK((k >= 0 && k < double(n_points)));
  return c;
}

} // namespace

TEST_CASE("particle snapshots are well-formed PolyData that read back to the particles", "[vtk]") {
  TempDir dir;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Particles<double> p;
  const std::size_t n = 9;
  for (std::size_t k = 0; k < n; ++k)
    p.add(Vec3<double>(0.0612345678901 * u(rng), 0.1 * u(rng), 123.456789012345 * u(rng)),
          1.1e-3 * (1 + 0.1 * u(rng)), 2500, k == 4 ? Motion::kinematic : Motion::free,
          Vec3<double>(u(rng), 1e-7 * u(rng), 3 * u(rng)),
          Vec3<double>(200 * u(rng), u(rng), 1e-3 * u(rng)));
  // Reverse storage so that ids differ from storage indices.
  std::vector<Index> order(n);
  for (std::size_t k = 0; k < n; ++k)
    order[k] = Index(n - 1 - k);
  p.permute(order);

  std::vector<double> film(n), bridge(n);
  std::vector<int> wet(n);
  std::vector<std::uint8_t> motion(n);
  for (std::size_t k = 0; k < n; ++k) {
    film[k] = 1e-12 * (1.5 + u(rng));
    bridge[k] = 3e-13 * (1.5 + u(rng));
    wet[k] = int(k % 4) - 1;
    motion[k] = std::uint8_t(p.motion[k]);
  }
  const fs::path file = dir.path / "particles_0001.vtp";
  write_particles_vtp(file, p,
                      {{"film_volume", film},
                       {"bridge_liquid", bridge},
                       {"wet_contacts", wet},
                       {"motion", motion}});
  CHECK(!fs::exists(file.string() + ".tmp"));

  const Element root = parse_file(file);
  REQUIRE(root.name == "VTKFile");
  CHECK(root.at("type") == "PolyData");
  const Element& piece = root.one("PolyData").one("Piece");
  REQUIRE(count(piece, "NumberOfPoints") == n);
  REQUIRE(count(piece, "NumberOfVerts") == n);
  CHECK(count(piece, "NumberOfPolys") == 0);

  // Points: the centres.
  const Element& pts = piece.one("Points").one("DataArray");
  CHECK(pts.at("type") == "Float64");
  REQUIRE(components(pts) == 3);
  const std::vector<double> xs = numbers(pts);
  REQUIRE(xs.size() == 3 * n);
  for (std::size_t k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c)
      CHECK(close(xs[3 * k + c], p.x[k][c]));

  // One vertex cell per point, in storage order.
  const Cells verts = cells(piece.one("Verts"), n, n);
  REQUIRE(verts.connectivity.size() == n);
  for (std::size_t k = 0; k < n; ++k) {
    CHECK(verts.connectivity[k] == double(k));
    CHECK(verts.offsets[k] == double(k + 1));
  }

  // Point data: the fixed arrays, then the caller's fields in the order given.
  struct Want {
    const char* name;
    const char* type;
    int comps;
    std::vector<double> values;
  };
  std::vector<Want> want = {
      {"radius", "Float64", 1, {}},           {"velocity", "Float64", 3, {}},
      {"angular_velocity", "Float64", 3, {}}, {"id", "UInt32", 1, {}},
      {"film_volume", "Float64", 1, film},    {"bridge_liquid", "Float64", 1, bridge},
      {"wet_contacts", "Int32", 1, {}},       {"motion", "UInt8", 1, {}}};
  for (std::size_t k = 0; k < n; ++k) {
    want[0].values.push_back(p.r[k]);
    for (int c = 0; c < 3; ++c) {
      want[1].values.push_back(p.v[k][c]);
      want[2].values.push_back(p.w[k][c]);
    }
    want[3].values.push_back(p.id[k]);
    want[6].values.push_back(wet[k]);
    want[7].values.push_back(motion[k]);
  }
  const auto arrays = piece.one("PointData").all("DataArray");
  REQUIRE(arrays.size() == want.size());
  for (std::size_t a = 0; a < want.size(); ++a) {
    INFO("array " << want[a].name);
    CHECK(arrays[a]->at("Name") == want[a].name);
    CHECK(arrays[a]->at("type") == want[a].type);
    CHECK(arrays[a]->at("format") == "ascii");
    REQUIRE(components(*arrays[a]) == want[a].comps);
    const std::vector<double> got = numbers(*arrays[a]);
    REQUIRE(got.size() == n * std::size_t(want[a].comps));
    for (std::size_t k = 0; k < got.size(); ++k)
      CHECK(close(got[k], want[a].values[k]));
  }
  CHECK(want[3].values.front() == double(n - 1)); // ids follow the particles, not the slots
  CHECK(want[7].values[n - 1 - 4] == double(Motion::kinematic));
}

TEST_CASE("snapshot errors name the field or the path", "[vtk]") {
  TempDir dir;
  Particles<double> p;
  p.add(Vec3<double>(0, 0, 0), 1e-3, 2500);
  p.add(Vec3<double>(3e-3, 0, 0), 1e-3, 2500);
  const std::vector<double> short_field(1, 0.0);
  CHECK_THROWS_AS(write_particles_vtp(dir.path / "a.vtp", p, {{"film_volume", short_field}}),
                  std::invalid_argument);
  CHECK(!fs::exists(dir.path / "a.vtp"));

  const fs::path bad = dir.path / "no_such_dir" / "b.vtp";
  std::string message;
  try {
    write_particles_vtp(bad, p);
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  CHECK(message.find(bad.string()) != std::string::npos);

  PvdIndex index(dir.path / "no_such_dir" / "run.pvd");
  CHECK_THROWS_AS(index.add(0.0, "b.vtp"), std::runtime_error);
  CHECK_THROWS_AS(write_cylinder_vtp(dir.path / "c.vtp", 0.1, 0.0, 0.04, 0.5, 0.5, 4),
                  std::invalid_argument);
  CHECK_THROWS_AS(write_annulus_vtp(dir.path / "d.vtp", 0.0, 0.02, HUGE_VAL, 0.0, 1.0, 4),
                  std::invalid_argument);
}

TEST_CASE("the PVD index lists its entries in order after every addition", "[vtk]") {
  TempDir dir;
  const fs::path path = dir.path / "run.pvd";
  PvdIndex index(path);
  const std::vector<double> times = {0.0, 12345 * 1e-5, 0.1 + 0.2, 2.5};
  const std::vector<std::string> files = {"p_0000.vtp", "p_0001.vtp", "walls & \"base\".vtp",
                                          "p_0003.vtp"};
  const std::vector<int> parts = {0, 0, 1, 0};
  for (std::size_t k = 0; k < times.size(); ++k) {
    index.add(times[k], files[k], parts[k]);
    CHECK(!fs::exists(path.string() + ".tmp"));
    const Element root = parse_file(path);
    REQUIRE(root.name == "VTKFile");
    CHECK(root.at("type") == "Collection");
    const auto sets = root.one("Collection").all("DataSet");
    REQUIRE(sets.size() == k + 1);
    for (std::size_t e = 0; e <= k; ++e) {
      CHECK(std::stod(sets[e]->at("timestep")) == times[e]); // 17 digits: exact
      CHECK(std::stoi(sets[e]->at("part")) == parts[e]);
      const std::string want = e == 2 ? "walls &amp; &quot;base&quot;.vtp" : files[e];
      CHECK(sets[e]->at("file") == want);
    }
  }
  CHECK(index.entries().size() == times.size());
}

TEST_CASE("wall sections are quad surfaces on the analytic cylinder and ring", "[vtk]") {
  TempDir dir;
  const double ax = 0.02, ay = -0.01;

  SECTION("cylinder section of a 30 degree wedge") {
    const double R = 0.1, lo = 0.01, hi = 0.05, a0 = 0.0, a1 = pi<double> / 6;
    const int seg = 8;
    write_cylinder_vtp(dir.path / "cyl.vtp", R, lo, hi, a0, a1, seg, ax, ay);
    const Element root = parse_file(dir.path / "cyl.vtp");
    const Element& piece = root.one("PolyData").one("Piece");
    const std::size_t np = count(piece, "NumberOfPoints");
    REQUIRE(np == 2 * (seg + 1));
    REQUIRE(count(piece, "NumberOfPolys") == std::size_t(seg));
    const std::vector<double> x = numbers(piece.one("Points").one("DataArray"));
    REQUIRE(x.size() == 3 * np);
    double amin = 10, amax = -10;
    for (std::size_t k = 0; k < np; ++k) {
      const double dx = x[3 * k] - ax, dy = x[3 * k + 1] - ay;
      CHECK(close(std::hypot(dx, dy), R));
      CHECK((close(x[3 * k + 2], lo) || close(x[3 * k + 2], hi)));
      amin = std::min(amin, std::atan2(dy, dx));
      amax = std::max(amax, std::atan2(dy, dx));
    }
    CHECK(std::abs(amin - a0) < 1e-8);
    CHECK(std::abs(amax - a1) < 1e-8);
    const Cells q = cells(piece.one("Polys"), seg, np);
    REQUIRE(q.connectivity.size() == 4 * std::size_t(seg));
    // Area of the faceted surface: seg planar rectangles of chord 2 R sin(da / 2) and height
    // hi - lo; each quad faces away from the axis.
    double area = 0;
    for (int c = 0; c < seg; ++c) {
      Vec3<double> v[4];
      for (int m = 0; m < 4; ++m) {
        const std::size_t i = std::size_t(q.connectivity[4 * c + m]);
        v[m] = Vec3<double>(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
      }
      const Vec3<double> nrm = 0.5 * (v[2] - v[0]).cross(v[3] - v[1]);
      area += nrm.norm();
      const Vec3<double> mid = 0.25 * (v[0] + v[1] + v[2] + v[3]) - Vec3<double>(ax, ay, 0);
      CHECK(nrm.dot(Vec3<double>(mid[0], mid[1], 0)) > 0);
    }
    const double chord = 2 * R * std::sin((a1 - a0) / (2 * seg));
    CHECK(close(area, seg * chord * (hi - lo)));
  }

  SECTION("ring section of the split bottom") {
    const double h = 0.003, rin = 0.03, rout = 0.1, a0 = pi<double> / 12, a1 = a0 + pi<double> / 6;
    const int seg = 6;
    write_annulus_vtp(dir.path / "ring.vtp", h, rin, rout, a0, a1, seg, ax, ay);
    const Element root = parse_file(dir.path / "ring.vtp");
    const Element& piece = root.one("PolyData").one("Piece");
    const std::size_t np = count(piece, "NumberOfPoints");
    REQUIRE(np == 2 * (seg + 1));
    REQUIRE(count(piece, "NumberOfPolys") == std::size_t(seg));
    const std::vector<double> x = numbers(piece.one("Points").one("DataArray"));
    REQUIRE(x.size() == 3 * np);
    for (std::size_t k = 0; k < np; ++k) {
      const double rho = std::hypot(x[3 * k] - ax, x[3 * k + 1] - ay);
      CHECK((close(rho, rin) || close(rho, rout)));
      CHECK(close(x[3 * k + 2], h));
      const double a = std::atan2(x[3 * k + 1] - ay, x[3 * k] - ax);
      CHECK((a > a0 - 1e-8 && a < a1 + 1e-8));
    }
    const Cells q = cells(piece.one("Polys"), seg, np);
    REQUIRE(q.connectivity.size() == 4 * std::size_t(seg));
    // Faceted ring: seg trapezoids of area (rout^2 - rin^2) sin(da) / 2, all facing +z.
    double area = 0;
    for (int c = 0; c < seg; ++c) {
      Vec3<double> v[4];
      for (int m = 0; m < 4; ++m) {
        const std::size_t i = std::size_t(q.connectivity[4 * c + m]);
        v[m] = Vec3<double>(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
      }
      const Vec3<double> nrm = 0.5 * (v[2] - v[0]).cross(v[3] - v[1]);
      CHECK(nrm[2] > 0);
      CHECK(std::abs(nrm[0]) + std::abs(nrm[1]) < 1e-12);
      area += nrm.norm();
    }
    CHECK(close(area, seg * 0.5 * (rout * rout - rin * rin) * std::sin((a1 - a0) / seg)));
  }
}
