#include "world/world_cache.hpp"

#include <sys/stat.h>
#include <xxhash.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <cstring>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <type_traits>

#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"

namespace mic::core {
namespace fs = std::filesystem;

namespace {
// Bump whenever the encoding below or what the loaders produce changes.
constexpr std::uint32_t kFormat = 2;  // 2: the connectivity file's records (excluded viewpoints)
constexpr char kMagic[8] = {'M', 'I', 'C', 'W', 'O', 'R', 'L', 'D'};
constexpr size_t kHeader = sizeof kMagic + 4 + 4 + 8 + 8;  // magic, format, reserved, payload size, XXH3-64

class Writer {
 public:
  template <class T>
  void put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put_string(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    out_.append(s);
  }
  template <class T>
  void put_array(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(v.size());
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

// Every read is bounds-checked: a truncated or garbled file throws, never reads past the end.
class Reader {
 public:
  Reader(const char* p, size_t n) : p_(p), end_(p + n) {}
  template <class T>
  T get() {
    T v;
    std::memcpy(&v, take(sizeof v), sizeof v);
    return v;
  }
  std::string get_string() {
    const auto n = get<std::uint32_t>();
    return std::string(take(n), n);
  }
  template <class T>
  std::vector<T> get_array() {
    const auto n = get<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(end_ - p_) / sizeof(T)) throw std::runtime_error("array runs past the end");
    std::vector<T> v(n);
    std::memcpy(v.data(), take(n * sizeof(T)), n * sizeof(T));
    return v;
  }
  size_t count(size_t min_bytes_each) {  // an element count that the rest of the file can hold
    const auto n = get<std::uint32_t>();
    if (min_bytes_each && n > static_cast<size_t>(end_ - p_) / min_bytes_each) throw std::runtime_error("count runs past the end");
    return n;
  }
  bool done() const { return p_ == end_; }

 private:
  const char* take(size_t n) {
    if (n > static_cast<size_t>(end_ - p_)) throw std::runtime_error("ends early (truncated)");
    const char* at = p_;
    p_ += n;
    return at;
  }
  const char* p_;
  const char* end_;
};

void put_graph(Writer& w, const Scan& s) {
  const NavGraph& g = s.graph;
  w.put_string(g.scan());
  w.put<std::uint32_t>(static_cast<std::uint32_t>(g.size()));
  for (int i = 0; i < g.size(); ++i) w.put_string(g.id(i));
  w.put_array(g.positions());
  for (int i = 0; i < g.size(); ++i) w.put_array(g.neighbors(i));
  w.put_array(g.record_nodes());
  w.put<std::uint32_t>(static_cast<std::uint32_t>(g.excluded_ids().size()));
  for (const auto& id : g.excluded_ids()) w.put_string(id);
  w.put_array(s.paths.distance_table());
  w.put_array(s.paths.next_hop_table());
}

std::shared_ptr<const Scan> get_graph(Reader& r) {
  std::string scan = r.get_string();
  const size_t n = r.count(4);
  std::vector<std::string> ids(n);
  for (auto& id : ids) id = r.get_string();
  auto positions = r.get_array<Position>();
  std::vector<std::vector<NavGraph::Edge>> adjacency(n);
  for (auto& edges : adjacency) edges = r.get_array<NavGraph::Edge>();
  auto record_nodes = r.get_array<int>();
  std::vector<std::string> excluded(r.count(4));
  for (auto& id : excluded) id = r.get_string();
  auto distances = r.get_array<double>();
  auto next_hops = r.get_array<int>();
  try {
    NavGraph g = NavGraph::from_adjacency(std::move(scan), std::move(ids), std::move(positions), std::move(adjacency),
                                          std::move(record_nodes), std::move(excluded));
    ShortestPaths p = ShortestPaths::from_tables(static_cast<int>(n), std::move(distances), std::move(next_hops));
    return std::make_shared<const Scan>(std::move(g), std::move(p));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(e.what());  // inconsistent tables: a corrupt file
  }
}

void put_objects(Writer& w, const std::vector<ViewpointObjects>& viewpoints) {
  w.put<std::uint32_t>(static_cast<std::uint32_t>(viewpoints.size()));
  for (const auto& vp : viewpoints) {
    w.put_string(vp.viewpoint);
    w.put<std::uint32_t>(static_cast<std::uint32_t>(vp.objects.size()));
    for (const auto& o : vp.objects) {
      w.put<std::int32_t>(o.object.obj_id);
      w.put_string(o.name);
      w.put_array(o.object.view_indices);
      w.put_array(o.object.boxes);
    }
  }
}

std::vector<ViewpointObjects> get_objects(Reader& r) {
  std::vector<ViewpointObjects> viewpoints(r.count(8));
  for (auto& vp : viewpoints) {
    vp.viewpoint = r.get_string();
    vp.objects.resize(r.count(24));
    for (auto& o : vp.objects) {
      o.object.obj_id = r.get<std::int32_t>();
      o.name = r.get_string();
      o.object.view_indices = r.get_array<int>();
      o.object.boxes = r.get_array<mic::Box>();
      if (o.object.boxes.size() != o.object.view_indices.size()) throw std::runtime_error("boxes and views differ in number");
    }
  }
  return viewpoints;
}

ScanParts parse_sources(const ScanSources& s) {
  ScanParts parts;
  if (!s.connectivity.empty()) parts.scan = std::make_shared<const Scan>(NavGraph::load(s.connectivity, s.scan));
  parts.objects.reserve(s.bbox_files.size());
  for (const auto& f : s.bbox_files) parts.objects.push_back(ObjectIndex::parse_file(f));
  return parts;
}

// magic, format, reserved, payload size, XXH3-64 of the payload; then the payload.
std::string with_header(const std::string& body) {
  Writer file;
  file.bytes().append(kMagic, sizeof kMagic);
  file.put<std::uint32_t>(kFormat);
  file.put<std::uint32_t>(0);
  file.put<std::uint64_t>(body.size());
  file.put<std::uint64_t>(XXH3_64bits(body.data(), body.size()));
  file.bytes().append(body);
  return std::move(file.bytes());
}

// A reader over the payload of `bytes` once its header checks out; throws what is wrong otherwise.
Reader checked_payload(const std::string& bytes) {
  if (bytes.size() < kHeader) throw std::runtime_error("shorter than its header (truncated)");
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) throw std::runtime_error("not a mic world cache file");
  Reader header(bytes.data() + sizeof kMagic, kHeader - sizeof kMagic);
  const auto format = header.get<std::uint32_t>();
  if (format != kFormat)
    throw std::runtime_error("format " + std::to_string(format) + ", expected " + std::to_string(kFormat));
  header.get<std::uint32_t>();
  const auto size = header.get<std::uint64_t>();
  const auto checksum = header.get<std::uint64_t>();
  if (size != bytes.size() - kHeader) throw std::runtime_error("payload size differs from its header (truncated)");
  const char* body = bytes.data() + kHeader;
  if (XXH3_64bits(body, size) != checksum) throw std::runtime_error("checksum mismatch");
  return Reader(body, size);
}

// A folder's identity for its listing: adding, removing or renaming an entry
// changes its mtime. Empty (not cacheable) when it cannot be read, or when
// it changed in the last 2 s: mtimes are coarse (a few ms on ext4), so a
// listing taken in the same tick as a change might miss a later one (as git
// treats "racily clean" files).
std::string folder_fingerprint(const fs::path& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) return "";
  if (std::time(nullptr) - st.st_mtim.tv_sec < 2) return "";
  Writer w;
  w.put_string(fs::absolute(dir).string());
  w.put<std::int64_t>(static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec);
  w.put<std::uint64_t>(static_cast<std::uint64_t>(st.st_ino));
  return std::move(w.bytes());
}

bool cache_disabled_by_environment() {
  const char* v = std::getenv("MIC_WORLD_CACHE");
  return v && (std::strcmp(v, "off") == 0 || std::strcmp(v, "0") == 0);
}
}  // namespace

