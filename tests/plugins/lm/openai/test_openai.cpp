// The openai plugin against a real HTTP server on 127.0.0.1 (a random port)
// that this test runs: both endpoints, 429 then 200 (retried), 400 (clear
// error, no retry), 500 until the retries run out, and a hang past the timeout.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "plugin_loader.hpp"
#include "test_context.hpp"

using nlohmann::json;

namespace {

// A TCP socket bound to 127.0.0.1 on a port the kernel picks.
int loopback_socket(int& port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    throw std::runtime_error("test server: cannot bind 127.0.0.1");
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  port = ntohs(addr.sin_port);
  return fd;
}

// A one-connection-at-a-time HTTP/1.1 server on loopback. Every loop is
// bounded by the stop flag and poll timeouts.
class FakeOpenAiServer {
 public:
  FakeOpenAiServer() {
    fd_ = loopback_socket(port_);
    if (::listen(fd_, 16) != 0) throw std::runtime_error("test server: cannot listen on 127.0.0.1");
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeOpenAiServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  std::string base_url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/v1"; }

  struct Seen {
    std::string path, headers;
    json body;
  };
  std::vector<Seen> seen() {
    std::lock_guard<std::mutex> lock(m_);
    return seen_;
  }
  std::atomic<int> rate_limited_left{0};  // answer this many RATE prompts with 429 first

 private:
  void serve() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const int c = ::accept(fd_, nullptr, nullptr);
      if (c < 0) continue;
      handle(c);
      ::close(c);
    }
  }

  static std::string reply(int status, const std::string& reason, const std::string& body,
                           const std::string& extra = "") {
    return "HTTP/1.1 " + std::to_string(status) + " " + reason + "\r\nContent-Type: application/json\r\n" + extra +
           "Content-Length: " + std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
  }

  void handle(int c) {
    std::string in;
    char buf[4096];
    std::size_t header_end = std::string::npos, want = 0;
    for (int polls = 0; polls < 100 && !stop_; ++polls) {  // at most ~5 s per request
      pollfd p{c, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::recv(c, buf, sizeof buf, 0);
      if (n <= 0) return;
      in.append(buf, static_cast<std::size_t>(n));
      if (header_end == std::string::npos && (header_end = in.find("\r\n\r\n")) != std::string::npos) {
        std::string lower = in.substr(0, header_end);
        for (auto& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
        const auto at = lower.find("content-length:");
        want = at == std::string::npos ? 0 : std::stoul(lower.substr(at + 15));
      }
      if (header_end != std::string::npos && in.size() >= header_end + 4 + want) break;
    }
    if (header_end == std::string::npos) return;
    Seen s;
    s.headers = in.substr(0, header_end);
    s.path = s.headers.substr(5, s.headers.find(' ', 5) - 5);  // "POST /v1/... HTTP/1.1"
    s.body = json::parse(in.substr(header_end + 4), nullptr, false);
    {
      std::lock_guard<std::mutex> lock(m_);
      seen_.push_back(s);
    }
    const bool chat = s.path == "/v1/chat/completions";
    const std::string prompt =
        chat ? s.body["messages"][0]["content"].get<std::string>() : s.body.value("prompt", std::string());
    std::string out;
    if (prompt == "HANG") {
      for (int i = 0; i < 60 && !stop_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      out = reply(200, "OK", R"({"choices": [{"text": "late", "finish_reason": "stop"}]})");
    } else if (prompt == "BAD") {
      out = reply(400, "Bad Request", R"({"error": {"message": "max_tokens is too large", "type": "invalid"}})");
    } else if (prompt == "FAIL500") {
      out = reply(500, "Internal Server Error", R"({"error": "model crashed"})");
    } else if (prompt == "RATE" && rate_limited_left > 0) {
      --rate_limited_left;
      out = reply(429, "Too Many Requests", R"({"error": {"message": "slow down"}})", "Retry-After: 0\r\n");
    } else if (chat) {
      out = reply(200, "OK",
                  json{{"choices", {{{"message", {{"role", "assistant"}, {"content", "chat:" + prompt}}},
                                     {"finish_reason", "stop"}}}}}
                      .dump());
    } else {
      // Like some servers, include the stop string in the text.
      out = reply(200, "OK",
                  json{{"choices", {{{"text", " echo:" + prompt + "\nStep 9"}, {"finish_reason", "length"}}}}}.dump());
    }
    ::send(c, out.data(), out.size(), MSG_NOSIGNAL);
  }

  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex m_;
  std::vector<Seen> seen_;
};

// A proxy set in the environment must not take loopback requests.
const bool kNoProxy = [] {
  ::setenv("no_proxy", "127.0.0.1,localhost", 1);
  ::setenv("NO_PROXY", "127.0.0.1,localhost", 1);
  return true;
}();

std::shared_ptr<mic::LanguageModel> load(mic::testing::TestContext& ctx, const std::string& yaml) {
  return mic::testing::load_plugin<mic::LanguageModel>("openai", yaml, ctx);
}

mic::LmRequest req(const std::string& prompt) {
  mic::LmRequest r;
  r.prompt = prompt;
  r.decoding.max_new_tokens = 12;
  return r;
}

}  // namespace

TEST(OpenAi, CompletionsAndChatEndpoints) {
  FakeOpenAiServer server;
  mic::testing::TestContext ctx;
  ::setenv("MIC_TEST_OPENAI_KEY", "sk-test-123", 1);
  auto lm = load(ctx, "{base_url: '" + server.base_url() + "/', model: tiny, api_key_env: MIC_TEST_OPENAI_KEY}");
  mic::LmRequest r = req("Where is a sink?");
  r.decoding.stop = {"\n"};
  r.decoding.temperature = 0.5;
  r.decoding.top_k = 40;
  r.decoding.seed = 7;
  auto out = lm->complete({r, req("second")});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].text, " echo:Where is a sink?");  // cut before the stop string
  EXPECT_EQ(out[0].finish_reason, "length");
  EXPECT_EQ(out[1].text, " echo:second\nStep 9");
  const auto seen = server.seen();
  ASSERT_EQ(seen.size(), 2u);
  const auto& first = seen[0].path == "/v1/completions" && seen[0].body["prompt"] == "Where is a sink?" ? seen[0] : seen[1];
  EXPECT_EQ(first.path, "/v1/completions");
  EXPECT_EQ(first.body["model"], "tiny");
  EXPECT_EQ(first.body["max_tokens"], 12);
  EXPECT_EQ(first.body["top_k"], 40);
  EXPECT_EQ(first.body["seed"], 7);
  EXPECT_EQ(first.body["stop"], json::array({"\n"}));
  EXPECT_NE(first.headers.find("Bearer sk-test-123"), std::string::npos) << first.headers;
  EXPECT_NE(lm->model_id().find("tiny"), std::string::npos);

