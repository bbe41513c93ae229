// Finding a checkerboard's inner corners in RGB and in thermal images.
//
// Thermal images of a heated board are blurred, noisy and low in contrast, and their polarity is
// the RGB's reversed (the black squares are the warm ones). The finder normalises the image to
// 8 bits between robust percentiles (ignoring invalid zero pixels), enhances local contrast
// (CLAHE), and tries OpenCV's sector-based finder and its classic finder on both polarities
// before giving up; corners are refined to sub-pixel accuracy.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace decant::calibration {

struct BoardSpec {
  int cols = 8;  // inner corners along a row
  int rows = 6;  // inner corners along a column
  double square_m = 0.03;

  void Validate() const;
  cv::Size pattern() const { return {cols, rows}; }
  // The corners in the board's own frame (z = 0), row-major as OpenCV reports them.
  std::vector<cv::Point3f> ObjectPoints() const;
};

// "8x6" -> {8, 6}; throws InputError otherwise.
BoardSpec ParseBoard(const std::string& cols_x_rows, double square_m);

struct BoardDetection {
  bool found = false;
  std::vector<cv::Point2f> corners;  // cols * rows, row-major
  std::string method;                // which attempt found it
  std::string reason;                // why not, when not found
};

// `image`: 8-bit grey or colour, or 16-bit (thermal counts). Never throws for an image without
// a board; throws InputError for an empty image or an unsupported type.
// `subpixel_window`: half size of the corner refinement window for the classic finder (OpenCV's
// calibration sample uses 5, i.e. an 11 x 11 window).
BoardDetection FindBoard(const cv::Mat& image, const BoardSpec& board, int subpixel_window = 5);

// The 8-bit, contrast-normalised version FindBoard works on (also what a panel shows).
cv::Mat NormaliseForDetection(const cv::Mat& image);

}  // namespace decant::calibration
