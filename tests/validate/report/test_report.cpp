// The report generator: builds a results directory by hand (results.json with known
// per-frame errors, frames.csv, table3.csv, a worst-frame EXR with known flows), writes the
// report and checks it against that data: the HTML and SVGs are well-formed XML and every file
// they reference exists, the plots carry exactly the refreshes and points of results.json, the
// images hold the closed-form colours, and a real headless Chromium renders the page without a
// console message to a non-blank screenshot.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_files.h"
#include <warpcheck/raytrace/io/exr_io.h>
#include <warpcheck/flow/flow_field.h>
#include <warpcheck/raytrace/io/image_io.h>
#include <warpcheck/raytrace/io/input_error.h>
#include <warpcheck/validate/report/report.h>
#include <warpcheck/validate/report/report_images.h>
#include <warpcheck/validate/report/report_results.h>
#include <warpcheck/validate/report/report_svg.h>

namespace warpcheck {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// 8-bit PNG samples read back as value / 255: half a step of rounding.
constexpr double kPngTol = 0.5 / 255.0;
// Means of a few hundred float-derived errors summed in double: only the last bits differ.
constexpr double kMeanTol = 1e-9;
// Errors built from float flows (gt + offset, both rounded to float): ~1e-7 px.
constexpr double kFloatTol = 1e-6;

// ---- a tiny XML well-formedness checker -------------------------------------------------

struct Element {
  std::string name;
  std::map<std::string, std::string> attrs;
};

struct XmlResult {
  std::string error;  ///< empty when well-formed
  std::vector<Element> elements;
};

bool validEntity(const std::string& s, size_t amp, size_t& end) {
  static const std::regex kEntity("^&(amp|lt|gt|quot|apos|#[0-9]+|#x[0-9A-Fa-f]+);");
  std::smatch m;
  const std::string rest = s.substr(amp, 16);
  if (!std::regex_search(rest, m, kEntity)) return false;
  end = amp + size_t(m.length(0));
  return true;
}

/// Checks XML well-formedness (every element closed and properly nested, quoted attributes,
/// no duplicate attributes, only XML's predefined or numeric entities, one root) and, outside
/// <svg>, that only HTML void elements are self-closed — `<div/>` is valid XML but an HTML
/// parser would leave it open.
XmlResult checkXml(const std::string& s, bool html) {
  static const std::set<std::string> kVoid = {"img", "br", "meta", "hr", "link", "input"};
  XmlResult r;
  std::vector<std::string> stack;
  int roots = 0, svgDepth = 0;
  size_t i = 0;
  auto fail = [&](const std::string& what) {
    r.error = what + " at byte " + std::to_string(i);
    return r;
  };
  while (i < s.size()) {
    if (s[i] == '&') {
      size_t end = 0;
      if (!validEntity(s, i, end)) return fail("bad entity");
      i = end;
      continue;
    }
    if (s[i] == '>') return fail("stray '>' in text");
    if (s[i] != '<') {
      if (stack.empty() && !std::isspace(static_cast<unsigned char>(s[i]))) {
        return fail("text outside the root");
      }
      ++i;
      continue;
    }
    if (s.compare(i, 4, "<!--") == 0) {
      const size_t e = s.find("-->", i);
      if (e == std::string::npos) return fail("unclosed comment");
      i = e + 3;
      continue;
    }
    if (s.compare(i, 2, "<?") == 0) {
      const size_t e = s.find("?>", i);
      if (e == std::string::npos) return fail("unclosed declaration");
      i = e + 2;
      continue;
    }
    if (s.compare(i, 9, "<!DOCTYPE") == 0) {
      const size_t e = s.find('>', i);
      if (e == std::string::npos || !stack.empty()) return fail("bad doctype");
      i = e + 1;
      continue;
    }
    if (s.compare(i, 2, "</") == 0) {
      const size_t e = s.find('>', i);
      if (e == std::string::npos) return fail("unclosed end tag");
      const std::string name = s.substr(i + 2, e - i - 2);
      if (stack.empty() || stack.back() != name) {
        return fail("end tag </" + name + "> does not match <" +
                    (stack.empty() ? std::string("none") : stack.back()) + ">");
      }
      if (name == "svg") --svgDepth;
      stack.pop_back();
      i = e + 1;
      continue;
    }
    // Start tag.
    size_t p = i + 1;
    const size_t nameEnd = s.find_first_of(" \t\n/>", p);
    if (nameEnd == std::string::npos || nameEnd == p) return fail("bad tag name");
    Element el{s.substr(p, nameEnd - p), {}};
    p = nameEnd;
    bool selfClosing = false;
    for (;;) {
      while (p < s.size() && std::isspace(static_cast<unsigned char>(s[p]))) ++p;
      if (p >= s.size()) return fail("unterminated tag");
      if (s[p] == '>') {
        ++p;
        break;
      }
      if (s.compare(p, 2, "/>") == 0) {
        selfClosing = true;
        p += 2;
        break;
      }
      const size_t eq = s.find('=', p);
      if (eq == std::string::npos) return fail("attribute without value");
      const std::string an = s.substr(p, eq - p);
      if (an.empty() || an.find_first_of(" \t\n<>\"'") != std::string::npos) {
        return fail("bad attribute name '" + an + "'");
      }
      const char q = s[eq + 1];
      if (q != '"' && q != '\'') return fail("unquoted attribute " + an);
      const size_t close = s.find(q, eq + 2);
      if (close == std::string::npos) return fail("unterminated attribute " + an);
      const std::string value = s.substr(eq + 2, close - eq - 2);
      if (value.find('<') != std::string::npos) return fail("'<' in attribute " + an);
      for (size_t a = value.find('&'); a != std::string::npos; a = value.find('&', a + 1)) {
        size_t end = 0;
        if (!validEntity(value, a, end)) return fail("bad entity in attribute " + an);
      }
      if (el.attrs.contains(an)) return fail("duplicate attribute " + an);
      el.attrs[an] = value;
      p = close + 1;
    }
    if (stack.empty() && ++roots > 1) return fail("second root element");
    if (html && svgDepth == 0 && selfClosing && !kVoid.contains(el.name)) {
      return fail("<" + el.name + "/> self-closed in HTML");
    }
    if (html && svgDepth == 0 && !selfClosing && kVoid.contains(el.name)) {
      return fail("void element <" + el.name + "> not self-closed");
    }
    if (!selfClosing) {
      stack.push_back(el.name);
      if (el.name == "svg") ++svgDepth;
    }
    r.elements.push_back(std::move(el));
    i = p;
  }
  if (!stack.empty()) return fail("unclosed <" + stack.back() + ">");
  if (roots != 1) return fail("no root element");
  return r;
}

std::vector<const Element*> withClass(const XmlResult& x, const std::string& cls) {
  std::vector<const Element*> out;
  for (const Element& e : x.elements) {
    const auto it = e.attrs.find("class");
    if (it == e.attrs.end()) continue;
    std::istringstream words(it->second);
    for (std::string w; words >> w;) {
      if (w == cls) out.push_back(&e);
    }
  }
  return out;
}

std::string unescape(std::string s) {
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&#39;", "'"}, {"&amp;", "&"}}) {
    for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) {
      s.replace(p, from.size(), to);
    }
  }
  return s;
}

