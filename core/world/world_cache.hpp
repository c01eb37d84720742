// The parsed world in a binary cache: one file per scan holding its graph,
// its all-pairs shortest-path tables and its BBox files' visible objects,
// checked against those source files (path, size, mtime in ns) before use.
// A file that is missing, stale, truncated, of another format version or
// whose checksum (XXH3-64 over the payload) fails is rebuilt from the JSON,
// never trusted. Where the cache folder cannot be written, loading goes on
// without it after one warning.
//
// Where: <cache root>/world-v<format>/<data key>/<scan>.bin, the cache root
// being --cache-dir, else $MIC_CACHE_DIR, else $XDG_CACHE_HOME/mic, else
// ~/.cache/mic (never the data folder, which may be read-only);
// MIC_WORLD_CACHE=off turns it off.
#pragma once

#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "world/nav_graph.hpp"
#include "world/objects.hpp"

namespace mic::core {

// $MIC_CACHE_DIR, else $XDG_CACHE_HOME/mic, else ~/.cache/mic, else a folder
// under the temporary directory: the root of every cache mic keeps.
std::filesystem::path default_cache_root();

struct WorldCacheOptions {
  std::filesystem::path root;  // cache root; empty: default_cache_root()
  bool enabled = true;         // false, or MIC_WORLD_CACHE=off/0: parse the JSON every time
};

// What one load did, scan by scan (for tests, benches and the curious).
struct WorldCacheStats {
  size_t hits = 0;      // read from the cache
  size_t missing = 0;   // no cache file yet: built and written
  size_t stale = 0;     // a source file changed (or appeared, or went): rebuilt
  size_t corrupt = 0;   // truncated, wrong format or checksum: rebuilt (with a warning)
  size_t unwritten = 0; // built but not written (the folder is not writable)
};

// A scan's sources: its connectivity file (empty when its graph is not
// needed) and its BBox files (empty when objects come from a merged file).
struct ScanSources {
  std::string scan;
  std::filesystem::path connectivity;
  std::vector<std::filesystem::path> bbox_files;
};

// What a scan's sources parse to.
struct ScanParts {
  std::shared_ptr<const Scan> scan;       // null when no connectivity file was given
  std::vector<ViewpointObjects> objects;  // parallel to bbox_files
};

class WorldCache {
 public:
  // `data_key` names the data folder the scans come from (part of the path,
  // so two data roots never share files).
  WorldCache(const WorldCacheOptions& options, const std::string& data_key);

  // The scan's parts, from the cache when it matches the sources, else parsed
  // (and written back). Input errors in the sources propagate as the JSON
  // loaders throw them. Thread-safe.
  ScanParts load(const ScanSources& sources);
  // ObjectIndex::list_dir(dir, only), from the cache while the folder's mtime
  // (and inode) are unchanged: adding, removing or renaming a file changes
  // them; a file changed in place is caught by load()'s fingerprint.
  std::map<std::string, std::vector<std::filesystem::path>> list_bbox_dir(const std::filesystem::path& dir,
                                                                          const std::set<std::string>& only);

  WorldCacheStats stats() const;
  const std::filesystem::path& folder() const { return folder_; }  // empty when disabled

 private:
  void note_unwritable(const std::string& why);

  std::filesystem::path folder_;
  std::atomic<bool> writable_{true};
  mutable std::mutex mutex_;
  WorldCacheStats stats_;
};

// Encoding, exposed for tests. `fingerprint` is the sources' identity as
// load() records it; decode returns null when the bytes do not hold exactly
// that (a stale cache), and throws std::runtime_error when they are not a
// well-formed cache file of this format (a corrupt one).
std::string fingerprint(const ScanSources& sources);
std::string encode_scan_parts(const std::string& fingerprint, const ScanParts& parts);
std::unique_ptr<ScanParts> decode_scan_parts(const std::string& bytes, const std::string& fingerprint);

}  // namespace mic::core