  auto chat = load(ctx, "{base_url: '" + server.base_url() + "', api: chat, api_key_env: MIC_TEST_NO_SUCH_KEY}");
  auto c = chat->complete({req("hello")});
  EXPECT_EQ(c[0].text, "chat:hello");
  EXPECT_EQ(server.seen().back().path, "/v1/chat/completions");
  EXPECT_EQ(server.seen().back().headers.find("Authorization"), std::string::npos);
  EXPECT_FALSE(server.seen().back().body.contains("model"));
  EXPECT_FALSE(server.seen().back().body.contains("seed"));  // greedy: no seed, no top_k
}

TEST(OpenAi, RateLimitIsRetried) {
  FakeOpenAiServer server;
  server.rate_limited_left = 2;
  mic::testing::TestContext ctx;
  auto lm = load(ctx, "{base_url: '" + server.base_url() + "', retries: 3, backoff_s: 0.01}");
  auto out = lm->complete({req("RATE")});
  EXPECT_EQ(out[0].text, " echo:RATE\nStep 9");
  EXPECT_EQ(server.seen().size(), 3u);
}

TEST(OpenAi, ClientErrorIsReportedWithoutRetry) {
  FakeOpenAiServer server;
  mic::testing::TestContext ctx;
  auto lm = load(ctx, "{base_url: '" + server.base_url() + "', retries: 3, backoff_s: 0.01}");
  try {
    lm->complete({req("BAD")});
    FAIL() << "an HTTP 400 was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(server.base_url() + "/completions"), std::string::npos) << what;
    EXPECT_NE(what.find("HTTP 400"), std::string::npos) << what;
    EXPECT_NE(what.find("max_tokens is too large"), std::string::npos) << what;
  }
  EXPECT_EQ(server.seen().size(), 1u);
}

TEST(OpenAi, ServerErrorsGiveUpAfterTheRetries) {
  FakeOpenAiServer server;
  mic::testing::TestContext ctx;
  auto lm = load(ctx, "{base_url: '" + server.base_url() + "', retries: 2, backoff_s: 0.01}");
  try {
    lm->complete({req("FAIL500")});
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("HTTP 500"), std::string::npos) << what;
    EXPECT_NE(what.find("model crashed"), std::string::npos) << what;
    EXPECT_NE(what.find("3 attempts"), std::string::npos) << what;
  }
  EXPECT_EQ(server.seen().size(), 3u);
}

TEST(OpenAi, HangPastTheTimeoutIsAClearError) {
  FakeOpenAiServer server;
  mic::testing::TestContext ctx;
  auto lm = load(ctx, "{base_url: '" + server.base_url() + "', timeout_s: 0.3, retries: 2}");
  const auto start = std::chrono::steady_clock::now();
  try {
    lm->complete({req("HANG")});
    FAIL() << "a hung request returned";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("timed out"), std::string::npos) << what;
    EXPECT_NE(what.find("timeout_s"), std::string::npos) << what;
    EXPECT_NE(what.find(server.base_url()), std::string::npos) << what;
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(3));
}

TEST(OpenAi, BadParametersAndRefusedConnections) {
  mic::testing::TestContext ctx;
  EXPECT_THROW(load(ctx, "{base_url: 'ftp://x'}"), std::runtime_error);
  EXPECT_THROW(load(ctx, "{api: edits}"), std::runtime_error);
  // A port nobody listens on: retried, then a clear error.
  int port = 0;
  ::close(loopback_socket(port));
  auto lm = load(ctx, "{base_url: 'http://127.0.0.1:" + std::to_string(port) + "/v1', retries: 1, backoff_s: 0.01}");
  try {
    lm->complete({req("x")});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(port)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("2 attempts"), std::string::npos) << e.what();
  }
}
