// PNG encoding and decoding with libpng itself, for the images Decant writes and reads all the
// time (recorded frames, labels, detections), so that a program need not load OpenCV's imgcodecs:
// through GDAL and GDCM that is about 110 libraries and 0.14 s of start-up in every process.
// Both sides give what OpenCV 4.6's own PNG codec gives, byte for byte and pixel for pixel
// (image_file_test compares them); whatever they leave to OpenCV is said below.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace decant::sensors::png {

// The eight bytes every PNG file begins with.
inline constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

// `image` as cv::imencode(".png", image, out, params) would encode it, for 8- or 16-bit images
// of 1, 3 or 4 channels and the parameters IMWRITE_PNG_COMPRESSION, IMWRITE_PNG_STRATEGY and
// IMWRITE_PNG_BILEVEL. nullopt for anything else (another depth or channel count, another
// parameter): OpenCV's to encode.
std::optional<std::vector<unsigned char>> Encode(const cv::Mat& image,
                                                 const std::vector<int>& params);

// The PNG in `bytes` as cv::imdecode(bytes, flags) would decode it, where that is plain: flags
// IMREAD_UNCHANGED for grey (1, 2, 4, 8 or 16 bits), RGB or RGBA (8 or 16 bits); IMREAD_GRAYSCALE
// for grey of at most 8 bits; IMREAD_COLOR for 8-bit RGB. Each without a palette, a transparency
// chunk or interlacing. nullopt for every other case, which OpenCV decodes. A PNG that libpng
// finds corrupt gives an empty Mat (as imdecode does).
std::optional<cv::Mat> Decode(std::string_view bytes, int flags);

// What Decode's direct path would give for `bytes`, less the pixels: the image's size and type,
// the file checked as Decode checks it (chunks, CRCs, the zlib stream and its Adler-32, the rows'
// filters) without un-filtering or storing a pixel (about half of a frame's decoding). nullopt
// where the direct path would not decode it.
struct Shape {
  cv::Size size;
  int type = -1;
};
std::optional<Shape> Check(std::string_view bytes, int flags);

// Whether Decode reads `bytes` by its direct path (libdeflate and its own un-filtering, without
// libpng): every PNG Decant writes, and plain ones from elsewhere. For the tests.
bool DecodesDirectly(std::string_view bytes, int flags);

}  // namespace decant::sensors::png
