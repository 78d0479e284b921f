#include "firmware/mesh_export.hpp"

#include <array>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "base/atomic_file.hpp"

namespace sf::fw {
namespace {

namespace fs = std::filesystem;

// A tetrahedron, counter-clockwise from outside, with values that do not round-trip through
// short decimals, and an odd vertex that no triangle uses.
pipe::Mesh make_mesh() {
  pipe::Mesh mesh;
  mesh.vertices = {{0.1f, 0.2f, 0.3f},
                   {1.2345678f, -0.3f, 0.25f},
                   {0.4f, 1.1f, -3.25e-5f},
                   {0.5f, 0.6f, 1234.5f},
                   {-7.0f, 1e-30f, 3.0e7f}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  for (const auto& v : mesh.vertices) mesh.normals.push_back((v - Eigen::Vector3f(0.5f, 0.5f, 0.5f)).normalized());
  return mesh;
}

// A fresh directory per test, removed afterwards.
class MeshExport : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "sf_mesh_export_XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr) << std::strerror(errno);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    return names;
  }
  fs::path dir_;
};

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::uint32_t u32_le(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(i)]);
  return v;
}
std::uint16_t u16_le(const std::string& b, std::size_t at) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(b[at]) | (static_cast<unsigned char>(b[at + 1]) << 8));
}
float f32_le(const std::string& b, std::size_t at) {
  const std::uint32_t bits = u32_le(b, at);
  float v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
Eigen::Vector3f vec3_le(const std::string& b, std::size_t at) {
  return {f32_le(b, at), f32_le(b, at + 4), f32_le(b, at + 8)};
}

std::string expected_ply_header(std::size_t vertices, std::size_t faces) {
  return "ply\n"
         "format binary_little_endian 1.0\n"
         "element vertex " +
         std::to_string(vertices) +
         "\n"
         "property float x\nproperty float y\nproperty float z\n"
         "property float nx\nproperty float ny\nproperty float nz\n"
         "element face " +
         std::to_string(faces) +
         "\n"
         "property list uchar uint vertex_indices\n"
         "end_header\n";
}

TEST_F(MeshExport, PlyRoundTripsWithTheExactHeader) {
  const pipe::Mesh mesh = make_mesh();
  const Status status = write_mesh(mesh, path("m.ply"));
  ASSERT_TRUE(status.is_ok()) << status.message();
  const std::string bytes = read_all(path("m.ply"));
  const std::string header = expected_ply_header(mesh.vertices.size(), mesh.triangles.size());
  ASSERT_EQ(bytes.substr(0, header.size()), header);
  ASSERT_EQ(bytes.size(), header.size() + 24 * mesh.vertices.size() + 13 * mesh.triangles.size());
  std::size_t at = header.size();
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i, at += 24) {
    EXPECT_EQ(vec3_le(bytes, at), mesh.vertices[i]) << "vertex " << i;
    EXPECT_EQ(vec3_le(bytes, at + 12), mesh.normals[i]) << "normal " << i;
  }
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i, at += 13) {
    EXPECT_EQ(static_cast<unsigned char>(bytes[at]), 3u);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(u32_le(bytes, at + 1 + 4 * k), mesh.triangles[i][k]);
  }
}

TEST_F(MeshExport, StlHasOneFiftyByteFacetPerTriangleWithItsNormal) {
  const pipe::Mesh mesh = make_mesh();
  const Status status = write_mesh(mesh, path("m.stl"));
  ASSERT_TRUE(status.is_ok()) << status.message();
  const std::string bytes = read_all(path("m.stl"));
  ASSERT_EQ(bytes.size(), 84 + 50 * mesh.triangles.size());
  EXPECT_NE(bytes.substr(0, 5), "solid") << "a binary STL header must not look like ASCII STL";
  EXPECT_EQ(u32_le(bytes, 80), mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const std::size_t at = 84 + 50 * i;
    const auto& t = mesh.triangles[i];
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_EQ(vec3_le(bytes, at + 12 + 12 * k), mesh.vertices[t[k]]) << "facet " << i << " corner " << k;
    const Eigen::Vector3f expected =
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).normalized();
    EXPECT_LT((vec3_le(bytes, at) - expected).norm(), 1e-6f) << "facet " << i;
    EXPECT_EQ(u16_le(bytes, at + 48), 0u);
  }
}

