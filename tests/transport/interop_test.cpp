// Cross-process, cross-vendor tests of the typed transport over loopback DDS. Each test case runs
// in its own domain id (given by CMake as --domain on the command line via SCENEBOT_TEST_DOMAIN).
#include <gtest/gtest.h>

#include <cstdlib>
#include <regex>
#include <string>

#include "../support/process.hpp"

using namespace std::chrono_literals;
using scenebot::testing::Process;

namespace {

int domain() {
  const char* d = std::getenv("SCENEBOT_TEST_DOMAIN");
  return d ? std::atoi(d) : 77;
}

std::string probe() { return scenebot::testing::bin_dir() + "/scenebot-dds-probe"; }

// Extracts "<label> A of B" as {A, B}.
std::pair<int, int> counts(const std::string& out, const std::string& label) {
  std::smatch m;
  if (std::regex_search(out, m, std::regex(label + " (\\d+) of (\\d+)"))) return {std::stoi(m[1]), std::stoi(m[2])};
  return {-1, -1};
}

struct Pair {
  const char* writer;
  const char* reader;
};
std::string name(const testing::TestParamInfo<Pair>& info) {
  return std::string(info.param.writer) + "_to_" + info.param.reader;
}
const Pair kPairs[] = {{"fastdds", "fastdds"}, {"cyclonedds", "cyclonedds"}, {"fastdds", "cyclonedds"},
                       {"cyclonedds", "fastdds"}};

class Interop : public testing::TestWithParam<Pair> {
 protected:
  std::vector<std::string> args(const char* mode, const char* vendor) const {
    return {probe(), mode, "--dds", vendor, "--domain", std::to_string(domain())};
  }
};

// Every IDL type, every field: client (writer vendor) -> server (reader vendor) -> back, compared.
TEST_P(Interop, EveryTypeRoundTripsFieldForField) {
  auto server_args = args("server", GetParam().reader);
  Process server(server_args);
  Process client(args("client", GetParam().writer));
  const int client_rc = client.wait(60s);
  const int server_rc = server.wait(10s);
  SCOPED_TRACE("client:\n" + client.output() + "\nserver:\n" + server.output());
  const auto [equal, total] = counts(client.output(), "round trips equal");
  EXPECT_EQ(client_rc, 0);
  EXPECT_EQ(server_rc, 0);
  EXPECT_GT(total, 0);
  EXPECT_EQ(equal, total);
  const auto [echoed, expected] = counts(server.output(), "echoed");
  EXPECT_EQ(echoed, expected);
  EXPECT_EQ(echoed, total);
}

// A reader that joins after 10 latched samples were written receives all 10, in order.
TEST_P(Interop, LateJoinerGetsTenOfTenLatched) {
  auto w = args("latched-writer", GetParam().writer);
  w.insert(w.end(), {"--count", "10"});
  Process writer(w);
  ASSERT_TRUE(writer.wait_for_output("published 10", 20s)) << writer.output();
  auto r = args("latched-reader", GetParam().reader);
  r.insert(r.end(), {"--count", "10"});
  Process reader(r);
  const int reader_rc = reader.wait(40s);
  const int writer_rc = writer.wait(10s);
  SCOPED_TRACE("writer:\n" + writer.output() + "\nreader:\n" + reader.output());
  EXPECT_EQ(counts(reader.output(), "received"), std::make_pair(10, 10));
  EXPECT_EQ(reader_rc, 0);
  EXPECT_EQ(writer_rc, 0);
}

// 20,000-point clouds at 10 Hz for 5 s on sensor QoS: all 50 arrive, intact.
TEST_P(Interop, PointCloudStreamLosesNothing) {
  auto r = args("cloud-reader", GetParam().reader);
  Process reader(r);
  Process writer(args("cloud-writer", GetParam().writer));
  const int writer_rc = writer.wait(60s);
  const int reader_rc = reader.wait(20s);
  SCOPED_TRACE("writer:\n" + writer.output() + "\nreader:\n" + reader.output());
  EXPECT_EQ(counts(reader.output(), "received"), std::make_pair(50, 50));
  EXPECT_EQ(writer_rc, 0);
  EXPECT_EQ(reader_rc, 0);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Interop, testing::ValuesIn(kPairs), name);

}  // namespace
