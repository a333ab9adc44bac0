// SecurityConfig: where a participant's DDS-Security files are, and the checks that make a bad
// setting an error instead of a participant that quietly runs without security. The backends turn
// the six files into their vendor's properties (fastdds_backend.cpp, cyclonedds_backend.cpp).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "scenebot/transport/transport.hpp"

namespace scenebot::transport {
namespace {

namespace fs = std::filesystem;

struct FileField {
  const char* name;
  std::string SecurityConfig::*path;
  const char* in_directory;  // its place in make_ca.sh's output; "%" is the identity's folder
};

// The six files in the order the DDS-Security specification lists their properties.
constexpr FileField kFiles[] = {
    {"identity_ca", &SecurityConfig::identity_ca, "identity_ca.pem"},
    {"identity_certificate", &SecurityConfig::identity_certificate, "%/cert.pem"},
    {"private_key", &SecurityConfig::private_key, "%/key.pem"},
    {"permissions_ca", &SecurityConfig::permissions_ca, "permissions_ca.pem"},
    {"governance", &SecurityConfig::governance, "governance.p7s"},
    {"permissions", &SecurityConfig::permissions, "%/permissions.p7s"},
};

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v == nullptr ? std::string() : std::string(v);
}

// An identity names a folder: no separators, no "." or "..".
bool plain_name(const std::string& s) {
  return !s.empty() && s != "." && s != ".." && s.find('/') == std::string::npos;
}

}  // namespace

bool SecurityConfig::enabled() const {
  if (!directory.empty()) return true;
  for (const auto& f : kFiles) {
    if (!(this->*f.path).empty()) return true;
  }
  return false;
}

SecurityConfig SecurityConfig::resolved() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("transport config: security: " + what); };
  SecurityConfig out = *this;
  if (!enabled()) return out;
  if (!directory.empty() && !identity.empty() && !plain_name(identity)) {
    fail("identity '" + identity + "' is not a folder name in " + directory);
  }
  for (const auto& f : kFiles) {
    std::string& path = out.*f.path;
    if (path.empty()) {
      const std::string rel = f.in_directory;
      const bool per_identity = rel.front() == '%';
      if (directory.empty()) {
        fail(std::string(f.name) + " is not set (give all six files, or a directory: SCENEBOT_SECURITY_DIR or "
             "transport.security.dir)");
      }
      if (per_identity && identity.empty()) {
        fail("directory " + directory + " is set but no identity is (SCENEBOT_SECURITY_IDENTITY or "
             "transport.security.identity: one of the folders make_ca.sh wrote there, e.g. policy)");
      }
      path = (fs::path(directory) / (per_identity ? identity + rel.substr(1) : rel)).string();
    }
    path = fs::absolute(path).lexically_normal().string();
  }
  return out;
}

SecurityConfig SecurityConfig::from_environment() {
  SecurityConfig s;
  s.directory = env("SCENEBOT_SECURITY_DIR");
  s.identity = env("SCENEBOT_SECURITY_IDENTITY");
  return s;
}

void SecurityConfig::validate() const {
  if (!enabled()) {
    if (!identity.empty()) {
      throw std::invalid_argument("transport config: security: identity '" + identity +
                                  "' is set but no directory is (SCENEBOT_SECURITY_DIR or transport.security.dir)");
    }
    return;
  }
  const SecurityConfig r = resolved();
  for (const auto& f : kFiles) {
    const std::string& path = r.*f.path;
    auto fail = [&](const std::string& why) {
      throw std::invalid_argument("transport config: security." + std::string(f.name) + " " + path + ": " + why);
    };
    std::error_code ec;
    if (!fs::exists(path, ec)) fail("no such file");
    if (!fs::is_regular_file(path, ec)) fail("not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("cannot be read (permissions?)");
    if (in.peek() == std::ifstream::traits_type::eof()) fail("is empty");
  }
}

}  // namespace scenebot::transport