fs::path default_cache_root() {
  if (const char* v = std::getenv("MIC_CACHE_DIR"); v && *v) return v;
  if (const char* v = std::getenv("XDG_CACHE_HOME"); v && *v) return fs::path(v) / "mic";
  if (const char* v = std::getenv("HOME"); v && *v) return fs::path(v) / ".cache" / "mic";
  return fs::temp_directory_path() / "mic-cache";
}

std::string fingerprint(const ScanSources& sources) {
  // File names only: their folders are part of the cache folder's data key.
  Writer w;
  w.put_string(sources.scan);
  auto add = [&w](const fs::path& file) {
    struct stat st {};
    if (::stat(file.c_str(), &st) != 0) return false;
    w.put_string(file.filename().string());
    w.put<std::uint64_t>(static_cast<std::uint64_t>(st.st_size));
    w.put<std::int64_t>(static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec);
    return true;
  };
  w.put<std::uint8_t>(sources.connectivity.empty() ? 0 : 1);
  if (!sources.connectivity.empty() && !add(sources.connectivity)) return "";
  w.put<std::uint32_t>(static_cast<std::uint32_t>(sources.bbox_files.size()));
  for (const auto& f : sources.bbox_files)
    if (!add(f)) return "";
  return std::move(w.bytes());
}

