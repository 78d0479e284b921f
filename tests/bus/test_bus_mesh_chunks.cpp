// Mesh files as SCANFORGE_MESH chunks and back: every order, duplicates, losses, several meshes,
// zstd on and off, and claims that would make the reassembler allocate without bound.
#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bus/bus_samples.hpp"
#include "bus/mesh_chunks.hpp"
#include "bus/messages.hpp"

namespace sf::bus {
namespace {

using scanforge::mesh_chunk_t;
using Added = MeshReassembler::Added;

// A PLY-like file: a text header, then repetitive binary (so zstd has something to do).
std::vector<std::uint8_t> sample_file(std::size_t size, std::uint32_t seed = 1) {
  std::vector<std::uint8_t> file(size);
  std::mt19937 random(seed);
  for (std::size_t i = 0; i < size; ++i) file[i] = static_cast<std::uint8_t>((i % 64 < 48) ? i % 7 : random());
  return file;
}

std::vector<mesh_chunk_t> chunks_of(const std::vector<std::uint8_t>& file, std::int64_t mesh_id, bool zstd,
                                    int max_data = mesh_chunk_t::MAX_DATA) {
  ChunkingOptions options;
  options.zstd = zstd;
  options.max_data = max_data;
  std::vector<mesh_chunk_t> chunks;
  const Status s = make_mesh_chunks(file, mesh_id, "scan-20261216-190501.ply", 1000, options, chunks);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return chunks;
}

// Every chunk goes through the wire and the checked decoder, as scanmon gets it.
mesh_chunk_t over_the_wire(const mesh_chunk_t& chunk) {
  const test::Bytes bytes = test::encode(chunk);
  mesh_chunk_t got;
  const Status s = decode_mesh_chunk(bytes.data(), bytes.size(), got);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return got;
}

Added add(MeshReassembler& r, const mesh_chunk_t& chunk, std::string* error = nullptr) {
  std::string why;
  const Added added = r.add(over_the_wire(chunk), &why);
  if (error != nullptr) *error = why;
  return added;
}

class BusMeshChunksBoth : public ::testing::TestWithParam<bool> {};

TEST_P(BusMeshChunksBoth, ChunksCarryTheFileAndItsChecks) {
  const bool zstd = GetParam();
  const auto file = sample_file(200'000);
  const auto chunks = chunks_of(file, 77, zstd);
  ASSERT_FALSE(chunks.empty());
  std::size_t payload = 0;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    const mesh_chunk_t& c = chunks[i];
    EXPECT_EQ(c.index, static_cast<std::int32_t>(i));
    EXPECT_EQ(c.count, static_cast<std::int32_t>(chunks.size()));
    EXPECT_EQ(c.total_bytes, 200'000);
    EXPECT_EQ(static_cast<std::uint32_t>(c.file_crc32), crc32_of(file.data(), file.size()));
    EXPECT_EQ(c.compression, zstd ? std::int8_t{mesh_chunk_t::ZSTD} : std::int8_t{mesh_chunk_t::NONE});
    EXPECT_LE(c.size, mesh_chunk_t::MAX_DATA);
    EXPECT_GT(c.size, 0);
    EXPECT_EQ(static_cast<std::uint32_t>(c.crc32), crc32_of(c.data.data(), c.data.size()));
    payload += c.data.size();
  }
  if (zstd) {
    EXPECT_LT(payload, file.size() / 2) << "zstd should shrink a repetitive file";
  } else {
    EXPECT_EQ(chunks.size(), 4u);  // 200000 / 61440, rounded up
    EXPECT_EQ(payload, file.size());
  }
}

TEST_P(BusMeshChunksBoth, ReassemblesInAnyOrderWithDuplicates) {
  const auto file = sample_file(300'000, 2);
  auto chunks = chunks_of(file, 5, GetParam(), 20'000);
  ASSERT_GE(chunks.size(), 2u);
  std::vector<mesh_chunk_t> shuffled = chunks;
  shuffled.insert(shuffled.end(), chunks.begin(), chunks.begin() + 1);  // a duplicate, before or after completion
  std::mt19937 random(3);
  std::shuffle(shuffled.begin(), shuffled.end(), random);
  MeshReassembler r;
  int completed = 0, duplicates = 0;
  for (const mesh_chunk_t& c : shuffled) {
    const Added added = add(r, c);
    ASSERT_NE(added, Added::rejected);
    completed += added == Added::completed;
    duplicates += added == Added::duplicate;
  }
  EXPECT_EQ(completed, 1);
  EXPECT_EQ(duplicates, 1);
  MeshReassembler::File out;
  ASSERT_TRUE(r.take(out));
  EXPECT_EQ(out.mesh_id, 5);
  EXPECT_EQ(out.file_name, "scan-20261216-190501.ply");
  EXPECT_EQ(out.bytes, file);
  EXPECT_FALSE(r.take(out));
  EXPECT_EQ(r.incomplete(), 0u);
  EXPECT_EQ(add(r, chunks[1]), Added::duplicate) << "a late duplicate of a completed mesh starts nothing";
  EXPECT_EQ(r.incomplete(), 0u);
  EXPECT_FALSE(r.take(out));
}

TEST_P(BusMeshChunksBoth, TwentyPercentLossIsListedAndFilledIn) {
  const auto file = sample_file(500'000, 4);
  const auto chunks = chunks_of(file, 9, GetParam(), 4'000);
  ASSERT_GE(chunks.size(), 20u);
  MeshReassembler r;
  std::vector<std::int32_t> dropped;
  for (const mesh_chunk_t& c : chunks) {
    // Drops every fifth chunk, the last one included when it falls there, plus a run of two.
    const bool drop = c.index % 5 == 2 || c.index == 10 || c.index == 11;
    if (drop) {
      dropped.push_back(c.index);
      continue;
    }
    ASSERT_EQ(add(r, c), Added::new_chunk);
  }
  std::vector<std::int32_t> listed;
  for (const MeshReassembler::Missing& m : r.missing()) {
    EXPECT_EQ(m.mesh_id, 9);
    ASSERT_LE(m.first_chunk, m.last_chunk);
    for (std::int32_t i = m.first_chunk; i <= m.last_chunk; ++i) listed.push_back(i);
  }
  EXPECT_EQ(listed, dropped);
  // 10..12 is one run (12 is a fifth chunk too).
  const auto runs = r.missing();
  EXPECT_TRUE(
      std::any_of(runs.begin(), runs.end(), [](const auto& m) { return m.first_chunk == 10 && m.last_chunk == 12; }));
  EXPECT_EQ(r.missing(3).size(), 3u);

  for (std::size_t k = 0; k < dropped.size(); ++k) {
    const Added added = add(r, chunks[static_cast<std::size_t>(dropped[k])]);
    EXPECT_EQ(added, k + 1 == dropped.size() ? Added::completed : Added::new_chunk);
  }
  EXPECT_TRUE(r.missing().empty());
  MeshReassembler::File out;
  ASSERT_TRUE(r.take(out));
  EXPECT_EQ(out.bytes, file);
}

TEST_P(BusMeshChunksBoth, ACorruptedFileCrcIsRejectedAndTheMeshDropped) {
  const auto file = sample_file(100'000, 5);
  auto chunks = chunks_of(file, 11, GetParam());
  for (mesh_chunk_t& c : chunks) c.file_crc32 ^= 0x40;  // consistent across chunks, wrong for the file
  MeshReassembler r;
  std::string error;
  for (std::size_t i = 0; i + 1 < chunks.size(); ++i) ASSERT_EQ(add(r, chunks[i]), Added::new_chunk);
  EXPECT_EQ(add(r, chunks.back(), &error), Added::rejected);
  EXPECT_NE(error.find("file_crc32"), std::string::npos) << error;
  EXPECT_NE(error.find("mesh 11"), std::string::npos) << error;
  EXPECT_EQ(r.incomplete(), 0u);
  MeshReassembler::File out;
  EXPECT_FALSE(r.take(out));
}

INSTANTIATE_TEST_SUITE_P(Zstd, BusMeshChunksBoth, ::testing::Bool(),
                         [](const auto& test_info) { return test_info.param ? "Zstd" : "Plain"; });

TEST(BusMeshChunks, AnEmptyFileIsOneEmptyChunk) {
  for (const bool zstd : {false, true}) {
    const auto chunks = chunks_of({}, 1, zstd);
    ASSERT_EQ(chunks.size(), 1u);
    EXPECT_EQ(chunks[0].total_bytes, 0);
    if (!zstd) {
      EXPECT_EQ(chunks[0].size, 0);
    }
    MeshReassembler r;
    ASSERT_EQ(add(r, chunks[0]), Added::completed);
    MeshReassembler::File out;
    ASSERT_TRUE(r.take(out));
    EXPECT_TRUE(out.bytes.empty());
  }
}

TEST(BusMeshChunks, SeveralMeshesInterleaved) {
  const auto a = sample_file(90'000, 6), b = sample_file(150'000, 7);
  const auto ca = chunks_of(a, 100, false, 10'000), cb = chunks_of(b, 200, true, 10'000);
  MeshReassembler r;
  std::vector<std::int64_t> completed;
  for (std::size_t i = 0; i < std::max(ca.size(), cb.size()); ++i) {
    for (const auto* chunks : {&cb, &ca}) {
      if (i >= chunks->size()) continue;
      const Added added = add(r, (*chunks)[chunks->size() - 1 - i]);  // backwards
      ASSERT_NE(added, Added::rejected);
      if (added == Added::completed) completed.push_back((*chunks)[0].mesh_id);
    }
  }
  ASSERT_EQ(completed.size(), 2u);
  MeshReassembler::File first, second;
  ASSERT_TRUE(r.take(first));
  ASSERT_TRUE(r.take(second));
  EXPECT_EQ(first.mesh_id, completed[0]);
  EXPECT_EQ(first.mesh_id == 100 ? first.bytes : second.bytes, a);
  EXPECT_EQ(first.mesh_id == 100 ? second.bytes : first.bytes, b);
}

TEST(BusMeshChunks, InconsistentChunksAreRejected) {
  const auto file = sample_file(200'000, 8);
  const auto chunks = chunks_of(file, 3, false);
  MeshReassembler r;
  ASSERT_EQ(add(r, chunks[0]), Added::new_chunk);
  std::string error;
  mesh_chunk_t other_count = chunks[1];
  other_count.count += 1;
  EXPECT_EQ(add(r, other_count, &error), Added::rejected);
  EXPECT_NE(error.find("disagrees"), std::string::npos) << error;
  mesh_chunk_t other_name = chunks[1];
  other_name.file_name = "other.ply";
  EXPECT_EQ(add(r, other_name), Added::rejected);
  mesh_chunk_t altered = chunks[0];
  altered.data[0] ^= 1;
  altered.crc32 = static_cast<std::int32_t>(crc32_of(altered.data.data(), altered.data.size()));
  EXPECT_EQ(add(r, altered, &error), Added::rejected);
  EXPECT_NE(error.find("differs"), std::string::npos) << error;
  // The good chunks still complete it.
  for (std::size_t i = 1; i < chunks.size(); ++i) {
    EXPECT_EQ(add(r, chunks[i]), i + 1 == chunks.size() ? Added::completed : Added::new_chunk);
  }
  MeshReassembler::File out;
  ASSERT_TRUE(r.take(out));
  EXPECT_EQ(out.bytes, file);
  mesh_chunk_t reused = chunks[0];
  reused.file_crc32 ^= 1;
  EXPECT_EQ(add(r, reused, &error), Added::rejected) << "a completed mesh id with another file";
}

TEST(BusMeshChunks, HostileClaimsAreRejectedBeforeAnythingIsStored) {
  MeshReassembler r;
  std::string error;
  mesh_chunk_t huge = test::sample_chunk();
  huge.total_bytes = std::int64_t{1} << 40;
  EXPECT_EQ(add(r, huge, &error), Added::rejected);
  EXPECT_NE(error.find("claims 1099511627776 bytes"), std::string::npos) << error;

  mesh_chunk_t many = test::sample_chunk();
  many.total_bytes = kMaxMeshBytes;
  many.count = kMaxMeshChunks + 1;
  EXPECT_EQ(add(r, many, &error), Added::rejected);
  EXPECT_NE(error.find("count 65537"), std::string::npos) << error;

  mesh_chunk_t too_many_for_size = test::sample_chunk();  // 100 bytes cannot fill 101 chunks
  too_many_for_size.count = 101;
  EXPECT_EQ(add(r, too_many_for_size, &error), Added::rejected);
  mesh_chunk_t too_few_for_size = test::sample_chunk();  // 1 MB cannot fit 3 plain chunks
  too_few_for_size.total_bytes = 1'000'000;
  EXPECT_EQ(add(r, too_few_for_size, &error), Added::rejected);
  EXPECT_NE(error.find("count 3 is not in 17.."), std::string::npos) << error;
  EXPECT_EQ(r.incomplete(), 0u);

  // Chunks that together hold more than the file.
  mesh_chunk_t a = test::sample_chunk();
  a.total_bytes = 8;
  a.count = 2;
  a.index = 0;
  ASSERT_EQ(add(r, a), Added::new_chunk);
  mesh_chunk_t b = a;
  b.index = 1;
  EXPECT_EQ(add(r, b, &error), Added::rejected);
  EXPECT_NE(error.find("more than the 8 bytes"), std::string::npos) << error;

  MeshReassembler small(1000);
  mesh_chunk_t over = test::sample_chunk();
  over.total_bytes = 1001;
  EXPECT_EQ(add(small, over, &error), Added::rejected);
  EXPECT_NE(error.find("not in 0..1000"), std::string::npos) << error;
}

TEST(BusMeshChunks, AZstdFrameOfAnotherSizeIsRejected) {
  const auto file = sample_file(50'000, 9);
  auto chunks = chunks_of(file, 4, true);
  ASSERT_EQ(chunks.size(), 1u);
  chunks[0].total_bytes += 1;
  MeshReassembler r;
  std::string error;
  EXPECT_EQ(add(r, chunks[0], &error), Added::rejected);
  EXPECT_NE(error.find("zstd frame does not say it holds 50001 bytes"), std::string::npos) << error;

  auto garbage = chunks_of(file, 5, false, 1000);  // plain bytes flagged as zstd
  garbage.resize(1);
  garbage[0].count = 1;
  garbage[0].total_bytes = 1000;
  garbage[0].compression = mesh_chunk_t::ZSTD;
  EXPECT_EQ(add(r, garbage[0], &error), Added::rejected);
  EXPECT_NE(error.find("zstd"), std::string::npos) << error;
}

TEST(BusMeshChunks, TheMeshThatWaitedLongestMakesRoomForANewOne) {
  MeshReassembler r;
  const auto file = sample_file(10'000, 10);
  const auto n = static_cast<std::int64_t>(MeshReassembler::kMaxIncomplete);
  for (std::int64_t id = 1; id <= n; ++id) ASSERT_EQ(add(r, chunks_of(file, id, false, 1000)[0]), Added::new_chunk);
  // Mesh 1 gets another chunk: now mesh 2 is the one that has waited longest.
  ASSERT_EQ(add(r, chunks_of(file, 1, false, 1000)[1]), Added::new_chunk);
  ASSERT_EQ(add(r, chunks_of(file, n + 1, false, 1000)[0]), Added::new_chunk);
  EXPECT_EQ(r.incomplete(), MeshReassembler::kMaxIncomplete);
  std::vector<std::int64_t> ids;
  for (const auto& m : r.missing(1000)) {
    if (ids.empty() || ids.back() != m.mesh_id) ids.push_back(m.mesh_id);
  }
  EXPECT_EQ(std::count(ids.begin(), ids.end(), 2), 0) << "mesh 2 was evicted";
  EXPECT_EQ(std::count(ids.begin(), ids.end(), 1), 1);
  EXPECT_EQ(std::count(ids.begin(), ids.end(), n + 1), 1);
  // Mesh 2 is forgotten, not poisoned: its chunks start it afresh.
  EXPECT_EQ(add(r, chunks_of(file, 2, false, 1000)[3]), Added::new_chunk);
}

TEST(BusMeshChunks, BadRequestsToChunkAreRefused) {
  std::vector<mesh_chunk_t> out;
  const auto file = sample_file(70'000);
  ChunkingOptions options;
  EXPECT_EQ(make_mesh_chunks(file, 1, "a/b.ply", 0, options, out).code(), StatusCode::invalid_argument);
  EXPECT_EQ(make_mesh_chunks(file, 1, "", 0, options, out).code(), StatusCode::invalid_argument);
  options.max_data = 0;
  EXPECT_EQ(make_mesh_chunks(file, 1, "x.ply", 0, options, out).code(), StatusCode::invalid_argument);
  options.max_data = mesh_chunk_t::MAX_DATA + 1;
  EXPECT_EQ(make_mesh_chunks(file, 1, "x.ply", 0, options, out).code(), StatusCode::invalid_argument);
  options.max_data = 1;
  const Status many = make_mesh_chunks(file, 1, "x.ply", 0, options, out);
  EXPECT_EQ(many.code(), StatusCode::invalid_argument);
  EXPECT_NE(many.message().find("70000 chunks"), std::string::npos) << many.message();
  options = {};
  options.zstd = true;
  options.zstd_level = 99;
  EXPECT_EQ(make_mesh_chunks(file, 1, "x.ply", 0, options, out).code(), StatusCode::invalid_argument);
}

}  // namespace
}  // namespace sf::bus
