// Read speed of the bag layer: MB/s of sensor_msgs/PointCloud2 payload (the
// data[] bytes) decoded to PointCloud from an MCAP file, on one core, with
// chunks uncompressed or zstd-compressed. The file is written first by a small
// writer here (mcap.dev/spec records, CDR little-endian), into the temp directory.
//   bench_bag_read [clouds=40] [points_per_cloud=120000] [repeats=3]
// Issue 14's target: >= 200 MB/s.

#include <unistd.h>
#include <zstd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"

namespace {

void put_u8(std::string& s, std::uint8_t v) { s.push_back(static_cast<char>(v)); }
template <typename T>
void put(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}
void put_str(std::string& s, const std::string& v) {
  put<std::uint32_t>(s, static_cast<std::uint32_t>(v.size()));
  s += v;
}
void record(std::string& out, std::uint8_t op, const std::string& body) {
  put_u8(out, op);
  put<std::uint64_t>(out, body.size());
  out += body;
}

// CDR (little-endian, aligned from byte 4) of a PointCloud2 with float32 x y z intensity.
std::string cloud_cdr(std::uint32_t n, std::uint32_t seed) {
  std::string s = {0, 1, 0, 0};
  auto align = [&](std::size_t a) {
    while ((s.size() - 4) % a) s.push_back(0);
  };
  auto u32 = [&](std::uint32_t v) {
    align(4);
    put(s, v);
  };
  auto str = [&](const std::string& v) {
    u32(static_cast<std::uint32_t>(v.size() + 1));
    s += v;
    s.push_back(0);
  };
  u32(1000);  // stamp.sec (int32, same bytes)
  u32(seed);
  str("lidar");
  u32(1);
  u32(n);
  u32(4);
  const char* names[4] = {"x", "y", "z", "intensity"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    str(names[i]);
    u32(4 * i);
    put_u8(s, 7);
    u32(1);
  }
  put_u8(s, 0);
  u32(16);
  u32(16 * n);
  u32(16 * n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float p[4] = {0.001f * static_cast<float>(i % 1000), 0.002f * static_cast<float>(i % 777),
                        0.5f + 0.0001f * static_cast<float>(seed), static_cast<float>(i & 255)};
    s.append(reinterpret_cast<const char*>(p), 16);
  }
  put_u8(s, 1);
  return s;
}

std::string write_mcap(int clouds, std::uint32_t points, bool zstd) {
  std::string out("\x89MCAP0\r\n", 8);
  std::string b;
  put_str(b, "ros2");
  put_str(b, "bench_bag_read");
  record(out, 0x01, b);
  b.clear();
  put<std::uint16_t>(b, 1);
  put_str(b, "sensor_msgs/msg/PointCloud2");
  put_str(b, "ros2msg");
  put_str(b, "");
  record(out, 0x03, b);
  b.clear();
  put<std::uint16_t>(b, 1);
  put<std::uint16_t>(b, 1);
  put_str(b, "/points");
  put_str(b, "cdr");
  put<std::uint32_t>(b, 0);
  record(out, 0x04, b);
  for (int k = 0; k < clouds; ++k) {
    std::string m;
    put<std::uint16_t>(m, 1);
    put<std::uint32_t>(m, static_cast<std::uint32_t>(k));
    put<std::uint64_t>(m, 1000000000000ull + static_cast<std::uint64_t>(k) * 100000000ull);
    put<std::uint64_t>(m, 1000000000000ull + static_cast<std::uint64_t>(k) * 100000000ull);
    m += cloud_cdr(points, static_cast<std::uint32_t>(k));
    std::string recs;
    record(recs, 0x05, m);
    // One message per chunk (the usual layout for large clouds).
    std::string c;
    put<std::uint64_t>(c, 0);
    put<std::uint64_t>(c, 0);
    put<std::uint64_t>(c, recs.size());
    put<std::uint32_t>(c, 0);  // no CRC
    if (zstd) {
      std::string z(ZSTD_compressBound(recs.size()), '\0');
      z.resize(ZSTD_compress(z.data(), z.size(), recs.data(), recs.size(), 1));
      put_str(c, "zstd");
      put<std::uint64_t>(c, z.size());
      c += z;
    } else {
      put_str(c, "");
      put<std::uint64_t>(c, recs.size());
      c += recs;
    }
    record(out, 0x06, c);
  }
  b.clear();
  put<std::uint32_t>(b, 0);
  record(out, 0x0F, b);
  b.clear();
  put<std::uint64_t>(b, 0);
  put<std::uint64_t>(b, 0);
  put<std::uint32_t>(b, 0);
  record(out, 0x02, b);
  out += std::string("\x89MCAP0\r\n", 8);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rescuemap;
  const int clouds = argc > 1 ? bench::parse_number<int>(argv[1], "clouds", 1, 100000) : 40;
  const auto points = argc > 2 ? bench::parse_number<std::uint32_t>(argv[2], "points_per_cloud", 1, 10000000) : 120000u;
  const int repeats = argc > 3 ? bench::parse_number<int>(argv[3], "repeats", 1, 100) : 3;
  for (bool zstd : {false, true}) {
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() / ("bench_bag_read_" + std::to_string(::getpid()) + (zstd ? "_zstd" : "") + ".mcap");
    {
      const std::string bytes = write_mcap(clouds, points, zstd);
      std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    double best = 1e300;
    std::size_t payload = 0, pts = 0;
    for (int r = 0; r < repeats; ++r) {
      payload = pts = 0;
      const auto t0 = std::chrono::steady_clock::now();
      auto bag = open_bag(path);
      bag->read([&](const BagMessageView& m) {
        const DecodedPointCloud2 d = decode_point_cloud2(m, "bench");
        payload += d.payload_bytes;
        pts += d.cloud.size();
        return true;
      });
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf("mcap %-5s: %d clouds x %u points, %.1f MB payload, best of %d: %.3f s = %.0f MB/s (%zu points)\n",
                zstd ? "zstd" : "none", clouds, points, static_cast<double>(payload) * 1e-6, repeats, best,
                static_cast<double>(payload) * 1e-6 / best, pts);
    std::filesystem::remove(path);
  }
  return 0;
}