std::string encode_scan_parts(const std::string& fp, const ScanParts& parts) {
  Writer payload;
  payload.put_string(fp);
  payload.put<std::uint8_t>(parts.scan ? 1 : 0);
  if (parts.scan) put_graph(payload, *parts.scan);
  put_objects(payload, parts.objects);
  return with_header(payload.bytes());
}

std::unique_ptr<ScanParts> decode_scan_parts(const std::string& bytes, const std::string& fp) {
  Reader r = checked_payload(bytes);
  if (r.get_string() != fp) return nullptr;  // well formed, but of other source files
  auto parts = std::make_unique<ScanParts>();
  if (r.get<std::uint8_t>()) parts->scan = get_graph(r);
  parts->objects = get_objects(r);
  if (!r.done()) throw std::runtime_error("bytes left after the payload");
  return parts;
}

WorldCache::WorldCache(const WorldCacheOptions& options, const std::string& data_key) {
  if (!options.enabled || cache_disabled_by_environment()) return;
  const fs::path root = options.root.empty() ? default_cache_root() : options.root;
  folder_ = root / ("world-v" + std::to_string(kFormat)) / base::hex64(mic::fnv1a(data_key));
}

void WorldCache::note_unwritable(const std::string& why) {
  if (writable_.exchange(false))
    std::cerr << "mic: warning: world cache " << folder_.string() << " cannot be written (" << why
              << "); loading the world from its JSON files without a cache\n";
}

ScanParts WorldCache::load(const ScanSources& sources) {
  const std::string fp = folder_.empty() ? "" : fingerprint(sources);
  if (fp.empty()) return parse_sources(sources);  // no cache, or a source missing: the parser names it
  const fs::path file = folder_ / (sources.scan + ".bin");
  size_t WorldCacheStats::*outcome = &WorldCacheStats::missing;
  std::error_code ec;
  if (fs::exists(file, ec)) {
    try {
      if (auto parts = decode_scan_parts(base::read_text(file), fp)) {
        std::lock_guard<std::mutex> lock(mutex_);
        ++stats_.hits;
        return std::move(*parts);
      }
      outcome = &WorldCacheStats::stale;
    } catch (const std::exception& e) {
      outcome = &WorldCacheStats::corrupt;
      std::cerr << "mic: warning: world cache " << file.string() << " is unusable (" << e.what() << "); rebuilding it\n";
    }
  }
  ScanParts parts = parse_sources(sources);
  bool written = false;
  if (writable_) {
    try {
      base::write_atomic(file, encode_scan_parts(fp, parts));
      written = true;
    } catch (const std::exception& e) {
      note_unwritable(e.what());
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  ++(stats_.*outcome);
  if (!written) ++stats_.unwritten;
  return parts;
}

std::map<std::string, std::vector<fs::path>> WorldCache::list_bbox_dir(const fs::path& dir, const std::set<std::string>& only) {
  const std::string fp = folder_.empty() ? "" : folder_fingerprint(dir);
  if (fp.empty()) return ObjectIndex::list_dir(dir, only);
  const fs::path file = folder_ / "bbox-listing.bin";
  std::vector<std::string> names;
  bool found = false;
  std::error_code ec;
  if (fs::exists(file, ec)) {
    try {
      const std::string bytes = base::read_text(file);  // the reader points into it
      Reader r = checked_payload(bytes);
      if (r.get_string() == fp) {
        names.resize(r.count(4));
        for (auto& n : names) n = r.get_string();
        found = r.done();
      }
    } catch (const std::exception&) {
      found = false;  // rebuilt below, like a corrupt scan file
    }
  }
  if (!found) {
    names.clear();
    for (const auto& [_, files] : ObjectIndex::list_dir(dir))  // every scan, checked names
      for (const auto& f : files) names.push_back(f.filename().string());
    if (writable_) {
      Writer w;
      w.put_string(fp);
      w.put<std::uint32_t>(static_cast<std::uint32_t>(names.size()));
      for (const auto& n : names) w.put_string(n);
      try {
        base::write_atomic(file, with_header(w.bytes()));
      } catch (const std::exception& e) {
        note_unwritable(e.what());
      }
    }
  }
  std::map<std::string, std::vector<fs::path>> by_scan;
  for (const auto& n : names) {
    std::string scan = n.substr(0, n.find('_'));  // list_dir checked the {scan}_{viewpoint}.json shape
    if (only.empty() || only.count(scan)) by_scan[std::move(scan)].push_back(dir / n);
  }
  return by_scan;  // names are in list_dir's sorted order
}

WorldCacheStats WorldCache::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace mic::core
