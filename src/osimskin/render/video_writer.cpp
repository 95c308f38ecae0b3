// MP4 (libx264) and GIF (libavfilter palettes + GIF encoder) writing with FFmpeg 5.1, fed
// from a bounded queue by one encoder thread; see video_writer.hpp for formats and guarantees.
#include "osimskin/render/video_writer.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavfilter/avfilter.h>
#include <libavfilter/buffersink.h>
#include <libavfilter/buffersrc.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libavutil/rational.h>
#include <libswscale/swscale.h>
}

#include <fmt/ranges.h>

#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::render {

namespace fs = std::filesystem;

namespace {

enum class Format { Mp4, Gif };

// Frames waiting for the encoder thread; with the one being encoded and the one the caller is
// filling, at most 4 frame buffers exist at any time.
constexpr std::size_t kQueueDepth = 2;

constexpr double kGifMaxFps = 50.0;

std::string av_error_text(int error) {
  std::array<char, AV_ERROR_MAX_STRING_SIZE> text{};
  av_strerror(error, text.data(), text.size());
  return text.data();
}

// Exact rational for the frame rate: NTSC rates as N*1000/1001, anything else to 1/1000.
AVRational frame_rate(double fps) {
  const double n = std::round(fps * 1.001);
  if (n >= 1 && std::abs(fps - n) > 1e-3 && std::abs(fps - n * 1000.0 / 1001.0) < 1e-3) {
    return AVRational{static_cast<int>(n) * 1000, 1001};
  }
  AVRational q{};
  av_reduce(&q.num, &q.den, std::llround(fps * 1000.0), 1000, INT_MAX);
  return q;
}

// FFmpeg logs at "info" level by default, and x264 prints its statistics there: only errors
// are worth showing a user of the command line. Left alone if someone already chose a level.
void quieten_ffmpeg_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (av_log_get_level() == AV_LOG_INFO) av_log_set_level(AV_LOG_ERROR);
  });
}

}  // namespace

struct VideoWriter::Impl {
  fs::path path;
  fs::path temporary;
  Format format = Format::Mp4;
  int width = 0, height = 0;          // as asked for
  int enc_width = 0, enc_height = 0;  // as encoded (MP4: padded to even)
  double fps = 0;
  AVRational rate{};

  AVFormatContext* mux = nullptr;
  AVStream* stream = nullptr;
  AVCodecContext* encoder = nullptr;
  AVPacket* packet = nullptr;
  // MP4: RGBA -> YUV420P.
  SwsContext* sws = nullptr;
  AVFrame* yuv = nullptr;
  // GIF: buffer -> split -> palettegen / paletteuse -> buffersink (PAL8).
  AVFilterGraph* graph = nullptr;
  AVFilterContext* source = nullptr;
  AVFilterContext* sink = nullptr;
  AVFrame* filtered = nullptr;

  std::int64_t frames_encoded = 0;  // encoder thread only
  std::int64_t packets_written = 0;
  int frames_accepted = 0;  // caller thread only
  bool finished = false;

  std::mutex mutex;
  std::condition_variable changed;
  std::deque<std::vector<std::uint8_t>> pending;
  std::vector<std::vector<std::uint8_t>> spare;  // recycled buffers, so frames do not allocate
  bool closing = false;
  std::exception_ptr error;
  std::thread worker;

  ~Impl() {
    stop_worker(/*discard=*/true);
    release_ffmpeg();
    if (!finished && !temporary.empty()) discard_temporary(temporary);
  }

  [[noreturn]] void fail(const char* what, int error_code) const {
    throw std::runtime_error(
        fmt::format("writing the video '{}': {}: {}", path.string(), what, av_error_text(error_code)));
  }
  // Muxer write errors are the disk's or the folder's (full, removed): the user's to fix.
  [[noreturn]] void fail_write(const char* what, int error_code) const {
    throw_input(path, "", "{}: {} (is the disk full?)", what, av_error_text(error_code));
  }

