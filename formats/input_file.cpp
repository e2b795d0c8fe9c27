#include "formats/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>
#include <vector>

#include "formats/error.hpp"

namespace teamgrasp::formats {

namespace {

std::string mib(std::uint64_t bytes) {
  std::ostringstream os;
  os << bytes << " bytes (" << (bytes >> 20) << " MiB)";
  return os.str();
}

std::string kind_of(mode_t m) {
  if (S_ISDIR(m)) return "is a directory, not a file";
  if (S_ISCHR(m)) return "is a character device (such as /dev/zero or /dev/null), not a file";
  if (S_ISBLK(m)) return "is a block device, not a file";
  if (S_ISFIFO(m)) return "is a FIFO (named pipe), not a file";
  if (S_ISSOCK(m)) return "is a socket, not a file";
  return "is not a regular file";
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens without blocking (a FIFO would block an ordinary open) and checks
// what the descriptor refers to; returns the reason it cannot be read.
std::optional<std::string> open_checked(const std::string& path, std::uint64_t max_bytes, const std::string& what,
                                        Fd& f, std::uint64_t& size) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return std::string("does not exist");
    if (errno == ENOTDIR) return std::string("does not exist (a folder on its path is a file)");
    return std::string("cannot be read: ") + std::strerror(errno);
  }
  if (!S_ISREG(st.st_mode)) return kind_of(st.st_mode);
  f.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (f.fd < 0) return std::string("cannot be read: ") + std::strerror(errno);
  if (::fstat(f.fd, &st) != 0) return std::string("cannot be read: ") + std::strerror(errno);
  if (!S_ISREG(st.st_mode)) return kind_of(st.st_mode);
  size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes)
    return "is " + std::to_string(size) + " bytes, over the limit of " + mib(max_bytes) + " for " + what;
  return std::nullopt;
}

}  // namespace

std::optional<std::string> input_file_problem(const std::string& path, std::uint64_t max_bytes,
                                              const std::string& what) {
  Fd f;
  std::uint64_t size = 0;
  return open_checked(path, max_bytes, what, f, size);
}

std::string not_a_regular_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return "";
  return kind_of(st.st_mode);
}

void check_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  if (auto why = input_file_problem(path, max_bytes, what)) throw InputError(path, "", "cannot open file (" + what + "): it " + *why);
}

std::string read_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes) {
  Fd f;
  std::uint64_t size = 0;
  if (auto why = open_checked(path, max_bytes, what, f, size))
    throw InputError(path, "", "cannot open file (" + what + "): it " + *why);
  std::string out;
  out.reserve(static_cast<std::size_t>(size));
  std::vector<char> buf(1 << 16);
  for (;;) {
    const ssize_t n = ::read(f.fd, buf.data(), buf.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path, "", "cannot read " + what + ": " + std::strerror(errno));
    }
    if (n == 0) break;
    out.append(buf.data(), static_cast<std::size_t>(n));
    if (out.size() > max_bytes)
      throw InputError(path, "", "cannot read " + what + ": it grew past the limit of " + mib(max_bytes) +
                                     " while being read");
  }
  return out;
}

std::optional<std::size_t> invalid_utf8_offset(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  std::size_t i = 0;
  while (i < n) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if (c >= 0xC2 && c <= 0xDF) len = 2, cp = c & 0x1F;
    else if (c >= 0xE0 && c <= 0xEF) len = 3, cp = c & 0x0F;
    else if (c >= 0xF0 && c <= 0xF4) len = 4, cp = c & 0x07;
    else return i;
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      if ((p[i + k] & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (p[i + k] & 0x3F);
    }
    if ((len == 3 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) || (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)))
      return i;
    i += len;
  }
  return std::nullopt;
}

std::string line_column(const std::string& text, std::size_t offset) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(col);
}

std::string printable(const std::string& s, std::size_t max_bytes) {
  std::string out;
  static const char* hex = "0123456789abcdef";
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (out.size() >= max_bytes) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7F) out += static_cast<char>(c);
    else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

// ---- OctoMap ---------------------------------------------------------------

namespace {

// The checks of check_octomap_file, over the file's bytes read once.
class OctomapCheck {
 public:
  OctomapCheck(const std::string& path, std::string data)
      : path_(path), data_(std::move(data)), binary_(path.size() > 3 && path.compare(path.size() - 3, 3, ".bt") == 0) {}

  void run() {
    header();
    tree();
    if (nodes_ != size_)
      fail("the header announces " + std::to_string(size_) + " nodes, the tree holds " +
           (nodes_ > size_ ? "more" : std::to_string(nodes_)));
    if (pos_ != data_.size()) fail(std::to_string(data_.size() - pos_) + " bytes follow the end of the tree");
  }

 private:
  [[noreturn]] void fail(const std::string& m) const { throw InputError(path_, "", "not a readable OctoMap file: " + m); }

  bool next_line(std::string& line) {
    if (pos_ >= data_.size()) return false;
    const std::size_t e = data_.find('\n', pos_);
    const std::size_t end = e == std::string::npos ? data_.size() : e;
    line = data_.substr(pos_, std::min<std::size_t>(end - pos_, 256));
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos_ = e == std::string::npos ? data_.size() : e + 1;
    return true;
  }

