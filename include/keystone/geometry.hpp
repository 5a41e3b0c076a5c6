// Plane geometry shared by the stages: points in image coordinates.
#pragma once

namespace keystone {

// Image coordinates: pixel centres at integer (x, y), x to the right, y down.
struct Point2 {
  double x = 0, y = 0;
  friend bool operator==(const Point2&, const Point2&) = default;
};

}  // namespace keystone
