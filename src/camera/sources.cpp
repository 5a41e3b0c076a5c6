// The frame sources: image files and sequences read with Keystone's codecs, videos
// and V4L2 cameras through OpenCV's videoio.
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <thread>

#include "camera/capture.hpp"
#include "camera/opencv_views.hpp"
#include "keystone/camera.hpp"
#include "keystone/error.hpp"
#include "keystone/io.hpp"
#include "keystone/odometry.hpp"

namespace keystone {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The two halves of a side-by-side view: left half, right half.
std::pair<Photo, Photo> split_side_by_side(const Photo& both, const std::string& name) {
  require(both.width() % 2 == 0 && both.width() >= 2,
          name + ": a side-by-side view needs an even width, this one is " + std::to_string(both.width()) + " px");
  const int half = both.width() / 2;
  return std::visit(
      [&](const auto& image) -> std::pair<Photo, Photo> {
        using Half = std::decay_t<decltype(image)>;
        return {Photo(Half(image.view().sub({0, 0, half, image.height()}))),
                Photo(Half(image.view().sub({half, 0, half, image.height()})))};
      },
      both.pixels());
}

// Pairs whose views differ in size, or differ from the first pair's, cannot be
// processed together with the others.
std::string size_problem(const StereoFrame& frame, int width, int height) {
  if (frame.left.width() != frame.right.width() || frame.left.height() != frame.right.height())
    return "the left view is " + size_text(frame.left.width(), frame.left.height()) + ", the right " +
           size_text(frame.right.width(), frame.right.height());
  if (width != 0 && (frame.left.width() != width || frame.left.height() != height))
    return "the views are " + size_text(frame.left.width(), frame.left.height()) + ", the first frame's " +
           size_text(width, height);
  return {};
}

// ---- Files -------------------------------------------------------------------------

struct FilePair {
  fs::path left, right;  // right empty: left is a side-by-side image
  double time_s = 0;
};

// Frames read from image files. A file that cannot be read, or whose size does not
// fit, is a dropped frame: a long recording keeps going past one bad file.
class FileSource final : public FrameSource {
 public:
  FileSource(std::vector<FilePair> pairs, std::string description, bool loop)
      : pairs_(std::move(pairs)), description_(std::move(description)), loop_(loop) {
    // The time from the end of one pass to the start of the next: one frame period
    // (30 Hz when a single frame gives none).
    if (pairs_.size() >= 2) period_s_ = (pairs_.back().time_s - pairs_.front().time_s) / double(pairs_.size() - 1);
  }

  std::optional<StereoFrame> next() override {
    while (true) {
      if (position_ == pairs_.size()) {
        if (!loop_ || delivered_in_pass_ == 0) return std::nullopt;
        position_ = 0;
        delivered_in_pass_ = 0;
        pass_offset_s_ += pairs_.back().time_s - pairs_.front().time_s + period_s_;
      }
      const FilePair& pair = pairs_[position_++];
      try {
        StereoFrame frame = read(pair);
        const std::string problem = size_problem(frame, width_, height_);
        require(problem.empty(), frame.name + ": " + problem);
        width_ = frame.left.width();
        height_ = frame.left.height();
        frame.index = index_++;
        ++delivered_in_pass_;
        return frame;
      } catch (const InputError& e) {
        ++dropped_;
        end_reason_ = e.what();
      }
    }
  }

  std::string description() const override { return description_; }
  std::int64_t dropped() const override { return dropped_; }
  // The last file's problem when no frame at all could be read.
  std::string end_reason() const override { return index_ == 0 && dropped_ > 0 ? end_reason_ : "end of input"; }

 private:
  StereoFrame read(const FilePair& pair) const {
    StereoFrame frame;
    frame.time_s = pair.time_s + pass_offset_s_;
    if (pair.right.empty()) {
      frame.name = pair.left.string();
      std::tie(frame.left, frame.right) = split_side_by_side(read_photo(pair.left), frame.name);
    } else {
      frame.name = pair.left.string() + " " + pair.right.string();
      frame.left = read_photo(pair.left);
      frame.right = read_photo(pair.right);
      match_kinds(frame.left, frame.right);
    }
    return frame;
  }

