#include "lm/cached_language_model.hpp"

#include <sqlite3.h>

#include <chrono>
#include <condition_variable>
#include <ctime>
#include <exception>
#include <iostream>
#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "lm/lm_usage.hpp"
#include "mic/base/sha256.hpp"

namespace mic::core {

using base::sha256_hex;
namespace fs = std::filesystem;

namespace {

// The decoding parameters that can change an answer. Greedy decoding ignores
// top_k and the seed, so they are left out: cells that differ only by seed
// share their greedy answers.
nlohmann::json decoding_json(const mic::Decoding& d) {
  nlohmann::json j = {{"max_new_tokens", d.max_new_tokens}, {"temperature", d.temperature}, {"stop", d.stop}};
  if (d.temperature > 0) {
    j["top_k"] = d.top_k;
    j["seed"] = d.seed;
  }
  return j;
}

std::string utc_stamp() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

// One in-flight inner request, shared by the threads that ask the same key.
struct Flight {
  std::mutex m;
  std::condition_variable cv;
  bool done = false;
  mic::LmCompletion result;
  std::exception_ptr error;
};

// Process-wide single-flight table, keyed by "<cache file>\n<sha256>".
std::mutex g_flights_mutex;
std::map<std::string, std::shared_ptr<Flight>> g_flights;

}  // namespace

std::string lm_cache_key_text(const std::string& backend, const std::string& model_id,
                              const mic::Decoding& decoding, const std::string& prompt) {
  // nlohmann::json objects keep keys sorted; dump() prints doubles round-trip.
  nlohmann::json j = {{"backend", backend}, {"model", model_id}, {"decoding", decoding_json(decoding)},
                      {"prompt", prompt}};
  return j.dump();
}

// ---------------------------------------------------------------------------
// The SQLite file.

struct CachedLanguageModel::Db {
  fs::path file;
  sqlite3* handle = nullptr;
  std::mutex m;  // one connection per model, used by one thread at a time

  ~Db() { close(); }
  void close() {
    if (handle) sqlite3_close(handle);
    handle = nullptr;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw mic::InfrastructureError("LM cache " + file.string() + ": " + what + ": " +
                             (handle ? sqlite3_errmsg(handle) : "cannot open"));
  }
  void exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(handle, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      std::string msg = err ? err : "?";
      sqlite3_free(err);
      throw mic::InfrastructureError("LM cache " + file.string() + ": " + sql + ": " + msg);
    }
  }