using test::readText;

// ---- the fixture ------------------------------------------------------------------------

constexpr int kW = 16, kH = 12;

struct SeqSpec {
  std::string name;
  bool closed = false;
  int frames = 0;
  std::vector<int> bases;
  bool paper = false;
  bool worstFrame = false;
  int worstIndex = -1;  ///< frame of the worst-frame EXR
};

/// Per-frame error model: within an interval of age d (frames since the base), the total grows
/// parabolically as the paper's Figs. 3–6 do; a refreshed frame has error 0.
double totalAt(int d) { return 0.004 * d * d; }

json perFrame(const SeqSpec& s, std::vector<double>& total) {
  json pf;
  int base = 0;
  total.clear();
  for (int k = 0; k < s.frames; ++k) {
    if (std::find(s.bases.begin(), s.bases.end(), k) != s.bases.end()) base = k;
    const int d = k - base;
    pf["frame"].push_back(k);
    pf["base_frame"].push_back(base);
    pf["refreshed"].push_back(d == 0);
    // Frame 5 of the closed-loop sequence has no value (null = NaN): the line must break.
    const bool missing = s.closed && k == 5;
    total.push_back(missing ? NAN : totalAt(d));
    pf["total_all_mean_px"].push_back(missing ? json() : json(totalAt(d)));
    pf["small_rotation_all_mean_px"].push_back(0.001 * d);
    pf["linearization_all_mean_px"].push_back(0.0035 * d * d);
    pf["total_noc_mean_px"].push_back(0.9 * totalAt(d));
    pf["predicted_sample_total_px"].push_back(k == 0 ? json() : json(1.1 * totalAt(d)));
    pf["predicted_bound_total_px"].push_back(2.0 * totalAt(d));
    pf["psnr_db"].push_back(d == 0 ? json() : json(40.0 - d));
    pf["hole_frac"].push_back(0.01 * d);
    pf["p"].push_back(json::array({0, 0, -0.1 * d, 0, 0, 0}));
    pf["p0"].push_back(json::array({0, 0, -0.6, 0, 0, 0}));
  }
  return pf;
}