  std::vector<FilePair> pairs_;
  std::string description_;
  bool loop_;
  std::size_t position_ = 0;
  std::int64_t delivered_in_pass_ = 0, index_ = 0, dropped_ = 0;
  double period_s_ = 1.0 / 30, pass_offset_s_ = 0;
  int width_ = 0, height_ = 0;
  std::string end_reason_;
};

// The images of two folders with the same file name, in name order.
std::vector<std::pair<fs::path, fs::path>> same_names(const fs::path& left, const fs::path& right) {
  std::vector<std::pair<fs::path, fs::path>> pairs;
  for (const fs::path& l : photo_files_in(left)) {
    if (fs::exists(right / l.filename())) pairs.emplace_back(l, right / l.filename());
  }
  return pairs;
}

std::unique_ptr<FrameSource> kitti_source(const fs::path& drive, const FrameSourceOptions& options) {
  const fs::path left = drive / "image_00" / "data", right = drive / "image_01" / "data";
  const std::vector<std::pair<fs::path, fs::path>> files = same_names(left, right);
  require(!files.empty(), drive.string() + ": no frame is in both image_00/data and image_01/data");
  std::vector<double> times;
  if (fs::exists(drive / "image_00" / "timestamps.txt"))
    times = read_kitti_timestamps(drive / "image_00" / "timestamps.txt");
  std::vector<FilePair> pairs;
  for (const auto& [l, r] : files) {
    // The frame number is the file name (its place in name order if the name is no
    // number); its time is that line of timestamps.txt, else 10 Hz.
    const std::string stem = l.stem().string();
    std::size_t parsed = 0;
    const auto [stop, error] = std::from_chars(stem.data(), stem.data() + stem.size(), parsed);
    const std::size_t number = error == std::errc() && stop == stem.data() + stem.size() ? parsed : pairs.size();
    const double time = number < times.size() ? times[number] - times.front() : double(number) * 0.1;
    pairs.push_back({l, r, time});
  }
  return std::make_unique<FileSource>(std::move(pairs),
                                      "KITTI raw drive " + drive.string() + " (" + std::to_string(files.size()) +
                                          " frames)",
                                      options.loop);
}

std::unique_ptr<FrameSource> euroc_source(const fs::path& mav, const FrameSourceOptions& options) {
  const std::vector<std::pair<fs::path, fs::path>> files = same_names(mav / "cam0" / "data", mav / "cam1" / "data");
  require(!files.empty(), mav.string() + ": no frame is in both cam0/data and cam1/data");
  std::vector<FilePair> pairs;
  // EuRoC names each image by its capture time in nanoseconds.
  const auto nanoseconds = [&](const fs::path& p) {
    try {
      return std::stoll(p.stem().string());
    } catch (const std::exception&) {
      throw InputError(p.string() + ": an EuRoC image is named by its time in nanoseconds");
    }
  };
  const long long first = nanoseconds(files.front().first);
  for (const auto& [l, r] : files) pairs.push_back({l, r, double(nanoseconds(l) - first) * 1e-9});
  return std::make_unique<FileSource>(
      std::move(pairs), "EuRoC sequence " + mav.string() + " (" + std::to_string(files.size()) + " frames)",
      options.loop);
}

std::unique_ptr<FrameSource> folder_pair_source(const fs::path& left, const fs::path& right,
                                                const FrameSourceOptions& options) {
  const std::vector<fs::path> lefts = photo_files_in(left), rights = photo_files_in(right);
  require(!lefts.empty(), left.string() + ": no image files (.png .jpg .jpeg .ppm .pgm .pnm) in this folder");
  require(lefts.size() == rights.size(), left.string() + " and " + right.string() + ": " +
                                             std::to_string(lefts.size()) + " and " + std::to_string(rights.size()) +
                                             " images; the two folders must pair up in name order");
  std::vector<FilePair> pairs;
  for (std::size_t i = 0; i < lefts.size(); ++i) pairs.push_back({lefts[i], rights[i], double(i) / 30.0});
  return std::make_unique<FileSource>(std::move(pairs),
                                      "image folders " + left.string() + " and " + right.string() + " (" +
                                          std::to_string(lefts.size()) + " frames at 30 Hz)",
                                      options.loop);
}

std::unique_ptr<FrameSource> folder_source(const fs::path& folder, const FrameSourceOptions& options) {
  if (fs::is_directory(folder / "image_00" / "data")) return kitti_source(folder, options);
  for (const fs::path& mav : {folder / "mav0", folder}) {
    if (fs::is_directory(mav / "cam0" / "data")) return euroc_source(mav, options);
  }
  throw InputError(folder.string() +
                   ": not a sequence folder (a KITTI raw drive with image_00/data and image_01/data, or an EuRoC "
                   "sequence with mav0/cam0/data and mav0/cam1/data)");
}

// ---- Videos and cameras ------------------------------------------------------------

// OpenCV delivers BGR; Keystone's pixels are RGB.
Image<Rgb8> from_opencv(const cv::Mat& bgr) {
  Image<Rgb8> rgb(bgr.cols, bgr.rows);
  cv::Mat out = opencv_view(rgb.view());
  if (bgr.channels() == 1) {
    cv::cvtColor(bgr, out, cv::COLOR_GRAY2RGB);
  } else {
    cv::cvtColor(bgr, out, cv::COLOR_BGR2RGB);
  }
  return rgb;
}

// A video file or a V4L2 camera through OpenCV's videoio.
class OpenCvCapture final : public CaptureDevice {
 public:
  // A camera's frames are timed by the steady clock when grabbed, from
  // `camera_start`; a video's (no start) by its decoder's position.
  OpenCvCapture(cv::VideoCapture capture, std::optional<Clock::time_point> camera_start)
      : capture_(std::move(capture)), camera_start_(camera_start) {}