  void release_ffmpeg() {
    av_frame_free(&filtered);
    av_frame_free(&yuv);
    av_packet_free(&packet);
    avfilter_graph_free(&graph);
    sws_freeContext(sws);
    sws = nullptr;
    avcodec_free_context(&encoder);
    if (mux) {
      if (mux->pb) avio_closep(&mux->pb);
      avformat_free_context(mux);
      mux = nullptr;
    }
  }

  void stop_worker(bool discard) {
    if (!worker.joinable()) return;
    {
      const std::lock_guard lock(mutex);
      closing = true;
      if (discard) pending.clear();
    }
    changed.notify_all();
    worker.join();
  }

  // ---- setup ---------------------------------------------------------------------------------

  void open(const VideoOptions& options) {
    const char* muxer_name = format == Format::Mp4 ? "mp4" : "gif";
    int err = avformat_alloc_output_context2(&mux, nullptr, muxer_name, temporary.c_str());
    if (err < 0 || !mux) fail("cannot create the muxer", err);
    packet = av_packet_alloc();
    if (!packet) fail("out of memory", AVERROR(ENOMEM));
    if (format == Format::Mp4) {
      open_h264(options);
    } else {
      open_gif();
    }
    stream = avformat_new_stream(mux, nullptr);
    if (!stream) fail("cannot add the video stream", AVERROR(ENOMEM));
    err = avcodec_parameters_from_context(stream->codecpar, encoder);
    if (err < 0) fail("cannot copy the encoder parameters", err);
    stream->time_base = encoder->time_base;
    stream->avg_frame_rate = rate;
    stream->r_frame_rate = rate;

    err = avio_open(&mux->pb, temporary.c_str(), AVIO_FLAG_WRITE);
    if (err < 0) throw_input(path, "", "cannot open '{}' for writing: {}", temporary.string(), av_error_text(err));
    AVDictionary* muxer_options = nullptr;
    if (format == Format::Mp4) {
      // moov before mdat: the file plays while it downloads (the muxer rewrites it at the end).
      av_dict_set(&muxer_options, "movflags", "+faststart", 0);
    } else {
      av_dict_set(&muxer_options, "loop", "0", 0);  // 0 = forever
    }
    err = avformat_write_header(mux, &muxer_options);
    av_dict_free(&muxer_options);
    if (err < 0) fail_write("cannot write the file header", err);
  }

  void open_h264(const VideoOptions& options) {
    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) {
      throw std::runtime_error(
          "this FFmpeg has no libx264 encoder, needed for .mp4 output "
          "(Debian: libavcodec59 from the main archive includes it)");
    }
    encoder = avcodec_alloc_context3(codec);
    if (!encoder) fail("out of memory", AVERROR(ENOMEM));
    encoder->width = enc_width;
    encoder->height = enc_height;
    encoder->pix_fmt = AV_PIX_FMT_YUV420P;
    encoder->sample_aspect_ratio = AVRational{1, 1};
    encoder->time_base = av_inv_q(rate);  // one tick per frame: constant frame rate by construction
    encoder->framerate = rate;
    // A key frame every 2 s keeps seeking in players quick.
    encoder->gop_size = std::clamp(static_cast<int>(std::lround(2 * fps)), 1, 600);
    encoder->thread_count = options.threads;
    encoder->color_range = AVCOL_RANGE_MPEG;
    encoder->colorspace = AVCOL_SPC_BT709;
    encoder->color_primaries = AVCOL_PRI_BT709;  // the sRGB primaries
    encoder->color_trc = AVCOL_TRC_BT709;        // what players expect of web video
    if (mux->oformat->flags & AVFMT_GLOBALHEADER) encoder->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;

    AVDictionary* codec_options = nullptr;
    av_dict_set(&codec_options, "preset", options.preset.c_str(), 0);
    av_dict_set(&codec_options, "crf", std::to_string(options.crf).c_str(), 0);
    const int err = avcodec_open2(encoder, codec, &codec_options);
    av_dict_free(&codec_options);
    if (err < 0) fail("cannot open the H.264 encoder", err);

