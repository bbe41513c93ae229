#include "decant/calibration/board.h"

#include <algorithm>
#include <cstdio>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"

namespace decant::calibration {

void BoardSpec::Validate() const {
  // OpenCV's corner finder needs more than two inner corners each way (it asserts otherwise).
  if (cols < 3 || cols > 50 || rows < 3 || rows > 50) {
    throw InputError("board " + std::to_string(cols) + "x" + std::to_string(rows) +
                     ": expected 3..50 inner corners each way");
  }
  if (!(square_m > 0.0 && square_m < 1.0)) {
    throw InputError("square size " + std::to_string(square_m) + " m: expected 0 < square < 1 m");
  }
}

std::vector<cv::Point3f> BoardSpec::ObjectPoints() const {
  std::vector<cv::Point3f> points;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c)
      points.emplace_back(float(c * square_m), float(r * square_m), 0.0f);
  }
  return points;
}

BoardSpec ParseBoard(const std::string& text, double square_m) {
  BoardSpec b;
  char x = 0;
  int consumed = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%n", &b.cols, &x, &b.rows, &consumed) != 3 ||
      (x != 'x' && x != 'X') || consumed != static_cast<int>(text.size())) {
    throw InputError("--board '" + text + "': expected COLSxROWS of inner corners, like 9x6");
  }
  b.square_m = square_m;
  b.Validate();
  return b;
}

cv::Mat NormaliseForDetection(const cv::Mat& image) {
  if (image.empty()) throw InputError("board image is empty");
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 1) {
    grey = image;
  } else {
    throw InputError("board image has " + std::to_string(image.channels()) +
                     " channels; expected 1 or 3");
  }
  if (grey.depth() != CV_8U && grey.depth() != CV_16U) {
    throw InputError("board image: expected 8- or 16-bit pixels");
  }
  // Window between the 1st and 99th percentiles of the valid (non-zero) pixels.
  cv::Mat values;
  grey.convertTo(values, CV_32F);
  std::vector<float> valid;
  valid.reserve(values.total() / 4);
  for (int i = 0; i < static_cast<int>(values.total()); i += 4) {
    const float v = values.at<float>(i);
    if (v > 0.0f) valid.push_back(v);
  }
  if (valid.size() < 16) return cv::Mat(grey.size(), CV_8U, cv::Scalar(0));
  std::sort(valid.begin(), valid.end());
  const float lo = valid[valid.size() / 100];
  const float hi = valid[valid.size() - 1 - valid.size() / 100];
  cv::Mat out;
  values.convertTo(out, CV_8U, 255.0 / std::max(hi - lo, 1e-3f),
                   -lo * 255.0 / std::max(hi - lo, 1e-3f));
  return out;
}

BoardDetection FindBoard(const cv::Mat& image, const BoardSpec& board, int subpixel_window) {
  board.Validate();
  const cv::Mat normalised = NormaliseForDetection(image);
  cv::Mat enhanced;
  cv::createCLAHE(2.0, cv::Size(8, 8))->apply(normalised, enhanced);
  cv::Mat smoothed;
  cv::GaussianBlur(enhanced, smoothed, cv::Size(0, 0), 1.0);
  BoardDetection result;
  struct Attempt {
    const char* name;
    const cv::Mat* image;
    bool invert;
    bool sector;
  };
  const Attempt attempts[] = {
      {"classic", &normalised, false, false},
      {"sector-based", &normalised, false, true},
      {"sector-based, enhanced", &enhanced, false, true},
      {"sector-based, inverted", &enhanced, true, true},
      {"classic, enhanced", &smoothed, false, false},
      {"classic, inverted", &smoothed, true, false},
  };
  for (const Attempt& a : attempts) {
    cv::Mat input;
    if (a.invert) {
      cv::bitwise_not(*a.image, input);
    } else {
      input = *a.image;
    }
    std::vector<cv::Point2f> corners;
    bool found = false;
    if (a.sector) {
      found = cv::findChessboardCornersSB(input, board.pattern(), corners,
                                          cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_ACCURACY);
    } else {
      found = cv::findChessboardCorners(
          input, board.pattern(), corners,
          cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
      if (found) {
        cv::cornerSubPix(
            input, corners, cv::Size(subpixel_window, subpixel_window), cv::Size(-1, -1),
            cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.0001));
      }
    }
    if (found && static_cast<int>(corners.size()) == board.cols * board.rows) {
      result.found = true;
      result.corners = std::move(corners);
      result.method = a.name;
      return result;
    }
  }
  result.reason = "no " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                  " board found (tried both polarities, with and without contrast enhancement)";
  return result;
}

}  // namespace decant::calibration