  bool grab() override {
    if (!capture_.grab()) return false;
    grab_time_s_ = camera_start_ ? std::chrono::duration<double>(Clock::now() - *camera_start_).count()
                                 : capture_.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    return true;
  }
  double grab_time_s() const override { return grab_time_s_; }
  bool retrieve(Photo& view) override {
    if (!capture_.retrieve(frame_) || frame_.empty()) return false;
    view = Photo(from_opencv(frame_));
    return true;
  }

 private:
  cv::VideoCapture capture_;
  std::optional<Clock::time_point> camera_start_;
  cv::Mat frame_;
  double grab_time_s_ = 0;
};

std::unique_ptr<CaptureDevice> open_video(const std::string& path) {
  require(fs::is_regular_file(path), path + ": no such video file");
  cv::VideoCapture capture(path, cv::CAP_FFMPEG);
  require(capture.isOpened(), path + ": not a video OpenCV can decode");
  return std::make_unique<OpenCvCapture>(std::move(capture), std::nullopt);
}

std::unique_ptr<CaptureDevice> open_v4l2_camera(const std::string& path, const FrameSourceOptions& options,
                                                Clock::time_point start) {
  require(fs::exists(path), path + ": no such camera device");
  cv::VideoCapture capture(path, cv::CAP_V4L2);
  require(capture.isOpened(), path + ": the camera cannot be opened (busy, or not a V4L2 capture device)");
  capture.set(cv::CAP_PROP_FRAME_WIDTH, options.camera_width);
  capture.set(cv::CAP_PROP_FRAME_HEIGHT, options.camera_height);
  capture.set(cv::CAP_PROP_FPS, options.camera_fps);
  // The newest frame, not a queue of old ones.
  capture.set(cv::CAP_PROP_BUFFERSIZE, 1);
  return std::make_unique<OpenCvCapture>(std::move(capture), start);
}

// One or two capture devices (videos or cameras) delivering the two views.
class CaptureSource final : public FrameSource {
 public:
  enum class Kind { video, camera };

  CaptureSource(Kind kind, std::vector<std::string> paths, const FrameSourceOptions& options,
                OpenCaptureDevice open_device)
      : kind_(kind), paths_(std::move(paths)), options_(options), open_device_(std::move(open_device)) {
    open();
  }