json sequenceJson(const SeqSpec& s) {
  json j;
  j["name"] = s.name;
  j["path"] = "../paths/" + s.name + ".json";
  j["refresh"] = {{"policy", s.closed ? "closed" : "open"},
                  {"interval", 12},
                  {"threshold_px", 0.5},
                  {"predictor", "sample"},
                  {"sample_stride_px", 4}};
  j["width"] = kW;
  j["height"] = kH;
  j["fps"] = 25;
  j["frames"] = s.frames;
  j["bases"] = s.bases;
  j["refresh_avg"] = double(s.frames) / double(s.bases.size());
  std::vector<double> total;
  j["per_frame"] = perFrame(s, total);
  double mx = 0;
  for (double v : total)
    if (std::isfinite(v)) mx = std::max(mx, v);
  j["max_mean_px"] = {{"small_rotation", 0.011},
                      {"linearization", 0.4},
                      {"total", mx},
                      {"di_incremental", 0.011},
                      {"lf_incremental", mx}};
  j["gains"] = {{"ops_model", 4.0}, {"measured", 2.5}, {"measured_vs_incremental_di", nullptr}};
  j["timings_s"] = {{"depth_image_warp", 0.1}, {"linearized_flow", 0.04}};
  j["predictor_max_abs_error_px"] = {{"sample", 0.02}, {"bound", 0.3}};
  j["longest_interval_under_threshold"] = {{"frames", 11}, {"capped_by_sequence_length", false}};
  if (s.paper) j["paper"] = {{"refresh", 12}, {"max_mse_px", 0.63}, {"gain", 4.0}};
  return j;
}

/// Worst-frame channels with closed-form content (see the fixture's comments).
struct WorstFrameData {
  std::vector<float> gtU, gtV, lfU, lfV, diU, diV, covered, mask, base, frame, splat;
  WorstFrameData() {
    const size_t n = size_t(kW) * kH;
    for (auto* v : {&gtU, &gtV, &lfU, &lfV, &diU, &diV, &covered, &mask}) v->resize(n);
    for (auto* v : {&base, &frame, &splat}) v->resize(n * 3);
    for (int j = 0; j < kH; ++j) {
      for (int i = 0; i < kW; ++i) {
        const size_t k = size_t(j) * kW + size_t(i);
        gtU[k] = 0.5f * float(i) - 4.0f;
        gtV[k] = 0.25f * float(j) - 1.5f;
        // Error (0.03 i, 0.04 i): |lf − gt| = 0.05 i px.
        lfU[k] = gtU[k] + 0.03f * float(i);
        lfV[k] = gtV[k] + 0.04f * float(i);
        diU[k] = gtU[k];
        diV[k] = gtV[k];
        mask[k] = float(PixelClass::Visible);
        covered[k] = i < 12 ? 1.0f : 0.0f;
        for (int c = 0; c < 3; ++c) {
          const float v = c == 0 ? float(i) / 15 : c == 1 ? float(j) / 11 : 0.5f;
          base[k * 3 + size_t(c)] = v;
          frame[k * 3 + size_t(c)] = v * 0.9f;
          splat[k * 3 + size_t(c)] = covered[k] * v;
        }
      }
    }
    for (int i = 0; i < kW; ++i) mask[size_t(i)] = float(PixelClass::Sky);  // top row: sky
    mask[size_t(11) * kW + 15] = float(PixelClass::Behind);
    mask[size_t(5) * kW + 0] = float(PixelClass::Occluded);
    lfU[size_t(7) * kW + 3] = NAN;  // a missing estimate
  }
  /// Mean of 0.05 i over the `all` set (rows 1..11, without the behind and missing pixels).
  double expectedMean() const {
    double sum = 0;
    int count = 0;
    for (int j = 1; j < kH; ++j)
      for (int i = 0; i < kW; ++i) {
        if ((j == 11 && i == 15) || (j == 7 && i == 3)) continue;
        sum += 0.05 * i;
        ++count;
      }
    return sum / count;
  }
};