  void header() {
    const std::string magic = binary_ ? "# Octomap OcTree binary file" : "# Octomap OcTree file";
    std::string line;
    if (!next_line(line) || line.compare(0, magic.size(), magic) != 0)
      fail("the first line must be \"" + magic + "\" (got \"" + printable(line, 60) + "\")");
    std::string id;
    bool have_size = false, have_res = false, have_data = false;
    double res = 0;
    while (next_line(line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      std::string key;
      ls >> key;
      if (key == "data") {
        have_data = true;
        break;
      }
      if (key == "id") ls >> id;
      else if (key == "size") have_size = read_size(ls, line);
      else if (key == "res") have_res = read_resolution(ls, line, res);
      else fail("unknown header line \"" + printable(line, 60) + "\" (expected id, size, res, data)");
    }
    if (id != "OcTree") fail("the header's id is \"" + printable(id, 60) + "\", expected \"OcTree\"");
    if (!have_size) fail("the header has no size line");
    if (!have_res) fail("the header has no res line");
    if (!(std::isfinite(res) && res >= limits::kMinOctomapResolution && res <= limits::kMaxOctomapResolution)) {
      std::ostringstream os;
      os << "the resolution " << res << " m is outside [" << limits::kMinOctomapResolution << ", "
         << limits::kMaxOctomapResolution << "] m";
      fail(os.str());
    }
    if (!have_data) fail("the header ends without a \"data\" line: the file holds no tree");
    if (size_ == 0) fail("the tree is empty (size 0); leave out /environment/octomap for an environment without one");
  }

  bool read_size(std::istringstream& ls, const std::string& line) {
    std::string v;
    ls >> v;
    if (v.empty() || v.size() > 12 || v.find_first_not_of("0123456789") != std::string::npos)
      fail("header line \"" + printable(line, 60) + "\": the size is not a node count");
    size_ = std::stoull(v);
    return true;
  }

  bool read_resolution(std::istringstream& ls, const std::string& line, double& res) const {
    std::string v;
    ls >> v;
    char* end = nullptr;
    res = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0') fail("header line \"" + printable(line, 60) + "\": the resolution is not a number");
    return true;
  }

  // The tree, depth first, with an explicit stack (a hostile file cannot
  // make this recurse): per node of depth d, the depths of its inner children.
  void tree() {
    std::vector<int> stack{0};
    nodes_ = 1;  // the root
    start_ = pos_;
    while (!stack.empty()) {
      const int d = stack.back();
      stack.pop_back();
      if (binary_) binary_node(d, stack);
      else full_node(d, stack);
      if (nodes_ > size_ + 8) break;  // reported by run()
    }
  }

  [[noreturn]] void truncated() const {
    fail("the tree is truncated at byte " + std::to_string(pos_) + " (" + std::to_string(pos_ - start_) +
         " bytes of data; the header announces " + std::to_string(size_) + " nodes)");
  }
  [[noreturn]] void too_deep() const {
    fail("the tree is deeper than " + std::to_string(limits::kOctomapDepth) + " levels");
  }

  // .bt: two bytes per node, two bits per child (none set: unknown, one set: a
  // leaf, both: an inner node).
  void binary_node(int d, std::vector<int>& stack) {
    if (pos_ + 2 > data_.size()) truncated();
    const auto a = static_cast<unsigned char>(data_[pos_]), b = static_cast<unsigned char>(data_[pos_ + 1]);
    pos_ += 2;
    for (int i = 0; i < 8; ++i) {
      const unsigned char byte = i < 4 ? a : b;
      const int k = i % 4;
      const bool lo = (byte >> (2 * k)) & 1, hi = (byte >> (2 * k + 1)) & 1;
      if (!lo && !hi) continue;  // unknown: no child
      ++nodes_;
      if (lo && hi) {
        if (d + 1 >= limits::kOctomapDepth) too_deep();
        stack.push_back(d + 1);
      } else if (d + 1 > limits::kOctomapDepth) {
        too_deep();
      }
    }
  }

  // .ot: per node its float value and a byte of child flags.
  void full_node(int d, std::vector<int>& stack) {
    if (pos_ + 5 > data_.size()) truncated();
    float v;
    std::memcpy(&v, data_.data() + pos_, sizeof v);
    if (!std::isfinite(v)) fail("node value at byte " + std::to_string(pos_) + " is not a finite number");
    const auto children = static_cast<unsigned char>(data_[pos_ + 4]);
    pos_ += 5;
    for (int i = 0; i < 8; ++i)
      if ((children >> i) & 1) {
        if (d + 1 > limits::kOctomapDepth) too_deep();
        ++nodes_;
        stack.push_back(d + 1);
      }
  }

  const std::string& path_;
  const std::string data_;
  const bool binary_;
  std::size_t pos_ = 0, start_ = 0;
  unsigned long long size_ = 0, nodes_ = 0;
};

}  // namespace

void check_octomap_file(const std::string& path) {
  OctomapCheck(path, read_input_file(path, "an OctoMap file", limits::kOctomapFileBytes)).run();
}

}  // namespace teamgrasp::formats
