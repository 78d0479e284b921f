#include "hal/replay/png_depth.hpp"

#include <fcntl.h>
#include <png.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "base/quote.hpp"

namespace sf::hal::replay {
namespace {

// libpng's allocations for one file. Bump allocation, reset before each file; free() of an arena
// block is a no-op. Requests that do not fit go to malloc and are counted.
struct Arena {
  unsigned char* base = nullptr;
  std::size_t size = 0;
  std::size_t used = 0;
  std::uint64_t fallbacks = 0;
};

png_voidp arena_malloc(png_structp png, png_alloc_size_t bytes) {
  auto* arena = static_cast<Arena*>(png_get_mem_ptr(png));
  constexpr std::size_t kAlign = alignof(std::max_align_t);
  const std::size_t rounded = (bytes + kAlign - 1) & ~(kAlign - 1);
  if (rounded >= bytes && arena->size - arena->used >= rounded) {
    void* block = arena->base + arena->used;
    arena->used += rounded;
    return block;
  }
  ++arena->fallbacks;
  return std::malloc(bytes);
}

void arena_free(png_structp png, png_voidp ptr) {
  auto* arena = static_cast<Arena*>(png_get_mem_ptr(png));
  const auto p = reinterpret_cast<std::uintptr_t>(ptr);
  const auto base = reinterpret_cast<std::uintptr_t>(arena->base);
  if (p >= base && p < base + arena->size) return;  // reclaimed by the next reset
  std::free(ptr);
}

// A file read through a fixed buffer (no FILE*, whose open allocates).
struct FileReader {
  int fd = -1;
  unsigned char* buf = nullptr;
  std::size_t cap = 0;
  std::size_t pos = 0;
  std::size_t len = 0;
  int err = 0;  // errno of a failed read
  bool eof = false;
};

std::size_t file_read(FileReader* r, unsigned char* out, std::size_t n) {
  std::size_t done = 0;
  while (done < n) {
    if (r->pos == r->len) {
      if (r->eof || r->err != 0) break;
      const ssize_t got = ::read(r->fd, r->buf, r->cap);
      if (got < 0) {
        if (errno == EINTR) continue;
        r->err = errno;
        break;
      }
      if (got == 0) {
        r->eof = true;
        break;
      }
      r->pos = 0;
      r->len = static_cast<std::size_t>(got);
    }
    const std::size_t take = std::min(n - done, r->len - r->pos);
    std::memcpy(out + done, r->buf + r->pos, take);
    r->pos += take;
    done += take;
  }
  return done;
}

enum class Outcome { ok, not_png, truncated, read_error, libpng_error, wrong_format, wrong_size };

// Everything the C-style decode touches lives here, in memory reached through one pointer, so
// that nothing held in a local variable can be clobbered by libpng's longjmp.
struct DecodeJob {
  FileReader file;
  Arena* arena = nullptr;
  bool header_only = false;
  int expect_width = 0;
  int expect_height = 0;
  png_bytep* rows = nullptr;
  png_structp png = nullptr;
  png_infop info = nullptr;
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  int interlace = 0;
  Outcome outcome = Outcome::ok;
  char message[256] = {};
};

void on_png_error(png_structp png, png_const_charp msg) {
  auto* job = static_cast<DecodeJob*>(png_get_error_ptr(png));
  if (job->outcome == Outcome::ok) job->outcome = Outcome::libpng_error;
  std::snprintf(job->message, sizeof job->message, "%s", msg);
  png_longjmp(png, 1);
}

// Warnings are about ancillary chunks (bad CRC on tEXt, unknown sRGB profile, ...): they cannot
// change the depth values, so they are not printed to stderr.
void on_png_warning(png_structp, png_const_charp) {}

void on_png_read(png_structp png, png_bytep out, png_size_t n) {
  auto* job = static_cast<DecodeJob*>(png_get_io_ptr(png));
  if (file_read(&job->file, out, n) != n) {
    job->outcome = job->file.err != 0 ? Outcome::read_error : Outcome::truncated;
    png_error(png, "file ends early");
  }
}

void destroy_png(DecodeJob* job) {
  png_destroy_read_struct(&job->png, job->info != nullptr ? &job->info : nullptr, nullptr);
}

// The libpng part, C style: no C++ object with a destructor is alive across setjmp/longjmp.
void run_decode(DecodeJob* job) {
  png_byte sig[8];
  const std::size_t got = file_read(&job->file, sig, sizeof sig);
  if (got < sizeof sig) {
    if (job->file.err != 0) {
      job->outcome = Outcome::read_error;
    } else {
      job->outcome = (got > 0 && png_sig_cmp(sig, 0, got) == 0) ? Outcome::truncated : Outcome::not_png;
    }
    return;
  }
  if (png_sig_cmp(sig, 0, sizeof sig) != 0) {
    job->outcome = Outcome::not_png;
    return;
  }
  job->png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, job, on_png_error, on_png_warning, job->arena,
                                      arena_malloc, arena_free);
  if (job->png == nullptr) {
    job->outcome = Outcome::libpng_error;
    std::snprintf(job->message, sizeof job->message, "libpng could not start");
    return;
  }
  job->info = png_create_info_struct(job->png);
  if (job->info == nullptr) {
    job->outcome = Outcome::libpng_error;
    std::snprintf(job->message, sizeof job->message, "libpng could not start");
    destroy_png(job);
    return;
  }
  if (setjmp(png_jmpbuf(job->png))) {
    destroy_png(job);
    return;
  }
  png_set_read_fn(job->png, job, on_png_read);
  png_set_sig_bytes(job->png, static_cast<int>(sizeof sig));
  png_set_user_limits(job->png, PngDepthDecoder::kMaxSide, PngDepthDecoder::kMaxSide);
  // libpng 1.6 mallocs the whole declared length of these chunks (up to 2 GB, for a 64-byte
  // file) before reading them; the chunk malloc limit only warns. Depth needs none of them, so
  // they are skipped unread, as unknown chunks are: 5 bytes (name and NUL) per entry.
  static constexpr png_byte kSkipped[] = "tEXt\0zTXt\0iTXt\0iCCP\0eXIf\0sPLT\0pCAL\0sCAL";
  static_assert(sizeof kSkipped == 8 * 5);
  png_set_keep_unknown_chunks(job->png, PNG_HANDLE_CHUNK_NEVER, kSkipped, 8);
  // Caps what libpng may still decompress into one buffer; no chunk a depth image needs is near it.
  png_set_chunk_malloc_max(job->png, PngDepthDecoder::kArenaBytes);
  png_read_info(job->png, job->info);
  job->width = png_get_image_width(job->png, job->info);
  job->height = png_get_image_height(job->png, job->info);
  job->bit_depth = png_get_bit_depth(job->png, job->info);
  job->color_type = png_get_color_type(job->png, job->info);
  job->interlace = png_get_interlace_type(job->png, job->info);
  if (job->bit_depth != 16 || job->color_type != PNG_COLOR_TYPE_GRAY) {
    job->outcome = Outcome::wrong_format;
  } else if (!job->header_only && (job->width != static_cast<png_uint_32>(job->expect_width) ||
                                   job->height != static_cast<png_uint_32>(job->expect_height))) {
    job->outcome = Outcome::wrong_size;
  } else if (!job->header_only) {
    if constexpr (std::endian::native == std::endian::little) png_set_swap(job->png);  // PNG is big-endian
    png_set_interlace_handling(job->png);
    png_read_update_info(job->png, job->info);
    png_read_image(job->png, job->rows);
    png_read_end(job->png, nullptr);  // checks the chunks after the image, up to IEND
  }
  destroy_png(job);
}

}  // namespace