/// The contract's attributes are strings; `intAttributes` writes ints instead (also read).
void writeWorstFrame(const std::string& path, const WorstFrameData& d, int frame, int base,
                     bool intAttributes) {
  ExrAttributes attrs;
  if (intAttributes) {
    attrs.ints["frame"] = frame;
    attrs.ints["base_frame"] = base;
  } else {
    attrs.strings["frame"] = std::to_string(frame);
    attrs.strings["base_frame"] = std::to_string(base);
  }
  std::vector<ExrChannelOut> ch;
  const auto add = [&](const char* name, const float* p, size_t stride = 1) {
    ch.push_back({name, ExrSampleType::Float, p, nullptr, stride});
  };
  add("gt.u", d.gtU.data());
  add("gt.v", d.gtV.data());
  add("lf.u", d.lfU.data());
  add("lf.v", d.lfV.data());
  add("di.u", d.diU.data());
  add("di.v", d.diV.data());
  add("covered", d.covered.data());
  add("mask", d.mask.data());
  const char* names[3][3] = {{"base.R", "base.G", "base.B"},
                             {"frame.R", "frame.G", "frame.B"},
                             {"splat.R", "splat.G", "splat.B"}};
  const std::vector<float>* rgb[3] = {&d.base, &d.frame, &d.splat};
  for (int img = 0; img < 3; ++img)
    for (int c = 0; c < 3; ++c) add(names[img][c], rgb[img]->data() + c, 3);
  writeExrChannels(path, kW, kH, attrs, ch);
}

class ReportTest : public test::ScratchDirTest {
 protected:
  ReportTest() : ScratchDirTest("report") {}
  void SetUp() override {
    ScratchDirTest::SetUp();
    seqs_ = {{"Tz", false, 25, {0, 12, 24}, true, true, 11},
             // A name with markup characters: escaped in HTML, sanitised in file names.
             {"Full & <fly>", true, 20, {0, 9, 17}, true, true, 16},
             {"Rx", false, 30, {0, 15}, false, false, -1}};
    json r;
    r["format"] = "warpcheck-results";
    r["version"] = 1;
    r["metadata"] = {{"warpcheck_version", "0.1.0"},
                     {"git_commit", "abc1234"},
                     {"machine", "testhost Linux x86_64"},
                     {"date", "2024-01-02T03:04:05Z"},
                     {"command", "warpcheck paper --out x"},
                     {"wall_seconds", 12.5},
                     {"conventions", "world: right-handed, metres, x east, y north, z up"}};
    r["config"] = {{"name", "paper"}, {"scene", "../hills.json"}, {"occlusion", true}};
    r["timing_method"] = "steady_clock, minimum of 3 runs";
    for (const SeqSpec& s : seqs_) r["sequences"].push_back(sequenceJson(s));
    results_ = r;
    writeResults();
    std::ofstream(dir_ / "frames.csv") << "sequence,frame\nTz,0\n";
    std::ofstream(dir_ / "table3.csv") << "motion,refresh_avg\nTz,8.33\n";
    for (const SeqSpec& s : seqs_) {
      if (!s.worstFrame) continue;
      fs::create_directories(dir_ / "sequences" / s.name);
      writeWorstFrame((dir_ / "sequences" / s.name / "worst_frame.exr").string(), wf_, s.worstIndex,
                      0, s.closed);
    }
  }
  // Kept on failure, or with WARPCHECK_KEEP_TEST_OUTPUT set, to look at the report.
  void TearDown() override {
    if (!std::getenv("WARPCHECK_KEEP_TEST_OUTPUT")) ScratchDirTest::TearDown();
  }
  void writeResults() { std::ofstream(dir_ / "results.json") << results_.dump(1); }
  std::string report(const std::string& rel) const { return (dir_ / "report" / rel).string(); }

  std::vector<SeqSpec> seqs_;
  json results_;
  WorstFrameData wf_;
};

// ---- HTML and references ----------------------------------------------------------------

