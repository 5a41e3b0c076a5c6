// Netpbm (P2, P3, P5, P6) and PFM. Both are a short text header followed by raw
// samples; every header field is validated before any pixel memory is allocated.
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "io/codecs.hpp"
#include "keystone/error.hpp"

namespace keystone::detail {

namespace {

// Reads whitespace-separated header tokens, skipping '#' comments.
class HeaderReader {
 public:
  HeaderReader(std::span<const std::uint8_t> bytes, const std::string& name) : bytes_(bytes), name_(name) {}

  std::string token() {
    skip_space_and_comments();
    std::string t;
    while (pos_ < bytes_.size() && !std::isspace(bytes_[pos_]) && t.size() < 32) t.push_back(static_cast<char>(bytes_[pos_++]));
    if (t.empty()) throw InputError(name_ + ": truncated header");
    return t;
  }
  std::uint64_t unsigned_field(const char* what, std::uint64_t max) {
    const std::string t = token();
    std::uint64_t v = 0;
    for (char c : t) {
      if (c < '0' || c > '9') throw InputError(name_ + ": bad " + what + " '" + t + "' in header");
      v = v * 10 + static_cast<std::uint64_t>(c - '0');
      if (v > max) throw InputError(name_ + ": " + what + " " + t + " out of range");
    }
    return v;
  }
  // Exactly one whitespace byte separates the header from binary data.
  void end_of_header() {
    if (pos_ >= bytes_.size() || !std::isspace(bytes_[pos_])) throw InputError(name_ + ": truncated header");
    ++pos_;
  }
  std::span<const std::uint8_t> rest() const { return bytes_.subspan(pos_); }
  std::size_t position() const { return pos_; }
  void skip_space_and_comments() {
    while (pos_ < bytes_.size()) {
      if (bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      } else if (std::isspace(bytes_[pos_])) {
        ++pos_;
      } else {
        break;
      }
    }
  }

 private:
  std::span<const std::uint8_t> bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
};

constexpr std::uint64_t kMaxDimension = 1u << 20;

template <typename T>
void fill_samples(T& image, int channels, std::uint32_t maxval, bool ascii, HeaderReader& header,
                  const std::string& name) {
  const std::size_t samples = image.size() * static_cast<std::size_t>(channels);
  const bool wide = maxval > 255;
  auto store = [&](std::size_t i, std::uint32_t v) {
    if (v > maxval) throw InputError(name + ": sample " + std::to_string(v) + " above maxval");
    // Samples are rescaled to the full range of the pixel type.
    const std::uint32_t full = wide ? 65535u : 255u;
    const auto scaled = (maxval == full) ? v : (v * full + maxval / 2) / maxval;
    using Sample = std::conditional_t<std::is_same_v<typename T::Pixel, Gray16>, std::uint16_t, std::uint8_t>;
    reinterpret_cast<Sample*>(image.data())[i] = static_cast<Sample>(scaled);
  };
  if (ascii) {
    for (std::size_t i = 0; i < samples; ++i) store(i, static_cast<std::uint32_t>(header.unsigned_field("sample", 65535)));
    return;
  }
  header.end_of_header();
  const auto data = header.rest();
  const std::size_t bytes_per_sample = wide ? 2 : 1;
  if (data.size() < samples * bytes_per_sample) throw InputError(name + ": truncated pixel data");
  for (std::size_t i = 0; i < samples; ++i) {
    const std::uint32_t v = wide ? (std::uint32_t{data[2 * i]} << 8 | data[2 * i + 1]) : data[i];
    store(i, v);
  }
}

}  // namespace

bool is_pnm(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == '2' || bytes[1] == '3' || bytes[1] == '5' || bytes[1] == '6');
}

AnyImage decode_pnm(std::span<const std::uint8_t> bytes, const std::string& name) {
  HeaderReader header(bytes, name);
  const std::string magic = header.token();
  const bool colour = magic == "P3" || magic == "P6";
  const bool ascii = magic == "P2" || magic == "P3";
  const auto width = header.unsigned_field("width", kMaxDimension);
  const auto height = header.unsigned_field("height", kMaxDimension);
  const auto maxval = static_cast<std::uint32_t>(header.unsigned_field("maxval", 65535));
  require(maxval > 0, name + ": maxval must be positive");
  check_dimensions(width, height, name);
  // Enough bytes must follow for the declared size before any pixel memory is
  // taken: one or two per binary sample, at least two (digit, space) per ASCII one.
  const std::uint64_t samples = width * height * (colour ? 3 : 1);
  const std::uint64_t needed = ascii ? 2 * samples - 1 : samples * (maxval > 255 ? 2 : 1);
  require(bytes.size() - header.position() >= needed, name + ": truncated pixel data");
  const int w = static_cast<int>(width), h = static_cast<int>(height);
  if (maxval > 255) {
    require(!colour, name + ": 16-bit colour PNM is not supported (16-bit gray is)");
    Image<Gray16> image(w, h);
    fill_samples(image, 1, maxval, ascii, header, name);
    return image;
  }
  if (colour) {
    Image<Rgb8> image(w, h);
    fill_samples(image, 3, maxval, ascii, header, name);
    return image;
  }
  Image<Gray8> image(w, h);
  fill_samples(image, 1, maxval, ascii, header, name);
  return image;
}

