#include <algorithm>

#include "faces/tables.hpp"
#include "keystone/cascade.hpp"

namespace keystone {

Image<std::uint32_t> tilted_integral(ImageView<const Gray8> image) {
  Image<std::uint32_t> table(image.width() + 1, image.height() + 1);
  std::vector<std::uint32_t> work;
  faces::integral_rows(image, true, work, [&](int y, const std::uint32_t*, const std::uint32_t*, const std::uint32_t* tilted) {
    std::copy(tilted, tilted + table.width(), table.row(y));
  });
  return table;
}

}  // namespace keystone