    sws = sws_getContext(enc_width, enc_height, AV_PIX_FMT_RGBA, enc_width, enc_height, AV_PIX_FMT_YUV420P,
                         SWS_BILINEAR | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INP, nullptr, nullptr, nullptr);
    if (!sws) fail("cannot create the RGBA to YUV converter", AVERROR(EINVAL));
    // RGB in is full range; YUV out is BT.709 limited range, as tagged above.
    const int* bt709 = sws_getCoefficients(SWS_CS_ITU709);
    sws_setColorspaceDetails(sws, bt709, 1, bt709, 0, 0, 1 << 16, 1 << 16);

    yuv = av_frame_alloc();
    if (!yuv) fail("out of memory", AVERROR(ENOMEM));
    yuv->format = AV_PIX_FMT_YUV420P;
    yuv->width = enc_width;
    yuv->height = enc_height;
    yuv->color_range = AVCOL_RANGE_MPEG;
    yuv->colorspace = AVCOL_SPC_BT709;
    if (const int e = av_frame_get_buffer(yuv, 0); e < 0) fail("cannot allocate a frame", e);
  }

  void open_gif() {
    const AVCodec* codec = avcodec_find_encoder(AV_CODEC_ID_GIF);
    if (!codec) throw std::runtime_error("this FFmpeg has no GIF encoder, needed for .gif output");
    encoder = avcodec_alloc_context3(codec);
    if (!encoder) fail("out of memory", AVERROR(ENOMEM));
    encoder->width = enc_width;
    encoder->height = enc_height;
    encoder->pix_fmt = AV_PIX_FMT_PAL8;
    encoder->time_base = AVRational{1, 100};  // GIF delays are in hundredths of a second
    encoder->framerate = rate;
    encoder->sample_aspect_ratio = AVRational{1, 1};
    int err = avcodec_open2(encoder, codec, nullptr);
    if (err < 0) fail("cannot open the GIF encoder", err);

    graph = avfilter_graph_alloc();
    filtered = av_frame_alloc();
    if (!graph || !filtered) fail("out of memory", AVERROR(ENOMEM));
    const std::string source_args = fmt::format("video_size={}x{}:pix_fmt={}:time_base=1/100:pixel_aspect=1/1",
                                                enc_width, enc_height, static_cast<int>(AV_PIX_FMT_RGBA));
    err = avfilter_graph_create_filter(&source, avfilter_get_by_name("buffer"), "in", source_args.c_str(), nullptr,
                                       graph);
    if (err < 0) fail("cannot create the filter source", err);
    err = avfilter_graph_create_filter(&sink, avfilter_get_by_name("buffersink"), "out", nullptr, nullptr, graph);
    if (err < 0) fail("cannot create the filter sink", err);
    const std::array<AVPixelFormat, 2> sink_formats{AV_PIX_FMT_PAL8, AV_PIX_FMT_NONE};
    err = av_opt_set_int_list(sink, "pix_fmts", sink_formats.data(), AV_PIX_FMT_NONE, AV_OPT_SEARCH_CHILDREN);
    if (err < 0) fail("cannot set the filter sink format", err);

    AVFilterInOut* outputs = avfilter_inout_alloc();
    AVFilterInOut* inputs = avfilter_inout_alloc();
    if (!outputs || !inputs) {
      avfilter_inout_free(&outputs);
      avfilter_inout_free(&inputs);
      fail("out of memory", AVERROR(ENOMEM));
    }
    outputs->name = av_strdup("in");
    outputs->filter_ctx = source;
    inputs->name = av_strdup("out");
    inputs->filter_ctx = sink;
    // A palette per frame (stats_mode=single, new=1): the best colours for each frame, and
    // nothing accumulates over the clip. palettegen only sees the frame rounded to 5 bits per
    // channel (0 and 255 stay exact): with 32768 rather than up to 16 million distinct colours
    // its median cut runs several times faster, while paletteuse still maps the full-precision
    // frame. Ordered (Bayer) dither does not crawl from frame to frame the way error diffusion
    // does, and compresses better.
    const char* description =
        "[in]split[a][b];"
        "[a]lutrgb=r='clip(8*floor((val+4)/8),0,255)':g='clip(8*floor((val+4)/8),0,255)':"
        "b='clip(8*floor((val+4)/8),0,255)',palettegen=stats_mode=single[p];"
        "[b][p]paletteuse=new=1:dither=bayer:bayer_scale=3[out]";
    err = avfilter_graph_parse_ptr(graph, description, &inputs, &outputs, nullptr);
    avfilter_inout_free(&outputs);
    avfilter_inout_free(&inputs);
    if (err < 0) fail("cannot build the GIF palette filters", err);
    err = avfilter_graph_config(graph, nullptr);
    if (err < 0) fail("cannot configure the GIF palette filters", err);
  }

  // ---- encoding (encoder thread, then the caller's thread in finish) --------------------------

  std::int64_t gif_pts(std::int64_t frame) const { return std::llround(static_cast<double>(frame) * 100.0 / fps); }

  void encode(std::vector<std::uint8_t>& rgba) {
    const int stride = enc_width * 4;
    if (format == Format::Mp4) {
      // The encoder may still hold the previous picture: get a buffer of our own to write.
      if (const int e = av_frame_make_writable(yuv); e < 0) fail("cannot allocate a frame", e);
      const std::uint8_t* planes[4] = {rgba.data(), nullptr, nullptr, nullptr};
      const int strides[4] = {stride, 0, 0, 0};
      sws_scale(sws, planes, strides, 0, enc_height, yuv->data, yuv->linesize);
      yuv->pts = frames_encoded++;
      send(yuv);
      return;
    }
    // GIF: alpha is not part of the output (paletteuse would make low alpha transparent).
    for (std::size_t i = 3; i < rgba.size(); i += 4) rgba[i] = 255;
    AVFrame* frame = av_frame_alloc();
    if (!frame) fail("out of memory", AVERROR(ENOMEM));
    frame->format = AV_PIX_FMT_RGBA;
    frame->width = enc_width;
    frame->height = enc_height;
    frame->data[0] = rgba.data();
    frame->linesize[0] = stride;
    frame->pts = gif_pts(frames_encoded++);
    // Not reference-counted, so the filter graph copies it and `rgba` can be reused.
    const int err = av_buffersrc_add_frame_flags(source, frame, AV_BUFFERSRC_FLAG_KEEP_REF);
    av_frame_free(&frame);
    if (err < 0) fail("cannot filter a frame", err);
    drain_filters();
  }

  void drain_filters() {
    for (;;) {
      const int err = av_buffersink_get_frame(sink, filtered);
      if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return;
      if (err < 0) fail("cannot filter a frame", err);
      send(filtered);
      av_frame_unref(filtered);
    }
  }

  // Sends a frame (nullptr: end of stream) and writes every packet the encoder has ready.
  void send(const AVFrame* frame) {
    int err = avcodec_send_frame(encoder, frame);
    if (err < 0) fail("cannot encode a frame", err);
    for (;;) {
      err = avcodec_receive_packet(encoder, packet);
      if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) return;
      if (err < 0) fail("cannot encode a frame", err);
      if (format == Format::Gif) {
        // One packet per frame, in order; the GIF delay is the step to the next frame's time.
        packet->duration = gif_pts(packets_written + 1) - gif_pts(packets_written);
      } else if (packet->duration <= 0) {
        packet->duration = 1;
      }
      ++packets_written;
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      err = av_interleaved_write_frame(mux, packet);  // takes the packet's data
      if (err < 0) fail_write("cannot write to the file", err);
    }
  }

  void run() {
    for (;;) {
      std::vector<std::uint8_t> frame;
      {
        std::unique_lock lock(mutex);
        changed.wait(lock, [&] { return !pending.empty() || closing; });
        if (pending.empty()) return;
        frame = std::move(pending.front());
        pending.pop_front();
      }
      changed.notify_all();
      bool failed = false;
      {
        const std::lock_guard lock(mutex);
        failed = error != nullptr;
      }
      if (!failed) {
        try {
          encode(frame);
        } catch (...) {
          const std::lock_guard lock(mutex);
          error = std::current_exception();
        }
      }
      {
        const std::lock_guard lock(mutex);
        spare.push_back(std::move(frame));
      }
      changed.notify_all();
    }
  }

  // ---- caller side -----------------------------------------------------------------------------

  void queue(const std::uint8_t* rgba, int stride_bytes, bool bottom_up) {
    if (finished) throw std::logic_error("VideoWriter::write_frame after finish()");
    if (!rgba) throw std::invalid_argument("VideoWriter::write_frame: null pixel buffer");
    if (stride_bytes == 0) stride_bytes = 4 * width;
    if (stride_bytes < 4 * width) {
      throw std::invalid_argument(
          fmt::format("VideoWriter::write_frame: stride {} bytes is less than 4 * width {}", stride_bytes, width));
    }
    std::vector<std::uint8_t> buffer;
    {
      std::unique_lock lock(mutex);
      changed.wait(lock, [&] { return pending.size() < kQueueDepth || error; });
      if (error) std::rethrow_exception(error);
      if (!spare.empty()) {
        buffer = std::move(spare.back());
        spare.pop_back();
      }
    }
    const auto out_stride = static_cast<std::size_t>(enc_width) * 4;
    buffer.resize(out_stride * enc_height);
    for (int y = 0; y < height; ++y) {
      const std::uint8_t* src = rgba + static_cast<std::ptrdiff_t>(bottom_up ? height - 1 - y : y) * stride_bytes;
      std::uint8_t* dst = buffer.data() + y * out_stride;
      std::memcpy(dst, src, static_cast<std::size_t>(width) * 4);
      // Padding to even repeats the edge, so chroma at the border is not mixed with black.
      if (enc_width > width) std::memcpy(dst + width * 4, dst + (width - 1) * 4, 4);
    }
    if (enc_height > height) {
      std::memcpy(buffer.data() + height * out_stride, buffer.data() + (height - 1) * out_stride, out_stride);
    }
    {
      const std::lock_guard lock(mutex);
      pending.push_back(std::move(buffer));
    }
    ++frames_accepted;
    changed.notify_all();
  }

  void complete() {
    if (finished) throw std::logic_error("VideoWriter::finish called twice");
    stop_worker(/*discard=*/false);
    try {
      if (error) std::rethrow_exception(error);
      if (frames_accepted == 0) {
        throw std::runtime_error(fmt::format("writing the video '{}': no frames were written", path.string()));
      }
      if (format == Format::Gif) {
        const int err = av_buffersrc_add_frame_flags(source, nullptr, 0);
        if (err < 0) fail("cannot flush the GIF filters", err);
        drain_filters();
      }
      send(nullptr);
      int err = av_write_trailer(mux);
      if (err < 0) fail_write("cannot finish the file", err);
      err = avio_closep(&mux->pb);
      if (err < 0) fail_write("cannot close the file", err);
      release_ffmpeg();
      move_into_place();
    } catch (...) {
      release_ffmpeg();
      discard_temporary(temporary);
      finished = true;  // nothing left to clean up, and no second try
      throw;
    }
    finished = true;
  }

  // Data on disk before the rename, so a crash cannot leave a truncated file under the name.
  void move_into_place() { commit_temporary(temporary, path); }
};

