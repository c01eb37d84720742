#include "mic/base/io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <thread>

namespace mic::base {

namespace {
std::string join_message(const std::string& file, const std::string& field, const std::string& message) {
  std::string out = file;
  if (!field.empty()) out += ": " + field;
  return out + ": " + message;
}

const char* type_name(nlohmann::json::value_t t) {
  using V = nlohmann::json::value_t;
  switch (t) {
    case V::object: return "an object";
    case V::array: return "an array";
    case V::string: return "a string";
    case V::boolean: return "a boolean";
    case V::number_integer:
    case V::number_unsigned: return "an integer";
    case V::number_float: return "a number";
    case V::null: return "null";
    default: return "a value";
  }
}

bool type_matches(const nlohmann::json& v, nlohmann::json::value_t t) {
  using V = nlohmann::json::value_t;
  if (t == V::number_integer || t == V::number_unsigned) return v.is_number_integer();
  if (t == V::number_float) return v.is_number();
  return v.type() == t;
}
}  // namespace

InputError::InputError(const std::string& file, const std::string& field, const std::string& message)
    : std::runtime_error(join_message(file, field, message)), file_(file), field_(field) {}

std::string read_text(const std::filesystem::path& file) {
  // One read of the known size: the world loaders read thousands of files.
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(file.c_str(), "rb"), &std::fclose);
  if (!f) throw InputError(file.string(), "", "cannot open file (" + std::string(std::strerror(errno)) + ")");
  std::string text;
  struct stat st {};
  if (::fstat(::fileno(f.get()), &st) == 0 && S_ISREG(st.st_mode)) text.resize(static_cast<size_t>(st.st_size));
  size_t got = std::fread(text.data(), 1, text.size(), f.get());
  text.resize(got);
  char buf[65536];  // files that grew, or that stat cannot size (pipes)
  while ((got = std::fread(buf, 1, sizeof buf, f.get())) > 0) text.append(buf, got);
  if (std::ferror(f.get())) throw InputError(file.string(), "", "cannot read file (" + std::string(std::strerror(errno)) + ")");
  return text;
}

nlohmann::json read_json(const std::filesystem::path& file) {
  std::string text = read_text(file);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file.string(), "", std::string("not valid JSON: ") + e.what());
  }
}

const nlohmann::json& require(const nlohmann::json& obj, const std::string& key, nlohmann::json::value_t type,
                              const std::filesystem::path& file, const std::string& where) {
  std::string path = where + "." + key;
  if (!obj.is_object()) throw InputError(file.string(), where, "expected an object");
  auto it = obj.find(key);
  if (it == obj.end()) throw InputError(file.string(), path, std::string("missing; expected ") + type_name(type));
  if (!type_matches(*it, type))
    throw InputError(file.string(), path,
                     std::string("expected ") + type_name(type) + ", found " + type_name(it->type()));
  return *it;
}

void write_atomic(const std::filesystem::path& file, const std::string& content) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::filesystem::path tmp = file;
  tmp += ".tmp." + std::to_string(::getpid()) + "." +
         std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()));
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error(tmp.string() + ": cannot write (" + std::strerror(errno) + ")");
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      ::close(fd);
      std::filesystem::remove(tmp);
      throw std::runtime_error(tmp.string() + ": write failed (" + reason + ")");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  ::fsync(fd);
  ::close(fd);
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(file.string() + ": cannot replace file (" + ec.message() + ")");
  }
}

}  // namespace mic::base
