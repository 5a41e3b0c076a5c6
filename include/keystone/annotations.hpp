// Face annotations: the images of a data set and the boxes drawn on them.
//
// Two formats are read, both recognised by their content:
//   dlib imglab XML   <dataset><images><image file='a.jpg'><box top='' left='' width='' height=''/>...
//                     (a box with ignore='1' is kept in `ignored`: neither found nor missed)
//   MIT+CMU box list  one image a line: `path n x y w h x y w h ...` (n boxes; blank lines
//                     and lines starting with # are skipped)
// Image paths are resolved against a root folder (by default the annotation file's
// own folder). Every problem is an InputError of one line naming the file and line.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "keystone/image.hpp"

namespace keystone {

struct AnnotatedImage {
  std::filesystem::path path;  // resolved against the root
  std::vector<Rect> boxes;
  std::vector<Rect> ignored;   // boxes to neither require nor penalise
};

// Parses annotation text; name prefixes error messages, root resolves relative paths.
std::vector<AnnotatedImage> parse_face_annotations(std::string_view text, const std::string& name,
                                                   const std::filesystem::path& root);
// Reads a file; an empty root means the file's own folder.
std::vector<AnnotatedImage> read_face_annotations(const std::filesystem::path& file,
                                                  const std::filesystem::path& root = {});

}  // namespace keystone
