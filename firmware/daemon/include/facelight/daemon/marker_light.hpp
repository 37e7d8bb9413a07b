#pragma once
// The light on the ground read off the marker (issue 28): the layout's printed cells, sampled in the back frame at
// the marker's pose, fed to photometry::markerIlluminance. Every cell of the printed bitmap (its white ring included)
// is sampled where it spans at least `minCell_px` pixels; its value is the mean of the central third of the cell (at
// least one pixel), each channel, so a blur or a pose error under a third of a cell does not mix it with its
// neighbours, and the median over the cells (markerIlluminance) keeps the ones that do mix out. (Only cells whose
// four neighbours share their colour would be safer, but tag36h11 has hardly any: 0 white of its 100.)
#include <vector>

#include "facelight/core/image.hpp"
#include "facelight/core/result.hpp"
#include "facelight/photometry/marker_reference.hpp"
#include "facelight/tracking/camera_model.hpp"
#include "facelight/tracking/tag_pose.hpp"

namespace facelight::daemon {

/// The layout's printed cells, in the layout (marker) frame.
struct MarkerCellTemplate {
  struct Cell {
    Vec3 centre_marker{0, 0, 0};
    Vec3 edgeU_marker{0, 0, 0};  ///< half a cell along the tag's x, in the marker frame
    Vec3 edgeV_marker{0, 0, 0};  ///< half a cell along the tag's y
    bool white = false;
  };
  std::vector<Cell> cells;
};

/// Errors: an invalid layout, a family without bitmaps (reversed border, unknown).
[[nodiscard]] Result<MarkerCellTemplate> markerCellTemplate(const tracking::TagLayout& layout);

/// The cells' mean codes (R, G, B; gray repeats) in `frame` (Gray8, Rgb8, Bgr8, Yuyv, Nv12: YUV as the renderer's
/// background converts it, BT.601 limited range) seen by `camera` at T_cam_marker. Cells behind the camera, outside
/// the frame or smaller than minCell_px are skipped.
[[nodiscard]] std::vector<photometry::MarkerCellSample> sampleMarkerCells(const ImageView& frame,
                                                                          const tracking::CameraIntrinsics& camera,
                                                                          const Iso3& T_cam_marker,
                                                                          const MarkerCellTemplate& cells,
                                                                          double minCell_px = 2.5);

}  // namespace facelight::daemon
