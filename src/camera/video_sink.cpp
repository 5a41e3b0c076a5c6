#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "camera/opencv_views.hpp"
#include "keystone/camera.hpp"
#include "keystone/error.hpp"

namespace keystone {

struct VideoSink::Writer {
  cv::VideoWriter video;
  cv::Mat bgr;
};

VideoSink::VideoSink(const std::filesystem::path& path, int width, int height, double fps)
    : writer_(std::make_unique<Writer>()), path_(path), width_(width), height_(height) {
  partial_ = path;
  partial_.replace_filename(path.stem().string() + ".part.avi");
  require(fps > 0 && fps <= 1000, path.string() + ": the video frame rate must be in (0, 1000]");
  writer_->video.open(partial_.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                      cv::Size(width, height));
  require(writer_->video.isOpened(), path.string() + ": cannot write a video here");
}

VideoSink::~VideoSink() {
  try {
    close();
  } catch (const std::exception&) {
    // A destructor must not throw; close() explicitly to learn of a failure.
  }
}

void VideoSink::write(ImageView<const Rgb8> frame) {
  require(writer_ != nullptr, path_.string() + ": the video is closed");
  require(frame.width() == width_ && frame.height() == height_, path_.string() + ": a frame of another size");
  cv::cvtColor(opencv_view(frame), writer_->bgr, cv::COLOR_RGB2BGR);
  writer_->video.write(writer_->bgr);
}

void VideoSink::close() {
  if (writer_ == nullptr) return;
  writer_->video.release();
  writer_.reset();
  std::error_code ec;
  std::filesystem::rename(partial_, path_, ec);
  require(!ec, path_.string() + ": cannot finish the video: " + ec.message());
}

}  // namespace keystone