  std::optional<StereoFrame> next() override {
    Clock::time_point last_frame = Clock::now();
    while (true) {
      std::optional<StereoFrame> frame = capture();
      if (frame) return frame;
      if (kind_ == Kind::video) {
        // The end of a video: start again when looping, unless nothing ever played.
        if (!options_.loop || index_ == 0) return std::nullopt;
        pass_offset_s_ = last_time_s_ + 1.0 / 30;
        open();
        continue;
      }
      const bool gone = std::any_of(paths_.begin(), paths_.end(), [](const std::string& p) { return !fs::exists(p); });
      if (gone || std::chrono::duration<double>(Clock::now() - last_frame).count() > options_.camera_timeout_s) {
        end_reason_ = gone ? "camera unplugged" : "no frame from the camera for " +
                                                      std::to_string(options_.camera_timeout_s) + " s";
        return std::nullopt;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

  std::string description() const override {
    std::string d = kind_ == Kind::video ? "video " : "camera ";
    for (const std::string& p : paths_) d += p + (&p == &paths_.back() ? "" : " + ");
    return d + (paths_.size() == 1 ? " (side by side)" : "");
  }
  std::int64_t dropped() const override { return dropped_; }
  std::string end_reason() const override { return end_reason_; }

 private:
  void open() {
    devices_.clear();  // a video is closed before it is opened again
    for (const std::string& path : paths_) devices_.push_back(open_device_(path));
  }

  // One pair, or nothing when a capture failed (dropped for a camera, the end for a video).
  std::optional<StereoFrame> capture() {
    // Grabbing every view first and decoding after keeps the two exposures close.
    std::vector<double> times;
    for (const std::unique_ptr<CaptureDevice>& device : devices_) {
      // No frame at all is waiting, not a drop; a view missing from a begun pair is.
      if (!device->grab()) return times.empty() ? std::nullopt : failed_capture();
      times.push_back(device->grab_time_s());
    }
    // Checked before decoding, so that a pair too far apart costs no decode.
    if (kind_ == Kind::camera && times.size() == 2 && std::abs(times[1] - times[0]) > options_.max_pair_skew_s)
      return failed_capture();
    std::vector<Photo> views(devices_.size());
    for (std::size_t i = 0; i < devices_.size(); ++i) {
      if (!devices_[i]->retrieve(views[i])) return failed_capture();
    }
    StereoFrame frame;
    frame.name = kind_ == Kind::video ? "frame " + std::to_string(index_) : "camera";
    if (views.size() == 1) {
      std::tie(frame.left, frame.right) = split_side_by_side(views[0], paths_[0]);
    } else {
      frame.left = std::move(views[0]);
      frame.right = std::move(views[1]);
    }
    const std::string problem = size_problem(frame, width_, height_);
    require(problem.empty(), description() + ": " + problem);
    width_ = frame.left.width();
    height_ = frame.left.height();
    last_time_s_ = times[0] + pass_offset_s_;
    frame.time_s = last_time_s_;
    frame.index = index_++;
    return frame;
  }

  // A camera's failed capture is a dropped pair; a video's is its end.
  std::nullopt_t failed_capture() {
    if (kind_ == Kind::camera) ++dropped_;
    return std::nullopt;
  }

  Kind kind_;
  std::vector<std::string> paths_;
  FrameSourceOptions options_;
  OpenCaptureDevice open_device_;
  std::vector<std::unique_ptr<CaptureDevice>> devices_;
  std::int64_t index_ = 0, dropped_ = 0;
  double pass_offset_s_ = 0, last_time_s_ = 0;
  int width_ = 0, height_ = 0;
  std::string end_reason_ = "end of input";
};

bool is_camera(const std::string& path) { return path.starts_with("/dev/video"); }

// Whether a file starts like an image Keystone reads (PNG, JPEG, PNM, PFM); anything
// else is handed to the video decoder.
bool starts_like_image(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[4] = {};
  in.read(magic, sizeof magic);
  const auto byte = [&](int i) { return static_cast<unsigned char>(magic[i]); };
  if (in.gcount() < 2) return false;
  if (byte(0) == 0x89 && magic[1] == 'P') return true;                        // PNG
  if (byte(0) == 0xFF && byte(1) == 0xD8) return true;                        // JPEG
  return magic[0] == 'P' && std::string_view("123456fF").find(magic[1]) != std::string_view::npos;  // PNM, PFM
}

}  // namespace

std::unique_ptr<FrameSource> camera_source(const std::vector<std::string>& paths, const FrameSourceOptions& options,
                                           const OpenCaptureDevice& open_device) {
  return std::make_unique<CaptureSource>(CaptureSource::Kind::camera, paths, options, open_device);
}

std::unique_ptr<FrameSource> open_frame_source(const std::vector<std::string>& paths, const FrameSourceOptions& options) {
  require(paths.size() == 1 || paths.size() == 2, "a source is one or two paths (see keystone run --help)");
  if (std::all_of(paths.begin(), paths.end(), is_camera)) {
    // The cameras' grab times count from one start, so that they can be compared.
    const Clock::time_point start = Clock::now();
    return camera_source(paths, options,
                         [options, start](const std::string& path) { return open_v4l2_camera(path, options, start); });
  }
  for (const std::string& path : paths) {
    require(!is_camera(path), path + ": a camera pairs with a camera only");
    require(fs::exists(path), path + ": no such file or folder");
  }
  if (paths.size() == 1 && fs::is_directory(paths[0])) return folder_source(paths[0], options);
  if (paths.size() == 2 && fs::is_directory(paths[0]) && fs::is_directory(paths[1]))
    return folder_pair_source(paths[0], paths[1], options);
  for (const std::string& path : paths) require(!fs::is_directory(path), path + ": a folder pairs with a folder only");
  const bool images = starts_like_image(paths[0]);
  if (paths.size() == 2) require(starts_like_image(paths[1]) == images, "a source pairs two images or two videos");
  if (!images) return std::make_unique<CaptureSource>(CaptureSource::Kind::video, paths, options, open_video);
  if (paths.size() == 1)
    return std::make_unique<FileSource>(std::vector<FilePair>{{paths[0], {}, 0}},
                                        "side-by-side image " + paths[0], options.loop);
  return std::make_unique<FileSource>(std::vector<FilePair>{{paths[0], paths[1], 0}},
                                      "image pair " + paths[0] + " " + paths[1], options.loop);
}

}  // namespace keystone
