#include "keystone/pipeline.hpp"

#include <cmath>
#include <future>
#include <limits>

#include "keystone/draw.hpp"
#include "keystone/error.hpp"
#include "keystone/report.hpp"
#include "keystone/timing.hpp"

namespace keystone {

namespace {

// The faces without distances, when there is no calibration to give them.
std::vector<FaceDistance> boxes_only(const std::vector<Rect>& boxes, double patch_fraction) {
  std::vector<FaceDistance> faces;
  for (const Rect& box : boxes) {
    FaceDistance f;
    f.box = box;
    f.patch = face_patch(box, patch_fraction);
    f.distance_m = std::numeric_limits<double>::infinity();
    faces.push_back(f);
  }
  return faces;
}

nlohmann::json depth_or_null(const std::optional<StereoCalibration>& calibration, double disparity) {
  return calibration ? number_or_null(calibration->disparity_to_depth(disparity)) : nlohmann::json();
}

nlohmann::json regions_record(const RegionStereoResult& regions, int scale,
                              const std::optional<StereoCalibration>& calibration) {
  const Segmentation& left = regions.left[static_cast<std::size_t>(regions.best_segmentation)];
  nlohmann::json matches = nlohmann::json::array();
  for (const RegionMatch& m : regions.best_matches()) {
    const Region& r = left.regions[static_cast<std::size_t>(m.left)];
    // Back to the frame's pixels: a pooled pixel's centre is at (x + 0.5) * scale - 0.5.
    const double disparity = m.disparity * scale;
    matches.push_back({{"centroid", {(r.centroid.x + 0.5) * scale - 0.5, (r.centroid.y + 0.5) * scale - 0.5}},
                       {"area", r.area * scale * scale},
                       {"disparity", disparity},
                       {"dy", m.dy * scale},
                       {"similarity", m.similarity},
                       {"depth_m", depth_or_null(calibration, disparity)}});
  }
  return {{"matches", std::move(matches)}, {"dy", regions.vertical_offset() * scale}};
}

nlohmann::json lines_record(const LineStereoResult& lines, const std::vector<TrackedSegment>& tracks,
                            const std::optional<StereoCalibration>& calibration) {
  nlohmann::json matches = nlohmann::json::array();
  for (const LineMatch& m : lines.matches) {
    const TrackedSegment& t = tracks[static_cast<std::size_t>(m.left)];
    matches.push_back({{"left", {m.left_top.x, m.left_top.y, m.left_bottom.x, m.left_bottom.y}},
                       {"disparity", {m.disparity_top, m.disparity_bottom}},
                       {"confidence", m.confidence},
                       {"track", t.track},
                       {"age", t.age},
                       {"depth_m", {depth_or_null(calibration, m.disparity_top),
                                    depth_or_null(calibration, m.disparity_bottom)}}});
  }
  int painted = 0;
  for (int y = 0; y < lines.disparity.height(); ++y) {
    for (int x = 0; x < lines.disparity.width(); ++x) painted += std::isfinite(lines.disparity(x, y)) ? 1 : 0;
  }
  int tracked_5 = 0;
  for (const TrackedSegment& t : tracks) tracked_5 += t.age >= 5 ? 1 : 0;
  return {{"left_segments", lines.left.size()},
          {"right_segments", lines.right.size()},
          {"dy", lines.offset.dy},
          {"dy_slope", lines.offset.slope},
          {"density", lines.disparity.empty() ? 0.0 : double(painted) / double(lines.disparity.size())},
          {"matches", std::move(matches)},
          {"tracks", tracks.size()},
          {"tracked_5", tracked_5}};
}

}  // namespace

void PerceptionParams::validate() const {
  require(region_scale >= 1 && region_scale <= 8, "region scale: must be 1 to 8");
  require(threads == 1 || threads == 2, "threads: must be 1 or 2");
  require(!odometry || lines, "odometry: needs the line perception");
  motion.validate();
  region.validate();
  line.validate();
  track.validate();
  faces.validate();
}

Perception::Perception(const PerceptionParams& params, std::optional<HaarCascade> cascade,
                       std::optional<StereoCalibration> calibration)
    : params_(params), calibration_(std::move(calibration)), tracker_(params.track) {
  params_.validate();
  if (cascade) detector_.emplace(std::move(*cascade));
  if (calibration_) calibration_->validate("calibration");
  require(!params_.odometry || calibration_, "odometry: needs a calibration (--calib)");
}

namespace {

// The region stereo of a pair pooled by scale (colour frames at scale 1 as they are).
RegionStereoResult pooled_region_stereo(ImageView<const Rgb8> left, ImageView<const Rgb8> right, int scale,
                                        const RegionStereoParams& params) {
  if (scale == 1) return region_stereo(left, right, params);
  return region_stereo(downsample(left, scale), downsample(right, scale), params);
}

// Gray frames are expanded to RGB after pooling, where it costs least.
RegionStereoResult pooled_region_stereo(ImageView<const Gray8> left, ImageView<const Gray8> right, int scale,
                                        const RegionStereoParams& params) {
  if (scale == 1) return region_stereo(to_rgb(left), to_rgb(right), params);
  return region_stereo(to_rgb(downsample(left, scale)), to_rgb(downsample(right, scale)), params);
}

}  // namespace

FramePerception Perception::process(ImageView<const Rgb8> left, ImageView<const Rgb8> right) {
  return process_views(left, right);
}

FramePerception Perception::process(ImageView<const Gray8> left, ImageView<const Gray8> right) {
  return process_views(left, right);
}

FramePerception Perception::process(const Photo& left, const Photo& right) {
  require(left.is_gray() == right.is_gray(), "one view is gray, the other colour");
  if (left.is_gray()) return process_views(left.gray().view(), right.gray().view());
  return process_views(left.rgb().view(), right.rgb().view());
}

template <typename Pixel>
FramePerception Perception::process_views(ImageView<const Pixel> left, ImageView<const Pixel> right) {
  require(left.width() == right.width() && left.height() == right.height(),
          "the left and right views differ in size");
  FramePerception out;
  out.width = left.width();
  out.height = left.height();
  Stopwatch total, stage;
  // Lines and faces see gray views: gray frames as they are, colour ones reduced to luma.
  ImageView<const Gray8> gray_left, gray_right;
  Image<Gray8> luma_left, luma_right;
  if constexpr (std::is_same_v<Pixel, Gray8>) {
    gray_left = left;
    gray_right = right;
  } else if (params_.lines || detector_) {
    luma_left = to_gray(left);
    luma_right = to_gray(right);
    gray_left = luma_left;
    gray_right = luma_right;
  }
  out.timing.gray = stage.lap_ms();

  // The regions need only the colour views: with two threads they run beside the rest.
  const auto regions = [&] {
    Stopwatch watch;
    RegionStereoResult result = pooled_region_stereo(left, right, params_.region_scale, params_.region);
    out.timing.regions = watch.lap_ms();
    return result;
  };
  std::future<RegionStereoResult> regions_beside;
  if (params_.regions) {
    out.region_scale = params_.region_scale;
    if (params_.threads == 2) {
      regions_beside = std::async(std::launch::async, regions);
    } else {
      out.regions = regions();
      stage.lap_ms();
    }
  }
  if (params_.lines) {
    out.lines = line_stereo(gray_left, gray_right, params_.line);
    out.timing.lines = stage.lap_ms();
    out.tracks = tracker_.track(gray_left, out.lines->left);
    out.timing.tracking = stage.lap_ms();
    if (params_.odometry) {
      if (!odometry_) odometry_.emplace(calibration_->for_image_size(out.width, out.height, "calibration"), params_.motion);
      out.odometry = odometry_->update(*out.lines, out.tracks);
      out.timing.odometry = stage.lap_ms();
    }
  }
  if (detector_) {
    if (calibration_) {
      out.faces = face_distances(*detector_, gray_left, gray_right,
                                 calibration_->for_image_size(out.width, out.height, "calibration"), params_.faces);
    } else {
      out.faces = boxes_only(detector_->detect(gray_left, params_.faces.detection), params_.faces.patch_fraction);
    }
    out.timing.faces = stage.lap_ms();
  }
  if (regions_beside.valid()) out.regions = regions_beside.get();
  out.timing.total = total.lap_ms();
  return out;
}

nlohmann::json perception_record(const FramePerception& frame, const std::optional<StereoCalibration>& calibration) {
  std::optional<StereoCalibration> scaled;
  if (calibration) scaled = calibration->for_image_size(frame.width, frame.height, "calibration");
  nlohmann::json record = {{"width", frame.width}, {"height", frame.height}};
  nlohmann::json timing = {{"gray", frame.timing.gray}, {"total", frame.timing.total}};
  if (frame.regions) {
    record["regions"] = regions_record(*frame.regions, frame.region_scale, scaled);
    timing["regions"] = frame.timing.regions;
  }
  if (frame.lines) {
    record["lines"] = lines_record(*frame.lines, frame.tracks, scaled);
    timing["lines"] = frame.timing.lines;
    timing["tracking"] = frame.timing.tracking;
  }
  if (frame.odometry) {
    nlohmann::json odometry = odometry_frame_report(*frame.odometry);
    odometry.erase("timing_ms");
    record["odometry"] = std::move(odometry);
    timing["odometry"] = frame.timing.odometry;
  }
  if (frame.faces) {
    nlohmann::json faces = nlohmann::json::array();
    for (const FaceDistance& f : *frame.faces) faces.push_back(face_distance_report(f));
    record["faces"] = std::move(faces);
    timing["faces"] = frame.timing.faces;
  }
  record["timing_ms"] = std::move(timing);
  return record;
}

Image<Rgb8> draw_perception(const Photo& left, const FramePerception& frame, double max_disparity) {
  Image<Rgb8> canvas = left.to_rgb();
  if (frame.regions) {
    const RegionStereoResult& regions = *frame.regions;
    const Segmentation& segmentation = regions.left[static_cast<std::size_t>(regions.best_segmentation)];
    const double s = frame.region_scale;
    for (const RegionMatch& m : regions.best_matches()) {
      std::vector<double> xy;
      for (const Point2& p : segmentation.regions[static_cast<std::size_t>(m.left)].hull) {
        xy.push_back((p.x + 0.5) * s - 0.5);
        xy.push_back((p.y + 0.5) * s - 0.5);
      }
      draw_polygon(canvas, xy, label_color(m.left));
    }
  }
  if (frame.lines) draw_line_matches(canvas, frame.lines->matches, max_disparity);
  if (frame.faces) {
    for (const FaceDistance& f : *frame.faces) draw_rect(canvas, f.box, Rgb8{255, 255, 255});
  }
  return canvas;
}

}  // namespace keystone
