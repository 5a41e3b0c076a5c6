// The seam between the camera frame source's pairing logic and the devices it
// reads: sources.cpp opens OpenCV captures through it, the tests fake devices.
// Internal to keystone_camera and its tests.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "keystone/camera.hpp"

namespace keystone {

// One capture device, a camera or a video. Taking a frame is split in two, as in
// OpenCV's videoio, so that every view of a pair is taken before any is decoded.
class CaptureDevice {
 public:
  virtual ~CaptureDevice() = default;
  // Takes the next frame without decoding it; false when none came.
  virtual bool grab() = 0;
  // When the last grabbed frame was taken, in seconds on a clock shared by the
  // devices of one source.
  virtual double grab_time_s() const = 0;
  // The last grabbed frame, decoded; false when it cannot be.
  virtual bool retrieve(Photo& view) = 0;
};

// Opens the device at a path; an InputError when it cannot.
using OpenCaptureDevice = std::function<std::unique_ptr<CaptureDevice>(const std::string& path)>;

// The cameras at `paths` (one side-by-side camera, or a left and a right one),
// opened with `open_device`: what open_frame_source gives for /dev/video paths, with
// V4L2 devices. A pair whose grabs are more than options.max_pair_skew_s apart, or
// that cannot be grabbed or retrieved, is dropped; the source ends when a path
// disappears or no frame comes for options.camera_timeout_s.
std::unique_ptr<FrameSource> camera_source(const std::vector<std::string>& paths, const FrameSourceOptions& options,
                                           const OpenCaptureDevice& open_device);

}  // namespace keystone