std::string png_format_name(int bit_depth, int color_type) {
  const char* colour = nullptr;
  switch (color_type) {
    case PNG_COLOR_TYPE_GRAY: colour = "grey"; break;
    case PNG_COLOR_TYPE_GRAY_ALPHA: colour = "grey+alpha"; break;
    case PNG_COLOR_TYPE_RGB: colour = "RGB"; break;
    case PNG_COLOR_TYPE_RGB_ALPHA: colour = "RGBA"; break;
    case PNG_COLOR_TYPE_PALETTE: colour = "palette"; break;
    default: return std::to_string(bit_depth) + "-bit colour type " + std::to_string(color_type);
  }
  return std::to_string(bit_depth) + "-bit " + colour;
}

struct PngDepthDecoder::State {
  std::unique_ptr<std::max_align_t[]> arena_storage;
  std::vector<unsigned char> read_buffer;
  std::vector<png_bytep> rows;
  Arena arena;
};

PngDepthDecoder::PngDepthDecoder() : state_(std::make_unique<State>()) {
  constexpr std::size_t kBlocks = kArenaBytes / sizeof(std::max_align_t);
  state_->arena_storage = std::make_unique<std::max_align_t[]>(kBlocks);
  state_->arena.base = reinterpret_cast<unsigned char*>(state_->arena_storage.get());
  state_->arena.size = kBlocks * sizeof(std::max_align_t);
  state_->read_buffer.resize(kReadBufferBytes);
}