  // A new file's switch to WAL takes its exclusive lock, and SQLite answers
  // BUSY at once, without the busy handler, while another process opens the
  // same new file: retry for as long as the busy timeout would wait.
  void set_wal() {
    for (int waited_ms = 0; waited_ms < 60000; waited_ms += 10) {
      const int rc = sqlite3_exec(handle, "PRAGMA journal_mode=WAL", nullptr, nullptr, nullptr);
      if (rc == SQLITE_OK) return;
      if ((rc & 0xff) != SQLITE_BUSY && (rc & 0xff) != SQLITE_LOCKED) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    exec("PRAGMA journal_mode=WAL");  // the error, named
  }

  // Opens and checks the file; returns an empty string when it is usable,
  // otherwise why it is not (a corrupt file or not a database).
  std::string try_open() {
    close();
    if (sqlite3_open_v2(file.string().c_str(), &handle,
                        SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr) != SQLITE_OK) {
      fail("cannot open");
    }
    sqlite3_busy_timeout(handle, 60000);
    sqlite3_stmt* st = nullptr;
    std::string problem;
    // quick_check reads every page: a file that is not a database fails here.
    if (sqlite3_prepare_v2(handle, "PRAGMA quick_check", -1, &st, nullptr) != SQLITE_OK) {
      problem = sqlite3_errmsg(handle);
    } else {
      int rc = sqlite3_step(st);
      if (rc == SQLITE_ROW) {
        const char* r = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
        if (!r || std::string(r) != "ok") problem = std::string("integrity check: ") + (r ? r : "?");
      } else if (rc != SQLITE_DONE) {
        problem = sqlite3_errmsg(handle);
      }
      sqlite3_finalize(st);
    }
    if (!problem.empty()) {
      const int code = sqlite3_extended_errcode(handle) & 0xff;
      if (code == SQLITE_BUSY || code == SQLITE_LOCKED) fail("database is busy");
      return problem;
    }
    set_wal();
    exec("PRAGMA synchronous=NORMAL");
    exec(
        "CREATE TABLE IF NOT EXISTS completions ("
        " key TEXT PRIMARY KEY, backend TEXT NOT NULL, model TEXT NOT NULL, decoding TEXT NOT NULL,"
        " prompt TEXT NOT NULL, completion TEXT NOT NULL, finish_reason TEXT NOT NULL,"
        " created TEXT NOT NULL, prompt_tokens INTEGER, completion_tokens INTEGER)");
    check_columns();
    return {};
  }

  // CREATE TABLE IF NOT EXISTS keeps a table of another shape: check it. A
  // cache from before token accounting (no count columns) gains them, its
  // rows' counts unknown (NULL).
  void check_columns() {
    static const std::string kBefore = "key backend model decoding prompt completion finish_reason created";
    static const std::string kWant = kBefore + " prompt_tokens completion_tokens";
    std::string got = columns();
    if (got == kBefore) {
      exec("BEGIN IMMEDIATE");
      try {
        if (columns() == kBefore) {  // another process may have added them meanwhile
          exec("ALTER TABLE completions ADD COLUMN prompt_tokens INTEGER");
          exec("ALTER TABLE completions ADD COLUMN completion_tokens INTEGER");
        }
        exec("COMMIT");
      } catch (...) {
        sqlite3_exec(handle, "ROLLBACK", nullptr, nullptr, nullptr);
        throw;
      }
      got = columns();
    }
    if (got != kWant)
      throw std::runtime_error("LM cache " + file.string() + ": table `completions` has the columns (" + got +
                               "), expected (" + kWant + "): not a mic LM cache; point --lm-cache elsewhere or move it aside");
  }

  std::string columns() {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(handle, "PRAGMA table_info(completions)", -1, &st, nullptr) != SQLITE_OK) fail("table_info");
    std::string got;
    while (sqlite3_step(st) == SQLITE_ROW) {
      const auto* name = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
      got += (got.empty() ? "" : " ") + std::string(name ? name : "?");
    }
    sqlite3_finalize(st);
    return got;
  }

  void open() {
    fs::create_directories(file.parent_path().empty() ? fs::path(".") : file.parent_path());
    std::string problem = try_open();
    if (problem.empty()) return;
    close();
    const fs::path aside = file.string() + ".corrupt-" + utc_stamp();
    std::error_code ec;
    fs::rename(file, aside, ec);
    if (ec) throw std::runtime_error("LM cache " + file.string() + " is corrupt (" + problem +
                                     ") and cannot be moved aside to " + aside.string() + ": " + ec.message());
    for (const char* side : {"-wal", "-shm"}) {
      fs::path p = file.string() + side;
      if (fs::exists(p)) fs::rename(p, aside.string() + side, ec);
    }
    std::cerr << "warning: LM cache " << file.string() << " is corrupt (" << problem << "); moved it aside to "
              << aside.string() << " and started a fresh cache\n";
    problem = try_open();
    if (!problem.empty()) fail("a fresh cache file is unusable: " + problem);
  }

  struct Row {
    std::string backend, model, decoding, prompt, completion, finish_reason;
    std::int64_t prompt_tokens = mic::kUnknownTokens, completion_tokens = mic::kUnknownTokens;
  };