TEST_F(ReportTest, IndexIsWellFormedAndEveryReferenceExists) {
  writeReport(dir_.string());
  const std::string html = readText(report("index.html"));
  const XmlResult x = checkXml(html, true);
  ASSERT_EQ(x.error, "");
  std::set<std::string> ids;
  for (const Element& e : x.elements)
    if (e.attrs.contains("id")) {
      EXPECT_TRUE(ids.insert(e.attrs.at("id")).second) << "duplicate id";
    }
  int images = 0, links = 0;
  for (const Element& e : x.elements) {
    for (const char* attr : {"src", "href"}) {
      if (!e.attrs.contains(attr)) continue;
      const std::string ref = unescape(e.attrs.at(attr));
      if (ref.starts_with("#")) {
        EXPECT_TRUE(ids.contains(ref.substr(1))) << "dangling anchor " << ref;
        continue;
      }
      EXPECT_EQ(ref.find("://"), std::string::npos) << "network reference " << ref;
      EXPECT_TRUE(fs::is_regular_file(dir_ / "report" / ref)) << "missing file " << ref;
      (e.name == "img" ? images : links)++;
    }
  }
  // Two sequences with worst frames: heatmap, 2 flows, wheel, base, splat, frame, holes each.
  EXPECT_EQ(images, 16);
  EXPECT_GE(links, 3 + 4);  // data files + summary, and one SVG link per sequence
  // Text is escaped, never raw markup.
  EXPECT_NE(html.find("Full &amp; &lt;fly&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<fly>"), std::string::npos);
  // Run metadata is shown.
  for (const char* s : {"0.1.0", "abc1234", "testhost Linux x86_64", "2024-01-02T03:04:05Z",
                        "warpcheck paper --out x", "world: right-handed"}) {
    EXPECT_NE(html.find(s), std::string::npos) << s;
  }
  // The sequence without a worst-frame EXR says so instead of failing.
  EXPECT_NE(html.find("sequences/Rx/worst_frame.exr does not exist"), std::string::npos);
  EXPECT_FALSE(fs::exists(report("images/Rx")));
}

TEST_F(ReportTest, Table3ShowsPaperValuesBesideOurs) {
  writeReport(dir_.string());
  const XmlResult x = checkXml(readText(report("index.html")), true);
  ASSERT_EQ(x.error, "");
  // Paper columns are present (some sequence has paper values) and marked as such.
  EXPECT_GE(withClass(x, "paper").size(), 3u * 3u + 3u);
  const std::string md = readText(report("summary.md"));
  // Tz: refresh avg 25/3, max total = totalAt(11) = 0.484, paper 12 / 0.63 / 4.
  EXPECT_NE(md.find("| [Tz](#seq-Tz) | 8.33 | 12 | 0.484 | 0.63 | 0.011 | 0.400 | 4.00 | 2.50 | "
                    "n/a | 4 | 11 |"),
            std::string::npos)
      << md;
  // Rx has no paper values: empty paper cells, not zeros.
  EXPECT_NE(md.find("| [Rx](#seq-Rx) | 15.00 |  |"), std::string::npos) << md;
  // Every Markdown link target exists.
  const std::regex link(R"(\]\(([^)#][^)]*)\))");
  int count = 0;
  for (auto it = std::sregex_iterator(md.begin(), md.end(), link); it != std::sregex_iterator();
       ++it, ++count) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "report" / (*it)[1].str())) << (*it)[1].str();
  }
  EXPECT_GE(count, 3 + 2 + 2 * 7 + 3);
  // Data copies are byte-identical.
  for (const char* f : {"results.json", "frames.csv", "table3.csv"}) {
    EXPECT_EQ(readText(report(std::string("data/") + f)), readText((dir_ / f).string())) << f;
  }
}

// ---- plots against the data -------------------------------------------------------------

TEST_F(ReportTest, SequencePlotsCarryTheRefreshesAndPointsOfTheResults) {
  writeReport(dir_.string());
  const std::vector<std::string> ids = {"Tz", "Full____fly_", "Rx"};
  size_t allMarkers = 0;
  for (size_t s = 0; s < seqs_.size(); ++s) {
    SCOPED_TRACE(seqs_[s].name);
    const XmlResult x = checkXml(readText(report("plots/" + ids[s] + "_error.svg")), false);
    ASSERT_EQ(x.error, "");
    // One star per refresh, at the refreshed frames: results.json's "bases".
    const auto markers = withClass(x, "refresh-marker");
    std::vector<int> frames;
    for (const Element* e : markers) frames.push_back(std::stoi(e->attrs.at("data-frame")));
    EXPECT_EQ(frames, seqs_[s].bases);
    int refreshed = 0;
    for (const auto& v : results_["sequences"][s]["per_frame"]["refreshed"])
      refreshed += v.get<bool>();
    EXPECT_EQ(markers.size(), size_t(refreshed));
    allMarkers += markers.size();
    // The total line has every finite frame (closed loop: frame 5 is null and breaks it).
    std::map<std::string, int> points, pieces;
    for (const Element* e : withClass(x, "series")) {
      const std::string key = e->attrs.at("data-series");
      points[key] = std::stoi(e->attrs.at("data-points"));
      ++pieces[key];
      // Each polyline's point list matches data-points summed over its pieces below.
    }
    const int frameCount = seqs_[s].frames;
    EXPECT_EQ(points["total"], seqs_[s].closed ? frameCount - 1 : frameCount);
    EXPECT_EQ(pieces["total"], seqs_[s].closed ? 2 : 1);
    EXPECT_EQ(points["small_rotation"], frameCount);
    EXPECT_EQ(points["linearization"], frameCount);
    // Predicted beside measured for closed loop only, and its threshold line.
    EXPECT_EQ(points.contains("predicted_sample"), seqs_[s].closed);
    const auto refs = withClass(x, "reference");
    ASSERT_EQ(refs.size(), seqs_[s].closed ? 1u : 0u);
    if (seqs_[s].closed) {
      EXPECT_EQ(refs[0]->attrs.at("data-value"), "0.5");
    }
    // Axis labels with units and a legend.
    EXPECT_EQ(withClass(x, "x-label").size(), 1u);
    EXPECT_EQ(withClass(x, "y-label").size(), 1u);
    EXPECT_EQ(withClass(x, "legend").size(), 1u);
  }
  // index.html inlines the same plots: the same number of stars.
  const XmlResult index = checkXml(readText(report("index.html")), true);
  EXPECT_EQ(withClass(index, "refresh-marker").size(), allMarkers);
}