PngDepthDecoder::~PngDepthDecoder() = default;

void PngDepthDecoder::reserve_rows(int max_height) {
  if (max_height > 0) state_->rows.assign(static_cast<std::size_t>(max_height), nullptr);
}

std::uint64_t PngDepthDecoder::heap_fallbacks() const { return state_->arena.fallbacks; }

namespace {

// Opens, runs the decode and turns its outcome into a Status. Allocates only on error paths.
Status decode_file(const char* path, DecodeJob& job, Arena& arena, std::vector<unsigned char>& read_buffer) {
  job.file.fd = ::open(path, O_RDONLY | O_CLOEXEC);
  if (job.file.fd < 0) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR) return {StatusCode::not_found, escape_text(path) + ": no such file"};
    return {StatusCode::io_error, escape_text(path) + ": cannot open: " + std::strerror(err)};
  }
  job.file.buf = read_buffer.data();
  job.file.cap = read_buffer.size();
  job.arena = &arena;
  arena.used = 0;
  run_decode(&job);
  ::close(job.file.fd);

  switch (job.outcome) {
    case Outcome::ok: return Status::ok();
    case Outcome::not_png: return {StatusCode::corrupt_data, escape_text(path) + ": not a PNG file (bad signature)"};
    case Outcome::truncated: return {StatusCode::corrupt_data, escape_text(path) + ": truncated PNG (file ends early)"};
    case Outcome::read_error:
      return {StatusCode::io_error, escape_text(path) + ": read failed: " + std::strerror(job.file.err)};
    case Outcome::libpng_error:
      return {StatusCode::corrupt_data, escape_text(path) + ": corrupt PNG: " + escape_text(job.message)};
    case Outcome::wrong_format:
      return {StatusCode::corrupt_data,
              escape_text(path) + " is " + png_format_name(job.bit_depth, job.color_type) + ", expected 16-bit grey"};
    case Outcome::wrong_size:
      return {StatusCode::corrupt_data, escape_text(path) + " is " + std::to_string(job.width) + "x" +
                                            std::to_string(job.height) + ", expected " +
                                            std::to_string(job.expect_width) + "x" + std::to_string(job.expect_height)};
  }
  return {StatusCode::corrupt_data, escape_text(path) + ": unreadable PNG"};
}

}  // namespace

Status PngDepthDecoder::read_header(const char* path, PngHeader& out) {
  DecodeJob job;
  job.header_only = true;
  Status status = decode_file(path, job, state_->arena, state_->read_buffer);
  if (!status) return status;
  out.width = static_cast<int>(job.width);
  out.height = static_cast<int>(job.height);
  out.bit_depth = job.bit_depth;
  out.color_type = job.color_type;
  out.interlaced = job.interlace != PNG_INTERLACE_NONE;
  return status;
}

Status PngDepthDecoder::decode(const char* path, pipe::ImageView<std::uint16_t> dst) {
  if (dst.empty() || dst.height > static_cast<int>(state_->rows.size())) {
    return {StatusCode::invalid_argument, escape_text(path) + ": decoder has rows for " +
                                              std::to_string(state_->rows.size()) + " lines, image has " +
                                              std::to_string(dst.height) + " (call reserve_rows at open)"};
  }
  for (int y = 0; y < dst.height; ++y)
    state_->rows[static_cast<std::size_t>(y)] = reinterpret_cast<png_bytep>(dst.row(y));
  DecodeJob job;
  job.expect_width = dst.width;
  job.expect_height = dst.height;
  job.rows = state_->rows.data();
  return decode_file(path, job, state_->arena, state_->read_buffer);
}

}  // namespace sf::hal::replay