  bool find(const std::string& key, Row& row) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(handle,
                           "SELECT backend, model, decoding, prompt, completion, finish_reason, prompt_tokens,"
                           " completion_tokens FROM completions "
                           "WHERE key = ?1",
                           -1, &st, nullptr) != SQLITE_OK) {
      fail("prepare lookup");
    }
    sqlite3_bind_text(st, 1, key.data(), static_cast<int>(key.size()), SQLITE_TRANSIENT);
    const int rc = sqlite3_step(st);
    if (rc == SQLITE_ROW) {
      auto col = [st](int i) {
        const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st, i));
        return std::string(p ? p : "", static_cast<std::size_t>(sqlite3_column_bytes(st, i)));
      };
      auto count = [st](int i) {
        return sqlite3_column_type(st, i) == SQLITE_NULL ? mic::kUnknownTokens : sqlite3_column_int64(st, i);
      };
      row = {col(0), col(1), col(2), col(3), col(4), col(5), count(6), count(7)};
    }
    sqlite3_finalize(st);
    if (rc != SQLITE_ROW && rc != SQLITE_DONE) fail("lookup");
    return rc == SQLITE_ROW;
  }

  void store(const std::vector<std::pair<std::string, Row>>& rows) {
    exec("BEGIN IMMEDIATE");
    try {
      sqlite3_stmt* st = nullptr;
      if (sqlite3_prepare_v2(handle,
                             "INSERT OR IGNORE INTO completions (key, backend, model, decoding, prompt, completion,"
                             " finish_reason, created, prompt_tokens, completion_tokens)"
                             " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
                             -1, &st, nullptr) != SQLITE_OK) {
        fail("prepare insert");
      }
      const std::string created = utc_stamp();
      for (const auto& [key, r] : rows) {
        const std::string* fields[] = {&key, &r.backend, &r.model, &r.decoding, &r.prompt, &r.completion,
                                       &r.finish_reason, &created};
        for (int i = 0; i < 8; ++i) {
          sqlite3_bind_text(st, i + 1, fields[i]->data(), static_cast<int>(fields[i]->size()), SQLITE_TRANSIENT);
        }
        const std::int64_t counts[] = {r.prompt_tokens, r.completion_tokens};
        for (int i = 0; i < 2; ++i) {
          if (counts[i] < 0) sqlite3_bind_null(st, 9 + i);
          else sqlite3_bind_int64(st, 9 + i, counts[i]);
        }
        if (sqlite3_step(st) != SQLITE_DONE) {
          sqlite3_finalize(st);
          fail("insert");
        }
        sqlite3_reset(st);
      }
      sqlite3_finalize(st);
      exec("COMMIT");
    } catch (...) {
      sqlite3_exec(handle, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  }
};

// ---------------------------------------------------------------------------

CachedLanguageModel::CachedLanguageModel(std::shared_ptr<mic::LanguageModel> inner, std::string backend,
                                         fs::path cache_file)
    : inner_(std::move(inner)), backend_(std::move(backend)), file_(std::move(cache_file)), db_(new Db) {
  if (!inner_) throw std::invalid_argument("CachedLanguageModel: no inner language model");
  model_id_ = inner_->model_id();
  db_->file = file_;
  db_->open();
}

CachedLanguageModel::~CachedLanguageModel() = default;

std::string CachedLanguageModel::model_id() const { return model_id_; }

LmCacheStats CachedLanguageModel::stats() const {
  return {inner_calls_.load(), inner_requests_.load(), hits_.load(), shared_.load(), empty_.load(),
          static_cast<double>(inner_ns_.load()) * 1e-9};
}

// One complete() call: each request's cache row and key, whether the cache
// answered it, and the flight it asks in or waits on.
struct CachedLanguageModel::Call {
  explicit Call(std::size_t n) : out(n), rows(n), keys(n), answered(n, false), flights(n) {}
  std::vector<mic::LmCompletion> out;
  std::vector<Db::Row> rows;
  std::vector<std::string> keys;
  std::vector<bool> answered;
  std::vector<std::shared_ptr<Flight>> flights;
  std::vector<std::size_t> owned;  // indices this call asks the inner model
  std::string flight_key(const std::filesystem::path& file, std::size_t i) const { return file.string() + '\n' + keys[i]; }
};

bool CachedLanguageModel::lookup(Call& c, std::size_t i) {
  Db::Row found;
  std::lock_guard<std::mutex> lock(db_->m);
  if (!db_->find(c.keys[i], found)) return false;
  const Db::Row& want = c.rows[i];
  // The full key is compared: a hash collision is reported, never served.
  if (found.backend != want.backend || found.model != want.model || found.decoding != want.decoding ||
      found.prompt != want.prompt) {
    throw std::runtime_error("LM cache " + file_.string() + ": SHA-256 collision on key " + c.keys[i]);
  }
  c.out[i] = {found.completion, found.finish_reason, true, found.prompt_tokens, found.completion_tokens};
  c.answered[i] = true;
  return true;
}

// Claims each missing key, or joins the thread that already asks it. A key
// repeated within the batch is asked once.
void CachedLanguageModel::claim(Call& c) {
  std::lock_guard<std::mutex> lock(g_flights_mutex);
  for (std::size_t i = 0; i < c.keys.size(); ++i) {
    if (c.answered[i]) continue;
    auto it = g_flights.find(c.flight_key(file_, i));
    if (it != g_flights.end()) {
      c.flights[i] = it->second;
      continue;
    }
    c.flights[i] = std::make_shared<Flight>();
    g_flights.emplace(c.flight_key(file_, i), c.flights[i]);
    c.owned.push_back(i);
  }
}

void CachedLanguageModel::finish(Call& c, std::size_t i, const mic::LmCompletion* result, std::exception_ptr error) {
  Flight& f = *c.flights[i];
  {
    std::lock_guard<std::mutex> lock(f.m);
    if (result) f.result = *result;
    f.error = error;
    f.done = true;
  }
  f.cv.notify_all();
  std::lock_guard<std::mutex> lock(g_flights_mutex);
  g_flights.erase(c.flight_key(file_, i));
}

// Sends requests `ask` to the inner model as one batch and stores the
// non-empty answers; every flight of `ask` ends, with the error if it fails.
void CachedLanguageModel::ask_inner(Call& c, const std::vector<mic::LmRequest>& batch,
                                    const std::vector<std::size_t>& ask) {
  std::vector<mic::LmRequest> misses;
  misses.reserve(ask.size());
  for (std::size_t i : ask) misses.push_back(batch[i]);
  try {
    ++inner_calls_;
    inner_requests_ += misses.size();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<mic::LmCompletion> got = inner_->complete(misses);
    inner_ns_ += static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count());
    if (got.size() != misses.size()) {
      throw std::runtime_error("language model '" + backend_ + "' returned " + std::to_string(got.size()) +
                               " completions for " + std::to_string(misses.size()) + " prompts");
    }
    std::vector<std::pair<std::string, Db::Row>> to_store;
    for (std::size_t j = 0; j < ask.size(); ++j) {
      const std::size_t i = ask[j];
      c.out[i] = got[j];
      c.out[i].cached = false;
      if (got[j].text.find_first_not_of(" \t\r\n") == std::string::npos) {
        ++empty_;  // returned to the caller (and recorded with its episode), never cached
        continue;
      }
      Db::Row r = c.rows[i];
      r.completion = got[j].text;
      r.finish_reason = got[j].finish_reason;
      r.prompt_tokens = got[j].prompt_tokens;
      r.completion_tokens = got[j].completion_tokens;
      to_store.emplace_back(c.keys[i], std::move(r));
    }
    if (!to_store.empty()) {
      std::lock_guard<std::mutex> lock(db_->m);
      db_->store(to_store);
    }
    for (std::size_t i : ask) finish(c, i, &c.out[i], nullptr);
  } catch (...) {
    auto error = std::current_exception();
    for (std::size_t i : ask) finish(c, i, nullptr, error);
    throw;
  }
}