TEST_F(ReportTest, PerDofChartsShowMaxErrorsAndGains) {
  writeReport(dir_.string());
  const XmlResult err = checkXml(readText(report("plots/dof_error.svg")), false);
  const XmlResult gain = checkXml(readText(report("plots/dof_gain.svg")), false);
  ASSERT_EQ(err.error, "");
  ASSERT_EQ(gain.error, "");
  std::map<std::pair<std::string, std::string>, double> bars;
  for (const Element* e : withClass(err, "bar")) {
    bars[{e->attrs.at("data-series"), unescape(e->attrs.at("data-category"))}] =
        std::stod(e->attrs.at("data-value"));
  }
  for (size_t s = 0; s < seqs_.size(); ++s) {
    const json& j = results_["sequences"][s];
    const auto bar = [&](const char* series) {
      return bars[std::make_pair(series, seqs_[s].name)];
    };
    EXPECT_DOUBLE_EQ(bar("total"), j["max_mean_px"]["total"].get<double>());
    EXPECT_DOUBLE_EQ(bar("linearization"), 0.4);
  }
  const double paperTz = bars[std::make_pair(std::string("paper"), std::string("Tz"))];
  EXPECT_DOUBLE_EQ(paperTz, 0.63);
  EXPECT_FALSE(bars.contains(std::make_pair(std::string("paper"), std::string("Rx"))));
  // Missing values are labelled n/a, never drawn as zero: Rx's paper error and gain, and
  // every measured_vs_incremental_di gain (null in the fixture).
  EXPECT_EQ(withClass(err, "bar-missing").size(), 1u);
  EXPECT_EQ(withClass(gain, "bar-missing").size(), 1u + 3u);
}

// ---- images -----------------------------------------------------------------------------

TEST(ReportColours, ClosedFormMiddleburyAndViridis) {
  using report::middleburyColour;
  const auto eq = [](report::Rgb8 c, int r, int g, int b) {
    return c.r == r && c.g == g && c.b == b;
  };
  EXPECT_TRUE(eq(middleburyColour(0, 0, 1), 255, 255, 255));  // no motion: white
  EXPECT_TRUE(eq(middleburyColour(1, 0, 1), 255, 0, 0));      // right: wheel colour 0, red
  // Left: a = 0, wheel position 27 = cyan→blue segment step 2: G = 255 − floor(255·2/11).
  EXPECT_TRUE(eq(middleburyColour(-1, 0, 1), 0, 255 - 46, 255));
  // Down: position 13.5, halfway between red→yellow steps 13 and 14: G = (221 + 238) / 2.
  EXPECT_TRUE(eq(middleburyColour(0, 1, 1), 255, 229, 0));
  EXPECT_TRUE(eq(middleburyColour(2, 0, 1), 191, 0, 0));        // beyond the rim: 75 %
  EXPECT_TRUE(eq(middleburyColour(0.5, 0, 1), 255, 127, 127));  // half saturation
  EXPECT_TRUE(eq(middleburyColour(10, 0, 20), 255, 127, 127));  // normalised by maxRadius
  EXPECT_TRUE(eq(middleburyColour(NAN, 0, 1), 0, 0, 0));        // unknown: black
  EXPECT_EQ(report::hexColour(report::viridis(0)), "#440154");
  EXPECT_EQ(report::hexColour(report::viridis(0.5)), "#21908C");
  EXPECT_EQ(report::hexColour(report::viridis(1)), "#FDE725");
  EXPECT_EQ(report::hexColour(report::viridis(7)), "#FDE725");  // clamped
}

