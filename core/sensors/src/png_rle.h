// Decant's own PNG encoder for camera frames: each row filtered by its left neighbour (SUB) and
// deflated with run-length matches alone, what zlib finds at level 1 with Z_RLE (OpenCV's fast
// settings, png_codec.h), but coded several times faster. zlib spends most of a noisy frame's time
// writing Huffman codes sixteen bits at a time; here a token is found, counted and written with
// a 64-bit bit buffer. The files are PNGs any decoder reads, of about the size zlib's would be;
// their bytes are not zlib's (image_file_test compares the pixels and the sizes).
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace decant::sensors::png {

// `image` as a PNG: 8-bit grey, BGR (stored as RGB) or BGRA (RGBA), or 16-bit grey. nullopt for
// any other type, which the caller encodes another way. The same image gives the same bytes.
std::optional<std::vector<unsigned char>> EncodeRunLength(const cv::Mat& image);

}  // namespace decant::sensors::png
