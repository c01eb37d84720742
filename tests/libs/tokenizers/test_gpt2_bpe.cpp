// GPT-2 byte-level BPE: ids equal to the Python reference
// (scripts/gpt2_bpe_reference.py -> fixtures/gpt2_bpe_cases.json) on the
// real vocabulary, and exact round trips of arbitrary bytes.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "mic/tokenizers/bpe.hpp"

namespace {

const std::string kTokenizerDir = std::string(MIC_TEST_DATA) + "/tokenizers/gpt2";

const mic_support::Gpt2Tokenizer& tokenizer() {
  static const mic_support::Gpt2Tokenizer tok(kTokenizerDir + "/encoder.json", kTokenizerDir + "/vocab.bpe");
  return tok;
}

nlohmann::json cases() {
  std::ifstream f(std::string(MIC_TEST_SOURCE_DIR) + "/tests/libs/tokenizers/fixtures/gpt2_bpe_cases.json");
  EXPECT_TRUE(f.good());
  return nlohmann::json::parse(f)["cases"];
}

}  // namespace

TEST(Gpt2Tokenizer, KnownIds) {
  EXPECT_EQ(tokenizer().encode("Hello world"), (std::vector<int>{15496, 995}));
  EXPECT_EQ(tokenizer().encode(" Hello"), (std::vector<int>{18435}));
  EXPECT_EQ(tokenizer().vocab_size(), 50257);
  EXPECT_EQ(tokenizer().eos_id(), 50256);
}

TEST(Gpt2Tokenizer, MatchesThePythonReference) {
  const auto all = cases();
  ASSERT_GE(all.size(), 20u);
  for (const auto& c : all) {
    const std::string text = c["text"];
    EXPECT_EQ(mic_support::gpt2_pretokenize(text), c["pieces"].get<std::vector<std::string>>()) << text;
    EXPECT_EQ(tokenizer().encode(text), c["ids"].get<std::vector<int>>()) << text;
    EXPECT_EQ(tokenizer().decode(c["ids"].get<std::vector<int>>()), text);
  }
}

TEST(Gpt2Tokenizer, RoundTripsArbitraryBytes) {
  std::mt19937 rng(7);
  // Valid UTF-8 from many scripts, and raw bytes that are not UTF-8 at all.
  const std::vector<std::string> alphabet = {"a", "Z", " ", "  ", "\n", "\t", "7", "'s", "'", "é", "ß", "Ж", "λ",
                                             "中", "の", "🙂", "\xe2\x80\x94", "\xc2\xa0", "\xff", "\x80", "\xc3",
                                             "\xe2\x82", "\x00", ".", "!?", "#"};
  for (int trial = 0; trial < 300; ++trial) {
    std::string text;
    const int len = static_cast<int>(rng() % 40);
    for (int k = 0; k < len; ++k) text += alphabet[rng() % alphabet.size()];
    std::string joined;
    for (const auto& p : mic_support::gpt2_pretokenize(text)) joined += p;
    ASSERT_EQ(joined, text);
    ASSERT_EQ(tokenizer().decode(tokenizer().encode(text)), text);
  }
  std::string all_bytes;
  for (int b = 0; b < 256; ++b) all_bytes += static_cast<char>(b);
  EXPECT_EQ(tokenizer().decode(tokenizer().encode(all_bytes)), all_bytes);
}

TEST(Gpt2Tokenizer, BadFilesAreNamed) {
  EXPECT_THROW(
      {
        try {
          mic_support::Gpt2Tokenizer("/nonexistent/encoder.json", kTokenizerDir + "/vocab.bpe");
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("/nonexistent/encoder.json"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
  const std::string bad = ::testing::TempDir() + "/bad_vocab.bpe";
  std::ofstream(bad) << "#version: 0.2\nĠ t\nonly_one_symbol\n";
  try {
    mic_support::Gpt2Tokenizer(kTokenizerDir + "/encoder.json", bad);
    FAIL() << "a malformed merge line was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad + ":3"), std::string::npos) << e.what();
  }
}

TEST(Gpt2Tokenizer, ValidUtf8ReplacesBrokenSequences) {
  EXPECT_EQ(mic_support::valid_utf8("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(mic_support::valid_utf8("caf\xc3"), "caf\xef\xbf\xbd");             // cut inside a character
  EXPECT_EQ(mic_support::valid_utf8("a\xc0\x80z"), "a\xef\xbf\xbd\xef\xbf\xbdz");  // overlong NUL
  EXPECT_EQ(mic_support::valid_utf8("\xed\xa0\x80"), "\xef\xbf\xbd\xef\xbf\xbd\xef\xbf\xbd");  // a surrogate
}