TEST_F(ReportTest, HeatmapFlowAndHoleImagesHoldTheWorstFrame) {
  writeReport(dir_.string());
  const report::WorstFrame w =
      report::readWorstFrame((dir_ / "sequences" / "Tz" / "worst_frame.exr").string());
  EXPECT_EQ(w.frame, "11");
  const report::ErrorImageStats st = report::errorStats(w);
  EXPECT_EQ(st.pixels, size_t(11 * kW - 2));
  EXPECT_NEAR(st.meanPx, wf_.expectedMean(), kFloatTol);
  EXPECT_NEAR(st.maxPx, 0.75, kFloatTol);
  EXPECT_NEAR(st.p99Px, 0.75, kFloatTol);  // rank ceil(0.99·174) = 173: an i = 15 pixel
  EXPECT_DOUBLE_EQ(st.scaleMaxPx, 1.0);    // 0.75 rounded up to a nice value
  EXPECT_FALSE(st.clipped);

  const ImageFloat heat = readImageFloat(report("images/Tz/error.png"));
  ASSERT_EQ(heat.width, kW);
  ASSERT_EQ(heat.height, kH);
  const auto px = [](const ImageFloat& im, int i, int j, int c) {
    return im.pixels[(size_t(j) * size_t(im.width) + size_t(i)) * size_t(im.channels) + size_t(c)];
  };
  const auto expectRgb = [&](const ImageFloat& im, int i, int j, report::Rgb8 c) {
    EXPECT_NEAR(px(im, i, j, 0), c.r / 255.0, kPngTol) << i << "," << j;
    EXPECT_NEAR(px(im, i, j, 1), c.g / 255.0, kPngTol) << i << "," << j;
    EXPECT_NEAR(px(im, i, j, 2), c.b / 255.0, kPngTol) << i << "," << j;
  };
  expectRgb(heat, 10, 4, report::viridis(0.5));  // 0.05 · 10 = 0.5 px of a 1 px scale
  expectRgb(heat, 0, 4, report::viridis(0));     // no error
  expectRgb(heat, 5, 0, {0x80, 0x80, 0x80});     // sky: outside the all set
  expectRgb(heat, 15, 11, {0x80, 0x80, 0x80});   // behind the camera
  expectRgb(heat, 3, 7, {0, 0, 0});              // missing estimate
  expectRgb(heat, 0, 5, report::viridis(0));     // occluded pixels are in the all set

  // Flow images share one normalisation: the largest |flow| of gt and lf (not behind).
  double radius = 0;
  for (size_t k = 0; k < wf_.gtU.size(); ++k) {
    if (wf_.mask[k] == float(PixelClass::Behind)) continue;
    radius = std::max(radius, std::hypot(double(wf_.gtU[k]), double(wf_.gtV[k])));
    if (std::isfinite(wf_.lfU[k])) {
      radius = std::max(radius, std::hypot(double(wf_.lfU[k]), double(wf_.lfV[k])));
    }
  }
  EXPECT_NEAR(report::flowMaxRadius(w), radius, kMeanTol);
  const ImageFloat gt = readImageFloat(report("images/Tz/flow_gt.png"));
  const ImageFloat lf = readImageFloat(report("images/Tz/flow_lf.png"));
  for (const auto& [i, j] : std::vector<std::pair<int, int>>{{0, 0}, {8, 6}, {15, 3}, {2, 11}}) {
    const size_t k = size_t(j) * kW + size_t(i);
    expectRgb(gt, i, j, report::middleburyColour(wf_.gtU[k], wf_.gtV[k], radius));
    expectRgb(lf, i, j, report::middleburyColour(wf_.lfU[k], wf_.lfV[k], radius));
  }
  expectRgb(lf, 3, 7, {0, 0, 0});  // unknown flow

  const ImageFloat holes = readImageFloat(report("images/Tz/holes.png"));
  double holeShare = 0;
  for (float v : holes.pixels) holeShare += v > 0.5f;
  EXPECT_DOUBLE_EQ(holeShare / double(kW * kH), 0.25);  // columns 12..15 uncovered
  const ImageFloat base = readImageFloat(report("images/Tz/base.png"));
  EXPECT_NEAR(px(base, 15, 0, 0), 1.0, kPngTol);  // linear 1 → sRGB 255
  EXPECT_NEAR(px(base, 0, 0, 0), 0.0, kPngTol);
  EXPECT_NEAR(px(base, 0, 0, 2), linearToSrgb8(0.5f) / 255.0, kPngTol);

  // The caption states our mean next to the results' value for the frame.
  const std::string html = readText(report("index.html"));
  EXPECT_NE(html.find(fmt::format("mean {:.3f} px", wf_.expectedMean())), std::string::npos);
  EXPECT_NE(html.find("25.00 % of the frame"), std::string::npos);
  EXPECT_NE(html.find("Worst frame: frame 11 (base frame 0)"), std::string::npos);
  EXPECT_NE(html.find("Worst frame: frame 16 (base frame 0)"), std::string::npos);  // int attrs
}