VideoWriter::VideoWriter(const fs::path& path, int width, int height, double fps, VideoOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  const std::string extension = ascii_lower(path.extension().string());
  if (extension == ".mp4") {
    w.format = Format::Mp4;
  } else if (extension == ".gif") {
    w.format = Format::Gif;
  } else {
    throw_input(path, "", "unknown video format '{}' (expected .mp4 or .gif)", path.extension().string());
  }
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    throw_input(path, "", "video size {}x{} is out of range (expected 1 to 16384 pixels each way)", width, height);
  }
  if (!std::isfinite(fps) || fps <= 0 || fps > 1000) {
    throw_input(path, "", "frame rate {} is out of range (expected a number of frames per second above 0)", fps);
  }
  if (w.format == Format::Gif && fps > kGifMaxFps) {
    throw_input(path, "",
                "frame rate {} is too high for GIF (expected at most {}: GIF delays are in 1/100 s and "
                "browsers slow delays under 2/100 s to 1/10 s)",
                fps, kGifMaxFps);
  }
  if (w.format == Format::Mp4) {
    if (options.crf < 0 || options.crf > 51)
      throw_input(path, "", "crf {} is out of range (expected 0 to 51)", options.crf);
    static const std::array<const char*, 10> presets{"ultrafast", "superfast", "veryfast", "faster",   "fast",
                                                     "medium",    "slow",      "slower",   "veryslow", "placebo"};
    if (std::find(presets.begin(), presets.end(), options.preset) == presets.end()) {
      throw_input(path, "", "unknown x264 preset '{}' (expected one of {})", options.preset, fmt::join(presets, ", "));
    }
    if (options.threads < 0)
      throw_input(path, "", "threads {} is negative (expected 0 = automatic, or more)", options.threads);
  }
  w.width = width;
  w.height = height;
  w.enc_width = w.format == Format::Mp4 ? width + (width & 1) : width;
  w.enc_height = w.format == Format::Mp4 ? height + (height & 1) : height;
  w.fps = fps;
  w.rate = frame_rate(fps);

  // A symbolic link is written through to its target; a device or FIFO is refused (a muxer
  // seeks back to finish an MP4, and a rename would replace the device).
  const OutputPath target = resolve_output_path(path);
  if (target.write_through) throw_in_file(path, "is a device or FIFO (expected a path to a regular file for a video)");
  w.path = target.path;
  const fs::path folder = w.path.has_parent_path() ? w.path.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw_input(path, "", "cannot write: the folder '{}' does not exist (expected an existing folder)",
                folder.string());
  }

  quieten_ffmpeg_once();
  w.temporary = create_temporary_beside(w.path, folder);  // removed by ~Impl if anything below throws
  w.open(options);
  w.worker = std::thread([&w] { w.run(); });
}

VideoWriter::~VideoWriter() = default;
VideoWriter::VideoWriter(VideoWriter&&) noexcept = default;
VideoWriter& VideoWriter::operator=(VideoWriter&&) noexcept = default;

VideoWriter::Impl& VideoWriter::self() const {
  if (!impl_) throw std::logic_error("VideoWriter used after being moved from");
  return *impl_;
}

void VideoWriter::write_frame(const std::uint8_t* rgba, int stride_bytes, bool bottom_up) {
  self().queue(rgba, stride_bytes, bottom_up);
}

void VideoWriter::write_frame(const Image& image) {
  Impl& w = self();
  if (image.width != w.width || image.height != w.height) {
    throw std::invalid_argument(fmt::format("VideoWriter::write_frame: image is {}x{}, the video {}x{}", image.width,
                                            image.height, w.width, w.height));
  }
  w.queue(image.rgba.data(), image.stride(), false);
}

void VideoWriter::finish() { self().complete(); }

int VideoWriter::width() const { return self().width; }
int VideoWriter::height() const { return self().height; }
int VideoWriter::frames_written() const { return self().frames_accepted; }
const fs::path& VideoWriter::path() const { return self().path; }

}  // namespace osimskin::render
