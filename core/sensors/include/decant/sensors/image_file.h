// Image files read and written as a user's files should be: the size in a PNG or JPEG header is
// checked before anything is decoded (a 20000x20000 PNG is refused in microseconds, not after
// 1.3 GB), every failure is an InputError that names the file, and writes go through a
// temporary name and a rename, so a reader never sees half an image.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace decant::sensors {

// The largest image Decant reads or writes, in each dimension: the cameras' limit
// (CameraIntrinsics::Validate).
inline constexpr int kMaxImageSide = 8192;

// Width and height from a PNG's IHDR or a JPEG's SOF header; nullopt when the file is neither
// (or too short to say). Throws InputError when the file cannot be opened.
std::optional<cv::Size> PeekImageSize(const std::filesystem::path& path);

// cv::imread with `flags` (the same pixels: plain PNGs by Decant's own codec, everything else by
// OpenCV's imgcodecs plugin), after the header's size is checked against `max_side`. `what` names
// the file in errors ("label", "rgb frame 12"). Throws InputError for a missing, corrupt or
// oversized file; never returns an empty image.
cv::Mat ReadImage(const std::filesystem::path& path, int flags, const std::string& what,
                  int max_side = kMaxImageSide);

// What ReadImage(path, flags, what, max_side) returns, less its pixels: the image's size and
// type, or the same InputError. A PNG that Decant's codec reads directly (every one it writes)
// is checked through (chunks, CRCs, the zlib stream, the rows' filters) without un-filtering or
// storing a pixel; any other image is read.
struct ImageShape {
  cv::Size size;
  int type = -1;
};
ImageShape CheckImage(const std::filesystem::path& path, int flags, const std::string& what,
                      int max_side = kMaxImageSide);

// cv::imencode(ext, image, out, params), the same bytes: PNGs by Decant's own libpng codec, other
// formats (and the rarer PNGs) by OpenCV's imgcodecs, which is loaded (a plugin) only then.
// False where the image cannot be encoded so; throws InputError where the plugin is missing.
bool EncodeImage(const std::string& ext, const cv::Mat& image, std::vector<unsigned char>& out,
                 const std::vector<int>& params = {});

// A camera frame as a PNG by Decant's own run-length coder (src/png_rle.h), for 8-bit grey, BGR
// and BGRA and 16-bit grey: the matches OpenCV's fast settings find (EncodeImage with no
// parameters), in a third to a half of the time and within a percent or two of the size. Any
// decoder gives back `image`, but the bytes are not OpenCV's. Other types as EncodeImage(".png",
// image, out) encodes them. False where the image cannot be encoded.
bool EncodeFramePng(const cv::Mat& image, std::vector<unsigned char>& out);

// Whether this process has loaded OpenCV's imgcodecs plugin (for the tests that keep it unloaded).
bool ImgcodecsLoaded();

// Encodes `image` in the format its extension names and writes it atomically. Throws
// InputError naming the file for an extension OpenCV cannot write, an image it cannot encode
// in that format, or a write that fails (the temporary is removed).
void WriteImage(const std::filesystem::path& path, const cv::Mat& image,
                const std::vector<int>& params = {});

}  // namespace decant::sensors