// Waits for the requests another thread (or an earlier index of this batch) is asking.
void CachedLanguageModel::join_others(Call& c) {
  for (std::size_t i = 0; i < c.keys.size(); ++i) {
    if (c.answered[i] || !c.flights[i] || std::find(c.owned.begin(), c.owned.end(), i) != c.owned.end()) continue;
    Flight& f = *c.flights[i];
    std::unique_lock<std::mutex> lock(f.m);
    f.cv.wait(lock, [&f] { return f.done; });
    if (f.error) std::rethrow_exception(f.error);
    c.out[i] = f.result;
    c.out[i].cached = true;
    c.out[i].cost = mic::kUnpriced;  // paid once, by the caller that asked the model
    ++shared_;
  }
}

std::vector<mic::LmCompletion> CachedLanguageModel::complete(const std::vector<mic::LmRequest>& batch) {
  const auto started = std::chrono::steady_clock::now();
  Call c(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) {
    c.rows[i] = {backend_, model_id_, decoding_json(batch[i].decoding).dump(), batch[i].prompt, {}, {}};
    c.keys[i] = sha256_hex(lm_cache_key_text(backend_, model_id_, batch[i].decoding, batch[i].prompt));
    if (lookup(c, i)) ++hits_;
  }
  claim(c);
  // A flight that ended between our lookup and our claim has stored its
  // answer already (store happens before the flight is released); so has
  // another process, possibly.
  std::vector<std::size_t> ask;
  for (std::size_t i : c.owned) {
    if (lookup(c, i)) {
      ++hits_;
      finish(c, i, &c.out[i], nullptr);
    } else {
      ask.push_back(i);
    }
  }
  if (!ask.empty()) ask_inner(c, batch, ask);
  join_others(c);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  for (auto& completion : c.out) completion.seconds = seconds;
  LmUsageScope::record(c.out, seconds);
  return std::move(c.out);
}

}  // namespace mic::core