TEST_F(MeshExport, ObjRoundTripsExactly) {
  const pipe::Mesh mesh = make_mesh();
  const Status status = write_mesh(mesh, path("m.obj"));
  ASSERT_TRUE(status.is_ok()) << status.message();
  std::istringstream in(read_all(path("m.obj")));
  pipe::Mesh back;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v" || tag == "vn") {
      std::string x, y, z;
      fields >> x >> y >> z;
      const Eigen::Vector3f v(std::strtof(x.c_str(), nullptr), std::strtof(y.c_str(), nullptr),
                              std::strtof(z.c_str(), nullptr));
      (tag == "v" ? back.vertices : back.normals).push_back(v);
    } else if (tag == "f") {
      std::array<std::uint32_t, 3> t{};
      for (auto& index : t) {
        std::string ref;
        fields >> ref;
        const std::size_t slashes = ref.find("//");
        ASSERT_NE(slashes, std::string::npos) << line;
        ASSERT_EQ(ref.substr(0, slashes), ref.substr(slashes + 2)) << "vertex and normal index differ: " << line;
        index = static_cast<std::uint32_t>(std::stoul(ref.substr(0, slashes)) - 1);
      }
      back.triangles.push_back(t);
    } else {
      FAIL() << "unexpected line: " << line;
    }
  }
  EXPECT_EQ(back.vertices, mesh.vertices);
  EXPECT_EQ(back.normals, mesh.normals);
  EXPECT_EQ(back.triangles, mesh.triangles);
}

TEST_F(MeshExport, ExtensionIsCaseInsensitive) {
  const pipe::Mesh mesh = make_mesh();
  ASSERT_TRUE(write_mesh(mesh, path("m.PLY")).is_ok());
  ASSERT_TRUE(write_mesh(mesh, path("m.Stl")).is_ok());
  ASSERT_TRUE(write_mesh(mesh, path("m.OBJ")).is_ok());
  EXPECT_EQ(read_all(path("m.PLY")).substr(0, 4), "ply\n");
  EXPECT_EQ(read_all(path("m.Stl")).size(), 84 + 50 * mesh.triangles.size());
  EXPECT_EQ(read_all(path("m.OBJ")).substr(0, 1), "#");
}

TEST_F(MeshExport, UnknownExtensionIsAnErrorNamingIt) {
  const Status status = write_mesh(make_mesh(), path("m.xyz"));
  ASSERT_FALSE(status.is_ok());
  EXPECT_EQ(status.code(), StatusCode::invalid_argument);
  EXPECT_NE(status.message().find(path("m.xyz")), std::string::npos) << status.message();
  EXPECT_NE(status.message().find("'.xyz'"), std::string::npos) << status.message();
  EXPECT_EQ(status.message().find('\n'), std::string::npos);
  EXPECT_TRUE(entries().empty()) << "nothing may be written";

  const Status none = write_mesh(make_mesh(), path("scan.d/mesh"));
  ASSERT_FALSE(none.is_ok());
  EXPECT_NE(none.message().find("no file extension"), std::string::npos) << none.message();
}

TEST_F(MeshExport, OverwritesAnExistingTarget) {
  { std::ofstream(path("m.stl")) << "old"; }
  ASSERT_TRUE(write_mesh(make_mesh(), path("m.stl")).is_ok());
  EXPECT_EQ(read_all(path("m.stl")).size(), 84 + 50 * make_mesh().triangles.size());
  EXPECT_EQ(entries(), std::vector<std::string>{"m.stl"}) << "no temporary file may be left";
}

TEST_F(MeshExport, NewFileGetsTheUmaskModeAndAReplacedFileKeepsItsMode) {
  const mode_t old_mask = umask(027);
  const Status fresh = write_mesh(make_mesh(), path("new.ply"));
  umask(old_mask);
  ASSERT_TRUE(fresh.is_ok()) << fresh.message();
  struct stat st {};
  ASSERT_EQ(stat(path("new.ply").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);

  { std::ofstream(path("kept.ply")) << "old"; }
  ASSERT_EQ(chmod(path("kept.ply").c_str(), 0604), 0);
  ASSERT_TRUE(write_mesh(make_mesh(), path("kept.ply")).is_ok());
  ASSERT_EQ(stat(path("kept.ply").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0604u);
  EXPECT_GT(st.st_size, 3);
}

TEST_F(MeshExport, SymlinkIsWrittenThroughNotReplaced) {
  std::filesystem::create_directories(path("store"));
  { std::ofstream(path("store/m.stl")) << "old"; }
  std::filesystem::create_symlink("store/m.stl", path("latest.stl"));
  ASSERT_TRUE(write_mesh(make_mesh(), path("latest.stl")).is_ok());
  EXPECT_TRUE(std::filesystem::is_symlink(path("latest.stl")));
  EXPECT_EQ(read_all(path("store/m.stl")).size(), 84 + 50 * make_mesh().triangles.size());
  std::vector<std::string> stored;
  for (const auto& e : fs::directory_iterator(path("store"))) stored.push_back(e.path().filename().string());
  EXPECT_EQ(stored, std::vector<std::string>{"m.stl"}) << "no temporary file may be left";
}

TEST_F(MeshExport, DanglingSymlinkIsWrittenThroughToItsTarget) {
  std::filesystem::create_directories(path("store"));
  std::filesystem::create_symlink("store/new.ply", path("next.ply"));  // relative, to a file not made yet
  ASSERT_TRUE(write_mesh(make_mesh(), path("next.ply")).is_ok());
  EXPECT_TRUE(std::filesystem::is_symlink(path("next.ply")));
  EXPECT_TRUE(std::filesystem::is_regular_file(path("store/new.ply")));
  EXPECT_EQ(output_target(path("next.ply")), path("store/new.ply"));
  EXPECT_EQ(output_target(path("plain.ply")), path("plain.ply"));
}

// Caps the size of files this process may write, so that a write fails half-way as on a full
// disk. SIGXFSZ is ignored so that the write returns EFBIG instead of killing the test.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = old_;
    limit.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &limit) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
  bool ok_ = false;
};

