// Where stereo frames come from, and their rectification: the front end of the
// live loop (`keystone run`). Video decoding, camera capture and the calibration
// maths are OpenCV's (videoio, calib3d); this part of Keystone (library
// keystone_camera) is the only one that links it.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "keystone/image.hpp"
#include "keystone/rig.hpp"

namespace keystone {

// ---- Rectification -----------------------------------------------------------------

// The threads OpenCV's own loops here (remapping, colour conversion) may use, for the
// whole process. The live loop passes its thread count, so that one means one core.
void set_camera_threads(int threads);

// Turns raw pairs of one size into rectified ones: the maps are built once (OpenCV
// initUndistortRectifyMap, from the file's rectification or from stereoRectify with
// zero disparity at infinity and only valid pixels kept) and applied to every frame
// (bilinear remap). A calibration of rectified images needs no maps: remaps() is
// then false and the frames are used as they come.
class StereoRectifier {
 public:
  // A calibration made for another size of the same aspect ratio is scaled to
  // width x height; a different aspect ratio is an InputError naming `name`.
  StereoRectifier(const CameraCalibration& calibration, int width, int height, const std::string& name);
  ~StereoRectifier();
  StereoRectifier(StereoRectifier&&) noexcept;
  StereoRectifier& operator=(StereoRectifier&&) noexcept;

  // Whether frames are remapped (a raw rig) or used as they are (rectified already).
  bool remaps() const;
  // The rectified pair's calibration: what turns a disparity into a depth.
  const StereoCalibration& rectified() const { return rectified_; }

  // The rectified views of a raw pair of the size given at construction (when
  // remaps()), in the pair's kind; the targets' buffers are reused when they fit.
  // Const: one rectifier serves several threads.
  void rectify(const Photo& left, const Photo& right, Photo& rectified_left, Photo& rectified_right) const;

 private:
  struct Maps;
  std::unique_ptr<Maps> maps_;
  StereoCalibration rectified_;
  int width_ = 0, height_ = 0;
};

// ---- Frame sources -----------------------------------------------------------------

// One pair as it was captured: both views of one size and one kind (gray cameras
// give gray views, colour cameras and videos RGB).
struct StereoFrame {
  Photo left, right;
  // Seconds: the capture time for cameras, the recorded time for sequences and
  // videos (file timestamps, or frame number / frame rate), 0-based.
  double time_s = 0;
  std::int64_t index = 0;  // 0, 1, 2, ... in delivery order
  std::string name;        // what the frame was made from (file names, "camera"), for reports
};

struct FrameSourceOptions {
  // Sequences, image pairs and videos start again from their first frame when they
  // end, forever (a soak test); cameras ignore it.
  bool loop = false;
  // Cameras: the requested capture size and rate (the device may choose another),
  // the largest time between the two views of one pair, and how long no frame may
  // arrive before the camera counts as gone.
  int camera_width = 640, camera_height = 480;
  double camera_fps = 30;
  double max_pair_skew_s = 0.010;
  double camera_timeout_s = 2.0;
};

// A source of stereo frames. next() blocks until a frame is ready and returns
// nothing at the end (the last file, the end of a video, a camera unplugged or
// silent for camera_timeout_s); why it ended is in end_reason().
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual std::optional<StereoFrame> next() = 0;
  // e.g. "KITTI raw sequence /data/drive (70 frames)".
  virtual std::string description() const = 0;
  // Frames the source could not deliver: unreadable captures, pairs too far apart in time.
  virtual std::int64_t dropped() const { return 0; }
  virtual std::string end_reason() const { return "end of input"; }
};

// The source a command line names, recognised by what the paths hold:
//   LEFT_IMAGE RIGHT_IMAGE        one stereo pair
//   IMAGE                         one side-by-side image (left half, right half)
//   FOLDER                        a KITTI raw drive (image_00/data, image_01/data,
//                                 image_00/timestamps.txt) or an EuRoC sequence
//                                 (mav0/cam0/data, mav0/cam1/data, named by time in ns)
//   LEFT_FOLDER RIGHT_FOLDER      two image sequences paired in name order
//   LEFT_VIDEO RIGHT_VIDEO        two videos, frame by frame
//   VIDEO                         one side-by-side video
//   /dev/videoL /dev/videoR       two V4L2 cameras, paired by capture time
//   /dev/videoN                   one side-by-side stereo camera
// Anything else (missing files, an unreadable video, an absent device, views of
// different sizes) is an InputError.
std::unique_ptr<FrameSource> open_frame_source(const std::vector<std::string>& paths,
                                               const FrameSourceOptions& options = {});

// ---- Video output ------------------------------------------------------------------

// Frames written as a Motion-JPEG AVI (OpenCV videoio) at a fixed rate. The video
// grows as `<name>.part.avi` beside the target and takes the target's name on
// close(), so an interrupted run never replaces an earlier video with a broken one.
class VideoSink {
 public:
  VideoSink(const std::filesystem::path& path, int width, int height, double fps);
  ~VideoSink();  // closes, as close() does, without throwing
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;

  // Frames of the size given at construction.
  void write(ImageView<const Rgb8> frame);
  void close();

 private:
  struct Writer;
  std::unique_ptr<Writer> writer_;
  std::filesystem::path path_, partial_;
  int width_, height_;
};

}  // namespace keystone