template <typename T>
std::vector<std::uint8_t> encode_pnm(ImageView<const T> image) {
  constexpr bool colour = std::is_same_v<T, Rgb8>;
  constexpr bool wide = std::is_same_v<T, Gray16>;
  const std::string header = std::string(colour ? "P6" : "P5") + "\n" + std::to_string(image.width()) + " " +
                             std::to_string(image.height()) + "\n" + (wide ? "65535" : "255") + "\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  for (int y = 0; y < image.height(); ++y) {
    const T* row = image.row(y);
    for (int x = 0; x < image.width(); ++x) {
      if constexpr (colour) {
        bytes.insert(bytes.end(), {row[x].r, row[x].g, row[x].b});
      } else if constexpr (wide) {
        bytes.insert(bytes.end(), {static_cast<std::uint8_t>(row[x] >> 8), static_cast<std::uint8_t>(row[x] & 0xFF)});
      } else {
        bytes.push_back(row[x]);
      }
    }
  }
  return bytes;
}
template std::vector<std::uint8_t> encode_pnm(ImageView<const Gray8>);
template std::vector<std::uint8_t> encode_pnm(ImageView<const Rgb8>);
template std::vector<std::uint8_t> encode_pnm(ImageView<const Gray16>);

bool is_pfm(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= 2 && bytes[0] == 'P' && (bytes[1] == 'f' || bytes[1] == 'F');
}

Image<GrayF> decode_pfm(std::span<const std::uint8_t> bytes, const std::string& name) {
  HeaderReader header(bytes, name);
  const std::string magic = header.token();
  require(magic == "Pf", name + ": colour PFM (PF) is not supported; disparity maps are one-channel (Pf)");
  const auto width = header.unsigned_field("width", kMaxDimension);
  const auto height = header.unsigned_field("height", kMaxDimension);
  const std::string scale_text = header.token();
  char* end = nullptr;
  const double scale = std::strtod(scale_text.c_str(), &end);
  require(end != scale_text.c_str() && *end == '\0' && std::isfinite(scale) && scale != 0.0,
          name + ": bad PFM scale '" + scale_text + "' (its sign gives the byte order; it must be non-zero)");
  check_dimensions(width, height, name);
  header.end_of_header();
  const auto data = header.rest();
  const int w = static_cast<int>(width), h = static_cast<int>(height);
  require(data.size() >= static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4, name + ": truncated pixel data");
  const bool little = scale < 0;
  const bool swap = little != (std::endian::native == std::endian::little);
  Image<GrayF> image(w, h);
  constexpr float kUnknown = std::numeric_limits<float>::infinity();
  for (int y = 0; y < h; ++y) {
    float* row = image.row(h - 1 - y);  // PFM stores the bottom row first
    const std::uint8_t* src = data.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w) * 4;
    for (int x = 0; x < w; ++x) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, src + 4 * x, 4);
      if (swap) bits = __builtin_bswap32(bits);
      const float v = std::bit_cast<float>(bits);
      // +inf is Middlebury's "unknown"; -inf has no meaning in a disparity map.
      if (v == -kUnknown)
        throw InputError(name + ": -infinity at pixel (" + std::to_string(x) + ", " + std::to_string(h - 1 - y) +
                         "); a PFM disparity is finite, or +infinity (or NaN) where unknown");
      row[x] = std::isnan(v) ? kUnknown : v;
    }
  }
  return image;
}

std::vector<std::uint8_t> encode_pfm(ImageView<const GrayF> image) {
  static_assert(std::endian::native == std::endian::little, "the PFM writer assumes a little-endian host");
  const std::string header = "Pf\n" + std::to_string(image.width()) + " " + std::to_string(image.height()) + "\n-1\n";
  std::vector<std::uint8_t> bytes(header.begin(), header.end());
  const std::size_t row_bytes = static_cast<std::size_t>(image.width()) * 4;
  bytes.resize(header.size() + row_bytes * static_cast<std::size_t>(image.height()));
  std::uint8_t* dst = bytes.data() + header.size();
  for (int y = image.height() - 1; y >= 0; --y, dst += row_bytes) std::memcpy(dst, image.row(y), row_bytes);
  return bytes;
}

}  // namespace keystone::detail