TEST_F(MeshExport, ExistingTargetSurvivesAWriteThatFailsHalfWay) {
  const std::string target = path("m.ply");
  { std::ofstream(target) << "precious"; }
  // Big enough that the data outgrows stdio's buffer and the cap bites mid-file.
  pipe::Mesh mesh;
  for (int i = 0; i < 20000; ++i) {
    mesh.vertices.emplace_back(static_cast<float>(i), 0.0f, 0.0f);
    mesh.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  for (std::uint32_t i = 0; i + 2 < 20000; i += 3) mesh.triangles.push_back({i, i + 1, i + 2});
  Status status;
  {
    FileSizeLimit limit(4096);
    ASSERT_TRUE(limit.ok()) << "cannot set RLIMIT_FSIZE";
    status = write_mesh(mesh, target);
  }
  ASSERT_FALSE(status.is_ok());
  EXPECT_EQ(status.code(), StatusCode::io_error);
  EXPECT_EQ(status.message(), "cannot write mesh " + target + ": " + std::strerror(EFBIG));
  EXPECT_EQ(read_all(target), "precious");
  EXPECT_EQ(entries(), std::vector<std::string>{"m.ply"}) << "the temporary file must be removed";
}

TEST_F(MeshExport, InvalidMeshIsRejectedBeforeTouchingTheTarget) {
  const std::string target = path("m.obj");
  { std::ofstream(target) << "precious"; }
  pipe::Mesh mesh = make_mesh();
  mesh.triangles.push_back({0, 1, 9});
  const Status status = write_mesh(mesh, target);
  ASSERT_FALSE(status.is_ok());
  EXPECT_EQ(status.code(), StatusCode::invalid_argument);
  EXPECT_NE(status.message().find("triangle 4 refers to vertex 9"), std::string::npos) << status.message();
  EXPECT_EQ(read_all(target), "precious");
  EXPECT_EQ(entries().size(), 1u);

  mesh = make_mesh();
  mesh.normals.pop_back();
  const Status normals = write_mesh(mesh, target);
  ASSERT_FALSE(normals.is_ok());
  EXPECT_NE(normals.message().find("5 vertices but 4 normals"), std::string::npos) << normals.message();
}

TEST_F(MeshExport, MissingDirectoryIsAnErrorNamingThePath) {
  const std::string target = path("no/such/dir/m.ply");
  const Status status = write_mesh(make_mesh(), target);
  ASSERT_FALSE(status.is_ok());
  EXPECT_EQ(status.message(), "cannot write mesh " + target + ": " + std::strerror(ENOENT));
}

TEST(MeshExportStream, DiskFullIsReportedAsNoSpaceLeftOnDevice) {
  if (access("/dev/full", W_OK) != 0) GTEST_SKIP() << "/dev/full is absent or not writable";
  for (const MeshFormat format : {MeshFormat::ply, MeshFormat::stl, MeshFormat::obj}) {
    std::FILE* full = std::fopen("/dev/full", "wb");
    ASSERT_NE(full, nullptr) << std::strerror(errno);
    const Status status = write_mesh(make_mesh(), format, full, "/dev/full");
    std::fclose(full);
    ASSERT_FALSE(status.is_ok());
    EXPECT_EQ(status.code(), StatusCode::io_error);
    EXPECT_EQ(status.message(), "cannot write mesh /dev/full: No space left on device");
  }
}

TEST(MeshExportStream, EmptyMeshIsAValidFile) {
  char* data = nullptr;
  std::size_t size = 0;
  std::FILE* memory = open_memstream(&data, &size);
  ASSERT_NE(memory, nullptr);
  const Status status = write_mesh(pipe::Mesh{}, MeshFormat::ply, memory, "memory");
  std::fclose(memory);
  const std::string bytes(data, size);
  std::free(data);
  ASSERT_TRUE(status.is_ok()) << status.message();
  EXPECT_EQ(bytes, expected_ply_header(0, 0));
}

}  // namespace
}  // namespace sf::fw
