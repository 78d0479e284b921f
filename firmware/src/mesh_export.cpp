#include "firmware/mesh_export.hpp"

#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>

#include <Eigen/Geometry>

#include "base/atomic_file.hpp"
#include "base/quote.hpp"

namespace sf::fw {
namespace {

constexpr const char* kFormatHint = "; use .ply, .stl or .obj";

Status write_failure(StatusCode code, const std::string& name, const std::string& cause) {
  return {code, "cannot write mesh " + escape_text(name) + ": " + cause};
}

// Explicit byte order, so the files are the same whatever the host's endianness.
void put_u16_le(unsigned char* p, std::uint16_t v) {
  p[0] = static_cast<unsigned char>(v);
  p[1] = static_cast<unsigned char>(v >> 8);
}
void put_u32_le(unsigned char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
void put_f32_le(unsigned char* p, float v) { put_u32_le(p, std::bit_cast<std::uint32_t>(v)); }
void put_vec3_le(unsigned char* p, const Eigen::Vector3f& v) {
  for (int i = 0; i < 3; ++i) put_f32_le(p + 4 * i, v[i]);
}

// Each writer returns false on the first failed write, with errno saying why.
bool put(std::FILE* file, const void* data, std::size_t size) { return std::fwrite(data, 1, size, file) == size; }
bool put(std::FILE* file, const std::string& text) { return put(file, text.data(), text.size()); }

bool write_ply(const pipe::Mesh& mesh, std::FILE* file) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(mesh.vertices.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "element face " +
      std::to_string(mesh.triangles.size()) + "\nproperty list uchar uint vertex_indices\nend_header\n";
  if (!put(file, header)) return false;
  std::array<unsigned char, 24> vertex;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    put_vec3_le(vertex.data(), mesh.vertices[i]);
    put_vec3_le(vertex.data() + 12, mesh.normals[i]);
    if (!put(file, vertex.data(), vertex.size())) return false;
  }
  std::array<unsigned char, 13> face;
  face[0] = 3;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) put_u32_le(face.data() + 1 + 4 * k, t[k]);
    if (!put(file, face.data(), face.size())) return false;
  }
  return true;
}

bool write_stl(const pipe::Mesh& mesh, std::FILE* file) {
  // Readers take a header starting with "solid" for ASCII STL, so this one must not.
  std::array<unsigned char, 84> header{};
  constexpr char kHeader[] = "binary STL written by scanforge";
  std::memcpy(header.data(), kHeader, sizeof(kHeader) - 1);
  put_u32_le(header.data() + 80, static_cast<std::uint32_t>(mesh.triangles.size()));
  if (!put(file, header.data(), header.size())) return false;
  std::array<unsigned char, 50> facet;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f& a = mesh.vertices[t[0]];
    const Eigen::Vector3f& b = mesh.vertices[t[1]];
    const Eigen::Vector3f& c = mesh.vertices[t[2]];
    Eigen::Vector3f normal = (b - a).cross(c - a);
    const float norm = normal.norm();
    // A zero-area facet gets the zero normal, which readers take as "compute it yourself".
    normal = norm > 0.0f ? Eigen::Vector3f(normal / norm) : Eigen::Vector3f::Zero();
    put_vec3_le(facet.data(), normal);
    put_vec3_le(facet.data() + 12, a);
    put_vec3_le(facet.data() + 24, b);
    put_vec3_le(facet.data() + 36, c);
    put_u16_le(facet.data() + 48, 0);
    if (!put(file, facet.data(), facet.size())) return false;
  }
  return true;
}

// One OBJ line, built in place. Numbers use to_chars: shortest round-trip text, and no locale
// (printf would write "0,5" under a German locale).
class ObjLine {
 public:
  void text(const char* s) {
    while (*s) push(*s++);
  }
  template <typename T>
  void number(T value) {
    const auto result = std::to_chars(buffer_.data() + size_, buffer_.data() + buffer_.size(), value);
    size_ = static_cast<std::size_t>(result.ptr - buffer_.data());
  }
  void push(char c) {
    if (size_ < buffer_.size()) buffer_[size_++] = c;
  }
  bool put_to(std::FILE* file) {
    push('\n');
    const bool ok = put(file, buffer_.data(), size_);
    size_ = 0;
    return ok;
  }

 private:
  std::array<char, 128> buffer_{};  // a line holds at most 3 floats or 6 integers
  std::size_t size_ = 0;
};

