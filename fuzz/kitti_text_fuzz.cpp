// KITTI raw drive text (eval-odometry, and run's timestamps): an OXTS record when the
// first byte is even, a timestamps.txt when it is odd; the rest is the file.
#include <cmath>

#include "fuzz_support.hpp"
#include "keystone/odometry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view text = keystone::fuzz::as_text(data + 1, size - 1);
  return keystone::fuzz::parse_or_refuse([&] {
    if (data[0] % 2 == 0) {
      const keystone::OxtsRecord r = keystone::parse_oxts_record(text, "fuzz");
      keystone::fuzz::check(std::abs(r.lat) < 90 && std::abs(r.lon) <= 180);
    } else {
      const std::vector<double> times = keystone::parse_kitti_timestamps(text, "fuzz");
      keystone::fuzz::check(!times.empty());
      for (std::size_t i = 1; i < times.size(); ++i) keystone::fuzz::check(times[i] >= times[i - 1]);
    }
  });
}