TEST_F(ReportTest, ReportIsDeterministic) {
  writeReport(dir_.string());
  std::map<std::string, std::string> first;
  for (const auto& e : fs::recursive_directory_iterator(dir_ / "report")) {
    if (e.is_regular_file()) first[e.path().string()] = readText(e.path().string());
  }
  writeReport(dir_.string());
  size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir_ / "report")) {
    if (!e.is_regular_file()) continue;
    ++files;
    EXPECT_EQ(readText(e.path().string()), first[e.path().string()]) << e.path();
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos);  // no temporaries
  }
  EXPECT_EQ(files, first.size());
}

// ---- bad input --------------------------------------------------------------------------

template <class Fn>
std::string inputErrorOf(Fn fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no InputError";
}

TEST_F(ReportTest, BadResultsAreInputErrorsNamingThePath) {
  fs::remove(dir_ / "results.json");
  EXPECT_NE(inputErrorOf([&] { writeReport(dir_.string()); }).find("results.json"),
            std::string::npos);
  results_["format"] = "something-else";
  writeResults();
  EXPECT_NE(inputErrorOf([&] { writeReport(dir_.string()); }).find("/format"), std::string::npos);
  results_["format"] = "warpcheck-results";
  results_["sequences"][1]["per_frame"]["total_all_mean_px"].erase(0);
  writeResults();
  const std::string e = inputErrorOf([&] { writeReport(dir_.string()); });
  EXPECT_NE(e.find("/sequences/1/per_frame/total_all_mean_px"), std::string::npos) << e;
  EXPECT_NE(e.find("19 entries"), std::string::npos) << e;
  results_["sequences"][1]["per_frame"]["total_all_mean_px"].push_back("0.3");
  writeResults();
  EXPECT_NE(inputErrorOf([&] { writeReport(dir_.string()); }).find("expected a number"),
            std::string::npos);
  EXPECT_NE(inputErrorOf([&] { writeReport((dir_ / "nope").string()); }).find("not a directory"),
            std::string::npos);
}

TEST_F(ReportTest, WorstFrameOfTheWrongSizeIsAnInputError) {
  results_["sequences"][0]["width"] = kW * 2;
  writeResults();
  const std::string e = inputErrorOf([&] { writeReport(dir_.string()); });
  EXPECT_NE(e.find("worst_frame.exr"), std::string::npos) << e;
  EXPECT_NE(e.find("differs"), std::string::npos) << e;
}

// ---- a real browser ---------------------------------------------------------------------

TEST_F(ReportTest, ChromiumRendersThePageWithoutConsoleErrors) {
  writeReport(dir_.string());
  const std::string shot = (dir_ / "screenshot.png").string();
  const std::string cmd = fmt::format("sh '{}/tests/validate/report/chromium_check.sh' '{}' '{}'",
                                      WARPCHECK_SOURCE_DIR, report("index.html"), shot);
  const int status = std::system(cmd.c_str());
  // Exit 3 = no chromium: a failure, not a skip (CI installs it, .ci/setup.sh).
  ASSERT_TRUE(WIFEXITED(status)) << cmd;
  ASSERT_EQ(WEXITSTATUS(status), 0) << cmd << (WEXITSTATUS(status) == 3 ? " (no chromium)" : "");
  const ImageFloat im = readImageFloat(shot);
  EXPECT_EQ(im.width, 1200);
  EXPECT_EQ(im.height, 1600);
  // Not blank: the page has text, tables and plots, so samples vary widely.
  const auto [lo, hi] = std::minmax_element(im.pixels.begin(), im.pixels.end());
  EXPECT_GT(*hi - *lo, 0.5f);
  size_t nonWhite = 0;
  for (size_t k = 0; k + 2 < im.pixels.size(); k += size_t(im.channels)) {
    nonWhite += im.pixels[k] < 0.9f || im.pixels[k + 1] < 0.9f || im.pixels[k + 2] < 0.9f;
  }
  EXPECT_GT(nonWhite, size_t(im.width) * size_t(im.height) / 100);
}

}  // namespace
}  // namespace warpcheck