bool put_obj_vec3(std::FILE* file, ObjLine& line, const char* tag, const Eigen::Vector3f& v) {
  line.text(tag);
  for (int i = 0; i < 3; ++i) {
    line.push(' ');
    line.number(v[i]);
  }
  return line.put_to(file);
}

bool write_obj(const pipe::Mesh& mesh, std::FILE* file) {
  if (!put(file, "# scanforge mesh: " + std::to_string(mesh.vertices.size()) + " vertices, " +
                     std::to_string(mesh.triangles.size()) + " triangles\n"))
    return false;
  ObjLine line;
  for (const auto& v : mesh.vertices)
    if (!put_obj_vec3(file, line, "v", v)) return false;
  for (const auto& n : mesh.normals)
    if (!put_obj_vec3(file, line, "vn", n)) return false;
  for (const auto& t : mesh.triangles) {
    line.push('f');
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t index = std::uint64_t{t[k]} + 1;  // OBJ counts from 1
      line.push(' ');
      line.number(index);
      line.text("//");
      line.number(index);
    }
    if (!line.put_to(file)) return false;
  }
  return true;
}

bool write_body(const pipe::Mesh& mesh, MeshFormat format, std::FILE* file) {
  switch (format) {
    case MeshFormat::ply: return write_ply(mesh, file);
    case MeshFormat::stl: return write_stl(mesh, file);
    case MeshFormat::obj: return write_obj(mesh, file);
  }
  errno = EINVAL;
  return false;
}

}  // namespace

Status mesh_format_for_path(const std::string& path, MeshFormat& format_out) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
    return write_failure(StatusCode::invalid_argument, path, std::string("no file extension") + kFormatHint);
  const std::string extension = path.substr(dot);
  std::string lower = extension;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == ".ply") {
    format_out = MeshFormat::ply;
  } else if (lower == ".stl") {
    format_out = MeshFormat::stl;
  } else if (lower == ".obj") {
    format_out = MeshFormat::obj;
  } else {
    return write_failure(StatusCode::invalid_argument, path, "unknown extension '" + extension + "'" + kFormatHint);
  }
  return Status::ok();
}

Status check_mesh(const pipe::Mesh& mesh, const std::string& name) {
  constexpr std::size_t kMaxCount = std::numeric_limits<std::uint32_t>::max();
  if (mesh.normals.size() != mesh.vertices.size())
    return write_failure(StatusCode::invalid_argument, name,
                         "the mesh has " + std::to_string(mesh.vertices.size()) + " vertices but " +
                             std::to_string(mesh.normals.size()) + " normals");
  if (mesh.vertices.size() > kMaxCount || mesh.triangles.size() > kMaxCount)
    return write_failure(StatusCode::invalid_argument, name, "the mesh has more than 2^32-1 vertices or triangles");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite() || !mesh.normals[i].allFinite())
      return write_failure(StatusCode::invalid_argument, name, "vertex " + std::to_string(i) + " is not finite");
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (const std::uint32_t index : mesh.triangles[i])
      if (index >= mesh.vertices.size())
        return write_failure(StatusCode::invalid_argument, name,
                             "triangle " + std::to_string(i) + " refers to vertex " + std::to_string(index) +
                                 " but the mesh has " + std::to_string(mesh.vertices.size()) + " vertices");
  return Status::ok();
}

Status write_mesh(const pipe::Mesh& mesh, MeshFormat format, std::FILE* file, const std::string& name) {
  if (Status checked = check_mesh(mesh, name); !checked) return checked;
  errno = 0;
  if (write_body(mesh, format, file) && std::fflush(file) == 0) return Status::ok();
  const int err = errno != 0 ? errno : EIO;
  return write_failure(StatusCode::io_error, name, std::strerror(err));
}

Status write_mesh(const pipe::Mesh& mesh, const std::string& path) {
  MeshFormat format;
  if (Status picked = mesh_format_for_path(path, format); !picked) return picked;
  // Reject a bad mesh before touching the disk.
  if (Status checked = check_mesh(mesh, path); !checked) return checked;
  std::string error;
  if (!write_file_atomic(
          path, "mesh", [&](std::FILE* file) { return write_body(mesh, format, file); }, error))
    return {StatusCode::io_error, error};
  return Status::ok();
}

}  // namespace sf::fw
