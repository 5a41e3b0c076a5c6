// Readers for the dlib imglab XML and the MIT+CMU box list.
#include <tinyxml2.h>

#include <charconv>
#include <string>

#include "core/text_lines.hpp"
#include "keystone/annotations.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"

namespace keystone {

namespace {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

fs::path resolve(const fs::path& root, const std::string& file) {
  const fs::path p(file);
  return p.is_absolute() ? p : root / p;
}

// No image side exceeds 2^20 (io's limit), so neither does a box on one; the bound
// also keeps sums such as 2 * x + width, which the evaluation computes, inside int.
constexpr int kMaxCoordinate = 1 << 20;

bool valid_box(const Rect& r) {
  const auto within = [](int v, int low) { return v >= low && v <= kMaxCoordinate; };
  return within(r.width, 1) && within(r.height, 1) && within(r.x, -kMaxCoordinate) && within(r.y, -kMaxCoordinate);
}

std::vector<AnnotatedImage> parse_dlib_xml(std::string_view text, const std::string& name, const fs::path& root) {
  const auto fail = [&](int line, const std::string& what) -> void {
    throw InputError(name + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
  };
  tinyxml2::XMLDocument doc;
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    fail(doc.ErrorLineNum(), std::string("malformed XML (") + doc.ErrorName() + ")");
  const XMLElement* dataset = doc.FirstChildElement("dataset");
  if (dataset == nullptr) fail(0, "not a dlib imglab file (no <dataset>)");
  const XMLElement* images = dataset->FirstChildElement("images");
  if (images == nullptr) fail(0, "<dataset> has no <images>");
  std::vector<AnnotatedImage> out;
  for (const XMLElement* image = images->FirstChildElement("image"); image != nullptr;
       image = image->NextSiblingElement("image")) {
    const char* file = image->Attribute("file");
    if (file == nullptr || *file == '\0') fail(image->GetLineNum(), "<image> has no file attribute");
    AnnotatedImage entry{resolve(root, file), {}, {}};
    for (const XMLElement* box = image->FirstChildElement("box"); box != nullptr; box = box->NextSiblingElement("box")) {
      Rect r;
      const bool complete = box->QueryIntAttribute("left", &r.x) == tinyxml2::XML_SUCCESS &&
                            box->QueryIntAttribute("top", &r.y) == tinyxml2::XML_SUCCESS &&
                            box->QueryIntAttribute("width", &r.width) == tinyxml2::XML_SUCCESS &&
                            box->QueryIntAttribute("height", &r.height) == tinyxml2::XML_SUCCESS;
      if (!complete) fail(box->GetLineNum(), "<box> needs integer top, left, width and height attributes");
      if (!valid_box(r)) fail(box->GetLineNum(), "<box> has a width or height below 1, or a value beyond 2^20");
      (box->BoolAttribute("ignore", false) ? entry.ignored : entry.boxes).push_back(r);
    }
    out.push_back(std::move(entry));
  }
  return out;
}

std::vector<AnnotatedImage> parse_box_list(std::string_view text, const std::string& name, const fs::path& root) {
  std::vector<AnnotatedImage> out;
  for_each_line(text, [&](std::string_view line, int line_number) {
    const auto fail = [&](const std::string& what) -> void {
      throw InputError(name + ":" + std::to_string(line_number) + ": " + what);
    };
    std::vector<std::string_view> tokens;
    for (std::size_t i = 0; i < line.size();) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      if (j > i) tokens.emplace_back(line.substr(i, j - i));
      i = j;
    }
    if (tokens.empty() || tokens[0].starts_with('#')) return;
    const auto integer = [&](std::size_t k, const char* what) {
      int value = 0;
      const std::string_view t = tokens[k];
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
      if (ec != std::errc() || ptr != t.data() + t.size())
        fail(std::string(what) + ": expected an integer, found \"" + std::string(t) + "\"");
      return value;
    };
    if (tokens.size() < 2) fail("expected `path n x y w h ...`");
    const int count = integer(1, "box count");
    if (count < 0 || tokens.size() != 2 + 4 * static_cast<std::size_t>(count))
      fail("the line announces " + std::to_string(count) + " boxes but holds " + std::to_string(tokens.size() - 2) +
           " numbers after the count (4 per box expected)");
    AnnotatedImage entry{resolve(root, std::string(tokens[0])), {}, {}};
    for (int b = 0; b < count; ++b) {
      const std::size_t k = 2 + 4 * static_cast<std::size_t>(b);
      const Rect r{integer(k, "box x"), integer(k + 1, "box y"), integer(k + 2, "box width"),
                   integer(k + 3, "box height")};
      if (!valid_box(r)) fail("box " + std::to_string(b + 1) + " has a width or height below 1, or a value beyond 2^20");
      entry.boxes.push_back(r);
    }
    out.push_back(std::move(entry));
  });
  return out;
}

}  // namespace

std::vector<AnnotatedImage> parse_face_annotations(std::string_view text, const std::string& name,
                                                   const fs::path& root) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  std::vector<AnnotatedImage> images = first != std::string_view::npos && text[first] == '<'
                                           ? parse_dlib_xml(text, name, root)
                                           : parse_box_list(text, name, root);
  require(!images.empty(), name + ": no annotated images");
  return images;
}

std::vector<AnnotatedImage> read_face_annotations(const fs::path& file, const fs::path& root) {
  const std::vector<std::uint8_t> bytes = read_file(file);
  const fs::path base = !root.empty() ? root : file.has_parent_path() ? file.parent_path() : fs::path(".");
  return parse_face_annotations(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                                file.string(), base);
}

}  // namespace keystone
