// Animated output of the headless renderer: RGBA8 frames in, an MP4 (H.264) or GIF file out.
// Frames: width x height pixels of 4 bytes (R, G, B, A; alpha is ignored), rows `stride_bytes`
// apart, top row first unless the caller says bottom_up (a glReadPixels buffer).
//
// The format follows the file extension (case-insensitive):
//  .mp4  H.264 via libx264, yuv420p (BT.709 matrix, limited range, tagged), constant frame
//        rate, 'moov' at the front (+faststart) so browsers start playing before the download
//        ends. yuv420p needs even sizes: an odd width or height is padded up to the next even
//        number by repeating the last column / row, so the file is at most 1 pixel larger.
//  .gif  256 colours per frame, each frame with its own palette (palettegen stats_mode=single +
//        paletteuse new=1, ordered dither), looping forever. GIF stores delays in 1/100 s, so
//        frame k is shown at round(100 k / fps) hundredths: 30 fps plays as delays 3,3,4,...
//        cs (exactly 30 fps on average); fps above 50 is refused, since browsers stretch
//        delays under 2 cs to 10 cs.
//
// Frame rates: the MP4 time base is the exact rational fps; values within 0.001 of
// N*1000/1001 (29.97, 23.976, 59.94) mean that NTSC rate, others are taken to 1/1000.
//
// Encoding runs on a background thread fed by a queue of at most 2 frames: write_frame copies
// the frame and returns while earlier frames encode, and memory does not grow with the number
// of frames. Nothing appears at `path` until finish() succeeds: the file is written under a
// temporary name in the same folder and renamed at the end; a writer destroyed without
// finish() (or a failed finish) removes the temporary file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "osimskin/render/image_writer.hpp"

namespace osimskin::render {

struct VideoOptions {
  int crf = 20;                     // MP4: x264 constant rate factor, 0 (lossless) .. 51
  std::string preset = "veryfast";  // MP4: x264 preset, ultrafast .. placebo
  int threads = 0;                  // MP4: x264 threads, 0 = as many as suit the cores
};

class VideoWriter {
 public:
  // Opens the encoder and the temporary output file. User errors (unknown extension, missing
  // or unwritable folder, non-positive size, fps <= 0 or too high for GIF, crf or preset out of
  // range) throw InputError naming `path`; codec failures throw std::runtime_error.
  VideoWriter(const std::filesystem::path& path, int width, int height, double fps, VideoOptions options = {});
  ~VideoWriter();  // without finish(): stops the encoder and removes the temporary file
  VideoWriter(VideoWriter&&) noexcept;
  VideoWriter& operator=(VideoWriter&&) noexcept;
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Queues one frame (copied before returning; blocks while 2 frames wait to be encoded).
  // stride_bytes: distance between rows, >= 4 * width (0 means 4 * width). An encoder failure
  // on an earlier frame is rethrown here.
  void write_frame(const std::uint8_t* rgba, int stride_bytes = 0, bool bottom_up = false);
  void write_frame(const Image& image);  // must be width x height

  // Encodes the queued frames, flushes the encoder, writes the trailer and renames the file
  // into place. At least one frame must have been written. Further calls are errors.
  void finish();

  int width() const;  // as asked for (the MP4 may be padded to even, see above)
  int height() const;
  int frames_written() const;  // frames accepted by write_frame so far
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  Impl& self() const;  // throws std::logic_error on a moved-from writer
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::render
